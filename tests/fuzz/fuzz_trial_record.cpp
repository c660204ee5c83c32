// Any text given to the trial record reader (`plot`, `report` and `bench` read records that
// other processes and people wrote) must end in a TrialResult that writes and reads back, or in a
// pretouch::Error that says what is wrong; any other exception or a crash is a bug.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "pretouch/engine/trial_record.hpp"

using namespace pretouch;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const TrialResult r = trialFromJson(text, "fuzz.json");
    // What was accepted must survive its own writer and reader.
    const TrialResult back = trialFromJson(trialToJson(r, -1), "fuzz.json (rewritten)");
    if (back.seed != r.seed || back.outcome != r.outcome ||
        back.iterations.size() != r.iterations.size())
      std::abort();
  } catch (const Error& e) {
    if (std::string(e.what()).rfind("fuzz.json", 0) != 0) std::abort();  // names its source
  }
  return 0;
}
