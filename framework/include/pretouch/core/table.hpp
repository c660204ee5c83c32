#pragma once

#include <vector>

#include "pretouch/core/pose.hpp"

namespace pretouch {

/// The support plane, world frame: points x on it satisfy normal.dot(x) + offset_m = 0, with
/// `normal` a unit vector pointing up, away from the table.
struct TablePlane {
  Vec3 normal = Vec3::UnitZ();
  double offset_m = 0.0;
  Vec3 centre_m = Vec3::Zero();  ///< A point on the plane near the middle of the table top.
  double extent_x_m = 0.0;       ///< Size of the table top along world x (0 if unknown).
  double extent_y_m = 0.0;       ///< Size of the table top along world y (0 if unknown).

  /// Signed height of `x` above the plane in metres (negative below).
  double height(const Vec3& x) const { return normal.dot(x) + offset_m; }
  static TablePlane horizontal(double height_m) {
    TablePlane t;
    t.offset_m = -height_m;
    t.centre_m = Vec3(0, 0, height_m);
    return t;
  }
};

/// What table segmentation found in one frame: the plane and the indices of the frame's pixels
/// that belong to the table and to each object above it.
struct TabletopSegmentation {
  TablePlane table;
  bool table_found = false;
  std::vector<int> table_pixels;                ///< Indices into DepthFrame::points_camera.
  std::vector<std::vector<int>> object_pixels;  ///< One list per object cluster.
};

}  // namespace pretouch
