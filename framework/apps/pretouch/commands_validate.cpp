// `pretouch validate CONFIG`: every problem of a config, before anything runs.
#include <iostream>

#include "commands.hpp"
#include "pretouch/engine/engine.hpp"

namespace pretouch::cli {

void addValidateCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("validate",
                                 "Check a config against the plugins' schemas; exit 2 on errors");
  auto opts = std::make_shared<PluginOptions>();
  auto path = std::make_shared<std::string>();
  auto over = std::make_shared<TrialOverrides>();
  opts->add(*cmd);
  over->add(*cmd);  // the same overrides as `run`, so what runs is what was checked
  cmd->add_option("config", *path, "Config file (YAML)")->required();
  cmd->callback([opts, path, over, &exit_code] {
    try {
      LoadedConfig loaded = over->load(*path, opts->policy());
      const Config& c = loaded.config;
      // Each plugin made as `run` makes it: what its constructor reads (the sim's scene, its
      // objects and meshes) is checked too, and nothing moves (hardware connects on configure).
      try {
        Engine engine(c, *loaded.registry);
      } catch (const PluginError& e) {
        std::cerr << *path << ": " << e.what() << "\n";
        exit_code = kExitBadConfig;
        return;
      }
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
