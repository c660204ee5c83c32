#pragma once
// Private to libpretouch: the strict reading of fixed-key YAML sections that the config and the
// experiment files share (typed values, ranges, unknown keys with a did-you-mean).

#include <algorithm>
#include <string>
#include <vector>

#include "pretouch/config/config_node.hpp"
#include "pretouch/config/params.hpp"
#include "pretouch/config/sections.hpp"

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
  /// The keys `bind` declares, each typed and in range as declared; a key left out or wrong
  /// keeps the value `out` had.
  template <class Settings>
  void declared(void (*bind)(ParamBinder&, Settings&), Settings& out) {
    const ParamSchema schema = sectionSchema(bind, out);
    ParamSet set = ParamSet::defaults(schema);
    for (const auto& spec : schema) {
      ParamValue v;
      if (convert(spec, &v)) set.set(spec.name, std::move(v));
    }
    ParamBinder read = ParamBinder::reading(set);
    bind(read, out);
  }
  template <class T>
  void real(const char* key, T& out, double min, double max, const char* unit = "") {
    ParamValue v;
    if (convert(realParam(key, 0.0, unit, min, max, ""), &v))
      out = static_cast<T>(std::get<double>(v));
  }
  template <class T>
  void integer(const char* key, T& out, double min, double max) {
    ParamValue v;
    if (convert(intParam(key, 0, min, max, ""), &v))
      out = static_cast<T>(std::get<std::int64_t>(v));
  }
  void text(const char* key, std::string& out, std::vector<std::string> choices = {}) {
    ParamValue v;
    if (convert(stringParam(key, "", std::move(choices), ""), &v)) out = std::get<std::string>(v);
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
  bool convert(const ParamSpec& spec, ParamValue* out) {
    const ConfigNode* n = take(spec.name.c_str());
    return n && convertValue(*n, spec, sub(spec.name), d_, out);
  }
  const ConfigNode* node_;
  std::string path_;
  Diags& d_;
  std::vector<std::string> known_;
};

/// Reads a section whose keys `bind` declares (a framework section, see sections.hpp).
template <class Settings>
void readDeclared(const ConfigNode* node, const std::string& path,
                  void (*bind)(ParamBinder&, Settings&), Settings& out, Diags& d) {
  SectionReader r(node, path, d);
  r.declared(bind, out);
  r.finish();
}

}  // namespace pretouch::detail
