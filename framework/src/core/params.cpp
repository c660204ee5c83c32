#include "pretouch/config/params.hpp"

#include <cmath>
#include <sstream>

#include "pretouch/core/error.hpp"

namespace pretouch {

const char* toString(ParamType t) {
  switch (t) {
    case ParamType::boolean:
      return "bool";
    case ParamType::integer:
      return "int";
    case ParamType::real:
      return "real";
    case ParamType::string:
      return "string";
    case ParamType::path:
      return "path";
    case ParamType::real_list:
      return "real list";
  }
  return "?";
}

ParamSpec realParam(std::string name, double def, std::string unit, double min, double max,
                    std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::real;
  s.default_value = def;
  s.unit = std::move(unit);
  s.min = min;
  s.max = max;
  s.doc = std::move(doc);
  return s;
}

ParamSpec intParam(std::string name, std::int64_t def, double min, double max, std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::integer;
  s.default_value = def;
  s.min = min;
  s.max = max;
  s.doc = std::move(doc);
  return s;
}

ParamSpec boolParam(std::string name, bool def, std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::boolean;
  s.default_value = def;
  s.doc = std::move(doc);
  return s;
}

ParamSpec stringParam(std::string name, std::string def, std::vector<std::string> choices,
                      std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::string;
  s.default_value = std::move(def);
  s.choices = std::move(choices);
  s.doc = std::move(doc);
  return s;
}

ParamSpec pathParam(std::string name, std::string def, std::string doc) {
  ParamSpec s = stringParam(std::move(name), std::move(def), {}, std::move(doc));
  s.type = ParamType::path;
  return s;
}

ParamSpec realListParam(std::string name, std::vector<double> def, std::string unit,
                        std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::real_list;
  s.default_value = std::move(def);
  s.unit = std::move(unit);
  s.doc = std::move(doc);
  return s;
}

ParamSet ParamSet::defaults(const ParamSchema& schema) {
  ParamSet set;
  for (const auto& s : schema) set.set(s.name, s.default_value);
  return set;
}

namespace {
template <class T>
const T& getAs(const std::map<std::string, ParamValue>& values, const std::string& name,
               const char* type) {
  auto it = values.find(name);
  if (it == values.end()) throw Error("parameter '" + name + "' is not declared");
  const T* v = std::get_if<T>(&it->second);
  if (!v) throw Error("parameter '" + name + "' is not of type " + type);
  return *v;
}
}  // namespace

double ParamSet::real(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end())
    if (const auto* i = std::get_if<std::int64_t>(&it->second)) return static_cast<double>(*i);
  return getAs<double>(values_, name, "real");
}
std::int64_t ParamSet::integer(const std::string& name) const {
  return getAs<std::int64_t>(values_, name, "int");
}
bool ParamSet::boolean(const std::string& name) const {
  return getAs<bool>(values_, name, "bool");
}
const std::string& ParamSet::string(const std::string& name) const {
  return getAs<std::string>(values_, name, "string");
}
const std::vector<double>& ParamSet::realList(const std::string& name) const {
  return getAs<std::vector<double>>(values_, name, "real list");
}

std::string formatValue(const ParamValue& v) {
  std::ostringstream os;
  os.precision(6);
  if (const auto* b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  if (const auto* i = std::get_if<std::int64_t>(&v)) return std::to_string(*i);
  if (const auto* d = std::get_if<double>(&v)) {
    if (std::isinf(*d)) return *d > 0 ? ".inf" : "-.inf";
    os << *d;
    return os.str();
  }
  if (const auto* s = std::get_if<std::string>(&v)) return "\"" + *s + "\"";
  const auto& list = std::get<std::vector<double>>(v);
  os << "[";
  for (std::size_t k = 0; k < list.size(); ++k) os << (k ? ", " : "") << list[k];
  os << "]";
  return os.str();
}

void ParamBinder::real(const char* name, double& field, const char* unit, double min, double max,
                       const char* doc) {
  if (out_) out_->push_back(realParam(name, field, unit, min, max, doc));
  if (in_) field = in_->real(name);
}

void ParamBinder::integer64(const char* name, std::int64_t& field, double min, double max,
                            const char* doc) {
  if (out_) out_->push_back(intParam(name, field, min, max, doc));
  if (in_) field = in_->integer(name);
}

void ParamBinder::boolean(const char* name, bool& field, const char* doc) {
  if (out_) out_->push_back(boolParam(name, field, doc));
  if (in_) field = in_->boolean(name);
}

void ParamBinder::string(const char* name, std::string& field, std::vector<std::string> choices,
                         const char* doc) {
  if (out_) out_->push_back(stringParam(name, field, std::move(choices), doc));
  if (in_) field = in_->string(name);
}

void ParamBinder::path(const char* name, std::string& field, const char* doc) {
  if (out_) out_->push_back(pathParam(name, field, doc));
  if (in_) field = in_->string(name);
}

void ParamBinder::realList(const char* name, std::vector<double>& field, const char* unit,
                           const char* doc, std::size_t list_size) {
  if (out_) {
    out_->push_back(realListParam(name, field, unit, doc));
    out_->back().list_size = list_size;
  }
  if (in_) field = in_->realList(name);
}

}  // namespace pretouch
