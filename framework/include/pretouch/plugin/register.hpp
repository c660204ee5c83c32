#pragma once

// Included by exactly one .cpp of each plugin library: the one that declares its descriptor.
// Kept apart from abi.hpp so that only that file pulls in Boost.DLL.

#include <boost/dll/alias.hpp>

#include "pretouch/plugin/abi.hpp"

/// Declares a plugin library's descriptor. Use once per library, at namespace scope:
///   PRETOUCH_PLUGIN(MyPlanner, pretouch::PluginKind::grasp_planner, "my_planner", "1.0.0",
///                   "what it does", &MyPlanner::schema)
/// where `MyPlanner` has a constructor taking `const pretouch::ParamSet&`.
#define PRETOUCH_PLUGIN(Class, Kind, Name, Version, Summary, SchemaFn)                            \
  namespace {                                                                                     \
  ::pretouch::Plugin* pretouch_create_instance(const ::pretouch::ParamSet& p) {                   \
    return new Class(p);                                                                          \
  }                                                                                               \
  }                                                                                               \
  extern "C" __attribute__((visibility("default")))                                               \
  const ::pretouch::PluginDescriptor pretouch_plugin_descriptor = {::pretouch::kPluginAbiVersion, \
                                                                   PRETOUCH_BUILD_FINGERPRINT,    \
                                                                   Kind,                          \
                                                                   Name,                          \
                                                                   Version,                       \
                                                                   Summary,                       \
                                                                   SchemaFn,                      \
                                                                   &pretouch_create_instance};    \
  BOOST_DLL_ALIAS(pretouch_plugin_descriptor, pretouch_plugin)
