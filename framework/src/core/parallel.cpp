#include "pretouch/core/parallel.hpp"

#include <atomic>
#include <thread>

namespace pretouch {
namespace {

int hardwareThreads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

std::atomic<int>& budget() {
  static std::atomic<int> threads{hardwareThreads()};
  return threads;
}

// Threads beyond the callers' that parallelFor calls are using now.
std::atomic<int> g_extra_in_use{0};

}  // namespace

int threadBudget() {
  return budget().load();
}

void setThreadBudget(int threads) {
  budget() = std::max(1, threads);
}

namespace detail {

int claimThreads(int wanted) {
  if (wanted <= 0) return 0;
  int used = g_extra_in_use.load();
  for (;;) {
    const int granted = std::min(wanted, threadBudget() - 1 - used);
    if (granted <= 0) return 0;
    if (g_extra_in_use.compare_exchange_weak(used, used + granted)) return granted;
  }
}

void releaseThreads(int threads) {
  if (threads > 0) g_extra_in_use -= threads;
}

}  // namespace detail
}  // namespace pretouch
