#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "pretouch/engine/engine.hpp"

namespace pretouch::cli {

/// Exit codes of the command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;        ///< Ran, but the work failed (a fault, a bad file).
inline constexpr int kExitBadConfig = 2;      ///< The config or the arguments are invalid.
inline constexpr int kExitInterrupted = 130;  ///< Stopped by Ctrl-C or SIGTERM (128 + SIGINT).

/// Options every subcommand that loads plugins shares.
struct PluginOptions {
  std::vector<std::string> plugin_dirs;
  bool allow_plugin_dirs = false;
  void add(CLI::App& app);
  PluginPolicy policy() const { return PluginPolicy{plugin_dirs, allow_plugin_dirs}; }
  std::vector<std::string> directories() const;
};

/// Options of commands that run trials: the scene and key=value overrides of the config.
struct TrialOverrides {
  std::string scene;
  std::vector<std::string> sets;
  void add(CLI::App& app);
  /// Loads `path`, applies the overrides, scans plugins and validates.
  LoadedConfig load(const std::string& path, const PluginPolicy& policy) const;
};

/// Each subcommand registers itself; `run` holds its exit code once CLI11 has parsed.
void addPluginsCommand(CLI::App& app, int& exit_code);
void addValidateCommand(CLI::App& app, int& exit_code);
void addRunCommand(CLI::App& app, int& exit_code);
void addPerceiveCommand(CLI::App& app, int& exit_code);
void addPlanCommand(CLI::App& app, int& exit_code);
void addPlotCommand(CLI::App& app, int& exit_code);
void addBenchCommand(CLI::App& app, int& exit_code);
void addReportCommand(CLI::App& app, int& exit_code);

/// Draws the trial recorded in `dir` as `dir`/trial.svg. Throws Error on a bad record.
void plotTrialDir(const std::string& dir);

/// A trial seed from the command line: a whole number in [1, 9e15] (the config's range).
bool parseSeed(const std::string& text, std::uint64_t* seed);
/// Creates `dir` if needed and checks it can be written into: "" if so, else why not.
std::string checkWritableDir(const std::string& dir);

/// Prints every diagnostic of a ConfigError, one per line, to stderr.
void printDiagnostics(const ConfigError& e);

/// `work()`'s exit code; a ConfigError printed as diagnostics (kExitBadConfig), any other error
/// as "pretouch COMMAND: what" (kExitFailure).
int exitCodeOf(const char* command, const std::function<int()>& work);

}  // namespace pretouch::cli
