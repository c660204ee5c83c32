#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pretouch/config/config_node.hpp"
#include "pretouch/config/params.hpp"
#include "pretouch/core/gripper.hpp"
#include "pretouch/map/occupancy_map.hpp"
#include "pretouch/plugin/abi.hpp"

namespace pretouch {

class PluginRegistry;

/// One plugin as a config names it: `{name: weighted_pca, params: {...}}`.
struct PluginConfig {
  PluginKind kind = PluginKind::shape_prior;
  std::string name;      ///< Empty if the section is absent (the plugin is not used).
  ParamSet params;       ///< Validated against the plugin's schema, defaults filled in.
  SourceMark mark;       ///< Where the section starts.
  std::string key_path;  ///< "planner", "priors[1]", ...
  bool enabled() const { return !name.empty(); }
};

/// Bounds of Algorithm 1 and the probing constants.
struct LoopConfig {
  int max_iterations = 10;
  int max_probes = 10;
  double time_budget_s = 600.0;
  double stability_threshold = 0.7;     ///< s_t of the paper.
  bool best_effort_grasp = false;       ///< At the bound, grasp the best candidate anyway.
  double probe_backoff_m = 0.05;        ///< Pretouch pose stands this far from the contact area.
  double probe_overshoot_m = 0.02;      ///< Travel past the contact area.
  double probe_speed_m_per_s = 0.0047;  ///< About 0.2 mm per sensor update at 23 Hz.
  /// While a probe travels, only cells above this block it: sensed ones (one Kinect hit gives
  /// 0.7), not the priors' hypotheses (at most p0 < 0.7), which the probe is there to test.
  double probe_obstacle_min_p = 0.69;
  /// Hypothesised cells at or above this, off the sensor's axis under the probing fingertip's
  /// face, stop its travel (the sensor would not announce them); below it the face passes
  /// through (a faint hypothesis, high on a transparency column or far behind a seen face).
  double probe_face_min_p = 0.5;
  /// Where a probe aims: "first_touch" (where the closing finger would first meet the cloud along
  /// its whole length: on a rounded object the tangent point, met face on), "contact" (the cell
  /// the planner expects the pad to meet first) or "knn_centroid" (the paper's: the centroid of
  /// the k cells the stability metric weighed). The aim then moves across the fingertip's end
  /// face onto the cells it would meet first.
  enum class ProbeTarget { first_touch, contact, knn_centroid };
  ProbeTarget probe_target = ProbeTarget::first_touch;
  /// How far past a sensed cell on the sensor's axis a probe may go on (depth noise puts sensed
  /// cells up to about a cell in front of the surface they saw; the sensor reports that surface
  /// before the fingertip reaches it). Sensed cells off the axis stop the probe.
  double probe_sensed_allowance_m = 0.0;
  /// Depth frames integrated before the priors (the Kinect gives 30 per second): repeated hits
  /// raise a sensed cell from p_hit toward the clamp, and the priors start from that (p0).
  int depth_frames = 2;
  int max_candidates = 5;  ///< Candidates tried per iteration when one is unreachable.
};

/// A whole validated configuration. Copyable value.
struct Config {
  std::string file;                      ///< The top-level file it came from.
  std::vector<std::string> plugin_dirs;  ///< Resolved; only trusted ones are used (see docs).
  OccupancyMapParams map;
  Box workspace;  ///< World frame; min == max means no crop.
  GripperModel gripper;
  PluginConfig hardware, depth_sensor, planner, stability, pretouch_sensor, motion;
  std::vector<PluginConfig> priors;  ///< Applied in this order.
  LoopConfig loop;
  std::uint64_t seed = 1;
  ConfigNode tree;  ///< The merged document, for records.
};

/// Reads, merges and validates a config against the plugins `registry` knows. Collects every
/// problem and throws ConfigError with all of them; returns a Config only when there are none.
PRETOUCH_API Config loadConfig(const std::string& path, const PluginRegistry& registry);
/// The same from an already merged tree (after `--set` overrides, or an experiment's).
PRETOUCH_API Config buildConfig(const ConfigNode& tree, const std::string& file,
                                const PluginRegistry& registry);

/// Validates one `params` map against a schema; appends problems to `diagnostics`.
PRETOUCH_API ParamSet validateParams(const ConfigNode* params, const ParamSchema& schema,
                                     const std::string& plugin_name, const std::string& key_path,
                                     const SourceMark& section_mark,
                                     std::vector<Diagnostic>& diagnostics);

}  // namespace pretouch
