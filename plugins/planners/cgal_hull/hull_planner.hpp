#pragma once

#include "pretouch/plugin/grasp_planner.hpp"

namespace pretouch::planning {

/// Configuration of the hull planner. Copyable value.
struct HullPlannerOptions {
  double collision_min_p = 0.5;           ///< Points with p >= this block the gripper.
  double antipodal_tolerance_deg = 10.0;  ///< Largest deviation of two face normals from opposite.
  double face_merge_deg =
      3.0;  ///< Hull triangles closer than this in normal (and coplanar) form one face.
  double finger_clearance_m =
      0.01;  ///< Opening = face distance + 2 x this, within the gripper's range.
  /// Inward step of the palm: the deepest free pose is found to within it, and a palm 5 mm
  /// further off than the cells allow left a round object's widest point beyond the pads.
  double step_m = 0.002;
  double approach_margin_m =
      0.01;  ///< Approaches start with the fingertips this far outside the cloud.
  double table_clearance_m = 0.005;  ///< Least height of any gripper corner above the table.
  double support_depth_m =
      0.005;              ///< Depth of each pad's footprint into the object for the support mass.
  double full_p = 0.971;  ///< Occupancy of a fully sensed cell (normalises the support).
  double min_thickness_m =
      0.003;  ///< Thinner oriented boxes (flat, linear clouds) give no candidate.
  std::size_t min_cluster_points = 10;
  std::size_t max_candidates = 20;

  /// Every parameter, bound to its field (the schema and the reading; see ParamBinder).
  void bind(ParamBinder& b);
  static ParamSchema schema();
};

/// Where one plan() call spent its time (seconds).
struct HullPlanStats {
  double hull_s = 0, obb_s = 0, pairs_s = 0, search_s = 0;
  std::size_t hull_triangles = 0, faces = 0, antipodal_pairs = 0, approach_lines = 0;
};

/// Plans on the convex hull of the cloud (CGAL convex_hull_3, oriented_bounding_box): hull
/// triangles merge into faces; pairs of faces whose outward normals are opposite within a
/// tolerance and whose distance fits the hand become grasps closing across them, approached from
/// above and from both horizontal sides, the palm stepping inward until the gripper would hit an
/// occupied cell. Each grasp is scored by the probability mass of cloud points under each pad's
/// footprint at its contact (relative to a fully sensed pad): the weaker contact counts most.
/// Immutable after construction; plan() is const and reentrant.
class HullGraspPlanner final : public GraspPlanner {
 public:
  explicit HullGraspPlanner(const ParamSet& params);
  explicit HullGraspPlanner(HullPlannerOptions options) : options_(options) {}
  ~HullGraspPlanner() override;
  static ParamSchema schema() { return HullPlannerOptions::schema(); }

  GraspCandidates plan(const ProbabilisticCloud& cloud, const GripperModel& gripper,
                       const TablePlane& table) const override;
  GraspCandidates plan(const ProbabilisticCloud& cloud, const GripperModel& gripper,
                       const TablePlane& table, HullPlanStats* stats) const;

 private:
  HullPlannerOptions options_;
};

}  // namespace pretouch::planning
