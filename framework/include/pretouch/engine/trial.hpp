#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pretouch/core/outcome.hpp"
#include "pretouch/core/probe.hpp"
#include "pretouch/engine/engine.hpp"
#include "pretouch/plugin/stability_metric.hpp"

namespace pretouch {

/// Finds the table and the objects in a frame (the framework's PCL segmentation by default).
using TabletopSegmenter = std::function<TabletopSegmentation(const DepthFrame&)>;

/// Wall-clock time of each stage, seconds.
struct StageTimes {
  double capture_s = 0, integrate_s = 0, segment_s = 0, priors_s = 0;
  double plan_s = 0, stability_s = 0, motion_s = 0, probe_s = 0, grasp_s = 0;
};

struct ProbeRecord {
  Finger finger = Finger::left;
  ProbeMotion motion;
  ProbeResult result;
  int measurements = 0;            ///< Estimates the sensor model produced.
  double nearest_estimate_m = -1;  ///< Smallest distance the sensor estimated; -1: none.
  std::size_t cells_updated = 0;   ///< Map cells the probe's readings wrote.
  std::string skipped;             ///< Why the probe was not run (unreachable, budget), else empty.
  std::string why;                 ///< Why the loop chose this probe.
};

/// One pass of Algorithm 1's loop: plan, judge, probe.
struct IterationRecord {
  int index = 0;
  std::size_t cloud_points = 0;  ///< Object cells with p > 0.5 the planner saw.
  double cloud_mass = 0;         ///< Their summed probability.
  std::size_t candidates = 0;
  GraspCandidates ranking;  ///< The candidates the loop considered this round, best first.
  bool has_candidate = false;
  GraspCandidate candidate;  ///< The best reachable candidate.
  StabilityResult stability;
  std::vector<std::string> rejected;  ///< Candidates passed over, and why.
  std::vector<ProbeRecord> probes;
  StageTimes times;
};

/// The whole trial; a copyable value that is written to JSON by `--record`.
struct TrialResult {
  std::uint64_t seed = 0;
  TrialOutcome outcome = TrialOutcome::fault;
  std::string reason;
  int probes = 0;
  GraspOutcome grasp;
  bool grasp_executed = false;
  int disturbances = 0;           ///< Contacts before closing, as the hardware counted them.
  std::size_t frame_returns = 0;  ///< Pixels with depth in the captured frame.
  std::size_t cells_after_depth = 0, cells_after_priors = 0;  ///< p > 0.5, whole map.
  std::vector<IterationRecord> iterations;
  StageTimes setup_times;  ///< Capture, integrate, segment, priors.
  double elapsed_s = 0;
};

struct TrialOptions {
  std::uint64_t seed = 1;
  /// Called as the trial goes, with one human-readable line per event (progress output).
  std::function<void(const std::string&)> log;
  /// Directory for trial.json, the map after each iteration (.bt) and its cloud (.pcd); empty:
  /// none.
  std::string record_dir;
  TabletopSegmenter segmenter;  ///< Empty: the framework's segmentation.
};

/// Algorithm 1 of the paper on one engine: capture depth -> map + priors -> loop { plan ->
/// stability per finger -> probe each finger below s_t; no probe this round -> grasp }.
/// Bounded by the loop limits of the config; always ends in a named outcome, never throws for
/// plugin failures (they end the trial as `fault` with the plugin's message).
PRETOUCH_API TrialResult runTrial(Engine& engine, const TrialOptions& options);

/// The seed runTrial() hands the hardware (HardwareContext::seed) for trial seed `trial_seed`:
/// lets a command capture exactly the frames a trial with that seed would.
PRETOUCH_API std::uint64_t hardwareSeedFor(std::uint64_t trial_seed);

/// The cells of `map` with p > 0.5 (what the depth sensor saw occupied, when taken after the
/// depth model and before the priors).
PRETOUCH_API CellKeySet occupiedCells(const OccupancyMap& map);

/// The cells of `map` the planner should see: p > 0.5, inside the workspace, above the table.
/// With `sensed` (the cells a sensor saw occupied), each point says whether it is one of them
/// and the cloud has provenance.
PRETOUCH_API ProbabilisticCloud objectCloud(const OccupancyMap& map, const TablePlane& table,
                                            const Box& workspace,
                                            const CellKeySet* sensed = nullptr);

}  // namespace pretouch
