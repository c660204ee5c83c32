#pragma once

#include <initializer_list>
#include <string>
#include <vector>

#include "pretouch/config/config_node.hpp"
#include "pretouch/core/pose.hpp"

namespace pretouch::sim {

/// Strict reading of one YAML map of an object or scene file. Every error is a pretouch::Error
/// of the form "FILE:LINE:COLUMN: key.path: what is wrong; what is expected", so a user can jump
/// to the spot. Not copyable state; a thin view over a ConfigNode that must outlive it.
class YamlMap {
 public:
  /// `node` must be a map; `path` is its key path for messages ("" at the top).
  YamlMap(const ConfigNode& node, std::string path);

  /// Refuses keys that are not in `allowed` (suggesting the closest one).
  void onlyKeys(std::initializer_list<const char*> allowed) const;

  bool has(const std::string& key) const { return node_.find(key) != nullptr; }
  const ConfigNode& node(const std::string& key) const;  ///< Required.
  const ConfigNode& self() const { return node_; }
  std::string keyPath(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

  double real(const std::string& key) const;
  double real(const std::string& key, double def) const;
  /// A real that must lie in [min, max].
  double realIn(const std::string& key, double def, double min, double max) const;
  std::int64_t integer(const std::string& key, std::int64_t def, std::int64_t min,
                       std::int64_t max) const;
  bool boolean(const std::string& key, bool def) const;
  std::string string(const std::string& key) const;
  std::string string(const std::string& key, const std::string& def) const;
  /// A list of exactly `n` reals.
  std::vector<double> reals(const std::string& key, std::size_t n) const;
  Vec3 vec3(const std::string& key) const;
  Vec3 vec3(const std::string& key, const Vec3& def) const;
  /// A path resolved against the directory of the file that holds it.
  std::string path(const std::string& key) const;

  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

 private:
  const ConfigNode& node_;
  std::string path_;
};

/// "FILE:LINE:COLUMN: key: message" as a pretouch::Error.
[[noreturn]] void failAt(const ConfigNode& node, const std::string& key_path,
                         const std::string& message);

/// Parses a real number; false if the text is not one entirely.
bool parseReal(const std::string& text, double* out);

}  // namespace pretouch::sim
