#include "pretouch/config/config.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include "pretouch/engine/plugin_registry.hpp"
#include "section_reader.hpp"

namespace fs = std::filesystem;

namespace pretouch {

namespace {

bool parseReal(const std::string& s, double* out) {
  if (s == ".inf" || s == "+.inf" || s == ".Inf") return *out = INFINITY, true;
  if (s == "-.inf" || s == "-.Inf") return *out = -INFINITY, true;
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (errno != 0 || end != s.c_str() + s.size() || std::isnan(v)) return false;
  *out = v;
  return true;
}

bool parseInt(const std::string& s, std::int64_t* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || end != s.c_str() + s.size()) return false;
  *out = v;
  return true;
}

bool parseBool(const std::string& s, bool* out) {
  if (s == "true" || s == "True" || s == "TRUE") return *out = true, true;
  if (s == "false" || s == "False" || s == "FALSE") return *out = false, true;
  return false;
}

std::string rangeText(double min, double max, const std::string& unit) {
  std::ostringstream os;
  os << "[" << formatValue(min) << ", " << formatValue(max) << "]";
  if (!unit.empty()) os << " " << unit;
  return os.str();
}

}  // namespace

namespace detail {

std::string joinNames(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) s += (i ? ", " : "") + names[i];
  return s.empty() ? "(none)" : s;
}

std::string resolvePath(const std::string& value, const ConfigNode& node) {
  fs::path p(value);
  if (p.is_relative() && !node.directory().empty()) p = fs::path(node.directory()) / p;
  return p.lexically_normal().string();
}

/// Converts one YAML value to a parameter of `spec`; reports what is wrong.
bool convertValue(const ConfigNode& v, const ParamSpec& spec, const std::string& path, Diags& d,
                  ParamValue* out) {
  auto fail = [&](const std::string& what) {
    d.push_back({v.mark, path, what});
    return false;
  };
  const std::string unit = spec.unit.empty() ? "" : " (" + spec.unit + ")";
  auto checkRange = [&](double x) {
    if (x < spec.min || x > spec.max)
      return fail(formatValue(x) + " is out of range " + rangeText(spec.min, spec.max, spec.unit));
    return true;
  };
  switch (spec.type) {
    case ParamType::real: {
      double x;
      if (!v.isScalar() || !parseReal(v.scalar, &x))
        return fail("expected a real number" + unit + ", got " +
                    (v.isScalar() ? "'" + v.scalar + "'"
                                  : "a " + std::string(v.isMap()        ? "map"
                                                       : v.isSequence() ? "list"
                                                                        : "null")));
      if (!checkRange(x)) return false;
      *out = x;
      return true;
    }
    case ParamType::integer: {
      std::int64_t x;
      if (!v.isScalar() || !parseInt(v.scalar, &x))
        return fail("expected an integer, got " +
                    (v.isScalar() ? "'" + v.scalar + "'" : std::string("a non-scalar")));
      if (!checkRange(static_cast<double>(x))) return false;
      *out = x;
      return true;
    }
    case ParamType::boolean: {
      bool x;
      if (!v.isScalar() || !parseBool(v.scalar, &x))
        return fail("expected true or false, got " +
                    (v.isScalar() ? "'" + v.scalar + "'" : std::string("a non-scalar")));
      *out = x;
      return true;
    }
    case ParamType::string:
    case ParamType::path: {
      if (!v.isScalar()) return fail("expected a string");
      if (!spec.choices.empty()) {
        bool ok = false;
        for (const auto& c : spec.choices) ok = ok || c == v.scalar;
        if (!ok) {
          const std::string near = closestMatch(v.scalar, spec.choices);
          return fail("'" + v.scalar + "' is not one of: " + joinNames(spec.choices) +
                      (near.empty() ? "" : "; did you mean '" + near + "'?"));
        }
      }
      if (spec.type == ParamType::string) {
        *out = v.scalar;
        return true;
      }
      // A path parameter names a file the plugin will read: a missing one is a config error
      // now, not a plugin failure after the run started.
      const std::string file = resolvePath(v.scalar, v);
      std::error_code ec;
      if (!file.empty() && fs::is_directory(file, ec))
        return fail("'" + file + "' is a directory; name a file in it");
      if (!file.empty() && !fs::exists(file, ec))
        return fail("no such file '" + file + "'" +
                    (v.mark.file.find("--") != std::string::npos
                         ? " (relative to the current directory)"
                         : " (relative paths are relative to the file that names them)"));
      *out = file;
      return true;
    }
    case ParamType::real_list: {
      if (!v.isSequence()) return fail("expected a list of real numbers" + unit);
      std::vector<double> xs;
      for (const auto& item : v.items) {
        double x;
        if (!item.isScalar() || !parseReal(item.scalar, &x)) {
          d.push_back({item.mark, path, "expected a real number in the list" + unit});
          return false;
        }
        xs.push_back(x);
      }
      if (spec.list_size != 0 && xs.size() != spec.list_size)
        return fail("expected " + std::to_string(spec.list_size) + " numbers" +
                    (spec.list_size == 3 ? " [x, y, z]" : ""));
      *out = xs;
      return true;
    }
  }
  return false;
}

/// Reads the fixed keys of a framework section and reports unknown ones.
std::vector<std::string> readPathList(const ConfigNode* node, const std::string& path, Diags& d) {
  std::vector<std::string> out;
  if (!node || node->isNull()) return out;
  if (!node->isSequence()) {
    d.push_back({node->mark, path, "expected a list of paths"});
    return out;
  }
  for (const auto& item : node->items) {
    if (!item.isScalar())
      d.push_back({item.mark, path, "expected a path"});
    else
      out.push_back(resolvePath(item.scalar, item));
  }
  return out;
}

}  // namespace detail

namespace {
using namespace detail;

std::string kindPhrase(PluginKind k) {
  switch (k) {
    case PluginKind::shape_prior:
      return "shape prior";
    case PluginKind::grasp_planner:
      return "grasp planner";
    case PluginKind::stability_metric:
      return "stability metric";
    case PluginKind::depth_sensor:
      return "depth sensor model";
    case PluginKind::pretouch_sensor:
      return "pretouch sensor model";
    case PluginKind::hardware:
      return "hardware plugin";
    case PluginKind::motion_checker:
      return "motion checker";
  }
  return "plugin";
}

PluginConfig readPlugin(const ConfigNode* node, PluginKind kind, const std::string& path,
                        const PluginRegistry& registry, Diags& d) {
  PluginConfig pc;
  pc.kind = kind;
  pc.key_path = path;
  if (!node || node->isNull()) return pc;
  pc.mark = node->key_mark;
  if (node->isScalar()) {  // shorthand: `planner: weighted_pca`
    ConfigNode expanded;
    expanded.kind = ConfigNode::Kind::map;
    expanded.mark = node->mark;
    expanded.key_mark = node->key_mark;
    expanded.entries.emplace_back("name", *node);
    return readPlugin(&expanded, kind, path, registry, d);
  }
  SectionReader r(node, path, d);
  r.text("name", pc.name);
  const ConfigNode* params = r.take("params");
  r.finish();
  if (!node->isMap()) return pc;
  const ConfigNode* name_node = node->find("name");
  if (!name_node) {
    d.push_back({node->key_mark, path + ".name",
                 "missing; name the " + kindPhrase(kind) +
                     " to use (available: " + joinNames(registry.names(kind)) + ")"});
    return pc;
  }
  const PluginInfo* info = registry.find(kind, pc.name);
  if (!info) {
    const auto names = registry.names(kind);
    const std::string near = closestMatch(pc.name, names);
    d.push_back({name_node->mark, path + ".name",
                 "no " + kindPhrase(kind) + " '" + pc.name + "'; available: " + joinNames(names) +
                     (near.empty() ? "" : "; did you mean '" + near + "'?")});
    return pc;
  }
  pc.params = validateParams(params, info->schema, pc.name, path + ".params", node->key_mark, d);
  return pc;
}

void readMap(const ConfigNode* node, OccupancyMapParams& m, Diags& d) {
  readDeclared(node, "map", bindMap, m, d);
  if (node && (m.p_hit <= 0.5 || m.p_hit >= 1.0 || m.p_miss <= 0.0 || m.p_miss >= 0.5))
    d.push_back({node->key_mark, "map", "p_hit must lie in (0.5, 1) and p_miss in (0, 0.5)"});
}

void readWorkspace(const ConfigNode* node, Box& ws, Diags& d) {
  readDeclared(node, "workspace", bindWorkspace, ws, d);
  if (node && !(ws.min_m.array() <= ws.max_m.array()).all())
    d.push_back({node->key_mark, "workspace", "min_m must not exceed max_m in any coordinate"});
  else if (node && node->isMap() && !(ws.min_m.array() < ws.max_m.array()).all())
    // An empty box would crop nothing at all (min == max is the "no crop" value inside).
    d.push_back({node->key_mark, "workspace",
                 "has no volume (min_m equals max_m in some coordinate); give a box around the "
                 "table, or remove the section to crop nothing"});
}

void readGripper(const ConfigNode* node, GripperModel& g, Diags& d) {
  readDeclared(node, "gripper", bindGripper, g, d);
  if (node && g.finger_end_x_m <= g.finger_start_x_m)
    d.push_back({node->key_mark, "gripper", "finger_end_x_m must exceed finger_start_x_m"});
  if (node && g.max_opening_m <= g.min_opening_m)
    d.push_back({node->key_mark, "gripper", "max_opening_m must exceed min_opening_m"});
}

}  // namespace

ParamSet validateParams(const ConfigNode* params, const ParamSchema& schema,
                        const std::string& plugin_name, const std::string& key_path,
                        const SourceMark& section_mark, Diags& d) {
  ParamSet set = ParamSet::defaults(schema);
  if (!params || params->isNull()) return set;
  if (!params->isMap()) {
    d.push_back({params->mark, key_path, "expected a map of parameters"});
    return set;
  }
  (void)section_mark;
  std::vector<std::string> names;
  for (const auto& s : schema) names.push_back(s.name);
  for (const auto& [key, value] : params->entries) {
    const std::string path = key_path + "." + key;
    const ParamSpec* spec = nullptr;
    for (const auto& s : schema)
      if (s.name == key) spec = &s;
    if (!spec) {
      const std::string near = closestMatch(key, names);
      d.push_back({value.key_mark, path,
                   "unknown parameter of " + plugin_name +
                       (near.empty() ? "; its parameters: " + joinNames(names)
                                     : "; did you mean '" + near + "'?")});
      continue;
    }
    ParamValue v;
    if (convertValue(value, *spec, path, d, &v)) set.set(key, v);
  }
  return set;
}

Config buildConfig(const ConfigNode& tree, const std::string& file,
                   const PluginRegistry& registry) {
  Diags d;
  Config c;
  c.file = file;
  c.tree = tree;
  SectionReader top(&tree, "", d);
  c.plugin_dirs = readPathList(top.take("plugin_dirs"), "plugin_dirs", d);
  top.declared(bindTopLevel, c);
  readMap(top.take("map"), c.map, d);
  readWorkspace(top.take("workspace"), c.workspace, d);
  readGripper(top.take("gripper"), c.gripper, d);
  c.hardware = readPlugin(top.take("hardware"), PluginKind::hardware, "hardware", registry, d);
  c.depth_sensor =
      readPlugin(top.take("depth_sensor"), PluginKind::depth_sensor, "depth_sensor", registry, d);
  c.planner = readPlugin(top.take("planner"), PluginKind::grasp_planner, "planner", registry, d);
  c.stability =
      readPlugin(top.take("stability"), PluginKind::stability_metric, "stability", registry, d);
  c.pretouch_sensor = readPlugin(top.take("pretouch_sensor"), PluginKind::pretouch_sensor,
                                 "pretouch_sensor", registry, d);
  c.motion = readPlugin(top.take("motion"), PluginKind::motion_checker, "motion", registry, d);
  if (const ConfigNode* priors = top.take("priors"); priors && !priors->isNull()) {
    if (!priors->isSequence()) {
      d.push_back({priors->mark, "priors", "expected a list of priors, applied in order"});
    } else {
      for (std::size_t i = 0; i < priors->items.size(); ++i)
        c.priors.push_back(readPlugin(&priors->items[i], PluginKind::shape_prior,
                                      "priors[" + std::to_string(i) + "]", registry, d));
    }
  }
  if (const ConfigNode* rule = top.take("prior_rule"))
    d.push_back({rule->key_mark, "prior_rule",
                 "has no effect here: each prior has its own `rule` parameter (priors: - name: "
                 "occlusion, params: {rule: set}); remove this key"});
  readDeclared(top.take("loop"), "loop", bindLoop, c.loop, d);
  top.take("include");
  if (const ConfigNode* ex = top.take("experiment"))
    d.push_back({ex->key_mark, "experiment",
                 "experiments are files of their own now: move this section to "
                 "configs/experiments/NAME.yaml (variants, scenes, trials, seed; see "
                 "docs/experiments.md) and run it with `pretouch bench`"});
  top.finish();
  if (!d.empty()) throw ConfigError(d);
  return c;
}

Config loadConfig(const std::string& path, const PluginRegistry& registry) {
  return buildConfig(loadYamlFile(path), path, registry);
}

}  // namespace pretouch
