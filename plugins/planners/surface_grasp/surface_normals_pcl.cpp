#include <pcl/common/centroid.h>
#include <pcl/common/eigen.h>
#include <pcl/features/feature.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "surface_normals.hpp"

namespace pretouch::planning {

namespace {
// Cell keys of a grid of `cell` cubes, 21 bits per axis (about +-3 km at 3 mm cells).
std::int64_t gridKey(int x, int y, int z) {
  constexpr std::int64_t kMask = (1 << 21) - 1;
  return ((static_cast<std::int64_t>(x) & kMask) << 42) |
         ((static_cast<std::int64_t>(y) & kMask) << 21) | (static_cast<std::int64_t>(z) & kMask);
}
}  // namespace

Neighbourhoods radiusNeighbours(const std::vector<Vec3>& points, double radius_m) {
  Neighbourhoods out;
  out.start.assign(points.size() + 1, 0);
  if (points.empty() || !(radius_m > 0)) return out;
  // What k-d tree radius search in PCL (KdTreeFLANN over PointXYZ) compares: single-precision
  // coordinates, the squared distance summed x, y, z in float, strictly below the squared
  // radius rounded to float; its answer sorted by (distance, index). A grid of cubes one radius
  // on a side holds every such neighbour in the 27 cubes around a point.
  std::vector<Eigen::Vector3f> f(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) f[i] = points[i].cast<float>();
  const float r2 = static_cast<float>(radius_m * radius_m);
  const double cell = radius_m * (1.0 + 1e-6);  // float rounding at a cube face stays inside
  auto cellOf = [&](const Eigen::Vector3f& p, int a) {
    return static_cast<int>(std::clamp(std::floor(static_cast<double>(p[a]) / cell), -1e6, 1e6));
  };
  std::unordered_map<std::int64_t, std::vector<int>> grid;
  grid.reserve(points.size());
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f[i].allFinite())
      grid[gridKey(cellOf(f[i], 0), cellOf(f[i], 1), cellOf(f[i], 2))].push_back(
          static_cast<int>(i));
  std::vector<std::pair<float, int>> found;
  for (std::size_t i = 0; i < f.size(); ++i) {
    found.clear();
    const Eigen::Vector3f& q = f[i];
    if (q.allFinite()) {
      const int cx = cellOf(q, 0), cy = cellOf(q, 1), cz = cellOf(q, 2);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find(gridKey(cx + dx, cy + dy, cz + dz));
            if (it == grid.end()) continue;
            for (const int j : it->second) {
              const Eigen::Vector3f& p = f[static_cast<std::size_t>(j)];
              float d2 = 0.0f, d;
              d = q.x() - p.x(), d2 += d * d;
              d = q.y() - p.y(), d2 += d * d;
              d = q.z() - p.z(), d2 += d * d;
              if (d2 < r2) found.emplace_back(d2, j);
            }
          }
      std::sort(found.begin(), found.end());
    }
    for (const auto& [d2, j] : found) out.index.push_back(j);
    out.start[i + 1] = static_cast<int>(out.index.size());
  }
  return out;
}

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
  const Neighbourhoods near = radiusNeighbours(points, radius_m);
  std::vector<int> idx;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (near.start[i + 1] - near.start[i] < 3) continue;
    idx.assign(near.index.begin() + near.start[i], near.index.begin() + near.start[i + 1]);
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
