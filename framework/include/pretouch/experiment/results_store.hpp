#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pretouch/engine/trial.hpp"
#include "pretouch/experiment/experiment.hpp"

namespace pretouch {

/// Who ran a part of an experiment, and how (a row of the `run` table).
struct RunInfo {
  std::string command_line, started_at, git_describe, host, framework_version, shard;
  int jobs = 1;
};

/// How one trial ended, as the runner saw it: the trial's own record, or why there is none
/// (the worker died of a signal or ran out of time: outcome fault).
struct TrialRow {
  std::string variant, scene;
  int index = 0;
  TrialResult result;
  double wall_s = 0;  ///< The worker's wall time, fork to exit.
};

/// One (variant, scene) of a summary. `trials_per_s` is the only time in it.
struct SummaryRow {
  std::string variant, scene;
  int trials = 0, successes = 0;
  double success_rate = 0, ci95_low = 0, ci95_high = 0;  ///< Wilson score interval.
  double mean_probes = 0;                                ///< Over every trial.
  double mean_probes_per_grasp = 0;  ///< Over the trials that ended grasped (0 if none).
  int disturbed = 0;  ///< Trials in which anything touched the object before closing.
  double mean_iterations = 0;
  std::map<std::string, int> outcomes;  ///< Count per outcome name.
  double trials_per_s = 0;              ///< At the run's parallelism: jobs / mean worker wall time.
  ReferenceRow reference;               ///< From the experiment file, if any.
};

/// A row of the `run` table: one invocation of `pretouch bench` (or one shard of it).
struct StoredRun {
  std::int64_t id = 0;
  RunInfo info;
  double wall_s = 0;   ///< 0 while the run had not finished (or was killed).
  int trials_run = 0;  ///< Trials it stored.
};

/// A row of the `variant` table.
struct StoredVariant {
  std::string name, config_file, config_hash, plugins;
  std::vector<std::string> sets;  ///< The overrides, "key.path=YAML", in the order applied.
};

/// A row of the `scene` table.
struct StoredScene {
  std::string name, file;
  int trials = 0;  ///< Trials per variant the experiment asked for.
  ReferenceRow reference;
};

/// A row of the `trial` table: how a trial ended and what it cost, without its iterations.
/// One judge's verdict on a trial's grasp (table `verdict`), where the hardware judged it more
/// than one way; `numbers` as stored ("slip_mm=0.43 tilt_deg=0.1 ...").
struct StoredVerdict {
  std::string judge;
  bool success = false;
  std::string reason, numbers;
};

struct StoredTrial {
  std::string variant, scene;
  int index = 0;
  std::uint64_t seed = 0;
  std::string outcome, reason;
  int probes = 0, iterations = 0, disturbances = 0;
  bool grasp_executed = false, judge_success = false, judge_disturbed = false;
  std::string judge_reason;
  std::int64_t frame_returns = 0, cells_after_depth = 0, cells_after_priors = 0;
  std::int64_t run = 0;  ///< The `run` row that stored it.
  double elapsed_s = 0, wall_s = 0;
  StageTimes times;                     ///< Seconds per stage, setup and every iteration summed.
  std::vector<StoredVerdict> verdicts;  ///< In the order the hardware gave them; often none.
};

/// The Wilson score interval of `successes` in `trials` at 95 % (z = 1.96); [0, 1] for none.
PRETOUCH_API void wilsonInterval(int successes, int trials, double* low, double* high);

/// An experiment's results in one SQLite file (schema in docs/experiments.md): tables meta, run,
/// variant, scene, trial, iteration, probe. Write-ahead logging and one transaction per trial, so
/// a run killed at any point leaves a file that opens and holds every trial that finished. Not
/// copyable; one writer at a time.
class PRETOUCH_API ResultsStore {
 public:
  /// Opens `path`; creates it when `create` and it does not exist. Throws Error when the file is
  /// not an SQLite database, is one of another program, or cannot be opened; never overwrites.
  ResultsStore(const std::string& path, bool create);
  /// Tag of the read-only constructor.
  struct ReadOnly {};
  /// Opens an existing results file for reading only: nothing is ever written to it (not even
  /// the schema, so a file of another kind stays as it is). Throws Error when the file is missing,
  /// is not an SQLite database, is an SQLite database of another program, or has another schema
  /// version.
  ResultsStore(const std::string& path, ReadOnly);
  ~ResultsStore();
  ResultsStore(const ResultsStore&) = delete;
  ResultsStore& operator=(const ResultsStore&) = delete;

  const std::string& path() const { return path_; }
  /// A value of the meta table ("" when absent): schema_version, experiment, experiment_id, ...
  std::string meta(const std::string& key) const;
  /// Whether the file holds an experiment yet.
  bool hasExperiment() const { return !meta("experiment_id").empty(); }

  /// Records the experiment (meta, variant and scene rows) in a new store, or checks that an
  /// existing one holds the same experiment: throws Error naming both otherwise.
  void bindExperiment(const Experiment& experiment);
  /// A new row of `run`; returns its id.
  std::int64_t beginRun(const RunInfo& info);
  void endRun(std::int64_t run, double wall_s, int trials_run);

  /// "variant/scene/index" of every trial stored.
  std::vector<std::string> finishedTrials() const;
  static std::string trialKey(const std::string& variant, const std::string& scene, int index);

  /// Stores one trial with its iterations and probes, in one transaction.
  void addTrial(std::int64_t run, const TrialRow& row);

  /// One row per (variant, scene), in the experiment's order when it is given, else by name.
  std::vector<SummaryRow> summary(const Experiment* experiment = nullptr) const;

  /// Every run, variant and scene stored, in the order they were recorded (variants and scenes in
  /// the experiment's order).
  std::vector<StoredRun> runs() const;
  std::vector<StoredVariant> variants() const;
  std::vector<StoredScene> scenes() const;
  /// Every trial stored, ordered by scene, then variant (both in the experiment's order), then
  /// trial index.
  std::vector<StoredTrial> trials() const;

  /// Every trial row without its times, one line each, ordered: what two runs of the same
  /// experiment and seed must agree on.
  std::vector<std::string> trialFingerprints() const;

  /// Joins shards into a new store `out`: refuses (Error) shards of different experiments, trials
  /// present in two shards, and an `out` that exists.
  static void merge(const std::vector<std::string>& inputs, const std::string& out);

  struct Db;

 private:
  std::string path_;
  std::unique_ptr<Db> db_;
};

}  // namespace pretouch
