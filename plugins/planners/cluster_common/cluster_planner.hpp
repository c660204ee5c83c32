#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "cluster_box.hpp"
#include "pretouch/plugin/grasp_planner.hpp"

namespace pretouch::planning {

/// Everything the cluster bounding-box planner is configured with. Copyable value.
struct ClusterPlannerOptions {
  ClusterBoxOptions box;
  /// Points with p >= this block the gripper. Below it a finger may be planned into space the map
  /// is unsure of: the loop weighs that contact area and probes it when it is weak.
  double collision_min_p = 0.7;
  double opening_m = 0.083;  ///< Opening used for every candidate (clamped to the gripper's range).
  double step_m = 0.005;     ///< Inward step of the palm along the approach.
  std::size_t keep_last_poses =
      8;  ///< Collision-free poses kept before the one that would collide.
  double min_points_between_fingers =
      15.0;                            ///< (Weighted) points a pose needs between the fingers.
  double side_min_height_m = 0.05;     ///< Side grasps only for boxes taller than this.
  double slide_step_m = 0.02;          ///< Spacing of along-axis grasps.
  std::size_t max_high_points = 40;    ///< High-point grasp positions.
  double high_point_spacing_m = 0.01;  ///< Least in-plane distance between two high points.
  double approach_margin_m = 0.01;     ///< The approach starts this far outside the box.
  double table_clearance_m = 0.005;    ///< Least height of any gripper corner above the table.
  /// Weights of [point_count (per cm^2 of cells), palm_dist_m, side_dist_m, overhead, fits_in_hand,
  /// not_edge, orthogonality, centered_dist_m, collision_points].
  std::vector<double> feature_weights{5, -1000, -1000, 10, 50, 50, 50, -1000, -1000};
  double sigmoid_offset = 50.0;  ///< Score = sigmoid((q - offset) / scale).
  double sigmoid_scale = 150.0 / 3.6;
  std::size_t max_candidates = 20;

  /// Every parameter, bound to its field (the schema and the reading; see ParamBinder); those
  /// that read p only when `box.weighted`.
  void bind(ParamBinder& b);
  /// Parameter schema shared by the planners built on this core.
  static ParamSchema schema();
  /// The same without the parameters that read p (the unweighted baseline's).
  static ParamSchema baselineSchema();
  /// Options from validated parameters; `weighted` switches the occupancy weights on or off.
  static ClusterPlannerOptions fromParams(const ParamSet& params, bool weighted);

 private:
  static ParamSchema schemaFor(bool weighted);
};

/// Where one plan() call spent its time (seconds) and how much it looked at.
struct ClusterPlanStats {
  double box_s = 0, grid_s = 0, search_s = 0, contacts_s = 0;
  std::size_t approach_lines = 0, poses_checked = 0, poses_scored = 0;
  ClusterBox box;
};

struct ClusterWorkspacePool;

/// The cluster bounding-box planner of Hsiao et al. (2010): a box from 2-D PCA of the points in
/// the table plane (z up), grasp families aligned with the box (overhead along both axes, side
/// grasps from four directions, along-axis grasps out to the box edge, high-point grasps), the
/// palm stepping inward until the gripper would hit occupied cells, and the feature score pushed
/// through a sigmoid. With `weighted` on, every point counts by its occupancy p (mean, covariance,
/// point counts), so the box and scores lean toward sensed cells while still covering
/// hypothesised ones. Immutable after construction; plan() is const and reentrant (scratch
/// buffers come from an internal pool, one per concurrent call, reused to spare page faults).
class ClusterGraspPlanner : public GraspPlanner {
 public:
  ClusterGraspPlanner(const ParamSet& params, bool weighted);
  explicit ClusterGraspPlanner(ClusterPlannerOptions options);
  ~ClusterGraspPlanner() override;

  GraspCandidates plan(const ProbabilisticCloud& cloud, const GripperModel& gripper,
                       const TablePlane& table) const override;
  /// plan() with timings and the fitted box.
  GraspCandidates plan(const ProbabilisticCloud& cloud, const GripperModel& gripper,
                       const TablePlane& table, ClusterPlanStats* stats) const;

  const ClusterPlannerOptions& options() const { return options_; }

 private:
  ClusterPlannerOptions options_;
  std::unique_ptr<ClusterWorkspacePool> pool_;
};

}  // namespace pretouch::planning
