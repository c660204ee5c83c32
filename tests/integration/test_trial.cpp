// Algorithm 1 end to end on the simulated world with the shipped plugins.
#include <gtest/gtest.h>

#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "pretouch/core/interrupt.hpp"
#include "pretouch/engine/trial.hpp"

using namespace pretouch;

namespace {

const std::string kSource = PRETOUCH_SOURCE_DIR;

struct TrialRun {
  std::unique_ptr<PluginRegistry> registry;
  std::unique_ptr<Engine> engine;
  TrialResult result;
  std::vector<std::string> lines;
};

TrialRun runScene(const std::string& scene, std::uint64_t seed,
                  const std::vector<std::string>& sets = {}) {
  ConfigNode tree = loadYamlFile(kSource + "/configs/default.yaml");
  setByPath(tree, "hardware.params.scene", "\"" + kSource + "/configs/scenes/" + scene + "\"",
            "test", kSource);
  // The loop's tests are pinned to the paper's planner, whose plans on these seeds they read
  // (seed 11 probes the glass, then plans on the knob); a test may set another.
  setByPath(tree, "planner", "{name: weighted_pca}", "test", kSource);
  // ...and to the motion checker's threshold they were written with (every cell an obstacle).
  setByPath(tree, "motion.params.obstacle_min_p", "0.5", "test", kSource);
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    setByPath(tree, s.substr(0, eq), s.substr(eq + 1), "test", kSource);
  }
  TrialRun run;
  run.registry = std::make_unique<PluginRegistry>(
      std::vector<std::string>{PluginRegistry::defaultPluginDir(), PRETOUCH_TEST_PLUGIN_DIR});
  run.engine =
      std::make_unique<Engine>(buildConfig(tree, "default.yaml", *run.registry), *run.registry);
  TrialOptions options;
  options.seed = seed;
  options.log = [&](const std::string& l) { run.lines.push_back(l); };
  run.result = runTrial(*run.engine, options);
  for (const auto& l : run.lines) std::cout << "  | " << l << "\n";
  return run;
}

}  // namespace

// Every probe that ran, in order.
std::vector<ProbeRecord> probesRun(const TrialResult& r) {
  std::vector<ProbeRecord> out;
  for (const auto& it : r.iterations)
    for (const auto& p : it.probes)
      if (p.skipped.empty()) out.push_back(p);
  return out;
}

TEST(Trial, CoffeePressProbesTheGlassAndTheKnobGraspIsRefused) {
  // Seed 11: the best grasp closes on the glass jug, whose right contact only the priors support,
  // so the loop probes it. The grasp it then executes pinches the plunger's knob, which the
  // judge refuses: lifted by its knob the plunger slides out of the lid.
  const TrialRun run = runScene("coffee_press.yaml", 11);
  const TrialResult& r = run.result;
  EXPECT_EQ(r.outcome, TrialOutcome::failed_grasp) << r.reason;
  EXPECT_NE(r.reason.find("holds only the plunger"), std::string::npos) << r.reason;
  EXPECT_GE(r.probes, 1) << "the glass jug's contacts stand on guesses: the loop must probe";
  EXPECT_EQ(r.disturbances, 0);
  EXPECT_GT(r.cells_after_priors, r.cells_after_depth) << "the priors add hypothesised cells";
  const std::vector<ProbeRecord> probes = probesRun(r);
  ASSERT_EQ(static_cast<int>(probes.size()), r.probes);
  ASSERT_FALSE(probes.empty());
  EXPECT_TRUE(probes.front().result.detected) << "the seashell finds the unseen glass";
  EXPECT_GT(probes.front().cells_updated, 0u);
  // A probe is never run twice at the same spot: the second would tell nothing new.
  for (std::size_t i = 0; i < probes.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_FALSE((probes[i].motion.target_m - probes[j].motion.target_m).norm() < 0.0075 &&
                   probes[i].motion.direction.dot(probes[j].motion.direction) > 0.95)
          << "probes " << j + 1 << " and " << i + 1 << " aim at the same spot";
  // Never a grasp below the threshold without best_effort_grasp.
  ASSERT_TRUE(r.grasp_executed);
  const auto& last = r.iterations.back().stability;
  EXPECT_GE(std::min(last.finger[0].s, last.finger[1].s),
            run.engine->config().loop.stability_threshold - 1e-6);
}

TEST(Trial, OpaqueBoxIsGraspedWithoutAProbe) {
  // Seen twice by the Kinect, the box's faces are known: no contact area needs a probe.
  const TrialRun run = runScene("box.yaml", 1);
  const TrialResult& r = run.result;
  EXPECT_EQ(r.outcome, TrialOutcome::grasped) << r.reason;
  EXPECT_EQ(r.probes, 0);
  EXPECT_EQ(r.disturbances, 0);
  ASSERT_EQ(r.iterations.size(), 1u);
  EXPECT_GE(std::min(r.iterations[0].stability.finger[0].s, r.iterations[0].stability.finger[1].s),
            run.engine->config().loop.stability_threshold);
}

TEST(Trial, EveryTrialEndsInANamedOutcomeWithoutTouching) {
  for (const char* scene : {"box.yaml", "juice_bottle.yaml"}) {
    SCOPED_TRACE(scene);
    const TrialRun run = runScene(scene, 3);
    EXPECT_NE(run.result.outcome, TrialOutcome::fault) << run.result.reason;
    EXPECT_FALSE(run.result.reason.empty());
    EXPECT_EQ(run.result.disturbances, 0);
    EXPECT_LE(run.result.probes, run.engine->config().loop.max_probes);
    EXPECT_LE(static_cast<int>(run.result.iterations.size()),
              run.engine->config().loop.max_iterations);
  }
}

TEST(Trial, DeafSensorChangesNothingAndTheLoopPassesOver) {
  // The trial of CoffeePressProbesTheGlassAndTheKnobGraspIsRefused with a sensor that never
  // detects: its probe moves no cell, so the candidate it was to confirm stays weak and is never
  // grasped. Nothing stops a deaf probe before the glass it was sent to find: where it touches,
  // the trial says so and ends there.
  const TrialRun run =
      runScene("coffee_press.yaml", 11, {"pretouch_sensor.name=test_deaf", "loop.max_probes=4"});
  const TrialResult& r = run.result;
  EXPECT_NE(r.outcome, TrialOutcome::fault) << r.reason;
  if (r.disturbances > 0) {
    EXPECT_EQ(r.outcome, TrialOutcome::object_disturbed) << r.reason;
    EXPECT_NE(r.reason.find("a probe touched the object"), std::string::npos) << r.reason;
    EXPECT_FALSE(r.grasp_executed);
  }
  const std::vector<ProbeRecord> probes = probesRun(r);
  ASSERT_GE(probes.size(), 1u);
  EXPECT_LE(r.probes, 4);
  EXPECT_LE(static_cast<int>(r.iterations.size()), run.engine->config().loop.max_iterations);
  for (const auto& p : probes) {
    EXPECT_FALSE(p.result.detected);
    EXPECT_EQ(p.cells_updated, 0u);
  }
  const GraspCandidate& probed = r.iterations.front().candidate;
  if (r.grasp_executed) {
    const auto& last = r.iterations.back();
    EXPECT_FALSE(last.candidate.world_T_tool.isApprox(probed.world_T_tool, 1e-9))
        << "the candidate the deaf probe could not confirm was grasped";
    EXPECT_GE(std::min(last.stability.finger[0].s, last.stability.finger[1].s),
              run.engine->config().loop.stability_threshold - 1e-6);
  }
}

TEST(Trial, DeafSensorEndsWithoutAGrasp) {
  // Without its plunger the press offers only the glass: every grasp needs a probe, and a sensor
  // that never detects cannot confirm any.
  const TrialRun run =
      runScene("press_jug.yaml", 1, {"pretouch_sensor.name=test_deaf", "loop.max_probes=4"});
  const TrialResult& r = run.result;
  EXPECT_EQ(r.outcome, TrialOutcome::no_stable_grasp) << r.reason;
  EXPECT_FALSE(r.grasp_executed);
  EXPECT_GE(r.probes, 1);
  EXPECT_LE(r.probes, 4);
  EXPECT_LE(static_cast<int>(r.iterations.size()), run.engine->config().loop.max_iterations);
  EXPECT_EQ(r.disturbances, 0) << r.reason;
}

TEST(Trial, SameSeedSameTrial) {
  const TrialRun a = runScene("coffee_press.yaml", 7), b = runScene("coffee_press.yaml", 7);
  ASSERT_EQ(a.result.iterations.size(), b.result.iterations.size());
  EXPECT_EQ(a.result.outcome, b.result.outcome);
  EXPECT_EQ(a.result.probes, b.result.probes);
  for (std::size_t i = 0; i < a.result.iterations.size(); ++i) {
    const auto &x = a.result.iterations[i], &y = b.result.iterations[i];
    EXPECT_EQ(x.cloud_points, y.cloud_points);
    EXPECT_EQ(x.candidate.family, y.candidate.family);
    EXPECT_TRUE(x.candidate.world_T_tool.isApprox(y.candidate.world_T_tool, 1e-12));
    EXPECT_EQ(x.stability.finger[0].s, y.stability.finger[0].s);
    ASSERT_EQ(x.probes.size(), y.probes.size());
    for (std::size_t k = 0; k < x.probes.size(); ++k)
      EXPECT_EQ(x.probes[k].result.travelled_m, y.probes[k].result.travelled_m);
  }
}

TEST(Trial, RecordWritesTrialAndMaps) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("pretouch_record_" + std::to_string(::getpid()));
  ConfigNode tree = loadYamlFile(kSource + "/configs/default.yaml");
  setByPath(tree, "hardware.params.scene", "\"" + kSource + "/configs/scenes/box.yaml\"", "test",
            kSource);
  PluginRegistry registry({PluginRegistry::defaultPluginDir()});
  Engine engine(buildConfig(tree, "default.yaml", registry), registry);
  TrialOptions options;
  options.record_dir = dir.string();
  const TrialResult r = runTrial(engine, options);
  ASSERT_NE(r.outcome, TrialOutcome::fault) << r.reason;
  EXPECT_TRUE(std::filesystem::exists(dir / "trial.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "iter_01_map.bt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "iter_01_cloud.pcd"));
  std::ifstream in(dir / "trial.json");
  std::string json((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(json.find("\"outcome\": \"" + std::string(toString(r.outcome)) + "\""),
            std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(Trial, AStopRequestEndsTheTrialAsAFaultBeforeItsNextIteration) {
  // What Ctrl-C does in `pretouch run` (InterruptScope), without a signal: the box scene, which
  // grasps on its first iteration, stops before it.
  requestInterrupt();
  const TrialRun stopped = runScene("box.yaml", 1);
  clearInterrupt();
  EXPECT_EQ(stopped.result.outcome, TrialOutcome::fault);
  EXPECT_EQ(stopped.result.reason, "interrupted (a stop request) before iteration 1");
  EXPECT_TRUE(stopped.result.iterations.empty());
  EXPECT_FALSE(stopped.result.grasp_executed);
  EXPECT_EQ(runScene("box.yaml", 1).result.outcome, TrialOutcome::grasped);  // cleared
}

TEST(Trial, InterruptScopeTurnsSigintIntoAStopRequestAndLeavesAnIgnoredSignalIgnored) {
  {
    const InterruptScope scope;
    ASSERT_FALSE(interruptRequested());
    ASSERT_EQ(raise(SIGINT), 0);  // with the default action this would end the test binary
    EXPECT_TRUE(interruptRequested());
    EXPECT_STREQ(interruptName(), "SIGINT");
  }
  clearInterrupt();
  std::signal(SIGTERM, SIG_IGN);
  {
    const InterruptScope scope;
    ASSERT_EQ(raise(SIGTERM), 0);
    EXPECT_FALSE(interruptRequested());
  }
  std::signal(SIGTERM, SIG_DFL);
}
