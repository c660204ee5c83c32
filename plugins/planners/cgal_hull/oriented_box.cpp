// The only translation unit that compiles CGAL's oriented_bounding_box.
#include <CGAL/Aff_transformation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/optimal_bounding_box.h>

#include <Eigen/SVD>

#include "hull_geometry.hpp"

namespace pretouch::planning {

OrientedBox orientedBoundingBox(const std::vector<Vec3>& points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  std::vector<K::Point_3> pts;
  pts.reserve(points.size());
  for (const Vec3& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  K::Aff_transformation_3 t;
  // The input is already the hull's vertex set, so CGAL need not build another hull; a fixed seed
  // makes the box (CGAL's optimiser is randomised) the same on every run.
  CGAL::oriented_bounding_box(pts, t, CGAL::parameters::use_convex_hull(false).random_seed(7));
  // t rotates the points so that the box is axis-aligned: its rows are the box axes in world.
  OrientedBox box;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) box.world_R_box(j, i) = CGAL::to_double(t.m(i, j));
  // Re-orthonormalise (the transformation is a rotation up to rounding).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(box.world_R_box, Eigen::ComputeFullU | Eigen::ComputeFullV);
  box.world_R_box = svd.matrixU() * svd.matrixV().transpose();
  if (box.world_R_box.determinant() < 0) box.world_R_box.col(2) *= -1.0;
  box.min_m = Vec3::Constant(1e300);
  box.max_m = Vec3::Constant(-1e300);
  for (const Vec3& p : points) {
    const Vec3 q = box.world_R_box.transpose() * p;
    box.min_m = box.min_m.cwiseMin(q);
    box.max_m = box.max_m.cwiseMax(q);
  }
  return box;
}

}  // namespace pretouch::planning
