#pragma once

#include <cstddef>
#include <string>

#include "pretouch/plugin/grasp_planner.hpp"

namespace pretouch::planning {

/// Configuration of the surface grasp planner. Copyable value.
struct SurfacePlannerOptions {
  /// Cells with p >= this block the gripper (0.5: every cell of the cloud, as the motion
  /// checker's default obstacle threshold has it, so that no candidate is planned through a cell
  /// the approach check then refuses).
  double collision_min_p = 0.5;
  /// Cells with p >= this are sensed: the pad rule and the friction cone are checked on them.
  /// A finger that meets only hypothesised cells has a contact for the stability metric to
  /// weigh and the loop to probe (0.69: one Kinect hit gives 0.7).
  double sensed_min_p = 0.69;
  /// Whether a cell must also have been seen by a sensor (the cloud's provenance: the depth
  /// camera before the priors, or a probe's detection) to count as sensed. Off by default:
  /// over 50 paired seeds it grasped more of the glass scenes (coffee_press 13 vs 10, press_jug
  /// 23 vs 21, juice_bottle 46 vs 43, clear_tumbler 5 vs 4) and the mug (41 vs 39), but fewer
  /// boxes (23 vs 30): the occlusion smear near a seen face is mostly the box's hidden body, and
  /// as a hypothesis it no longer keeps the pads off grasps that close on nothing
  /// (docs/architecture.md).
  bool sensed_needs_provenance = false;
  double mu = 0.5;                   ///< Pad friction coefficient; cone half angle atan(mu).
  double friction_margin_deg = 5.0;  ///< Contacts must lie this far inside the cone.
  /// A finger's first touch may be at most this much nearer than its pad's (the judge's rule).
  double pad_tolerance_m = 0.0015;
  /// A sensed contact on a flat face takes the pad rule from the line through the cells the
  /// finger meets first along its length (per column of cells, the nearest), not from the cells.
  /// A box's face turned 5 - 15 deg off the fingers is a staircase of 5 mm cells whose treads tie
  /// its tip with its pad while the face meets the tip first ("toward its tip, 7.7 mm beyond the
  /// pad"), and a face turned with the fingers ties a step with the pad. Flat: a line fits the
  /// steps about as well as a parabola. Over 50 paired seeds a scene, 277 -> 282 grasped of 300
  /// (seeds 1 - 50; the box and the mug), 281 -> 280 (51 - 100) (docs/architecture.md).
  bool flat_face_fit = false;
  double finger_clearance_m = 0.008;  ///< Each finger opens this far beyond the held segment.
  /// ...and this far where an end of the segment is a hypothesis (its width is a guess).
  double hypothesis_clearance_m = 0.02;
  /// A hypothesised contact's pad margin, measured on the hypothesis's own cells: 1 where the
  /// pad meets them first, 0 where the finger meets them this much nearer than its pad; it
  /// counts as far as the map is sure of those cells ((p - 0.5) / 0.5), the rest is the neutral
  /// 0.5 (0: always 0.5). Over 50 paired seeds per scene: 236 -> 248 grasped of 300
  /// (seeds 1 - 50), 239 -> 248 (51 - 100), the press jug and the coffee press gaining most
  /// (docs/architecture.md).
  double hypothesis_margin_m = 0.006;
  /// A side grasp's palm may reach this far past the face of a blocking cell fainter than
  /// `firm_min_p` that stands under a firm one, at most to its centre (the fingers never: where
  /// a finger meets a hypothesis is where the probes look). Such a cell is a column a prior hung
  /// from a seen part (the transparency prior's, under a lid), standing where the part's cells
  /// stand, up to a cell wider than the part (the grid and the Kinect's edge noise); the palm
  /// stopped at its face left a jug's widest point beyond the pads (docs/architecture.md). A
  /// faint cell with nothing seen above (a column over a shadow) stops the palm at its face.
  /// 0: every blocking cell does. The motion checker must allow as much (ompl_fcl's
  /// palm_inset_m).
  double hypothesis_inset_m = 0.0;
  /// Blocking cells at least this sure stop the palm at their face (two Kinect hits: 0.845; the
  /// transparency prior's columns start just below that, one cell down from the seen cell).
  double firm_min_p = 0.84;
  /// The palm of a side grasp above and below the fingers' height may reach hypothesis_inset_m
  /// into every blocking cell, firm ones too: just under a lid the palm's top meets the lid's rim
  /// cells, which stand up to a cell wider than the lid (the grid and the Kinect's edge noise)
  /// over the glass the fingers hold. Beside the fingers the palm keeps the rule above.
  bool palm_outside_pads_inset = false;
  /// With both contacts on sensed cells, a side grasp's palm may reach at most this far into the
  /// believed cells (any p above 0.5, blocking or not) between the fingers' inner faces: what a
  /// sensor confirmed on both sides is one object, and the faint cells between are likely its
  /// body. Low on the jug, where the lid's hypothesis has faded below collision_min_p, the palm
  /// passed 10 - 20 mm into them once two probes had found the glass's sides, and touched it;
  /// a hypothesis stands up to about 9 mm proud of the glass, so the palm may go 10 mm in.
  double confirmed_palm_entry_m = 0.01;
  /// A top grasp on a segment the camera saw part of reaches with its fingertips at most this far
  /// below the lowest cell of it a sensor saw (with the cloud's provenance: not a prior's cell
  /// as sure by p): below lies what the camera did not see, which may be wider than the part
  /// seen (a bottle's shoulder under its cap) and meet the fingertips before the pads. Negative:
  /// no bound.
  double top_tip_below_sensed_m = 0.0;
  double yaw_step_deg = 15.0;         ///< Spacing of approach (side) and closing (top) yaws.
  double side_height_step_m = 0.012;  ///< Spacing of side grasp heights.
  double top_lateral_step_m = 0.008;  ///< Spacing of top grasps across the closing axis.
  double depth_step_m = 0.005;        ///< Spacing of the depths tried behind the deepest free one.
  int depth_steps = 3;                ///< Depths tried behind the deepest free one.
  double table_clearance_m = 0.005;   ///< Least height of any gripper corner above the table.
  double normal_radius_m = 0.0125;    ///< Neighbourhood of the normal estimation.
  /// Contact normals only from cells whose neighbourhood is a sheet (see LocalPlane::planarity):
  /// across a rod a cell or two thick the cells say nothing about the normal the pad meets.
  double min_planarity = 0.2;
  /// Weights of the geometric quality terms: friction (antipodal within the cone), pad coverage,
  /// pad margin (first touch on the pad), clearance (room beside the fingers), height (contacts
  /// near the object's middle height rather than its top or bottom), certainty (how sure the map
  /// is of the weaker contact's cells), centring (a side grasp's grasp point over the middle of
  /// what it holds along the approach, where a round object is widest; a top or rim grasp over
  /// the middle of the cloud across its closing axis, each cell weighted by p - 0.5, so that
  /// the occlusion prior's smear behind a seen face draws it little).
  double weight_friction = 1.0, weight_coverage = 1.0, weight_pad_margin = 1.0,
         weight_clearance = 0.5, weight_height = 0.5, weight_certainty = 3.0, weight_centring = 4.0;
  /// What a top grasp (not a rim grasp) is centred over across its closing axis: the whole
  /// cloud's middle (false) or the middle of the part it holds (true: the cells between its
  /// fingers within a finger's length of the part's top, each weighted by p - 0.5).
  bool centre_top_on_held = false;
  double outline_min_p = 0.8;  ///< Cells with p >= this give the outline's axes.
  double min_thickness_m = 0.003;
  std::size_t min_cluster_points = 10;
  std::size_t max_candidates = 20;
  /// Candidates within this distance and angle of a better one are not returned (0: all are).
  double distinct_distance_m = 0.015, distinct_angle_deg = 20.0;

  /// Every parameter, bound to its field (the schema and the reading; see ParamBinder).
  void bind(ParamBinder& b);
  static ParamSchema schema();
};

/// What one plan() call looked at and where it spent its time (seconds).
struct SurfacePlanStats {
  double normals_s = 0, search_s = 0;
  std::size_t orientations = 0, segments = 0, poses = 0, rejected_pad = 0, rejected_friction = 0,
              rejected_touch = 0, valid = 0;
};

/// Grasps planned on the cloud's surface with the simulator judge's contact model. Candidates:
/// side grasps (horizontal approach) at several heights and yaws, top grasps (from above) at
/// several yaws and positions across the cloud's outline, and rim grasps: wherever the cells
/// under a finger's path leave a gap a finger fits into (the inside of a container), the
/// segments between gaps are held on their own, so one finger goes inside the wall. For each
/// pose the gripper is swept in along its approach (palm and fingers clear of every blocking
/// cell all the way from the pregrasp), each finger closes until its box meets the first cell,
/// the pad must meet the surface within `pad_tolerance_m` of that first touch (the surface from
/// the local planes of PCL's normal estimation, not the cells' staircase), and each contact's
/// normal must lie within the friction cone. What passes is ranked by geometric quality
/// (friction, pad coverage, pad margin, clearance, height); whether a contact stands on sensed
/// cells is left to the stability metric. Immutable after construction; plan() is const and
/// reentrant.
class SurfaceGraspPlanner final : public GraspPlanner {
 public:
  explicit SurfaceGraspPlanner(const ParamSet& params);
  explicit SurfaceGraspPlanner(SurfacePlannerOptions options) : options_(options) {}
  ~SurfaceGraspPlanner() override;
  static ParamSchema schema() { return SurfacePlannerOptions::schema(); }

  GraspCandidates plan(const ProbabilisticCloud& cloud, const GripperModel& gripper,
                       const TablePlane& table) const override;
  GraspCandidates plan(const ProbabilisticCloud& cloud, const GripperModel& gripper,
                       const TablePlane& table, SurfacePlanStats* stats) const;

  const SurfacePlannerOptions& options() const { return options_; }

 private:
  SurfacePlannerOptions options_;
};

}  // namespace pretouch::planning
