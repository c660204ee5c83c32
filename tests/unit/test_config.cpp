#include <gtest/gtest.h>

#include <algorithm>

#include "pretouch/config/config.hpp"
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
