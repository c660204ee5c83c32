#pragma once

// Plain interfaces to the two CGAL features the hull planner uses. Each is compiled in its own
// translation unit (CGAL is heavy to compile); nothing CGAL crosses this header.

#include <array>
#include <vector>

#include "pretouch/core/pose.hpp"

namespace pretouch::planning {

/// A closed convex triangle mesh: vertices and triangles (indices) ordered counter-clockwise seen
/// from outside, so (b - a) x (c - a) points out.
struct HullMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
};

/// Convex hull of the points (CGAL convex_hull_3). Returns an empty mesh when the points do not
/// span a volume (fewer than 4, coplanar, collinear).
HullMesh convexHull(const std::vector<Vec3>& points);

/// An oriented box: world_R_box columns are its axes; the points' extents along them.
struct OrientedBox {
  Eigen::Matrix3d world_R_box = Eigen::Matrix3d::Identity();
  Vec3 min_m = Vec3::Zero();  ///< Extents in box axes (coordinates world_R_box^T * x).
  Vec3 max_m = Vec3::Zero();
  Vec3 size() const { return max_m - min_m; }
  Vec3 centre() const { return world_R_box * (0.5 * (min_m + max_m)); }
};

/// Near-minimal-volume oriented bounding box of the points (CGAL oriented_bounding_box), which
/// should be a convex hull's vertices (no hull is rebuilt). Deterministic (fixed seed).
/// Requires at least one point.
OrientedBox orientedBoundingBox(const std::vector<Vec3>& points);

}  // namespace pretouch::planning
