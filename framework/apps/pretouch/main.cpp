// The `pretouch` command: one binary, one subcommand per job.
#include <iostream>

#include "commands.hpp"
#include "pretouch/plugin/abi.hpp"

namespace pretouch::cli {

void PluginOptions::add(CLI::App& app) {
  app.add_option("--plugin-dir", plugin_dirs,
                 "Also load plugins from this directory (trusted; may be repeated)");
  app.add_flag("--allow-plugin-dirs", allow_plugin_dirs,
               "Trust every plugin directory the config names in plugin_dirs");
}

std::vector<std::string> PluginOptions::directories() const {
  auto dirs = PluginRegistry::trustedDirs();
  dirs.insert(dirs.end(), plugin_dirs.begin(), plugin_dirs.end());
  return dirs;
}

void printDiagnostics(const ConfigError& e) {
  for (const auto& d : e.diagnostics()) std::cerr << d.format() << "\n";
}

int exitCodeOf(const char* command, const std::function<int()>& work) {
  try {
    return work();
  } catch (const ConfigError& e) {
    printDiagnostics(e);
    return kExitBadConfig;
  } catch (const std::exception& e) {
    std::cerr << "pretouch " << command << ": " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace pretouch::cli

int main(int argc, char** argv) {
  using namespace pretouch::cli;
  CLI::App app{
      "pretouch: grasp unknown and transparent objects by probing uncertain contacts with a "
      "pretouch sensor before grasping"};
  app.set_version_flag("--version", std::string("pretouch ") + PRETOUCH_FRAMEWORK_VERSION +
                                        " (plugin ABI " +
                                        std::to_string(pretouch::kPluginAbiVersion) + ")");
  app.require_subcommand(1);
  int exit_code = kExitOk;
  addPluginsCommand(app, exit_code);
  addValidateCommand(app, exit_code);
  addRunCommand(app, exit_code);
  addPerceiveCommand(app, exit_code);
  addPlanCommand(app, exit_code);
  addPlotCommand(app, exit_code);
  addBenchCommand(app, exit_code);
  addReportCommand(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitBadConfig;
  } catch (const pretouch::ConfigError& e) {
    printDiagnostics(e);
    return kExitBadConfig;
  } catch (const std::exception& e) {
    std::cerr << "pretouch: " << e.what() << "\n";
    return kExitFailure;
  }
  return exit_code;
}
