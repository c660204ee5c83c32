#pragma once
// For a test that needs a real plugin from another folder (a stability metric, the depth model):
// the plugin as the build ships it, loaded through the framework's registry like any host does,
// so no test links another plugin's internals.

#include <string>

#include "pretouch/engine/plugin_registry.hpp"

namespace pretouch::test {

/// The plugins in the build's plugin directory.
inline const PluginRegistry& builtPlugins() {
  static const PluginRegistry registry({PluginRegistry::defaultPluginDir()});
  return registry;
}

/// Whether the build has the plugin (a test without it skips itself).
inline bool haveBuiltPlugin(PluginKind kind, const std::string& name) {
  return builtPlugins().find(kind, name) != nullptr;
}

/// The plugin's declared defaults with `overrides` set over them.
inline ParamSet builtPluginParams(PluginKind kind, const std::string& name,
                                  const ParamSet& overrides = {}) {
  const PluginInfo* info = builtPlugins().find(kind, name);
  if (!info) throw Error("the build has no " + std::string(toString(kind)) + " '" + name + "'");
  ParamSet p = ParamSet::defaults(info->schema);
  for (const auto& [key, value] : overrides.values()) p.set(key, value);
  return p;
}

/// An instance of a built plugin (see builtPluginParams).
template <class T>
PluginInstance<T> makeBuiltPlugin(PluginKind kind, const std::string& name,
                                  const ParamSet& overrides = {}) {
  return builtPlugins().create<T>(kind, name, builtPluginParams(kind, name, overrides));
}

}  // namespace pretouch::test
