// `pretouch validate CONFIG`: every problem of a config, before anything runs.
#include <iostream>

#include "commands.hpp"

namespace pretouch::cli {

void addValidateCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("validate",
                                 "Check a config against the plugins' schemas; exit 2 on errors");
  auto opts = std::make_shared<PluginOptions>();
  auto path = std::make_shared<std::string>();
  opts->add(*cmd);
  cmd->add_option("config", *path, "Config file (YAML)")->required();
  cmd->callback([opts, path, &exit_code] {
    try {
      LoadedConfig loaded = loadConfigWithPlugins(*path, opts->policy());
      const Config& c = loaded.config;
      std::cout << *path << ": ok";
      auto show = [](const char* what, const PluginConfig& p) {
        if (p.enabled()) std::cout << "\n  " << what << ": " << p.name;
      };
      show("hardware", c.hardware);
      show("depth_sensor", c.depth_sensor);
      for (const auto& p : c.priors) show("prior", p);
      show("planner", c.planner);
      show("stability", c.stability);
      show("pretouch_sensor", c.pretouch_sensor);
      show("motion", c.motion);
      std::cout << "\n";
      exit_code = kExitOk;
    } catch (const ConfigError& e) {
      printDiagnostics(e);
      exit_code = kExitBadConfig;
    }
  });
}

}  // namespace pretouch::cli
