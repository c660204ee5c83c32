// `pretouch bench` as a user runs it: the command in a shell, its database read back.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "pretouch/experiment/results_store.hpp"

namespace fs = std::filesystem;
using namespace pretouch;

namespace {

const std::string kSource = PRETOUCH_SOURCE_DIR;
const std::string kPretouch = PRETOUCH_CLI;

struct TempDir {
  fs::path dir;
  TempDir() {
    char tmpl[] = "/tmp/pretouch_bench_XXXXXX";
    dir = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::string file(const std::string& name, const std::string& text) const {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  }
  std::string path(const std::string& name) const { return (dir / name).string(); }
};

struct Result {
  int code = -1;
  std::string out;  ///< stdout and stderr
};

Result sh(const std::string& args) {
  const std::string cmd = kPretouch + " " + args + " 2>&1";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Runs `args` (a bench into a results file); a failure says how the command exited and what it
/// printed (a sanitizer's report). One failure is not the command's: under load, LeakSanitizer's
/// own tracer thread sometimes crashes at exit before it has looked at anything ("Tracer caught
/// signal 11 ... LeakSanitizer has encountered a fatal error", google/sanitizers#1353), after the
/// run finished and printed its table. That run is repeated once with --force (which replaces the
/// results file it wrote); a leak report, or the same crash twice, still fails.
::testing::AssertionResult succeeds(const std::string& args) {
  Result r = sh(args);
  if (r.code != 0 &&
      r.out.find("LeakSanitizer has encountered a fatal error") != std::string::npos &&
      r.out.find("detected memory leaks") == std::string::npos) {
    std::cerr << "pretouch " << args << ": LeakSanitizer's tracer crashed at exit; run again:\n"
              << r.out;
    r = sh(args + " --force");
  }
  if (r.code == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "pretouch " << args << " exited " << r.code << ":\n"
                                       << r.out;
}

/// A small experiment: the default config on two scenes, and a variant without probes.
std::string smallExperiment(const TempDir& t, int trials, const std::string& extra_variant = "") {
  return t.file("small.yaml",
                "name: small\nseed: 3\ntrials: " + std::to_string(trials) + "\nscenes:\n  - " +
                    kSource + "/configs/scenes/juice_bottle.yaml\n  - " + kSource +
                    "/configs/scenes/box.yaml\nvariants:\n"
                    "  - name: default\n    config: " +
                    kSource +
                    "/configs/default.yaml\n"
                    "  - name: no_probes\n    config: " +
                    kSource + "/configs/default.yaml\n    set: [loop.max_probes=0]\n" +
                    extra_variant);
}

std::vector<std::string> fingerprints(const std::string& db) {
  ResultsStore s(db, false);
  return s.trialFingerprints();
}

}  // namespace

TEST(Bench, SameExperimentAndSeedGiveTheSameRowsAndASummary) {
  TempDir t;
  const std::string exp = smallExperiment(t, 2);
  const Result a = sh("bench " + exp + " --jobs 2 --out " + t.path("a.db") + " --summary-json " +
                      t.path("a.json"));
  ASSERT_EQ(a.code, 0) << a.out;
  const Result b = sh("bench " + exp + " --jobs 1 --out " + t.path("b.db"));
  ASSERT_EQ(b.code, 0) << b.out;
  const auto fa = fingerprints(t.path("a.db")), fb = fingerprints(t.path("b.db"));
  EXPECT_GE(fa.size(), 8u);  // 8 trials, each with at least one iteration
  // --jobs 2 gives each worker half the cores' threads, --jobs 1 all: the rows do not change.
  EXPECT_EQ(fa, fb);
  EXPECT_NE(a.out.find("2 worker(s) of "), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("juice_bottle"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("95% CI"), std::string::npos) << a.out;

  std::ifstream in(t.path("a.json"));
  const auto j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 4u);  // (2 scenes) x (2 variants)
  int trials = 0;
  for (const auto& row : j) {
    for (const char* key :
         {"variant", "scene", "trials", "successes", "success_rate", "ci95", "mean_probes",
          "mean_probes_per_grasp", "disturbed", "outcomes", "trials_per_s"})
      EXPECT_TRUE(row.contains(key)) << key;
    trials += row["trials"].get<int>();
    EXPECT_LE(row["ci95"][0].get<double>(), row["success_rate"].get<double>());
    EXPECT_GE(row["ci95"][1].get<double>(), row["success_rate"].get<double>());
    int counted = 0;
    for (const auto& [k, n] : row["outcomes"].items()) counted += n.get<int>();
    EXPECT_EQ(counted, row["trials"].get<int>());
  }
  EXPECT_EQ(trials, 8);
  // Paired: the variants' trial k share a seed.
  ResultsStore s(t.path("a.db"), false);
  EXPECT_EQ(s.meta("experiment"), "small");
}

TEST(Bench, ACrashingPluginIsOneFaultRowAndTheRunGoesOn) {
  TempDir t;
  const std::string exp =
      smallExperiment(t, 1,
                      "  - name: crashing\n    config: " + kSource +
                          "/configs/default.yaml\n    set: [planner=test_abort]\n");
  const Result r = sh("bench " + exp + " --plugin-dir " + PRETOUCH_TEST_PLUGIN_DIR +
                      " --jobs 2 --out " + t.path("r.db") + " --summary-json " + t.path("s.json"));
  ASSERT_EQ(r.code, 0) << r.out;
  ResultsStore s(t.path("r.db"), false);
  const auto rows = s.summary();
  ASSERT_EQ(rows.size(), 6u);
  for (const auto& row : rows) {
    EXPECT_EQ(row.trials, 1) << row.variant << "/" << row.scene;
    if (row.variant == "crashing")
      EXPECT_EQ(row.outcomes.at("fault"), 1);
    else
      EXPECT_EQ(row.outcomes.count("fault"), 0u) << row.variant << "/" << row.scene;
  }
  bool named = false;
  for (const auto& f : s.trialFingerprints())
    named = named || f.find("killed by signal 6") != std::string::npos;
  EXPECT_TRUE(named) << "the fault names the signal";
}

TEST(Bench, KilledThenResumedEqualsAnUninterruptedRun) {
  TempDir t;
  const std::string exp = smallExperiment(t, 3);
  ASSERT_TRUE(succeeds("bench " + exp + " --jobs 2 --out " + t.path("whole.db")));

  const std::string db = t.path("cut.db");
  const pid_t pid = fork();
  if (pid == 0) {
    const int null = open("/dev/null", 0);
    dup2(null, 1), dup2(null, 2);
    execl(kPretouch.c_str(), kPretouch.c_str(), "bench", exp.c_str(), "--jobs", "2", "--out",
          db.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it hard once a few trials are stored (not all of them).
  std::size_t seen = 0;
  for (int i = 0; i < 600 && seen < 3; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    try {
      if (fs::exists(db)) seen = ResultsStore(db, false).finishedTrials().size();
    } catch (const Error&) {  // not created yet
    }
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  const std::size_t kept = ResultsStore(db, false).finishedTrials().size();
  EXPECT_GE(kept, 3u);
  EXPECT_LT(kept, 12u) << "the run finished before it was killed; nothing was tested";

  const Result again = sh("bench " + exp + " --jobs 2 --out " + db);
  EXPECT_EQ(again.code, 2) << "an existing results file is never overwritten silently";
  EXPECT_NE(again.out.find("--resume"), std::string::npos) << again.out;
  const Result resumed = sh("bench " + exp + " --jobs 2 --resume --out " + db);
  ASSERT_EQ(resumed.code, 0) << resumed.out;
  EXPECT_NE(resumed.out.find(std::to_string(12 - kept) + " to run"), std::string::npos)
      << resumed.out;
  EXPECT_EQ(fingerprints(db), fingerprints(t.path("whole.db")));
}

// SIGTERM is how Slurm stops a job (scancel, a time limit) and Ctrl-C sends SIGINT: either must
// end the run soon, with the trials that finished kept, even while trials are still queued. Both
// reach every process of the job, the trials' workers too: a trial stopped that way is not a
// result (no fault row), and --resume runs it again.
TEST(Bench, TerminatedWithTrialsLeftEndsSoonAndResumes) {
  TempDir t;
  const std::string exp = smallExperiment(t, 3);
  const std::string db = t.path("term.db");
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);  // a process group of its own, signalled whole as Slurm does
    const int null = open("/dev/null", 0);
    dup2(null, 1), dup2(null, 2);
    execl(kPretouch.c_str(), kPretouch.c_str(), "bench", exp.c_str(), "--jobs", "1", "--out",
          db.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::size_t seen = 0;
  for (int i = 0; i < 600 && seen < 2; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    try {
      if (fs::exists(db)) seen = ResultsStore(db, false).finishedTrials().size();
    } catch (const Error&) {  // not created yet
    }
  }
  ASSERT_GE(seen, 2u) << "no trial finished within 30 s";
  kill(-pid, SIGTERM);
  int status = 0;
  bool ended = false;
  for (int i = 0; i < 200 && !ended; ++i) {  // 10 s: one trial's time at most, not the rest's
    ended = waitpid(pid, &status, WNOHANG) == pid;
    if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!ended) kill(pid, SIGKILL), waitpid(pid, &status, 0);
  ASSERT_TRUE(ended) << "bench went on running after SIGTERM";
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::size_t kept = ResultsStore(db, false).finishedTrials().size();
  EXPECT_GE(kept, 2u);
  EXPECT_LT(kept, 12u) << "the run finished before it was stopped; nothing was tested";
  const Result resumed = sh("bench " + exp + " --jobs 2 --resume --out " + db);
  ASSERT_EQ(resumed.code, 0) << resumed.out;
  EXPECT_EQ(ResultsStore(db, false).finishedTrials().size(), 12u);
  for (const auto& f : ResultsStore(db, false).trialFingerprints())
    EXPECT_EQ(f.find("killed by signal"), std::string::npos) << f;
}

TEST(Bench, ShardsMergeIntoTheOneProcessRun) {
  TempDir t;
  const std::string exp = smallExperiment(t, 2);
  ASSERT_TRUE(succeeds("bench " + exp + " --out " + t.path("all.db")));
  ASSERT_TRUE(succeeds("bench " + exp + " --shard 1/2 --out " + t.path("s1.db")));
  ASSERT_TRUE(succeeds("bench " + exp + " --shard 2/2 --out " + t.path("s2.db")));
  EXPECT_EQ(ResultsStore(t.path("s1.db"), false).finishedTrials().size(), 4u);
  const Result m =
      sh("bench merge " + t.path("s1.db") + " " + t.path("s2.db") + " -o " + t.path("m.db"));
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_EQ(fingerprints(t.path("m.db")), fingerprints(t.path("all.db")));

  const Result overlap =
      sh("bench merge " + t.path("s1.db") + " " + t.path("s1.db") + " -o " + t.path("o.db"));
  EXPECT_EQ(overlap.code, 2);
  EXPECT_NE(overlap.out.find("overlapping"), std::string::npos) << overlap.out;
  EXPECT_FALSE(fs::exists(t.path("o.db")));

  ASSERT_TRUE(succeeds("bench " + exp + " --seed 9 --shard 2/2 --out " + t.path("other.db")));
  const Result other =
      sh("bench merge " + t.path("s1.db") + " " + t.path("other.db") + " -o " + t.path("x.db"));
  EXPECT_EQ(other.code, 2);
  EXPECT_NE(other.out.find("not of 'small'"), std::string::npos) << other.out;
  EXPECT_FALSE(fs::exists(t.path("x.db")));
}

TEST(Bench, BadInputIsRefusedWithWhereAndNothingIsOverwritten) {
  TempDir t;
  const std::string good = smallExperiment(t, 1);
  auto refused = [&](const std::string& args, const std::string& expect) {
    const Result r = sh(args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(expect), std::string::npos) << args << "\n" << r.out;
  };
  const std::string missing_scene =
      t.file("m.yaml", "scenes: [nowhere.yaml]\nvariants:\n  - {name: a, config: " + kSource +
                           "/configs/default.yaml}\n");
  refused("bench " + missing_scene, "m.yaml:1:10: scenes[0]: no scene file");
  const std::string missing_config = t.file(
      "c.yaml", "scenes: [" + kSource +
                    "/configs/scenes/box.yaml]\nvariants:\n  - {name: a, config: nope.yaml}\n");
  refused("bench " + missing_config, "variants[0].config: no config file");
  const std::string typo = t.file(
      "o.yaml", "scenes: [" + kSource +
                    "/configs/scenes/box.yaml]\nvariants:\n  - name: a\n    config: " + kSource +
                    "/configs/default.yaml\n    set: [loop.max_probs=1]\n");
  refused("bench " + typo, "o.yaml:5:11: loop.max_probs: in variant 'a' on scene 'box'");
  refused("bench " + typo, "did you mean 'max_probes'?");
  const std::string key = t.file("k.yaml", "trails: 3\n");
  refused("bench " + key, "k.yaml:1:1: trails: unknown section; did you mean 'trials'?");
  refused("bench " + good + " --shard 3/2", "--shard 3/2");
  refused("bench " + good + " --jobs 0", "--jobs");

  const std::string junk = t.file("junk.db", "this is not a database, and it stays as it is\n");
  refused("bench " + good + " --resume --out " + junk, "not an SQLite results file");
  std::ifstream in(junk);
  std::string kept((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(kept, "this is not a database, and it stays as it is\n");

  ASSERT_TRUE(succeeds("bench " + good + " --out " + t.path("r.db")));
  const auto before = fingerprints(t.path("r.db"));
  refused("bench " + good + " --seed 5 --resume --out " + t.path("r.db"), "a different experiment");
  EXPECT_EQ(fingerprints(t.path("r.db")), before);
}

TEST(Bench, WilsonInterval) {
  double lo, hi;
  wilsonInterval(12, 12, &lo, &hi);
  EXPECT_NEAR(lo, 0.7575, 5e-4);
  EXPECT_DOUBLE_EQ(hi, 1.0);
  wilsonInterval(9, 10, &lo, &hi);
  EXPECT_NEAR(lo, 0.5958, 5e-4);
  EXPECT_NEAR(hi, 0.9821, 5e-4);
  wilsonInterval(0, 50, &lo, &hi);
  EXPECT_DOUBLE_EQ(lo, 0.0);
  EXPECT_NEAR(hi, 0.0713, 5e-4);
}
