#pragma once

// Surface normals of a cloud of cells, behind a plain interface so that PCL stays in one
// translation unit (surface_normals_pcl.cpp).

#include <vector>

#include "pretouch/core/pose.hpp"

namespace pretouch::planning {

/// The local plane around one point: the unit normal (unoriented: the sign is arbitrary, a
/// finger meets the surface from whichever side it comes) and the centroid of the neighbours the
/// plane was fitted to. `valid` is false when too few neighbours were found to fit a plane.
struct LocalPlane {
  Vec3 normal = Vec3::UnitZ();
  Vec3 centroid = Vec3::Zero();
  double curvature = 0.0;  ///< PCL's surface variation: smallest eigenvalue / sum (0 flat).
  /// (l1 - l0) / l2 of the neighbours' covariance eigenvalues l0 <= l1 <= l2: near 1 for a sheet
  /// of cells (a face, a wall, the boundary of a solid), near 0 along a line of cells (a rod one
  /// or two cells thick), whose "normal" is any direction across the rod.
  double planarity = 0.0;
  bool valid = false;
};

/// The neighbours of every point within a radius: those of point i are
/// index[start[i] .. start[i + 1]), nearest first, the point itself included.
struct Neighbourhoods {
  std::vector<int> start;
  std::vector<int> index;
};

/// The same neighbours, in the same order, as PCL's k-d tree radius search (KdTreeFLANN over
/// the points in single precision, sorted), found with a uniform grid: the map's cells are a
/// lattice, where a grid answers in a fraction of the tree's time (bench_normals compares the
/// two and checks the sets equal).
Neighbourhoods radiusNeighbours(const std::vector<Vec3>& points, double radius_m);

/// PCL's normal estimation (the neighbours within `radius_m`, their covariance, its smallest
/// eigenvector) for each point, with the neighbours' centroid. Needs at least 3 neighbours
/// within `radius_m` (the point itself included).
std::vector<LocalPlane> estimateLocalPlanes(const std::vector<Vec3>& points, double radius_m);

}  // namespace pretouch::planning
