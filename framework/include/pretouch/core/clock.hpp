#pragma once

#include <chrono>

namespace pretouch {

/// The clock of every stage time a record or a planner's statistics report: monotonic, so a
/// wall-clock step during a trial cannot make a stage take negative time.
using SteadyClock = std::chrono::steady_clock;

/// Seconds on SteadyClock since `t0`.
inline double secondsSince(SteadyClock::time_point t0) {
  return std::chrono::duration<double>(SteadyClock::now() - t0).count();
}

}  // namespace pretouch
