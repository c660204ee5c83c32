// `pretouch run CONFIG`: one trial of Algorithm 1, printed as it goes.
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "pretouch/engine/trial.hpp"

namespace pretouch::cli {

void TrialOverrides::add(CLI::App& cmd) {
  cmd.add_option("--scene", scene,
                 "Scene file for the simulated hardware (sets hardware.params.scene)");
  cmd.add_option("--set", sets, "Override a config value: key.path=YAML (may be repeated)");
}

LoadedConfig TrialOverrides::load(const std::string& path, const PluginPolicy& policy) const {
  ConfigNode tree = loadYamlFile(path);
  const std::string cwd = std::filesystem::current_path().string();
  if (!scene.empty()) setByPath(tree, "hardware.params.scene", "\"" + scene + "\"", "--scene", cwd);
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError({{SourceMark{"--set", 0, 0}, s, "expected key.path=value"}});
    setByPath(tree, s.substr(0, eq), s.substr(eq + 1), "--set", cwd);
  }
  LoadedConfig out;
  out.registry = std::make_unique<PluginRegistry>(pluginDirsFor(tree, path, policy));
  out.config = buildConfig(tree, path, *out.registry);
  return out;
}

void addRunCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("run", "Run one trial (Algorithm 1) and print each iteration");
  auto opts = std::make_shared<PluginOptions>();
  auto over = std::make_shared<TrialOverrides>();
  auto path = std::make_shared<std::string>();
  auto seed = std::make_shared<std::uint64_t>(0);
  auto record = std::make_shared<std::string>();
  opts->add(*cmd);
  over->add(*cmd);
  cmd->add_option("config", *path, "Config file (YAML)")->required();
  cmd->add_option("--seed", *seed, "Trial seed (default: the config's seed)");
  cmd->add_option(
      "--record", *record,
      "Write trial.json and, after each iteration, the map (.bt, .ot) and its cloud (.pcd) here");
  cmd->callback([=, &exit_code] {
    LoadedConfig loaded;
    try {
      loaded = over->load(*path, opts->policy());
    } catch (const ConfigError& e) {
      printDiagnostics(e);
      exit_code = kExitBadConfig;
      return;
    }
    Engine engine(loaded.config, *loaded.registry);
    TrialOptions options;
    options.seed = *seed ? *seed : loaded.config.seed;
    options.record_dir = *record;
    options.log = [](const std::string& line) { std::cout << line << std::endl; };
    const TrialResult r = runTrial(engine, options);
    if (!record->empty())
      std::cout << "recorded to " << *record
                << "/ (trial.json, iter_NN_map.bt, iter_NN_cloud.pcd)\n";
    exit_code = r.outcome == TrialOutcome::fault ? kExitFailure : kExitOk;
  });
}

}  // namespace pretouch::cli
