#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>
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

/// "0.005", "true", "[1, 2]", "\"name\"" - how a value reads in YAML.
PRETOUCH_API std::string formatValue(const ParamValue& v);

}  // namespace pretouch
