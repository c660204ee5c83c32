#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pretouch/config/config.hpp"
#include "pretouch/engine/plugin_registry.hpp"
#include "pretouch/plugin/depth_sensor.hpp"
#include "pretouch/plugin/grasp_planner.hpp"
#include "pretouch/plugin/hardware.hpp"
#include "pretouch/plugin/motion_checker.hpp"
#include "pretouch/plugin/pretouch_sensor.hpp"
#include "pretouch/plugin/shape_prior.hpp"
#include "pretouch/plugin/stability_metric.hpp"

namespace pretouch {

/// Which plugin directories a run may load from. The build's own directory and those in
/// PRETOUCH_PLUGIN_PATH are trusted; a config's `plugin_dirs` must lie inside a trusted one, or
/// the user must allow it explicitly (`--allow-plugin-dirs`).
struct PluginPolicy {
  std::vector<std::string> extra_trusted_dirs;  ///< From the command line (--plugin-dir).
  bool allow_config_dirs = false;               ///< Accept any directory a config names.
};

/// The directories to scan for `config`, or throws ConfigError naming an untrusted entry.
PRETOUCH_API std::vector<std::string> pluginDirsFor(const ConfigNode& tree, const std::string& file,
                                                    const PluginPolicy& policy);

/// Every plugin of one configured pipeline, created from a validated Config. Owns the instances;
/// they may outlive the registry that loaded them. Move-only.
class PRETOUCH_API Engine {
 public:
  /// Loads plugins from `registry` as `config` names them. Throws Error/PluginError naming the
  /// plugin that could not be created.
  Engine(const Config& config, const PluginRegistry& registry);
  ~Engine();
  Engine(Engine&&) noexcept;
  Engine& operator=(Engine&&) noexcept;

  const Config& config() const { return config_; }

  PluginInstance<Hardware> hardware;
  PluginInstance<DepthSensor> depth_sensor;
  std::vector<PluginInstance<ShapePrior>> priors;
  PluginInstance<GraspPlanner> planner;
  PluginInstance<StabilityMetric> stability;
  PluginInstance<PretouchSensor> pretouch_sensor;
  PluginInstance<MotionChecker> motion;

 private:
  Config config_;
};

/// Reads `path`, scans the plugin directories the policy allows and validates the config:
/// the usual first step of every command. Throws ConfigError with every problem found.
struct LoadedConfig {
  std::unique_ptr<PluginRegistry> registry;
  Config config;
};
PRETOUCH_API LoadedConfig loadConfigWithPlugins(const std::string& path,
                                                const PluginPolicy& policy);

}  // namespace pretouch
