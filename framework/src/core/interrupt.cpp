#include "pretouch/core/interrupt.hpp"

#include <atomic>
#include <csignal>
#include <utility>

namespace pretouch {
namespace {

// Lock-free atomics are async-signal-safe; a volatile sig_atomic_t would not be visible to the
// plugins' threads in order.
std::atomic<int> g_signal{0};
std::atomic<bool> g_requested{false};
static_assert(std::atomic<int>::is_always_lock_free && std::atomic<bool>::is_always_lock_free);

extern "C" void onStopSignal(int sig) {
  g_signal.store(sig, std::memory_order_relaxed);
  g_requested.store(true, std::memory_order_release);
  std::signal(sig, SIG_DFL);  // a second one kills
}

}  // namespace

bool interruptRequested() {
  return g_requested.load(std::memory_order_acquire);
}

const char* interruptName() {
  const int sig = g_signal.load(std::memory_order_relaxed);
  return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a stop request";
}

void requestInterrupt() {
  g_requested.store(true, std::memory_order_release);
}

void clearInterrupt() {
  g_signal.store(0, std::memory_order_relaxed);
  g_requested.store(false, std::memory_order_release);
}

struct InterruptScope::Saved {
  struct sigaction sigint;
  struct sigaction sigterm;
};

InterruptScope::InterruptScope() : saved_(new Saved{}) {
  struct sigaction a {};
  a.sa_handler = onStopSignal;
  sigemptyset(&a.sa_mask);
  a.sa_flags = SA_RESTART;  // a read or sleep in progress goes on; the flag is polled
  // A signal the process was started with ignored stays ignored (nohup, a shell's background
  // job): whoever ignored it did not want it to stop this process.
  for (auto [sig, old] :
       {std::pair{SIGINT, &saved_->sigint}, std::pair{SIGTERM, &saved_->sigterm}}) {
    sigaction(sig, nullptr, old);
    if (old->sa_handler != SIG_IGN) sigaction(sig, &a, nullptr);
  }
}

InterruptScope::~InterruptScope() {
  sigaction(SIGINT, &saved_->sigint, nullptr);
  sigaction(SIGTERM, &saved_->sigterm, nullptr);
  delete saved_;
}

}  // namespace pretouch
