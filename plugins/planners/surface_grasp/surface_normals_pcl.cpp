#include <pcl/common/centroid.h>
#include <pcl/common/eigen.h>
#include <pcl/features/feature.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include "surface_normals.hpp"

namespace pretouch::planning {

std::vector<LocalPlane> estimateLocalPlanes(const std::vector<Vec3>& points, double radius_m) {
  std::vector<LocalPlane> out(points.size());
  if (points.size() < 3) return out;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->points.reserve(points.size());
  // Single precision loses nothing at 5 mm cells a metre from the origin (about 0.1 um).
  for (const Vec3& p : points)
    cloud->points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                               static_cast<float>(p.z()));
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  std::vector<int> idx;
  std::vector<float> d2;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (tree.radiusSearch(cloud->points[i], radius_m, idx, d2) < 3) continue;
    // What pcl::NormalEstimation does per point (computePointNormal), keeping the centroid that
    // it computes on the way: the planner evaluates the local plane at each cell.
    EIGEN_ALIGN16 Eigen::Matrix3f cov;
    Eigen::Vector4f centroid;
    if (pcl::computeMeanAndCovarianceMatrix(*cloud, idx, cov, centroid) == 0) continue;
    float nx = 0, ny = 0, nz = 0, curvature = 0;
    pcl::solvePlaneParameters(cov, nx, ny, nz, curvature);
    const Vec3 n(nx, ny, nz);
    if (!n.allFinite() || n.norm() < 0.5) continue;
    out[i].normal = n.normalized();
    out[i].centroid = centroid.head<3>().cast<double>();
    out[i].curvature = curvature;
    Eigen::Vector3f eig;
    pcl::eigen33(cov, eig);  // ascending
    out[i].planarity = eig(2) > 0.0f ? static_cast<double>((eig(1) - eig(0)) / eig(2)) : 0.0;
    out[i].valid = true;
  }
  return out;
}

}  // namespace pretouch::planning
