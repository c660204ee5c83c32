#pragma once
// Private to libpretouch: the strict reading of fixed-key YAML sections that the config and the
// experiment files share (typed values, ranges, unknown keys with a did-you-mean).

#include <algorithm>
#include <string>
#include <vector>

#include "pretouch/config/config_node.hpp"
#include "pretouch/config/params.hpp"
#include "pretouch/core/gripper.hpp"

namespace pretouch::detail {

using Diags = std::vector<Diagnostic>;

/// "a, b, c", or "(none)".
std::string joinNames(const std::vector<std::string>& names);
/// `value` relative to the file `node` came from, normalised.
std::string resolvePath(const std::string& value, const ConfigNode& node);
/// Converts one YAML value to a parameter of `spec`; appends what is wrong to `d`.
bool convertValue(const ConfigNode& v, const ParamSpec& spec, const std::string& path, Diags& d,
                  ParamValue* out);
/// A list of paths, each resolved against its own file.
std::vector<std::string> readPathList(const ConfigNode* node, const std::string& path, Diags& d);

class SectionReader {
 public:
  SectionReader(const ConfigNode* node, std::string path, Diags& d)
      : node_(node), path_(std::move(path)), d_(d) {
    if (node_ && !node_->isMap() && !node_->isNull()) {
      d_.push_back({node_->mark, path_, "expected a map of keys"});
      node_ = nullptr;
    }
  }
  template <class T>
  void real(const char* key, T& out, double min, double max, const char* unit = "") {
    ParamSpec s = realParam(key, 0.0, unit, min, max, "");
    ParamValue v;
    if (const ConfigNode* n = take(key); n && convertValue(*n, s, sub(key), d_, &v))
      out = static_cast<T>(std::get<double>(v));
  }
  template <class T>
  void integer(const char* key, T& out, double min, double max) {
    ParamSpec s = intParam(key, 0, min, max, "");
    ParamValue v;
    if (const ConfigNode* n = take(key); n && convertValue(*n, s, sub(key), d_, &v))
      out = static_cast<T>(std::get<std::int64_t>(v));
  }
  void boolean(const char* key, bool& out) {
    ParamSpec s = boolParam(key, false, "");
    ParamValue v;
    if (const ConfigNode* n = take(key); n && convertValue(*n, s, sub(key), d_, &v))
      out = std::get<bool>(v);
  }
  void text(const char* key, std::string& out, std::vector<std::string> choices = {}) {
    ParamSpec s = stringParam(key, "", std::move(choices), "");
    ParamValue v;
    if (const ConfigNode* n = take(key); n && convertValue(*n, s, sub(key), d_, &v))
      out = std::get<std::string>(v);
  }
  /// One of the named values (string choices mapped to an enum where they are declared).
  template <class T>
  void choice(const char* key, T& out, const std::vector<std::pair<const char*, T>>& names) {
    std::vector<std::string> choices;
    for (const auto& [n, v] : names) choices.emplace_back(n);
    std::string s;
    text(key, s, choices);
    for (const auto& [n, v] : names)
      if (s == n) out = v;
  }
  void vec3(const char* key, Vec3& out, const char* unit) {
    ParamSpec s = realListParam(key, {}, unit, "");
    ParamValue v;
    if (const ConfigNode* n = take(key); n && convertValue(*n, s, sub(key), d_, &v)) {
      const auto& xs = std::get<std::vector<double>>(v);
      if (xs.size() != 3)
        d_.push_back({n->mark, sub(key), "expected 3 numbers [x, y, z]"});
      else
        out = Vec3(xs[0], xs[1], xs[2]);
    }
  }
  /// A key handled elsewhere; marks it known and returns it.
  const ConfigNode* take(const char* key) {
    known_.push_back(key);
    return node_ ? node_->find(key) : nullptr;
  }
  std::string sub(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  /// Reports every key nobody took, with a suggestion.
  void finish() {
    if (!node_) return;
    for (const auto& [key, value] : node_->entries) {
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      const std::string near = closestMatch(key, known_);
      d_.push_back({value.key_mark, sub(key),
                    std::string(path_.empty() ? "unknown section" : "unknown key") +
                        (near.empty() ? "; known: " + joinNames(known_)
                                      : "; did you mean '" + near + "'?")});
    }
  }

 private:
  const ConfigNode* node_;
  std::string path_;
  Diags& d_;
  std::vector<std::string> known_;
};

}  // namespace pretouch::detail
