// Declares a descriptor by hand with an ABI number the host does not speak.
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
    999,
    PRETOUCH_BUILD_FINGERPRINT,
    pretouch::PluginKind::stability_metric,
    "test_bad_abi",
    "0.0.1",
    "Test plugin: wrong ABI",
    &noParams,
    &create};
BOOST_DLL_ALIAS(pretouch_plugin_descriptor, pretouch_plugin)
