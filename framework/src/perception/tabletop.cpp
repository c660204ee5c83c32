// Table plane and object clusters with PCL; depth frames to and from PCD.
#include "pretouch/perception/tabletop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>
#include <vector>

#include <pcl/ModelCoefficients.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/PointIndices.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "pretouch/core/error.hpp"
#include "pretouch/core/parallel.hpp"

namespace pretouch {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool boxEmpty(const Box& b) {
  return (b.max_m.array() <= b.min_m.array()).any();
}

/// Least-squares plane through `pts[idx]`: normal (unit, pointing to +z of world) and offset.
template <class Points>
bool fitPlane(const Points& pts, const std::vector<int>& idx, Vec3* normal, double* offset) {
  if (idx.size() < 3) return false;
  Vec3 c = Vec3::Zero();
  for (int i : idx) c += pts[i];
  c /= static_cast<double>(idx.size());
  // The six distinct sums of d d^T, each accumulated in the same order as the full product
  // would be (the same matrix, half the arithmetic).
  double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  for (int i : idx) {
    const Vec3 d = pts[i] - c;
    xx += d.x() * d.x(), xy += d.x() * d.y(), xz += d.x() * d.z();
    yy += d.y() * d.y(), yz += d.y() * d.z(), zz += d.z() * d.z();
  }
  Eigen::Matrix3d cov;
  cov << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (es.info() != Eigen::Success) return false;
  Vec3 n = es.eigenvectors().col(0).normalized();
  if (n.z() < 0) n = -n;
  *normal = n;
  *offset = -n.dot(c);
  return true;
}

/// T * p for an affine T given as its 4 x 4 matrix, with the same operations in the same order
/// as Eigen's Transform * vector (so the same bits), but inline: Eigen's out-of-line call cost
/// as much as the rest of the per-pixel loop.
inline Vec3 toWorld(const Eigen::Matrix4d& m, const Vec3f& p) {
  const double x = p.x(), y = p.y(), z = p.z();
  return Vec3(((m(0, 0) * x + m(0, 1) * y) + m(0, 2) * z) + m(0, 3),
              ((m(1, 0) * x + m(1, 1) * y) + m(1, 2) * z) + m(1, 3),
              ((m(2, 0) * x + m(2, 1) * y) + m(2, 2) * z) + m(2, 3));
}

struct CellHash {
  std::size_t operator()(const Eigen::Vector3i& k) const {
    return (static_cast<std::size_t>(k.x()) * 73856093u) ^
           (static_cast<std::size_t>(k.y()) * 19349663u) ^
           (static_cast<std::size_t>(k.z()) * 83492791u);
  }
};
struct CellEq {
  bool operator()(const Eigen::Vector3i& a, const Eigen::Vector3i& b) const { return a == b; }
};

/// The clusters of PCL's EuclideanClusterExtraction (minimum size 1, no maximum) over `pts`:
/// points closer than `tolerance` are linked, PCL's way (float squared distance, summed x, y,
/// z, strictly below float(double(tolerance)^2), as its FLANN radius search), and the clusters
/// come in PCL's order (found from the lowest unclustered index, each sorted, then sorted by
/// size, largest first, with its very sort call). Found on a grid of cells a little wider than
/// the tolerance, so a point's neighbours lie in its own and the 26 adjacent cells: a tenth of
/// the kd-tree's time. Falls back to PCL when the grid would be huge.
std::vector<std::vector<int>> euclideanClusters(const std::vector<Eigen::Vector3f>& pts,
                                                float tolerance) {
  std::vector<std::vector<int>> clusters;
  const int n = static_cast<int>(pts.size());
  if (n == 0) return clusters;
  const float r2 = static_cast<float>(double(tolerance) * double(tolerance));
  const double cell = double(tolerance) * 1.001 + 1e-9;  // any pair within range: adjacent cells
  Eigen::Vector3f lo = pts[0], hi = pts[0];
  for (const auto& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  long dims[3];
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    dims[a] = static_cast<long>(std::floor((double(hi[a]) - lo[a]) / cell)) + 1;
    cells *= double(dims[a]);
  }
  auto cellOf = [&](const Eigen::Vector3f& p, int a) {
    return std::min(dims[a] - 1, static_cast<long>(std::floor((double(p[a]) - lo[a]) / cell)));
  };
  std::vector<int> parent(n);
  for (int i = 0; i < n; ++i) parent[i] = i;
  auto root = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  if (!(tolerance > 0) || cells > double(1 << 18)) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : pts) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(cloud);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(tolerance);
    ec.setMinClusterSize(1);
    ec.setMaxClusterSize(std::numeric_limits<int>::max());
    ec.setSearchMethod(tree);
    ec.setInputCloud(cloud);
    std::vector<pcl::PointIndices> found;
    ec.extract(found);
    for (auto& c : found) clusters.push_back(std::move(c.indices));
    return clusters;
  }
  // Points by cell (a counting sort), then each point against the points of the cells at or
  // after its own in the 27-neighbourhood's first half (each pair once).
  std::vector<long> key(n);
  for (int i = 0; i < n; ++i)
    key[i] = cellOf(pts[i], 0) + dims[0] * (cellOf(pts[i], 1) + dims[1] * cellOf(pts[i], 2));
  std::vector<int> start(static_cast<std::size_t>(cells) + 1, 0), sorted(n);
  for (int i = 0; i < n; ++i) ++start[key[i] + 1];
  for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i = 0; i < n; ++i) sorted[fill[key[i]]++] = i;
  }
  auto linked = [&](int i, int j) {
    float d = 0;  // FLANN's L2_Simple: diff = a - b, result += diff * diff
    for (int a = 0; a < 3; ++a) {
      const float diff = pts[i][a] - pts[j][a];
      d += diff * diff;
    }
    return d < r2;
  };
  for (int i = 0; i < n; ++i) {
    const long cx = key[i] % dims[0], cy = (key[i] / dims[0]) % dims[1],
               cz = key[i] / (dims[0] * dims[1]);
    for (long dz = 0; dz <= 1; ++dz)
      for (long dy = (dz ? -1 : 0); dy <= 1; ++dy)
        for (long dx = (dz || dy ? -1 : 0); dx <= 1; ++dx) {
          const long x = cx + dx, y = cy + dy, z = cz + dz;
          if (x < 0 || y < 0 || x >= dims[0] || y >= dims[1] || z >= dims[2]) continue;
          const long c = x + dims[0] * (y + dims[1] * z);
          for (int s = start[c]; s < start[c + 1]; ++s) {
            const int j = sorted[s];
            if (c == key[i] && j <= i) continue;  // own cell: each pair once
            if (!linked(i, j)) continue;
            const int ri = root(i), rj = root(j);
            if (ri != rj) parent[std::max(ri, rj)] = std::min(ri, rj);
          }
        }
  }
  // Clusters by their lowest index (PCL's seeds), members in ascending order.
  std::vector<int> cluster_of(n, -1);
  for (int i = 0; i < n; ++i) {
    const int r = root(i);
    if (cluster_of[r] < 0)
      cluster_of[r] = static_cast<int>(clusters.size()), clusters.emplace_back();
    clusters[cluster_of[r]].push_back(i);
  }
  std::sort(
      clusters.rbegin(), clusters.rend(),
      [](const std::vector<int>& a, const std::vector<int>& b) { return a.size() < b.size(); });
  return clusters;
}

}  // namespace

TabletopSegmentation segmentTabletop(const DepthFrame& frame, const TabletopParams& params) {
  TabletopSegmentation out;
  const std::size_t n = frame.points_camera.size();
  const bool crop = !boxEmpty(params.workspace);

  // The usable pixels (usable[u]) and their world positions (world[u]), in pixel order. Two
  // threads each take half of the frame; the halves' positions stay where they were written
  // (world[] looks into the right half) rather than being copied into one array: fresh pages
  // cost more than the arithmetic on this machine, and a first frame pays for every one.
  const Eigen::Matrix4d& m = frame.world_T_camera.matrix();
  std::vector<int> usable;
  std::vector<int> pixels[2];
  std::vector<Vec3> positions[2];
  // RANSAC runs on a strided subsample: the table fills much of a tabletop frame, so a few
  // thousand points pin it down as well as 300k do. Every n-th pixel in each image direction of
  // an organised frame (every n^2-th point of an unorganised one), collected in the same pass.
  const int stride = std::max(1, params.ransac_stride_px);
  const int width = frame.organised() ? frame.intrinsics.width_px : static_cast<int>(n);
  std::vector<pcl::PointXYZ> samples[2];
  {
    auto find = [&](int h) {
      const std::size_t begin = n * h / 2, end = n * (h + 1) / 2;
      // Written through plain pointers into room for every pixel, cut to size after (push_back
      // was an out-of-line call per point here). Eigen's vectors start uninitialised.
      pixels[h].resize(end - begin);
      positions[h].resize(end - begin);
      int* pixel_out = pixels[h].data();
      Vec3* position_out = positions[h].data();
      // Pixel i's row and column modulo the stride, counted along instead of divided.
      const std::size_t period = frame.organised() ? 0 : std::size_t(stride) * stride;
      int col = 0, row_mod = 0, col_mod = 0;
      std::size_t i_mod = 0;
      if (frame.organised()) {
        col = static_cast<int>(begin % width);
        row_mod = static_cast<int>((begin / width) % stride), col_mod = col % stride;
      } else {
        i_mod = begin % period;
      }
      for (std::size_t i = begin; i < end; ++i) {
        const bool sampled = frame.organised() ? (row_mod == 0 && col_mod == 0) : i_mod == 0;
        if (frame.organised()) {
          if (++col_mod == stride) col_mod = 0;
          if (++col == width) {
            col = col_mod = 0;
            if (++row_mod == stride) row_mod = 0;
          }
        } else if (++i_mod == period) {
          i_mod = 0;
        }
        const Vec3f& p = frame.points_camera[i];
        if (!p.allFinite() || p.z() <= 0.0f) continue;  // no return, or behind the camera
        const Vec3 w = toWorld(m, p);
        if (!w.allFinite() || (crop && !params.workspace.contains(w))) continue;
        *pixel_out++ = static_cast<int>(i);
        *position_out++ = w;
        if (sampled)
          samples[h].push_back(pcl::PointXYZ(static_cast<float>(w.x()), static_cast<float>(w.y()),
                                             static_cast<float>(w.z())));
      }
      pixels[h].resize(static_cast<std::size_t>(pixel_out - pixels[h].data()));
      positions[h].resize(static_cast<std::size_t>(position_out - positions[h].data()));
    };
    parallelFor(2, find);
    usable = std::move(pixels[0]);
    usable.insert(usable.end(), pixels[1].begin(), pixels[1].end());
  }
  struct World {
    const std::vector<Vec3>& first;
    const std::vector<Vec3>& second;
    const int split;
    const Vec3& operator[](int u) const { return u < split ? first[u] : second[u - split]; }
  } const world{positions[0], positions[1], static_cast<int>(positions[0].size())};
  const int n_usable = static_cast<int>(usable.size());
  if (n_usable < std::max(3, params.min_table_points)) return out;

  pcl::PointCloud<pcl::PointXYZ>::Ptr sample(new pcl::PointCloud<pcl::PointXYZ>);
  sample->reserve(samples[0].size() + samples[1].size());
  for (const auto& half : samples)
    for (const auto& q : half) sample->push_back(q);
  if (sample->size() < 3) return out;

  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setAxis(Eigen::Vector3f::UnitZ());
  sac.setEpsAngle(params.max_tilt_rad);
  sac.setDistanceThreshold(params.plane_distance_m);
  sac.setMaxIterations(std::max(1, params.ransac_iterations));
  sac.setOptimizeCoefficients(false);  // refit below on the full frame instead
  sac.setInputCloud(sample);
  pcl::PointIndices sample_inliers;
  pcl::ModelCoefficients coeff;
  sac.segment(sample_inliers, coeff);
  if (sample_inliers.indices.empty() || coeff.values.size() != 4) return out;

  Vec3 normal(coeff.values[0], coeff.values[1], coeff.values[2]);
  double offset = coeff.values[3];
  const double norm = normal.norm();
  if (!(norm > 0)) return out;
  normal /= norm, offset /= norm;
  if (normal.z() < 0) normal = -normal, offset = -offset;

  // Inliers in the full frame, then a least-squares refit (twice: the second pass drops the
  // noise tails the RANSAC plane's small tilt let in).
  std::vector<int> inliers;  // indices into usable / world
  std::vector<int> half_inliers;
  for (int pass = 0; pass < 2; ++pass) {
    // Each half of the points (those of each half of the pixels) on its own thread, joined in
    // order: the single loop's list.
    inliers.clear(), half_inliers.clear();
    parallelFor(2, [&](int h) {
      std::vector<int>& into = h == 0 ? inliers : half_inliers;
      const int base = h == 0 ? 0 : world.split;
      const std::vector<Vec3>& pts = positions[h];
      into.resize(pts.size());
      int* o = into.data();
      for (int j = 0; j < static_cast<int>(pts.size()); ++j)
        if (std::abs(normal.dot(pts[j]) + offset) <= params.plane_distance_m) *o++ = base + j;
      into.resize(static_cast<std::size_t>(o - into.data()));
    });
    inliers.insert(inliers.end(), half_inliers.begin(), half_inliers.end());
    if (!fitPlane(world, inliers, &normal, &offset)) return out;
  }
  if (static_cast<int>(inliers.size()) < params.min_table_points) return out;
  if (std::acos(std::clamp(normal.z(), -1.0, 1.0)) > params.max_tilt_rad) return out;

  out.table_found = true;
  out.table.normal = normal;
  out.table.offset_m = offset;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  out.table_pixels.resize(inliers.size());
  for (std::size_t j = 0; j < inliers.size(); ++j) {
    const int u = inliers[j];
    lo = lo.cwiseMin(world[u]), hi = hi.cwiseMax(world[u]);
    out.table_pixels[j] = usable[u];
  }
  const Vec3 mid = 0.5 * (lo + hi);
  out.table.centre_m = mid - (normal.dot(mid) + offset) * normal;
  out.table.extent_x_m = hi.x() - lo.x();
  out.table.extent_y_m = hi.y() - lo.y();

  // Object points: above the band, below the ceiling, over the table top.
  std::vector<int> above;  // indices into usable / world
  for (int u = 0; u < n_usable; ++u) {
    const Vec3& w = world[u];
    const double h = normal.dot(w) + offset;
    if (h <= params.min_object_height_m || h > params.max_object_height_m) continue;
    if (w.x() < lo.x() || w.x() > hi.x() || w.y() < lo.y() || w.y() > hi.y()) continue;
    above.push_back(u);
  }
  if (above.empty()) return out;

  // Cluster on voxels a third of the tolerance wide (a few thousand instead of tens of
  // thousands of points); each pixel takes its voxel's cluster.
  const double voxel = std::max(1e-3, params.cluster_tolerance_m / 3.0);
  std::unordered_map<Eigen::Vector3i, int, CellHash, CellEq> voxel_of;
  std::vector<int> pixel_voxel(above.size());
  std::vector<Vec3> sums;
  std::vector<int> counts;
  for (std::size_t a = 0; a < above.size(); ++a) {
    const Vec3& w = world[above[a]];
    const Eigen::Vector3i k((w / voxel).array().floor().cast<int>());
    auto [it, inserted] = voxel_of.emplace(k, static_cast<int>(sums.size()));
    if (inserted) sums.push_back(Vec3::Zero()), counts.push_back(0);
    sums[it->second] += w;
    ++counts[it->second];
    pixel_voxel[a] = it->second;
  }
  std::vector<Eigen::Vector3f> centroids;
  centroids.reserve(sums.size());
  for (std::size_t v = 0; v < sums.size(); ++v) {
    const Vec3 c = sums[v] / counts[v];
    centroids.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()),
                           static_cast<float>(c.z()));
  }
  const std::vector<std::vector<int>> voxel_clusters =
      euclideanClusters(centroids, static_cast<float>(params.cluster_tolerance_m));
  std::vector<int> cluster_of_voxel(sums.size(), -1);
  for (std::size_t c = 0; c < voxel_clusters.size(); ++c)
    for (int v : voxel_clusters[c]) cluster_of_voxel[v] = static_cast<int>(c);
  std::vector<std::vector<int>> clusters(voxel_clusters.size());
  for (std::size_t a = 0; a < above.size(); ++a) {
    const int c = cluster_of_voxel[pixel_voxel[a]];
    if (c >= 0) clusters[c].push_back(usable[above[a]]);
  }
  for (auto& c : clusters)
    if (static_cast<int>(c.size()) >= params.min_object_points)
      out.object_pixels.push_back(std::move(c));
  std::sort(out.object_pixels.begin(), out.object_pixels.end(),
            [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return out;
}

// ------------------------------------------------------------------------------ PCD files
namespace {

/// Camera orientation and intrinsics from an organised cloud whose pixels' viewing directions
/// are known: [u v 1]^T ~ K R d for each pixel with direction d (world). Solves for M = K R by
/// the direct linear method, then splits M into K (upper triangular) and R (a rotation).
/// Returns false when the fit is poor (reprojection RMS above 1 px).
bool recoverCamera(const std::vector<Vec3>& pts, int width, int height, const Vec3& origin,
                   Eigen::Matrix3d* camera_R_world, CameraIntrinsics* k_out) {
  std::vector<int> valid;
  for (int i = 0; i < static_cast<int>(pts.size()); ++i)
    if (pts[i].allFinite() && (pts[i] - origin).norm() > 1e-6) valid.push_back(i);
  if (valid.size() < 50) return false;
  const std::size_t step = std::max<std::size_t>(1, valid.size() / 4000);
  std::vector<int> used;
  for (std::size_t j = 0; j < valid.size(); j += step) used.push_back(valid[j]);
  // Normalise pixel coordinates for conditioning.
  const double su = 2.0 / width, sv = 2.0 / height;
  Eigen::MatrixXd a(2 * used.size(), 9);
  for (std::size_t j = 0; j < used.size(); ++j) {
    const int i = used[j];
    const double u = (i % width + 0.5) * su - 1.0, v = (i / width + 0.5) * sv - 1.0;
    const Vec3 d = (pts[i] - origin).normalized();
    a.row(2 * j) << -d.transpose(), Vec3::Zero().transpose(), u * d.transpose();
    a.row(2 * j + 1) << Vec3::Zero().transpose(), -d.transpose(), v * d.transpose();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinV);
  const Eigen::VectorXd m = svd.matrixV().col(8);
  Eigen::Matrix3d mn;
  mn << m(0), m(1), m(2), m(3), m(4), m(5), m(6), m(7), m(8);
  // Undo the normalisation: [u_px v_px 1] = T [u v 1], T = diag(1/su, 1/sv) with offsets.
  Eigen::Matrix3d t;
  t << 1.0 / su, 0, 1.0 / su - 0.5, 0, 1.0 / sv, 1.0 / sv - 0.5, 0, 0, 1;
  Eigen::Matrix3d mm = t * mn;
  if (mm.determinant() < 0) mm = -mm;
  // RQ decomposition via QR of the row-reversed transpose.
  Eigen::Matrix3d p;
  p << 0, 0, 1, 0, 1, 0, 1, 0, 0;
  Eigen::HouseholderQR<Eigen::Matrix3d> qr((p * mm).transpose());
  Eigen::Matrix3d q = qr.householderQ();
  Eigen::Matrix3d r = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Matrix3d kk = p * r.transpose() * p;
  Eigen::Matrix3d rr = p * q.transpose();
  for (int c = 0; c < 3; ++c)
    if (kk(c, c) < 0) kk.col(c) *= -1, rr.row(c) *= -1;
  if (rr.determinant() < 0) return false;
  if (std::abs(kk(2, 2)) < 1e-12) return false;
  kk /= kk(2, 2);
  if (!(kk(0, 0) > 0 && kk(1, 1) > 0)) return false;
  // Reprojection check on the fitted pixels.
  double sq = 0;
  for (int i : used) {
    const Vec3 c = rr * (pts[i] - origin);
    if (c.z() <= 0) return false;
    const double u = kk(0, 0) * c.x() / c.z() + kk(0, 2);  // skew is not kept, so not used
    const double v = kk(1, 1) * c.y() / c.z() + kk(1, 2);
    sq += std::pow(u - (i % width), 2) + std::pow(v - (i / width), 2);
  }
  if (std::sqrt(sq / used.size()) > 1.0) return false;
  *camera_R_world = rr;
  k_out->width_px = width;
  k_out->height_px = height;
  k_out->fx_px = kk(0, 0);
  k_out->fy_px = kk(1, 1);
  k_out->cx_px = kk(0, 2);
  k_out->cy_px = kk(1, 2);
  return true;
}

/// A virtual 640 x 480 camera at `origin` looking at the points' centroid; each point lands in
/// its pixel, the nearest one winning.
DepthFrame projectIntoVirtualCamera(const std::vector<Vec3>& pts, const Vec3& origin,
                                    const std::string& path, PcdLoadReport* report) {
  Vec3 centroid = Vec3::Zero();
  std::size_t count = 0;
  for (const auto& p : pts)
    if (p.allFinite()) centroid += p, ++count;
  if (count == 0) throw Error(path + ": the cloud holds no finite point; nothing to perceive");
  centroid /= static_cast<double>(count);
  const Vec3 forward = centroid - origin;
  if (forward.norm() < 1e-6)
    throw Error(path + ": the points are centred on the sensor origin; check --sensor-origin");
  const Vec3 f = forward.normalized();
  Vec3 right = f.cross(Vec3::UnitZ());
  if (right.norm() < 1e-6) right = Vec3::UnitY().cross(f);  // looking straight up or down
  DepthFrame frame;
  frame.world_T_camera = Pose::Identity();
  frame.world_T_camera.linear() = frameFromZ(f, right);
  frame.world_T_camera.translation() = origin;
  const Pose camera_T_world = frame.world_T_camera.inverse();
  CameraIntrinsics& k = frame.intrinsics;
  // Narrow the field of view only if the Kinect's does not hold every point.
  double max_tx = 0, max_ty = 0;
  std::size_t in_front = 0;
  for (const auto& p : pts) {
    if (!p.allFinite()) continue;
    const Vec3 c = camera_T_world * p;
    if (c.z() <= 1e-6) continue;
    ++in_front;
    max_tx = std::max(max_tx, std::abs(c.x() / c.z()));
    max_ty = std::max(max_ty, std::abs(c.y() / c.z()));
  }
  if (in_front == 0)
    throw Error(path + ": every point lies behind the sensor origin; check --sensor-origin");
  const double fx = std::min(
      {525.0, (k.cx_px - 0.5) / std::max(max_tx, 1e-9), (k.cy_px - 0.5) / std::max(max_ty, 1e-9)});
  k.fx_px = k.fy_px = fx;
  frame.points_camera.assign(static_cast<std::size_t>(k.width_px) * k.height_px,
                             Vec3f::Constant(kNaN));
  std::size_t outside = 0, landed = 0;
  for (const auto& p : pts) {
    if (!p.allFinite()) continue;
    const Vec3 c = camera_T_world * p;
    if (c.z() <= 1e-6) continue;
    const long u = std::lround(k.fx_px * c.x() / c.z() + k.cx_px),
               v = std::lround(k.fy_px * c.y() / c.z() + k.cy_px);
    if (u < 0 || v < 0 || u >= k.width_px || v >= k.height_px) {
      ++outside;
      continue;
    }
    ++landed;
    Vec3f& slot = frame.points_camera[v * k.width_px + u];
    if (!slot.allFinite() || slot.z() > c.z()) slot = c.cast<float>();
  }
  report->organised = false;
  report->non_finite = pts.size() - count;
  report->behind_sensor = count - in_front;
  report->outside_view = outside;
  report->used = frame.validCount();
  report->behind_nearer_point = landed - report->used;
  return frame;
}

}  // namespace

namespace {

/// The header, checked line by line before PCL reads it. PCL's header reader matches keywords by
/// prefix, takes numbers from the start of words, lets a repeated line override (or not) and
/// sizes the cloud's data from what it parsed before reading any of it: a header claiming 4
/// billion points in a 300-byte file is an allocation that fails or swallows the machine. So a
/// header is accepted only as the PCD format writes it (each keyword once, in the format's
/// order, with its own number of well-formed values), and what it claims is checked against the
/// file's length: a point of ASCII takes at least two bytes per value, of binary its size, and
/// LZF (binary_compressed) expands at most 88 times (a back-reference of 264 bytes in three).
void checkPcdHeader(const std::string& path) {
  static const char* const kKeys[] = {"VERSION", "FIELDS", "SIZE",      "TYPE",   "COUNT",
                                      "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const double bytes = static_cast<double>(std::filesystem::file_size(path, ec));
  std::vector<std::vector<std::string>> values(std::size(kKeys));
  std::vector<bool> seen(std::size(kKeys), false);
  int last = -1;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    const std::string at = path + ":" + std::to_string(line_no) + ": ";
    std::istringstream words(line);
    std::string key;
    if (!(words >> key) || key[0] == '#') continue;
    int k = 0;
    while (k < static_cast<int>(std::size(kKeys)) && key != kKeys[k]) ++k;
    if (k == static_cast<int>(std::size(kKeys)))
      throw Error(at + "'" + key.substr(0, 40) +
                  "' is not a PCD header line (VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, "
                  "VIEWPOINT, POINTS, DATA, in that order)");
    if (seen[k]) throw Error(at + "a second " + key + " line in the header");
    if (k < last)
      throw Error(at + key + " after " + kKeys[last] + ": the header's lines are out of order");
    seen[k] = true, last = k;
    for (std::string w; words >> w;) values[k].push_back(w);
    if (key == "DATA") break;
  }
  const int kFields = 1, kSize = 2, kType = 3, kCount = 4, kWidth = 5, kHeight = 6, kView = 7,
            kPoints = 8, kData = 9;
  const std::string at = path + ": the PCD header ";
  if (!seen[kData]) throw Error(at + "has no DATA line (truncated, or not a PCD file)");
  if (!seen[kFields] || values[kFields].empty()) throw Error(at + "names no FIELDS");
  const std::size_t n_fields = values[kFields].size();
  // Whole-word numbers only, each an integer in [lo, hi].
  auto integer = [&](const std::string& w, const char* key, double lo, double hi) {
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (end != w.c_str() + w.size() || v != std::floor(v) || v < lo || v > hi)
      throw Error(at + key + " value '" + w.substr(0, 40) + "' is not an integer from " +
                  std::to_string(static_cast<long long>(lo)) + " to " +
                  std::to_string(static_cast<long long>(hi)));
    return v;
  };
  for (const int k : {kSize, kType, kCount})
    if (seen[k] && values[k].size() != n_fields)
      throw Error(at + kKeys[k] + " has " + std::to_string(values[k].size()) + " values for " +
                  std::to_string(n_fields) + " FIELDS");
  double step = 0, per_point = 0;
  for (std::size_t f = 0; f < n_fields; ++f) {
    const double size = seen[kSize] ? integer(values[kSize][f], "SIZE", 1, 8) : 4;
    const double count = seen[kCount] ? integer(values[kCount][f], "COUNT", 1, 1e6) : 1;
    if (seen[kType] && values[kType][f] != "F" && values[kType][f] != "I" &&
        values[kType][f] != "U")
      throw Error(at + "TYPE value '" + values[kType][f].substr(0, 40) + "' is not F, I or U");
    step += size * count, per_point += count;
  }
  for (const int k : {kWidth, kHeight, kPoints})
    if (seen[k] && values[k].size() != 1)
      throw Error(at + kKeys[k] + " needs one value, has " + std::to_string(values[k].size()));
  if (seen[kView] && values[kView].size() != 7)
    throw Error(at + "VIEWPOINT needs 7 values (x y z qw qx qy qz), has " +
                std::to_string(values[kView].size()));
  const double width = seen[kWidth] ? integer(values[kWidth][0], "WIDTH", 0, 4294967295.0) : 0;
  const double height = seen[kHeight] ? integer(values[kHeight][0], "HEIGHT", 0, 4294967295.0) : 1;
  const double points = seen[kPoints] ? integer(values[kPoints][0], "POINTS", 0, 4294967295.0) : 0;
  const std::string data = values[kData].empty() ? "" : values[kData][0];
  if (data != "ascii" && data != "binary" && data != "binary_compressed")
    throw Error(at + "DATA is '" + data.substr(0, 40) +
                "'; PCD data is ascii, binary or binary_compressed");
  const double claimed = std::max(points, width * height);
  const double need = data == "ascii"               ? claimed * 2.0 * per_point
                      : data == "binary_compressed" ? claimed * step / 88.0
                                                    : claimed * step;
  if (need > bytes) {
    std::ostringstream what;
    what << path << ": the header claims " << claimed << " points of " << step
         << " bytes, more than a file of " << static_cast<long>(bytes)
         << " bytes can hold (truncated, or POINTS/WIDTH/HEIGHT are wrong)";
    throw Error(what.str());
  }
  if (data == "binary_compressed") {
    // The block's own sizes (two little-endian uint32 after the header), which PCL allocates
    // for before comparing them with the header's points.
    unsigned char sizes[8];
    if (!in.read(reinterpret_cast<char*>(sizes), 8))
      throw Error(path + ": the binary_compressed data ends before its sizes (truncated)");
    auto le32 = [&](int o) {
      return double(sizes[o] | (sizes[o + 1] << 8) | (sizes[o + 2] << 16) |
                    (std::uint32_t(sizes[o + 3]) << 24));
    };
    const double packed = le32(0), unpacked = le32(4);
    const double left = bytes - static_cast<double>(in.tellg());
    if (packed > left || unpacked != claimed * step) {
      std::ostringstream what;
      what << path << ": the binary_compressed block says " << packed << " bytes packed (" << left
           << " left in the file) unpacking to " << unpacked << "; the header's " << claimed
           << " points of " << step << " bytes take " << claimed * step
           << " (corrupt or truncated)";
      throw Error(what.str());
    }
  }
}

/// Checks DATA ascii line by line (PCL's reader turns a word into 0 or stops early, silently):
/// each line holds `values` numbers.
void checkAsciiData(const std::string& path, std::size_t values) {
  std::ifstream in(path);
  std::string line;
  int line_no = 0;
  bool data = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!data) {
      data = line.rfind("DATA", 0) == 0;
      continue;
    }
    std::istringstream tokens(line);
    std::string tok;
    std::size_t n = 0;
    for (;;) {
      tokens >> std::ws;
      const auto column = static_cast<long>(tokens.tellg()) + 1;
      if (!(tokens >> tok)) break;
      char* end = nullptr;
      std::strtod(tok.c_str(), &end);
      if (end != tok.c_str() + tok.size())
        throw Error(path + ":" + std::to_string(line_no) + ":" + std::to_string(column) +
                    ": expected a number, got '" + tok + "'");
      ++n;
    }
    if (n != 0 && n != values)
      throw Error(path + ":" + std::to_string(line_no) + ": expected " + std::to_string(values) +
                  " numbers (one per FIELDS entry and COUNT), got " + std::to_string(n));
  }
}

const char* typeName(std::uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8:
      return "I 1";
    case pcl::PCLPointField::UINT8:
      return "U 1";
    case pcl::PCLPointField::INT16:
      return "I 2";
    case pcl::PCLPointField::UINT16:
      return "U 2";
    case pcl::PCLPointField::INT32:
      return "I 4";
    case pcl::PCLPointField::UINT32:
      return "U 4";
    case pcl::PCLPointField::FLOAT32:
      return "F 4";
    case pcl::PCLPointField::FLOAT64:
      return "F 8";
    default:
      return "unknown";
  }
}

}  // namespace

std::string PcdLoadReport::summary(const std::string& path) const {
  std::ostringstream s;
  s << points_in_file << " points in " << path << ": " << used << " used"
    << (organised ? " (its pixel layout kept)" : " (projected into a virtual 640 x 480 camera)");
  const std::size_t dropped = points_in_file - used;
  if (dropped == 0) return s.str();
  s << ", " << dropped << " dropped (";
  const char* sep = "";
  auto part = [&](std::size_t n, const char* why) {
    if (n) s << sep << n << " " << why, sep = ", ";
  };
  part(non_finite, "non-finite");
  part(behind_sensor, "behind the sensor origin");
  part(outside_view, "outside the virtual camera's view");
  part(behind_nearer_point, "behind a nearer point in the same virtual pixel");
  s << ")";
  return s.str();
}

DepthFrame loadDepthFramePcd(const std::string& path, const Vec3& sensor_origin_world) {
  PcdLoadReport report;
  return loadDepthFramePcd(path, sensor_origin_world, &report);
}

DepthFrame loadDepthFramePcd(const std::string& path, const Vec3& sensor_origin_world,
                             PcdLoadReport* report) {
  PcdLoadReport own;
  if (!report) report = &own;
  *report = PcdLoadReport{};
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw Error(path + ": no such file; pass a PCD cloud (ASCII or binary)");
  if (!sensor_origin_world.allFinite())
    throw Error(path + ": the sensor origin is not finite; pass --sensor-origin X,Y,Z in metres");
  pcl::PCLPointCloud2 header;
  pcl::PCDReader reader;
  Eigen::Vector4f origin4;
  Eigen::Quaternionf orientation;
  int version = 0, data_type = 0;
  unsigned int data_idx = 0;
  // PCL's reader can also throw (a std::out_of_range on some malformed headers).
  int header_status = -1;
  checkPcdHeader(path);
  try {
    header_status =
        reader.readHeader(path, header, origin4, orientation, version, data_type, data_idx);
  } catch (const std::exception& e) {
    throw Error(path + ": not a readable PCD file (" + e.what() + ")");
  }
  if (header_status != 0) throw Error(path + ": not a readable PCD file (bad or truncated header)");
  if (header.fields.empty())
    throw Error(path + ": not a readable PCD file (no FIELDS in its header)");
  bool has[3] = {false, false, false};
  std::size_t values = 0;
  for (const auto& f : header.fields) {
    values += f.count;
    for (int a = 0; a < 3; ++a)
      if (f.name == std::string(1, "xyz"[a])) has[a] = true;
  }
  if (!(has[0] && has[1] && has[2])) throw Error(path + ": the PCD file has no x, y, z fields");
  if (data_type == 0) checkAsciiData(path, values);
  pcl::PCLPointCloud2 blob;
  int read_status = -1;
  try {
    read_status = reader.read(path, blob);
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read the points of the PCD file (" + e.what() + ")");
  }
  if (read_status != 0)
    throw Error(path + ": cannot read the points of the PCD file (truncated data?)");
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  if (n == 0) throw Error(path + ": the cloud has no points; nothing to perceive");
  if (blob.data.size() < n * blob.point_step)
    throw Error(path + ": the data holds fewer points than WIDTH x HEIGHT (truncated?)");
  // Each coordinate as float32 or float64, wherever its field lies in a point.
  std::uint32_t offset[3] = {0, 0, 0};
  bool wide[3] = {false, false, false};
  for (int a = 0; a < 3; ++a)
    for (const auto& f : blob.fields)
      if (f.name == std::string(1, "xyz"[a])) {
        if (f.datatype != pcl::PCLPointField::FLOAT32 && f.datatype != pcl::PCLPointField::FLOAT64)
          throw Error(path + ": field '" + f.name + "' has TYPE/SIZE " + typeName(f.datatype) +
                      "; x, y and z must be floating point (TYPE F, SIZE 4 or 8)");
        offset[a] = f.offset;
        wide[a] = f.datatype == pcl::PCLPointField::FLOAT64;
        // The bytes the field spans (up to the next field or the point's end) must hold its
        // type: a header whose SIZE disagrees with its TYPE (or has no TYPE) lays out less.
        std::uint32_t end = blob.point_step;
        for (const auto& other : blob.fields)
          if (other.offset > f.offset) end = std::min(end, other.offset);
        if (f.offset + (wide[a] ? 8u : 4u) > end)
          throw Error(path + ": field '" + f.name + "' spans " + std::to_string(end - f.offset) +
                      " byte(s) of each point, too few for its TYPE " + typeName(f.datatype) +
                      "; check that its SIZE and TYPE agree (F 4 or F 8)");
      }
  report->points_in_file = n;
  std::vector<Vec3> pts(n);
  std::size_t finite = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* point = blob.data.data() + i * blob.point_step;
    Vec3 p;
    for (int a = 0; a < 3; ++a) {
      if (wide[a]) {
        double v;
        std::memcpy(&v, point + offset[a], sizeof v);
        p[a] = v;
      } else {
        float v;
        std::memcpy(&v, point + offset[a], sizeof v);
        p[a] = v;
      }
    }
    pts[i] = p.allFinite() ? p : Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    finite += pts[i].allFinite() ? 1 : 0;
  }
  if (finite == 0)
    throw Error(path + ": the cloud holds no finite point (all NaN or inf); nothing to perceive");

  if (blob.height > 1) {
    Eigen::Matrix3d r;
    CameraIntrinsics k;
    if (recoverCamera(pts, static_cast<int>(blob.width), static_cast<int>(blob.height),
                      sensor_origin_world, &r, &k)) {
      DepthFrame frame;
      frame.intrinsics = k;
      frame.world_T_camera = Pose::Identity();
      frame.world_T_camera.linear() = r.transpose();
      frame.world_T_camera.translation() = sensor_origin_world;
      frame.points_camera.resize(pts.size());
      report->organised = true;
      report->non_finite = n - finite;
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const Vec3 c = r * (pts[i] - sensor_origin_world);
        const bool ok = pts[i].allFinite() && c.z() > 0;
        frame.points_camera[i] = ok ? Vec3f(c.cast<float>()) : Vec3f(Vec3f::Constant(kNaN));
        report->used += ok;
        report->behind_sensor += pts[i].allFinite() && !ok;
      }
      return frame;
    }
  }
  return projectIntoVirtualCamera(pts, sensor_origin_world, path, report);
}

void saveDepthFramePcd(const DepthFrame& frame, const std::string& path) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  if (frame.organised()) {
    cloud.width = frame.intrinsics.width_px;
    cloud.height = frame.intrinsics.height_px;
  } else {
    cloud.width = static_cast<std::uint32_t>(frame.points_camera.size());
    cloud.height = 1;
  }
  cloud.is_dense = false;
  cloud.points.resize(frame.points_camera.size());
  for (std::size_t i = 0; i < frame.points_camera.size(); ++i) {
    const Vec3f& p = frame.points_camera[i];
    if (p.allFinite()) {
      const Vec3 w = frame.world_T_camera * p.cast<double>();
      cloud.points[i] = pcl::PointXYZ(static_cast<float>(w.x()), static_cast<float>(w.y()),
                                      static_cast<float>(w.z()));
    } else {
      cloud.points[i] = pcl::PointXYZ(kNaN, kNaN, kNaN);
    }
  }
  const Vec3 t = frame.world_T_camera.translation();
  cloud.sensor_origin_ = Eigen::Vector4f(static_cast<float>(t.x()), static_cast<float>(t.y()),
                                         static_cast<float>(t.z()), 0.0f);
  cloud.sensor_orientation_ = Eigen::Quaternionf(frame.world_T_camera.linear().cast<float>());
  if (cloud.points.empty()) throw Error(path + ": the frame has no pixels; nothing to write");
  if (pcl::io::savePCDFileBinary(path, cloud) != 0)
    throw Error(path +
                ": cannot write the PCD file; check that the directory exists and is writable");
}

}  // namespace pretouch
