#pragma once

#include <cstdint>
#include <string>

namespace pretouch {

/// The order of a pretouch sensor's readings by their 32-bit microsecond timestamps, as the
/// fingertip boards stamp them: a reading must come after the last one accepted. The counter
/// wraps every 71.6 minutes, so "after" is an unsigned difference of less than half its range.
/// A repeated timestamp is the same reading delivered twice; an earlier one arrived out of order.
/// Decoders drop both as malformed. Copyable value; one per decoder.
class ReadingOrder {
 public:
  /// "" when `timestamp_us` follows the last accepted one, which it then becomes; otherwise why
  /// not, naming `what` (e.g. "seashell buffer"), and nothing changes.
  std::string accept(std::uint32_t timestamp_us, const std::string& what) {
    if (have_) {
      const std::uint32_t delta = timestamp_us - last_;
      if (delta == 0)
        return "repeated " + what + " timestamp " + std::to_string(timestamp_us) +
               " us: the same reading delivered twice; dropped";
      if (delta > 0x80000000u)
        return what + " timestamp " + std::to_string(timestamp_us) +
               " us is not after the previous " + std::to_string(last_) +
               " us: out of order; dropped";
    }
    have_ = true;
    last_ = timestamp_us;
    return std::string();
  }

  /// Forgets the last timestamp (a new probe: the first reading is accepted whatever it holds).
  void reset() { have_ = false; }

 private:
  bool have_ = false;
  std::uint32_t last_ = 0;
};

}  // namespace pretouch
