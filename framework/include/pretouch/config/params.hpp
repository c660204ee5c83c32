#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "pretouch/core/export.hpp"

namespace pretouch {

/// The types a plugin parameter can have. `path` is an input file: the host resolves it relative
/// to the directory of the config file that set it and refuses one that does not exist.
enum class ParamType { boolean, integer, real, string, path, real_list };
PRETOUCH_API const char* toString(ParamType t);

using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>>;

/// One declared parameter, as a plugin publishes it (in the spirit of OMPL's declareParam):
/// the host checks a config against these before anything is created.
struct ParamSpec {
  std::string name;  ///< snake_case, with the unit as suffix where it has one (`range_m`).
  ParamType type = ParamType::real;
  ParamValue default_value;
  std::string unit;                                       ///< "m", "1/m", "Hz", "" for none.
  double min = -std::numeric_limits<double>::infinity();  ///< Inclusive; numbers only.
  double max = std::numeric_limits<double>::infinity();   ///< Inclusive; numbers only.
  std::vector<std::string> choices;                       ///< Allowed strings (empty: any).
  std::string doc;                                        ///< One line.
  std::size_t list_size = 0;  ///< real_list: exactly this many numbers (0: any number).
};

using ParamSchema = std::vector<ParamSpec>;

/// Helpers to write schemas compactly.
PRETOUCH_API ParamSpec realParam(std::string name, double def, std::string unit, double min,
                                 double max, std::string doc);
PRETOUCH_API ParamSpec intParam(std::string name, std::int64_t def, double min, double max,
                                std::string doc);
PRETOUCH_API ParamSpec boolParam(std::string name, bool def, std::string doc);
PRETOUCH_API ParamSpec stringParam(std::string name, std::string def,
                                   std::vector<std::string> choices, std::string doc);
PRETOUCH_API ParamSpec pathParam(std::string name, std::string def, std::string doc);
PRETOUCH_API ParamSpec realListParam(std::string name, std::vector<double> def, std::string unit,
                                     std::string doc);

/// Validated parameter values: every declared parameter is present (set or defaulted), each of
/// its declared type and in range. Copyable value.
class PRETOUCH_API ParamSet {
 public:
  ParamSet() = default;
  /// Every parameter at its default.
  static ParamSet defaults(const ParamSchema& schema);

  void set(const std::string& name, ParamValue v) { values_[name] = std::move(v); }
  bool has(const std::string& name) const { return values_.count(name) != 0; }

  /// Typed access; throws pretouch::Error naming the parameter if missing or of another type.
  double real(const std::string& name) const;
  std::int64_t integer(const std::string& name) const;
  bool boolean(const std::string& name) const;
  const std::string& string(const std::string& name) const;
  const std::vector<double>& realList(const std::string& name) const;

  const std::map<std::string, ParamValue>& values() const { return values_; }

 private:
  std::map<std::string, ParamValue> values_;
};

/// Declares each parameter once, bound to a field of a plugin's settings struct (in the spirit
/// of Drake's `Visit(DRAKE_NVP(...))` and OMPL's `declareParam`): the same `bind` function makes
/// the schema, with each field's value in a default-constructed struct as its default, and reads
/// a validated ParamSet back into the fields, so a name, a default and a reading cannot drift
/// apart. Choices map strings to values (an enum, a bool) where they are declared.
///
///   struct MyOptions {
///     double range_m = 0.004;
///     enum class Rule { set, add_log_odds } rule = Rule::set;
///     void bind(ParamBinder& b) {
///       b.real("range_m", range_m, "m", 0.0, 0.02, "Sensing range");
///       b.choice("rule", rule, {{"set", Rule::set}, {"add_log_odds", Rule::add_log_odds}},
///                "How a prior writes a cell");
///     }
///   };
///   ParamSchema s = schemaOf<MyOptions>();   MyOptions o = fromParams<MyOptions>(set);
class PRETOUCH_API ParamBinder {
 public:
  /// Appends a spec per bound field to `*out`; fields are read, not written.
  static ParamBinder declaring(ParamSchema* out) { return ParamBinder(out, nullptr); }
  /// Writes each bound field from `in` (validated against the same schema).
  static ParamBinder reading(const ParamSet& in) { return ParamBinder(nullptr, &in); }

  void real(const char* name, double& field, const char* unit, double min, double max,
            const char* doc);
  template <class Int>
  void integer(const char* name, Int& field, double min, double max, const char* doc) {
    std::int64_t v = static_cast<std::int64_t>(field);
    integer64(name, v, min, max, doc);
    field = static_cast<Int>(v);
  }
  void boolean(const char* name, bool& field, const char* doc);
  /// A free string (`choices` empty) or one of `choices`.
  void string(const char* name, std::string& field, std::vector<std::string> choices,
              const char* doc);
  void path(const char* name, std::string& field, const char* doc);
  void realList(const char* name, std::vector<double>& field, const char* unit, const char* doc,
                std::size_t list_size = 0);
  /// A fixed-size vector of numbers (an Eigen Vec3: `[x, y, z]` in YAML, exactly that many).
  template <class Vec>
  void realArray(const char* name, Vec& field, const char* unit, const char* doc) {
    std::vector<double> v(field.data(), field.data() + field.size());
    realList(name, v, unit, doc, static_cast<std::size_t>(field.size()));
    for (std::size_t i = 0; i < v.size() && i < static_cast<std::size_t>(field.size()); ++i)
      field[static_cast<decltype(field.size())>(i)] = v[i];
  }
  /// One of the named values; the field's value must be one of them (its name is the default).
  template <class T>
  void choice(const char* name, T& field, const std::vector<std::pair<const char*, T>>& names,
              const char* doc) {
    std::vector<std::string> strings;
    std::string current;
    for (const auto& [n, v] : names) {
      strings.emplace_back(n);
      if (v == field && current.empty()) current = n;
    }
    string(name, current, strings, doc);
    if (in_)
      for (const auto& [n, v] : names)
        if (current == n) field = v;
  }

 private:
  ParamBinder(ParamSchema* out, const ParamSet* in) : out_(out), in_(in) {}
  void integer64(const char* name, std::int64_t& field, double min, double max, const char* doc);
  ParamSchema* out_;
  const ParamSet* in_;
};

/// The schema of a settings struct with a `void bind(ParamBinder&)` member, its defaults those
/// of `defaults` (a default-constructed one unless given).
template <class Options>
ParamSchema schemaOf(Options defaults = Options{}) {
  ParamSchema schema;
  ParamBinder b = ParamBinder::declaring(&schema);
  defaults.bind(b);
  return schema;
}

/// A settings struct read from validated parameters (see schemaOf).
template <class Options>
Options fromParams(const ParamSet& params) {
  Options o;
  ParamBinder b = ParamBinder::reading(params);
  o.bind(b);
  return o;
}

/// "0.005", "true", "[1, 2]", "\"name\"" - how a value reads in YAML.
PRETOUCH_API std::string formatValue(const ParamValue& v);

}  // namespace pretouch
