#include "yaml_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>

#include "pretouch/core/error.hpp"

namespace pretouch::sim {

namespace fs = std::filesystem;

void failAt(const ConfigNode& node, const std::string& key_path, const std::string& message) {
  throw Error(node.mark.str() + ": " + (key_path.empty() ? "" : key_path + ": ") + message);
}

bool parseReal(const std::string& text, double* out) {
  if (text.empty()) return false;
  if (text == ".inf" || text == "inf") return *out = HUGE_VAL, true;
  if (text == "-.inf" || text == "-inf") return *out = -HUGE_VAL, true;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || std::isnan(v)) return false;
  *out = v;
  return true;
}

YamlMap::YamlMap(const ConfigNode& node, std::string path) : node_(node), path_(std::move(path)) {
  if (!node.isMap()) failAt(node, path_, "expected a map of keys (key: value)");
}

void YamlMap::onlyKeys(std::initializer_list<const char*> allowed) const {
  std::vector<std::string> names(allowed.begin(), allowed.end());
  for (const auto& [key, value] : node_.entries) {
    bool ok = false;
    for (const auto& n : names) ok = ok || n == key;
    if (ok) continue;
    const std::string near = closestMatch(key, names);
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw Error(value.key_mark.str() + ": " + keyPath(key) + ": unknown key" +
                (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                "; allowed here: " + list);
  }
}

const ConfigNode& YamlMap::node(const std::string& key) const {
  const ConfigNode* n = node_.find(key);
  if (!n) failAt(node_, keyPath(key), "missing required key '" + key + "'");
  return *n;
}

void YamlMap::fail(const std::string& key, const std::string& message) const {
  const ConfigNode* n = node_.find(key);
  failAt(n ? *n : node_, keyPath(key), message);
}

namespace {
double scalarReal(const ConfigNode& n, const std::string& path) {
  double v = 0;
  if (!n.isScalar() || !parseReal(n.scalar, &v))
    failAt(n, path, "expected a real number, got '" + n.scalar + "'");
  return v;
}
}  // namespace

double YamlMap::real(const std::string& key) const {
  return scalarReal(node(key), keyPath(key));
}
double YamlMap::real(const std::string& key, double def) const {
  return has(key) ? real(key) : def;
}

double YamlMap::realIn(const std::string& key, double def, double min, double max) const {
  const double v = real(key, def);
  if (!(v >= min && v <= max))
    fail(key, "value " + std::to_string(v) + " is out of range; expected " + std::to_string(min) +
                  " to " + std::to_string(max));
  return v;
}

std::int64_t YamlMap::integer(const std::string& key, std::int64_t def, std::int64_t min,
                              std::int64_t max) const {
  if (!has(key)) return def;
  const ConfigNode& n = node(key);
  char* end = nullptr;
  const long long v = n.isScalar() ? std::strtoll(n.scalar.c_str(), &end, 10) : 0;
  if (!n.isScalar() || n.scalar.empty() || end != n.scalar.c_str() + n.scalar.size())
    failAt(n, keyPath(key), "expected an integer, got '" + n.scalar + "'");
  if (v < min || v > max)
    failAt(n, keyPath(key),
           "value " + std::to_string(v) + " is out of range; expected " + std::to_string(min) +
               " to " + std::to_string(max));
  return v;
}

bool YamlMap::boolean(const std::string& key, bool def) const {
  if (!has(key)) return def;
  const ConfigNode& n = node(key);
  if (n.isScalar() && (n.scalar == "true" || n.scalar == "True")) return true;
  if (n.isScalar() && (n.scalar == "false" || n.scalar == "False")) return false;
  failAt(n, keyPath(key), "expected true or false, got '" + n.scalar + "'");
}

std::string YamlMap::string(const std::string& key) const {
  const ConfigNode& n = node(key);
  if (!n.isScalar()) failAt(n, keyPath(key), "expected a string");
  return n.scalar;
}
std::string YamlMap::string(const std::string& key, const std::string& def) const {
  return has(key) ? string(key) : def;
}

std::vector<double> YamlMap::reals(const std::string& key, std::size_t n) const {
  const ConfigNode& list = node(key);
  if (!list.isSequence() || list.items.size() != n)
    failAt(list, keyPath(key), "expected a list of " + std::to_string(n) + " real numbers");
  std::vector<double> out;
  for (const auto& item : list.items) out.push_back(scalarReal(item, keyPath(key)));
  return out;
}

Vec3 YamlMap::vec3(const std::string& key) const {
  const auto v = reals(key, 3);
  return Vec3(v[0], v[1], v[2]);
}
Vec3 YamlMap::vec3(const std::string& key, const Vec3& def) const {
  return has(key) ? vec3(key) : def;
}

std::string YamlMap::path(const std::string& key) const {
  const ConfigNode& n = node(key);
  if (!n.isScalar() || n.scalar.empty()) failAt(n, keyPath(key), "expected a file path");
  fs::path p(n.scalar);
  if (p.is_relative() && !n.directory().empty()) p = fs::path(n.directory()) / p;
  return p.lexically_normal().string();
}

}  // namespace pretouch::sim
