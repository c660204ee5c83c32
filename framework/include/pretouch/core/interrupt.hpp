#pragma once
// A process-wide request to stop, set from a signal handler (Ctrl-C, or SIGTERM as a batch system
// sends) and read by whatever runs long: the pr2 plugin between the goals it streams holds the arm
// where it is and ends the trial as a fault instead of being killed mid-motion. The host owns the
// signals; plugins only read the flag.

#include "pretouch/core/export.hpp"

namespace pretouch {

/// Whether a stop was requested since the process started (or since clearInterrupt()).
/// Async-signal-safe to set, cheap to read: plugins may poll it every control tick.
PRETOUCH_API bool interruptRequested();

/// What asked, for messages: "SIGINT", "SIGTERM", or "a stop request" (requestInterrupt()).
PRETOUCH_API const char* interruptName();

/// Requests a stop without a signal (a test, an embedding application's own stop button).
PRETOUCH_API void requestInterrupt();

/// Forgets a request (a test running several trials in one process).
PRETOUCH_API void clearInterrupt();

/// While alive, SIGINT and SIGTERM request a stop instead of killing the process; the first
/// signal also restores the default action, so a second Ctrl-C kills at once. A signal ignored
/// when it starts (nohup, a shell's background job) stays ignored. The previous handlers come
/// back when it ends.
class PRETOUCH_API InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  struct Saved;
  Saved* saved_;
};

}  // namespace pretouch
