#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "pretouch/config/config.hpp"
#include "pretouch/config/sections.hpp"
#include "pretouch/engine/engine.hpp"
#include "test_helpers.hpp"

using namespace pretouch;
using pretouch::test::TempDir;

namespace {

const PluginRegistry& registry() {
  static PluginRegistry r({PRETOUCH_TEST_PLUGIN_DIR});
  return r;
}

// The diagnostics a config produces (empty if it is valid).
std::vector<Diagnostic> problems(const std::string& path) {
  try {
    loadConfig(path, registry());
  } catch (const ConfigError& e) {
    return e.diagnostics();
  }
  return {};
}

std::string only(const std::vector<Diagnostic>& d) {
  EXPECT_EQ(d.size(), 1u);
  return d.empty() ? "" : d[0].format();
}

/// Every key of every section with the value its struct field holds, read field by field here
/// (not through the declarations) so that a key bound to the wrong field shows.
std::map<std::string, ParamValue> fieldValues(const Config& c) {
  auto list = [](const Vec3& v) { return std::vector<double>{v.x(), v.y(), v.z()}; };
  const auto& m = c.map;
  const auto& g = c.gripper;
  const auto& l = c.loop;
  const char* targets[] = {"first_touch", "contact", "knn_centroid"};
  return {
      {".seed", static_cast<std::int64_t>(c.seed)},
      {"map.resolution_m", m.resolution_m},
      {"map.p_hit", m.p_hit},
      {"map.p_miss", m.p_miss},
      {"map.clamp_min", m.clamp_min},
      {"map.clamp_max", m.clamp_max},
      {"workspace.min_m", list(c.workspace.min_m)},
      {"workspace.max_m", list(c.workspace.max_m)},
      {"gripper.palm_min_m", list(g.palm.min_m)},
      {"gripper.palm_max_m", list(g.palm.max_m)},
      {"gripper.finger_start_x_m", g.finger_start_x_m},
      {"gripper.finger_end_x_m", g.finger_end_x_m},
      {"gripper.finger_thickness_m", g.finger_thickness_m},
      {"gripper.finger_height_m", g.finger_height_m},
      {"gripper.fingertip_radius_m", g.fingertip_radius_m},
      {"gripper.pad_centre_x_m", g.pad_centre_x_m},
      {"gripper.pad_length_m", g.pad_length_m},
      {"gripper.pad_height_m", g.pad_height_m},
      {"gripper.min_opening_m", g.min_opening_m},
      {"gripper.max_opening_m", g.max_opening_m},
      {"gripper.tool_point_x_m", g.tool_point_x_m},
      {"gripper.pregrasp_backoff_m", g.pregrasp_backoff_m},
      {"loop.max_iterations", std::int64_t{l.max_iterations}},
      {"loop.max_probes", std::int64_t{l.max_probes}},
      {"loop.time_budget_s", l.time_budget_s},
      {"loop.stability_threshold", l.stability_threshold},
      {"loop.best_effort_grasp", l.best_effort_grasp},
      {"loop.probe_backoff_m", l.probe_backoff_m},
      {"loop.probe_overshoot_m", l.probe_overshoot_m},
      {"loop.probe_speed_m_per_s", l.probe_speed_m_per_s},
      {"loop.probe_obstacle_min_p", l.probe_obstacle_min_p},
      {"loop.probe_face_min_p", l.probe_face_min_p},
      {"loop.probe_target", std::string(targets[static_cast<int>(l.probe_target)])},
      {"loop.probe_sensed_allowance_m", l.probe_sensed_allowance_m},
      {"loop.max_candidates", std::int64_t{l.max_candidates}},
      {"loop.depth_frames", std::int64_t{l.depth_frames}},
  };
}

}  // namespace

TEST(Config, ValidConfigFillsDefaultsAndOverrides) {
  TempDir t;
  const auto f = t.file("c.yaml",
                        "map:\n  resolution_m: 0.01\n"
                        "stability:\n  name: test_echo\n  params:\n    value: 0.8\n"
                        "loop:\n  max_probes: 3\n");
  const Config c = loadConfig(f, registry());
  EXPECT_DOUBLE_EQ(c.map.resolution_m, 0.01);
  EXPECT_DOUBLE_EQ(c.map.p_hit, 0.7);  // default kept
  EXPECT_EQ(c.stability.name, "test_echo");
  EXPECT_DOUBLE_EQ(c.stability.params.real("value"), 0.8);
  EXPECT_EQ(c.stability.params.integer("count"), 3);  // declared default
  EXPECT_EQ(c.loop.max_probes, 3);
  EXPECT_EQ(c.loop.max_iterations, 10);
}

TEST(Config, UnknownParameterSuggestsClosest) {
  TempDir t;
  const auto f = t.file("c.yaml", "stability:\n  name: test_echo\n  params:\n    valeu: 0.8\n");
  EXPECT_EQ(
      only(problems(f)),
      f + ":4:5: stability.params.valeu: unknown parameter of test_echo; did you mean 'value'?");
}

TEST(Config, UnknownSectionAndKeySuggest) {
  TempDir t;
  const auto f = t.file("c.yaml", "mapp:\n  resolution_m: 0.01\nloop:\n  max_probe: 3\n");
  const auto d = problems(f);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].format(), f + ":4:3: loop.max_probe: unknown key; did you mean 'max_probes'?");
  EXPECT_EQ(d[1].format(), f + ":1:1: mapp: unknown section; did you mean 'map'?");
}

TEST(Config, UnknownPluginListsAvailable) {
  TempDir t;
  const auto f = t.file("c.yaml", "stability:\n  name: test_ech\n");
  EXPECT_EQ(only(problems(f)), f + ":2:9: stability.name: no stability metric 'test_ech'; "
                                   "available: test_echo; did you mean 'test_echo'?");
}

TEST(Config, WrongTypeAndOutOfRange) {
  TempDir t;
  const auto f =
      t.file("c.yaml",
             "stability:\n  name: test_echo\n  params:\n    value: high\n    count: 2.5\n"
             "    throw_on_evaluate: maybe\n    mode: medium\n"
             "map:\n  resolution_m: 2.0\n");
  const auto d = problems(f);
  ASSERT_EQ(d.size(), 5u);
  EXPECT_EQ(d[0].format(), f + ":9:17: map.resolution_m: 2 is out of range [0.001, 0.1] m");
  EXPECT_EQ(d[1].format(), f + ":4:12: stability.params.value: expected a real number, got 'high'");
  EXPECT_EQ(d[2].format(), f + ":5:12: stability.params.count: expected an integer, got '2.5'");
  EXPECT_EQ(d[3].format(),
            f + ":6:24: stability.params.throw_on_evaluate: expected true or false, got 'maybe'");
  EXPECT_EQ(d[4].format(), f + ":7:11: stability.params.mode: 'medium' is not one of: fast, slow");
}

TEST(Config, RangeIsChecked) {
  TempDir t;
  const auto f = t.file("c.yaml", "stability:\n  name: test_echo\n  params:\n    value: 1.5\n");
  EXPECT_EQ(only(problems(f)), f + ":4:12: stability.params.value: 1.5 is out of range [0, 1]");
}

TEST(Config, YamlSyntaxErrorHasPosition) {
  TempDir t;
  const auto f = t.file("c.yaml", "map:\n  resolution_m: [0.1\n");
  const std::string msg = only(problems(f));
  EXPECT_EQ(msg.rfind(f + ":", 0), 0u) << msg;
  EXPECT_NE(msg.find("YAML syntax error"), std::string::npos) << msg;
}

TEST(Config, DuplicateKeyIsAnError) {
  TempDir t;
  const auto f = t.file("c.yaml", "loop:\n  max_probes: 3\n  max_probes: 4\n");
  EXPECT_EQ(only(problems(f)),
            f + ":3:3: max_probes: duplicate key; each key may appear once in a map");
}

TEST(Config, IncludeMergesAndOverrides) {
  TempDir t;
  t.file("base.yaml", "map:\n  resolution_m: 0.01\n  p_hit: 0.8\nloop:\n  max_probes: 7\n");
  const auto f = t.file("c.yaml", "include: base.yaml\nmap:\n  p_hit: 0.9\n");
  const Config c = loadConfig(f, registry());
  EXPECT_DOUBLE_EQ(c.map.resolution_m, 0.01);  // from the included file
  EXPECT_DOUBLE_EQ(c.map.p_hit, 0.9);          // overridden
  EXPECT_EQ(c.loop.max_probes, 7);
}

// A preset that includes a config and names another plugin in a section starts that section
// without the replaced plugin's parameters (the new plugin would refuse them); naming the same
// plugin keeps them. `--set section.name=...` does the same.
TEST(Config, NamingAnotherPluginDropsTheIncludedParamsOfTheOldOne) {
  TempDir t;
  t.file("base.yaml",
         "planner:\n  name: surface_grasp\n  params:\n    collision_min_p: 0.66\n"
         "stability:\n  name: test_echo\n  params:\n    value: 0.8\n");
  const auto other = t.file("other.yaml", "include: base.yaml\nplanner:\n  name: pca_baseline\n");
  ConfigNode tree = loadYamlFile(other);
  const ConfigNode* planner = tree.find("planner");
  ASSERT_NE(planner, nullptr);
  EXPECT_EQ(planner->find("name")->scalar, "pca_baseline");
  EXPECT_EQ(planner->find("params"), nullptr);
  EXPECT_NE(tree.find("stability")->find("params"), nullptr);  // untouched section

  const auto same = t.file("same.yaml", "include: base.yaml\nstability:\n  name: test_echo\n");
  EXPECT_NE(loadYamlFile(same).find("stability")->find("params"), nullptr);  // same plugin

  setByPath(tree, "stability.name", "test_other", "--set", t.path());
  EXPECT_EQ(tree.find("stability")->find("params"), nullptr);
  EXPECT_EQ(tree.find("stability")->find("name")->scalar, "test_other");
  setByPath(tree, "planner.params.k", "3", "--set", t.path());
  setByPath(tree, "planner.name", "pca_baseline", "--set", t.path());  // same name
  EXPECT_NE(tree.find("planner")->find("params"), nullptr);
}

TEST(Config, ErrorsInIncludedFileNameThatFile) {
  TempDir t;
  const auto base = t.file("base.yaml", "loop:\n  max_probes: -1\n");
  const auto f = t.file("c.yaml", "include: base.yaml\n");
  EXPECT_EQ(only(problems(f)), base + ":2:15: loop.max_probes: -1 is out of range [0, 1000]");
}

TEST(Config, IncludeLoopIsReported) {
  TempDir t;
  t.file("a.yaml", "include: b.yaml\n");
  t.file("b.yaml", "include: a.yaml\n");
  const std::string msg = only(problems(t.path() + "/a.yaml"));
  EXPECT_NE(msg.find("include loop: a.yaml -> b.yaml -> a.yaml"), std::string::npos) << msg;
}

TEST(Config, MissingFileIsReported) {
  const std::string msg = only(problems("/nonexistent/dir/c.yaml"));
  EXPECT_NE(msg.find("no such file '/nonexistent/dir/c.yaml'"), std::string::npos) << msg;
}

TEST(Config, MissingIncludeNamesTheIncludingLine) {
  TempDir t;
  const auto f = t.file("c.yaml", "map: {}\ninclude: nothere.yaml\n");
  const std::string msg = only(problems(f));
  EXPECT_EQ(msg.rfind(f + ":2:10:", 0), 0u) << msg;
}

TEST(Config, ShorthandPluginName) {
  TempDir t;
  const auto f = t.file("c.yaml", "stability: test_echo\n");
  EXPECT_EQ(loadConfig(f, registry()).stability.name, "test_echo");
}

TEST(Config, EveryProblemIsCollected) {
  TempDir t;
  const auto f =
      t.file("c.yaml",
             "planner:\n  name: nope\nstability:\n  nam: test_echo\nloop:\n  max_iterations: 0\n");
  EXPECT_EQ(problems(f).size(), 4u);  // unknown planner, unknown key 'nam', missing name, range
}

TEST(Config, AnExperimentSectionPointsToExperimentFiles) {
  TempDir t;
  const auto f = t.file("c.yaml", "experiment:\n  name: cmp\n");
  const std::string msg = only(problems(f));
  EXPECT_NE(msg.find("experiment: experiments are files of their own"), std::string::npos) << msg;
  EXPECT_NE(msg.find("pretouch bench"), std::string::npos) << msg;
}

TEST(Config, ClosestMatch) {
  EXPECT_EQ(closestMatch("stepp", {"step_m", "max_steps"}), "step_m");
  EXPECT_EQ(closestMatch("knn", {"knn_mean", "pad_mass"}), "knn_mean");
  EXPECT_EQ(closestMatch("zzzzzz", {"knn_mean", "pad_mass"}), "");
}

TEST(Config, PluginDirsOutsideTrustedAreRefused) {
  TempDir t;
  const auto f = t.file("c.yaml", "plugin_dirs: [/tmp/elsewhere]\n");
  ConfigNode tree = loadYamlFile(f);
  try {
    pluginDirsFor(tree, f, PluginPolicy{});
    FAIL() << "expected a refusal";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("outside the trusted plugin directories"),
              std::string::npos);
  }
  // Allowed when the user trusts it on the command line.
  const auto dirs = pluginDirsFor(tree, f, PluginPolicy{{"/tmp/elsewhere"}, false});
  EXPECT_EQ(dirs.back(), "/tmp/elsewhere");
}

// The framework's own sections as declared (pretouch/config/sections.hpp): declared defaults are
// the structs' own, a config reads every key into its field, and a bad value still names its
// file, line and column.
TEST(FrameworkSections, DeclaredDefaultsAreTheStructDefaults) {
  const auto fields = fieldValues(Config{});
  std::size_t declared = 0;
  for (const auto& section : frameworkSections()) {
    for (const auto& spec : section.schema) {
      const std::string key = section.name + "." + spec.name;
      ++declared;
      const auto it = fields.find(key);
      ASSERT_NE(it, fields.end()) << key << " is declared but not checked here";
      EXPECT_EQ(spec.default_value, it->second) << key;
      EXPECT_FALSE(spec.doc.empty()) << key;
      if (spec.type == ParamType::real || spec.type == ParamType::integer) {
        const double v = spec.type == ParamType::real
                             ? std::get<double>(spec.default_value)
                             : static_cast<double>(std::get<std::int64_t>(spec.default_value));
        EXPECT_TRUE(v >= spec.min && v <= spec.max) << key << " default out of its own range";
      }
    }
  }
  EXPECT_EQ(declared, fields.size()) << "a field of a framework section is not declared";
}

TEST(FrameworkSections, AConfigWithoutThemReadsToTheDefaults) {
  TempDir t;
  const Config c = loadConfig(t.file("c.yaml", "{}\n"), registry());
  EXPECT_EQ(fieldValues(c), fieldValues(Config{}));
}

TEST(FrameworkSections, EveryKeyIsReadIntoItsField) {
  TempDir t;
  const auto f = t.file(
      "c.yaml",
      "seed: 77\n"
      "map: {resolution_m: 0.004, p_hit: 0.8, p_miss: 0.3, clamp_min: 0.2, clamp_max: 0.9}\n"
      "workspace: {min_m: [0.1, -0.2, 0.3], max_m: [1.1, 0.4, 1.5]}\n"
      "gripper: {palm_min_m: [0.03, -0.07, -0.02], palm_max_m: [0.13, 0.07, 0.02], "
      "finger_start_x_m: 0.13, finger_end_x_m: 0.19, finger_thickness_m: 0.03, "
      "finger_height_m: 0.02, fingertip_radius_m: 0.01, pad_centre_x_m: 0.16, "
      "pad_length_m: 0.027, pad_height_m: 0.016, min_opening_m: 0.01, max_opening_m: 0.08, "
      "tool_point_x_m: 0.17, pregrasp_backoff_m: 0.11}\n"
      "loop: {max_iterations: 7, max_probes: 6, time_budget_s: 300, stability_threshold: 0.6, "
      "best_effort_grasp: true, probe_backoff_m: 0.04, probe_overshoot_m: 0.01, "
      "probe_speed_m_per_s: 0.005, probe_obstacle_min_p: 0.6, probe_face_min_p: 0.55, "
      "probe_target: knn_centroid, probe_sensed_allowance_m: 0.003, max_candidates: 4, "
      "depth_frames: 3}\n");
  const auto read = fieldValues(loadConfig(f, registry()));
  const auto defaults = fieldValues(Config{});
  const std::map<std::string, ParamValue> expected = {
      {".seed", std::int64_t{77}},
      {"map.resolution_m", 0.004},
      {"map.p_hit", 0.8},
      {"map.p_miss", 0.3},
      {"map.clamp_min", 0.2},
      {"map.clamp_max", 0.9},
      {"workspace.min_m", std::vector<double>{0.1, -0.2, 0.3}},
      {"workspace.max_m", std::vector<double>{1.1, 0.4, 1.5}},
      {"gripper.palm_min_m", std::vector<double>{0.03, -0.07, -0.02}},
      {"gripper.palm_max_m", std::vector<double>{0.13, 0.07, 0.02}},
      {"gripper.finger_start_x_m", 0.13},
      {"gripper.finger_end_x_m", 0.19},
      {"gripper.finger_thickness_m", 0.03},
      {"gripper.finger_height_m", 0.02},
      {"gripper.fingertip_radius_m", 0.01},
      {"gripper.pad_centre_x_m", 0.16},
      {"gripper.pad_length_m", 0.027},
      {"gripper.pad_height_m", 0.016},
      {"gripper.min_opening_m", 0.01},
      {"gripper.max_opening_m", 0.08},
      {"gripper.tool_point_x_m", 0.17},
      {"gripper.pregrasp_backoff_m", 0.11},
      {"loop.max_iterations", std::int64_t{7}},
      {"loop.max_probes", std::int64_t{6}},
      {"loop.time_budget_s", 300.0},
      {"loop.stability_threshold", 0.6},
      {"loop.best_effort_grasp", true},
      {"loop.probe_backoff_m", 0.04},
      {"loop.probe_overshoot_m", 0.01},
      {"loop.probe_speed_m_per_s", 0.005},
      {"loop.probe_obstacle_min_p", 0.6},
      {"loop.probe_face_min_p", 0.55},
      {"loop.probe_target", std::string("knn_centroid")},
      {"loop.probe_sensed_allowance_m", 0.003},
      {"loop.max_candidates", std::int64_t{4}},
      {"loop.depth_frames", std::int64_t{3}},
  };
  EXPECT_EQ(read, expected);
  for (const auto& [key, value] : expected)  // the file sets every key away from its default
    EXPECT_NE(value, defaults.at(key)) << key;
}

TEST(FrameworkSections, BadValuesNameFileLineAndColumn) {
  TempDir t;
  const auto f = t.file("c.yaml",
                        "seed: -4\n"
                        "workspace:\n  min_m: [0.1, -0.2]\n  max_m: [1, 1, x]\n"
                        "gripper:\n  palm_min_m: 3\n  pad_length_m: 0.5\n"
                        "loop:\n  probe_target: contac\n  best_effort_grasp: yes\n"
                        "  depth_frames: 1.5\n  maxprobes: 3\n");
  const auto d = problems(f);
  std::vector<std::string> got;
  for (const auto& x : d) got.push_back(x.format());
  const std::vector<std::string> want = {
      f + ":1:7: seed: -4 is out of range [0, 9e+15]",
      f + ":3:10: workspace.min_m: expected 3 numbers [x, y, z]",
      f + ":4:17: workspace.max_m: expected a real number in the list (m)",
      f + ":2:1: workspace: has no volume (min_m equals max_m in some coordinate); give a box "
          "around the table, or remove the section to crop nothing",
      f + ":6:15: gripper.palm_min_m: expected a list of real numbers (m)",
      f + ":7:17: gripper.pad_length_m: 0.5 is out of range [0.001, 0.2] m",
      f + ":10:22: loop.best_effort_grasp: expected true or false, got 'yes'",
      f + ":9:17: loop.probe_target: 'contac' is not one of: first_touch, contact, "
          "knn_centroid; did you mean 'contact'?",
      f + ":11:17: loop.depth_frames: expected an integer, got '1.5'",
      f + ":12:3: loop.maxprobes: unknown key; did you mean 'max_probes'?",
  };
  EXPECT_EQ(got, want);
}

TEST(FrameworkSections, ASectionThatIsNotAMapIsRefused) {
  TempDir t;
  const auto f = t.file("c.yaml", "loop: 3\n");
  EXPECT_EQ(only(problems(f)), f + ":1:7: loop: expected a map of keys");
}
