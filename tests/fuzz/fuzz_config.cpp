// Any text given to the config loader must end in a valid Config or a ConfigError whose every
// diagnostic says something; any other exception or a crash is a bug.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "pretouch/config/config.hpp"
#include "pretouch/engine/plugin_registry.hpp"

using namespace pretouch;

namespace {
// A schema with one parameter of every type, so `params:` maps exercise the converters.
const ParamSchema& schema() {
  static const ParamSchema s = {
      realParam("range_m", 0.004, "m", 0.0, 0.1, "a real"),
      intParam("k", 40, 1, 1000, "an integer"),
      boolParam("on", true, "a flag"),
      stringParam("mode", "a", {"a", "b"}, "a choice"),
      pathParam("file", "x.yaml", "a path"),
      realListParam("list", {1.0}, "m", "a list"),
  };
  return s;
}

void check(const ConfigError& e) {
  if (e.diagnostics().empty()) std::abort();
  for (const auto& d : e.diagnostics())
    if (d.message.empty() || d.format().empty()) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const PluginRegistry registry(std::vector<std::string>{});
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ConfigNode tree = parseYaml(text, "fuzz.yaml");
    if (tree.isMap()) {
      std::vector<Diagnostic> d;
      if (const ConfigNode* params = tree.find("params"))
        validateParams(params, schema(), "fuzz", "params", tree.mark, d);
    }
    buildConfig(tree, "fuzz.yaml", registry);
  } catch (const ConfigError& e) {
    check(e);
  }
  return 0;
}
