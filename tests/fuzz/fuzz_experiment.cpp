// Any text given as an experiment file must load or end in a ConfigError whose every diagnostic
// says something; any other exception or a crash is a bug. (Files it names are looked up on disk:
// the fuzzer's inputs name files that mostly do not exist, which is one of the paths tested.)
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "pretouch/experiment/experiment.hpp"

using namespace pretouch;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path =
      "/tmp/pretouch_fuzz_experiment_" + std::to_string(getpid()) + ".yaml";
  {
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const Experiment e = loadExperiment(path);
    if (e.scenes.empty() || e.variants.empty()) std::abort();  // loaded means runnable
    for (const auto& s : e.scenes)
      if (s.trials < 1 || s.name.empty()) std::abort();
  } catch (const ConfigError& err) {
    if (err.diagnostics().empty()) std::abort();
    for (const auto& d : err.diagnostics())
      if (d.message.empty()) std::abort();
  }
  return 0;
}
