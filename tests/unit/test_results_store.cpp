// ResultsStore's readers (what `pretouch report` draws from) and its read-only opening.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "pretouch/experiment/results_store.hpp"
#include "test_helpers.hpp"

namespace fs = std::filesystem;
using namespace pretouch;

namespace {

Experiment twoVariants() {
  Experiment e;
  e.name = "readers";
  e.file = "/somewhere/readers.yaml";
  e.seed = 40;
  e.id = 1234;
  ExperimentVariant a;
  a.name = "zeta";  // first in the file, last by name: the file's order must win
  a.config_file = "/cfg/default.yaml";
  a.plugins = "planner=weighted_pca 1.0.0";
  ExperimentVariant b;
  b.name = "alpha";
  b.config_file = "/cfg/default.yaml";
  b.sets = {"loop.max_probes=0", "priors=[]"};
  e.variants = {a, b};
  ExperimentScene s;
  s.name = "press";
  s.file = "/scenes/press.yaml";
  s.trials = 2;
  s.reference = {"Jiang & Smith, Table I", 12, 12, 1.54};
  ExperimentScene t;
  t.name = "bottle";
  t.file = "/scenes/bottle.yaml";
  t.trials = 2;
  e.scenes = {s, t};
  return e;
}

TrialRow trial(const std::string& variant, const std::string& scene, int index,
               TrialOutcome outcome, int iterations) {
  TrialRow row;
  row.variant = variant, row.scene = scene, row.index = index, row.wall_s = 2.5;
  TrialResult& r = row.result;
  r.seed = 40 + index;
  r.outcome = outcome;
  r.reason = "because, \"quoted\"";
  r.probes = index + 1;
  r.elapsed_s = 2.0;
  r.setup_times.capture_s = 0.25;
  r.setup_times.priors_s = 0.5;
  for (int i = 0; i < iterations; ++i) {
    IterationRecord it;
    it.index = i;
    it.times.plan_s = 0.125;
    it.times.probe_s = 1.0;
    r.iterations.push_back(it);
  }
  return row;
}

std::string contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(ResultsStore, ReadersReturnWhatWasStoredInTheExperimentsOrder) {
  pretouch::test::TempDir t;
  const std::string db = t.path() + "/r.db";
  {
    ResultsStore w(db, true);
    w.bindExperiment(twoVariants());
    RunInfo info;
    info.command_line = "pretouch bench readers.yaml --jobs 3";
    info.git_describe = "v1-2-gabc";
    info.jobs = 3;
    const auto run = w.beginRun(info);
    // Stored out of order: the readers sort by the experiment's order, then by trial.
    w.addTrial(run, trial("alpha", "bottle", 1, TrialOutcome::grasped, 1));
    w.addTrial(run, trial("alpha", "press", 0, TrialOutcome::no_stable_grasp, 3));
    w.addTrial(run, trial("zeta", "press", 1, TrialOutcome::fault, 0));
    TrialRow judged = trial("zeta", "press", 0, TrialOutcome::grasped, 2);
    judged.result.grasp.verdicts = {{"geometric", false, "off the pad", {}},
                                    {"physics", true, "lifted", {{"slip_mm", 0.5}}}};
    w.addTrial(run, judged);
    w.endRun(run, 9.5, 4);
  }
  const ResultsStore r(db, ResultsStore::ReadOnly{});
  {
    // Every judge's verdict, in the order given, on the trial that had them and no other.
    int with = 0;
    for (const StoredTrial& t : r.trials()) {
      if (t.verdicts.empty()) continue;
      ++with;
      EXPECT_EQ(t.variant, "zeta");
      EXPECT_EQ(t.index, 0);
      ASSERT_EQ(t.verdicts.size(), 2u);
      EXPECT_EQ(t.verdicts[0].judge, "geometric");
      EXPECT_FALSE(t.verdicts[0].success);
      EXPECT_EQ(t.verdicts[1].judge, "physics");
      EXPECT_TRUE(t.verdicts[1].success);
      EXPECT_EQ(t.verdicts[1].reason, "lifted");
      EXPECT_EQ(t.verdicts[1].numbers, "slip_mm=0.5");
    }
    EXPECT_EQ(with, 1);
  }
  const auto runs = r.runs();
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].info.command_line, "pretouch bench readers.yaml --jobs 3");
  EXPECT_EQ(runs[0].info.git_describe, "v1-2-gabc");
  EXPECT_EQ(runs[0].info.jobs, 3);
  EXPECT_DOUBLE_EQ(runs[0].wall_s, 9.5);
  EXPECT_EQ(runs[0].trials_run, 4);

  const auto variants = r.variants();
  ASSERT_EQ(variants.size(), 2u);
  EXPECT_EQ(variants[0].name, "zeta");
  EXPECT_EQ(variants[0].plugins, "planner=weighted_pca 1.0.0");
  EXPECT_TRUE(variants[0].sets.empty());
  EXPECT_EQ(variants[1].sets, (std::vector<std::string>{"loop.max_probes=0", "priors=[]"}));

  const auto scenes = r.scenes();
  ASSERT_EQ(scenes.size(), 2u);
  EXPECT_EQ(scenes[0].name, "press");
  EXPECT_EQ(scenes[0].reference.successes, 12);
  EXPECT_DOUBLE_EQ(scenes[0].reference.probes_per_grasp, 1.54);
  EXPECT_EQ(scenes[1].reference.trials, 0);
  EXPECT_LT(scenes[1].reference.probes_per_grasp, 0) << "no published probes: stored as NULL";

  const auto trials = r.trials();
  ASSERT_EQ(trials.size(), 4u);
  std::vector<std::string> order;
  for (const auto& x : trials) order.push_back(ResultsStore::trialKey(x.variant, x.scene, x.index));
  EXPECT_EQ(order, (std::vector<std::string>{"zeta/press/0", "zeta/press/1", "alpha/press/0",
                                             "alpha/bottle/1"}));
  const StoredTrial& probed = trials[2];
  EXPECT_EQ(probed.outcome, "no_stable_grasp");
  EXPECT_EQ(probed.reason, "because, \"quoted\"");
  EXPECT_EQ(probed.seed, 40u);
  EXPECT_EQ(probed.probes, 1);
  EXPECT_EQ(probed.iterations, 3);
  // Setup times as stored, loop times summed over the iterations.
  EXPECT_DOUBLE_EQ(probed.times.capture_s, 0.25);
  EXPECT_DOUBLE_EQ(probed.times.priors_s, 0.5);
  EXPECT_DOUBLE_EQ(probed.times.plan_s, 3 * 0.125);
  EXPECT_DOUBLE_EQ(probed.times.probe_s, 3.0);
  EXPECT_DOUBLE_EQ(probed.wall_s, 2.5);
  EXPECT_EQ(trials[1].outcome, "fault");
  EXPECT_EQ(trials[1].iterations, 0);
}

TEST(ResultsStore, ReadOnlyRefusesOtherFilesAndLeavesThemAsTheyAre) {
  pretouch::test::TempDir t;
  EXPECT_THROW(ResultsStore(t.path() + "/missing.db", ResultsStore::ReadOnly{}), Error);
  EXPECT_FALSE(fs::exists(t.path() + "/missing.db")) << "reading never creates";
  const std::string junk = t.file("junk.db", "not a database at all, but long enough to be read\n");
  const std::string empty = t.file("empty.db", "");
  for (const auto& path : {junk, empty}) {
    const std::string before = contents(path);
    try {
      ResultsStore s(path, ResultsStore::ReadOnly{});
      ADD_FAILURE() << path << " was opened as a results file";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("not a pretouch results file"), std::string::npos)
          << e.what();
    }
    EXPECT_EQ(contents(path), before) << path;
  }
  EXPECT_THROW(ResultsStore(t.path(), ResultsStore::ReadOnly{}), Error) << "a directory";
}
