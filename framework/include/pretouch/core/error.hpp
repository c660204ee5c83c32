#pragma once

#include <stdexcept>
#include <string>

#include "pretouch/core/export.hpp"

namespace pretouch {

/// The one exception type the framework throws. `what()` is a complete sentence for the user:
/// what went wrong and, where the framework knows, what to do about it.
class PRETOUCH_API Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  ~Error() override;
};

/// An error that arose inside a plugin. The host catches whatever a plugin throws at the boundary
/// and re-throws it as this, naming the plugin, so a trace never ends in an anonymous exception.
class PRETOUCH_API PluginError : public Error {
 public:
  PluginError(std::string plugin, const std::string& message);
  ~PluginError() override;
  const std::string& plugin() const { return plugin_; }

 private:
  std::string plugin_;
};

}  // namespace pretouch
