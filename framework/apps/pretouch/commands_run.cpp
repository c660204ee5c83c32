// `pretouch run CONFIG`: one trial of Algorithm 1, printed as it goes.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "pretouch/core/interrupt.hpp"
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

bool parseSeed(const std::string& text, std::uint64_t* seed) {
  // The config's own range for seeds; CLI11 would wrap "-1" around to 2^64 - 1.
  if (text.empty() || text.size() > 16 || text.find_first_not_of("0123456789") != std::string::npos)
    return false;
  *seed = std::stoull(text);
  return *seed >= 1 && *seed <= 9000000000000000ULL;
}

std::string checkWritableDir(const std::string& dir) {
  if (dir.empty()) return "an empty path; name the directory to record into";
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    return "is a file; name a directory";
  std::filesystem::create_directories(dir, ec);
  if (ec) return "cannot create it (" + ec.message() + ")";
  // Found out now, not after the capture and the planning.
  const auto probe = std::filesystem::path(dir) / ".pretouch_write_test";
  std::ofstream(probe) << "x";
  if (!std::filesystem::exists(probe, ec)) return "cannot write into it (permissions?)";
  std::filesystem::remove(probe, ec);
  return "";
}

void addRunCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("run", "Run one trial (Algorithm 1) and print each iteration");
  auto opts = std::make_shared<PluginOptions>();
  auto over = std::make_shared<TrialOverrides>();
  auto path = std::make_shared<std::string>();
  auto seed = std::make_shared<std::string>();
  auto record = std::make_shared<std::string>();
  opts->add(*cmd);
  over->add(*cmd);
  cmd->add_option("config", *path, "Config file (YAML)")->required();
  cmd->add_option("--seed", *seed, "Trial seed (default: the config's seed)");
  cmd->add_option(
      "--record", *record,
      "Write trial.json and, after each iteration, the map (.bt, .ot) and its cloud (.pcd) here");
  cmd->callback([=, &exit_code] {
    std::uint64_t trial_seed = 0;
    if (cmd->count("--seed") && !parseSeed(*seed, &trial_seed)) {
      std::cerr << "pretouch run: --seed " << *seed
                << ": expected a whole number from 1 to 9000000000000000\n";
      exit_code = kExitBadConfig;
      return;
    }
    if (cmd->count("--record")) {
      if (const std::string why = checkWritableDir(*record); !why.empty()) {
        std::cerr << "pretouch run: --record '" << *record << "': " << why << "\n";
        exit_code = kExitBadConfig;
        return;
      }
    }
    LoadedConfig loaded;
    try {
      loaded = over->load(*path, opts->policy());
    } catch (const ConfigError& e) {
      printDiagnostics(e);
      exit_code = kExitBadConfig;
      return;
    }
    std::unique_ptr<Engine> engine;
    try {
      engine = std::make_unique<Engine>(loaded.config, *loaded.registry);
    } catch (const PluginError& e) {  // a plugin refused what the config gave it
      std::cerr << *path << ": " << e.what() << "\n";
      exit_code = kExitBadConfig;
      return;
    }
    TrialOptions options;
    options.seed = trial_seed ? trial_seed : loaded.config.seed;
    options.record_dir = *record;
    options.log = [](const std::string& line) { std::cout << line << std::endl; };
    // Ctrl-C ends the trial as a fault at the next step (a robot's arm held where it is), with
    // its record written; a second Ctrl-C kills.
    const InterruptScope interrupts;
    const TrialResult r = runTrial(*engine, options);
    if (!record->empty())
      std::cout << "recorded to " << *record
                << "/ (trial.json, iter_NN_map.bt, iter_NN_cloud.pcd)\n";
    exit_code = interruptRequested()               ? kExitInterrupted
                : r.outcome == TrialOutcome::fault ? kExitFailure
                                                   : kExitOk;
  });
}

}  // namespace pretouch::cli
