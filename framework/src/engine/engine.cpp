#include "pretouch/engine/engine.hpp"

#include <filesystem>

namespace fs = std::filesystem;

namespace pretouch {
namespace {

bool inside(const std::string& dir, const std::string& root) {
  std::error_code ec;
  const fs::path d = fs::weakly_canonical(dir, ec), r = fs::weakly_canonical(root, ec);
  auto di = d.begin();
  for (auto ri = r.begin(); ri != r.end(); ++ri, ++di) {
    if (ri->empty()) continue;  // trailing separator
    if (di == d.end() || *di != *ri) return false;
  }
  return true;
}

template <class T>
PluginInstance<T> make(const PluginRegistry& registry, const PluginConfig& pc) {
  if (!pc.enabled()) return {};
  return registry.create<T>(pc.kind, pc.name, pc.params);
}

}  // namespace

std::vector<std::string> pluginDirsFor(const ConfigNode& tree, const std::string& file,
                                       const PluginPolicy& policy) {
  std::vector<std::string> trusted = PluginRegistry::trustedDirs();
  trusted.insert(trusted.end(), policy.extra_trusted_dirs.begin(), policy.extra_trusted_dirs.end());
  std::vector<std::string> dirs = trusted;
  const ConfigNode* node = tree.find("plugin_dirs");
  if (!node || !node->isSequence()) return dirs;
  std::vector<Diagnostic> d;
  for (const auto& item : node->items) {
    if (!item.isScalar()) continue;  // reported by buildConfig
    fs::path p(item.scalar);
    if (p.is_relative() && !item.directory().empty()) p = fs::path(item.directory()) / p;
    const std::string dir = p.lexically_normal().string();
    bool ok = policy.allow_config_dirs;
    for (const auto& t : trusted) ok = ok || inside(dir, t);
    if (!ok) {
      d.push_back({item.mark, "plugin_dirs",
                   "'" + dir + "' is outside the trusted plugin directories; pass --plugin-dir " +
                       dir + " (or --allow-plugin-dirs) to load plugins from it"});
      continue;
    }
    dirs.push_back(dir);
  }
  (void)file;
  if (!d.empty()) throw ConfigError(d);
  return dirs;
}

LoadedConfig loadConfigWithPlugins(const std::string& path, const PluginPolicy& policy) {
  ConfigNode tree = loadYamlFile(path);
  LoadedConfig out;
  out.registry = std::make_unique<PluginRegistry>(pluginDirsFor(tree, path, policy));
  out.config = buildConfig(tree, path, *out.registry);
  return out;
}

Engine::Engine(const Config& config, const PluginRegistry& registry) : config_(config) {
  hardware = make<Hardware>(registry, config.hardware);
  depth_sensor = make<DepthSensor>(registry, config.depth_sensor);
  for (const auto& p : config.priors) priors.push_back(make<ShapePrior>(registry, p));
  planner = make<GraspPlanner>(registry, config.planner);
  stability = make<StabilityMetric>(registry, config.stability);
  pretouch_sensor = make<PretouchSensor>(registry, config.pretouch_sensor);
  motion = make<MotionChecker>(registry, config.motion);
}

Engine::~Engine() = default;
Engine::Engine(Engine&&) noexcept = default;
Engine& Engine::operator=(Engine&&) noexcept = default;

}  // namespace pretouch
