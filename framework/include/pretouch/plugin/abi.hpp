#pragma once

// The one thing every plugin library exports. Read this file before writing a plugin; the rules
// are in docs/plugin-author-guide.md.

#include <cstdint>

#include "pretouch/config/params.hpp"
#include "pretouch/core/export.hpp"

namespace pretouch {

/// Bumped whenever a header under pretouch/plugin/ or pretouch/core/, or the schema types of
/// pretouch/config/params.hpp, change in a way that breaks binary compatibility. The host refuses a
/// library built against another number.
inline constexpr std::uint32_t kPluginAbiVersion = 3;

#define PRETOUCH_STRINGIFY_IMPL(x) #x
#define PRETOUCH_STRINGIFY(x) PRETOUCH_STRINGIFY_IMPL(x)
#ifndef PRETOUCH_FRAMEWORK_VERSION
#define PRETOUCH_FRAMEWORK_VERSION "0.1.0"
#endif

/// What must match between host and plugin beyond the ABI number: the compiler, the C++ library
/// ABI, Eigen's alignment (Debian's PCL needs 16) and the framework version. Computed in the
/// translation unit that includes it, so host and plugin each embed their own.
#define PRETOUCH_BUILD_FINGERPRINT                          \
  "compiler=" __VERSION__ ";cxx11_abi=" PRETOUCH_STRINGIFY( \
      _GLIBCXX_USE_CXX11_ABI) ";framework=" PRETOUCH_FRAMEWORK_VERSION

/// Kinds of plugin, one interface each (see the headers beside this one).
enum class PluginKind : std::uint32_t {
  shape_prior = 1,
  grasp_planner = 2,
  stability_metric = 3,
  depth_sensor = 4,
  pretouch_sensor = 5,
  hardware = 6,
  motion_checker = 7,
};
PRETOUCH_API const char* toString(PluginKind k);
/// Parses "grasp_planner" etc.; returns false if unknown.
PRETOUCH_API bool parsePluginKind(const char* text, PluginKind* out);

class Plugin;

/// The exported descriptor. The first two fields are plain data so the host can check them
/// before it touches anything whose layout could differ.
struct PluginDescriptor {
  std::uint32_t abi_version;
  const char* fingerprint;  ///< PRETOUCH_BUILD_FINGERPRINT of the plugin's build.
  PluginKind kind;
  const char* name;         ///< Unique within its kind; what configs name.
  const char* version;      ///< The plugin's own version.
  const char* summary;      ///< One line for `pretouch plugins`.
  ParamSchema (*schema)();  ///< The parameters it accepts.
  /// Makes one instance from validated parameters. Ownership passes to the caller; the host
  /// deletes it through the virtual destructor while the library is still loaded.
  Plugin* (*create)(const ParamSet& params);
};

/// Base of every plugin interface: no data, no copying, a virtual destructor.
class PRETOUCH_API Plugin {
 public:
  Plugin() = default;
  Plugin(const Plugin&) = delete;
  Plugin& operator=(const Plugin&) = delete;
  virtual ~Plugin();
};

}  // namespace pretouch
