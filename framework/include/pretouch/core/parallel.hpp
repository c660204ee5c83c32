#pragma once
// One way to run independent pieces of work on several threads, within one process-wide thread
// budget. The budget exists because this code also runs inside `pretouch bench` workers (one
// process per trial, as many as cores): each of them spawning a thread per core for the camera,
// the priors and the segmentation oversubscribes the machine and makes every trial slower.

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace pretouch {

/// The most threads parallelFor calls may keep busy at once in this process, the calling
/// thread included (>= 1). Default: the machine's hardware threads.
int threadBudget();

/// Sets the budget (values below 1 count as 1). `pretouch bench` gives each worker process
/// cores / jobs; a test sets 1 to check that a loop's result does not depend on its threads.
void setThreadBudget(int threads);

namespace detail {
/// Takes up to `wanted` threads beyond the caller's from the budget; returns how many it got
/// (0 when the budget is used up, e.g. inside another parallelFor). Give them back with
/// releaseThreads.
int claimThreads(int wanted);
void releaseThreads(int threads);
}  // namespace detail

/// Calls fn(part) once for every part in [0, parts), on the calling thread and on as many more
/// threads as the budget has free, each taking the next part not yet started; returns when all
/// have finished. After an exception no new part starts, and the exception of the lowest failed
/// part is rethrown. Because which thread runs a part varies, fn must write only what belongs
/// to its part: the result is then the same for every budget (1 included).
template <class Fn>
void parallelFor(int parts, Fn&& fn) {
  if (parts <= 0) return;
  const int extra = parts > 1 ? detail::claimThreads(parts - 1) : 0;
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::mutex error_mutex;
  int error_part = parts;
  std::exception_ptr error;
  auto work = [&] {
    for (int p; !failed.load(std::memory_order_relaxed) && (p = next.fetch_add(1)) < parts;) {
      try {
        fn(p);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (p < error_part) error_part = p, error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(extra));
  try {
    for (int t = 0; t < extra; ++t) pool.emplace_back(work);
  } catch (...) {
    // No thread to be had (resource limits): the parts not taken run on this thread.
  }
  work();
  for (auto& th : pool) th.join();
  detail::releaseThreads(extra);
  if (error) std::rethrow_exception(error);
}

}  // namespace pretouch
