// Declares a descriptor as if built by another compiler.
#include <boost/dll/alias.hpp>

#include "pretouch/plugin/abi.hpp"

namespace {
pretouch::ParamSchema noParams() {
  return {};
}
pretouch::Plugin* create(const pretouch::ParamSet&) {
  return nullptr;
}
}  // namespace

extern "C" __attribute__((visibility("default")))
const pretouch::PluginDescriptor pretouch_plugin_descriptor = {
    pretouch::kPluginAbiVersion,
    "compiler=clang 99.0;cxx11_abi=0;framework=0.0.0",
    pretouch::PluginKind::stability_metric,
    "test_bad_fingerprint",
    "0.0.1",
    "Test plugin: other build",
    &noParams,
    &create};
BOOST_DLL_ALIAS(pretouch_plugin_descriptor, pretouch_plugin)
