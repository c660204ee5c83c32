#pragma once

#include <string>
#include <vector>

#include "pretouch/core/cloud.hpp"
#include "pretouch/core/gripper.hpp"
#include "pretouch/core/table.hpp"

namespace pretouch::planning {

/// How the object's bounding box is fitted (Hsiao et al. 2010's cluster box, optionally with
/// occupancy weights). Copyable value.
struct ClusterBoxOptions {
  /// Where the box's axes in the table plane come from: the (weighted) principal axes of all
  /// points, as in Hsiao et al. and the paper, or the smallest rectangle around the cells the
  /// depth sensor saw (`outline_min_p`), which the occlusion prior's smear along the camera rays
  /// does not turn toward the view direction.
  enum class Axes { pca, outline };
  Axes axes = Axes::outline;
  double outline_min_p = 0.8;  ///< Outline cells: p at least this (two Kinect hits: 0.845)...
  double outline_top_fraction = 0.2;  ///< ...or, when fewer qualify, the top fraction by p.
  bool weighted = true;               ///< Points weigh their p (else 1 each).
  double trim_fraction = 0.02;  ///< Weight fraction at each end of a dimension that may be trimmed.
  double trim_span_m = 0.02;    ///< ...but only when that tail spans more than this.
  double trim_margin_m = 0.005;  ///< A trimmed bound keeps this margin beyond the tail's inner end.
  double isotropy_ratio =
      0.9;  ///< Minor/major variance above this: axes from the smallest-area box.
  double min_thickness_m = 0.003;  ///< Smallest 3-D standard deviation of a graspable cloud.
  std::size_t min_points = 10;     ///< Fewer points: no box.
};

/// The box, in its own frame ("box frame"): z the table normal with z = 0 on the table, x the
/// major axis in the table plane (see ClusterBoxOptions::axes), y = z cross x, origin
/// below the (weighted) mass centre. Copyable value.
struct ClusterBox {
  bool valid = false;
  std::string why_invalid;  ///< When !valid: a sentence saying why.
  Pose world_T_box = Pose::Identity();
  Vec3 min_m = Vec3::Zero();  ///< Trimmed extents, box frame.
  Vec3 max_m = Vec3::Zero();
  Vec3 all_min_m = Vec3::Zero();  ///< Untrimmed extents, box frame.
  Vec3 all_max_m = Vec3::Zero();
  double mass_centre_height_m = 0.0;  ///< The mass centre is (0, 0, this) in the box frame.
  double total_weight = 0.0;
  std::size_t points = 0;

  Vec3 centreWorld() const { return world_T_box * (0.5 * (min_m + max_m)); }
  Vec3 massCentreWorld() const { return world_T_box * Vec3(0, 0, mass_centre_height_m); }
  Vec3 size() const { return max_m - min_m; }
};

/// Fits the box. When `box_coords` is given it receives every point's box-frame coordinates (in
/// cloud order). Never throws for degenerate input: an empty, tiny, flat or linear cloud gives
/// an invalid box. The cloud and table must have passed checkCloud / tableNormal.
ClusterBox computeClusterBox(const ProbabilisticCloud& cloud, const TablePlane& table,
                             const ClusterBoxOptions& options,
                             std::vector<Vec3>* box_coords = nullptr);

}  // namespace pretouch::planning
