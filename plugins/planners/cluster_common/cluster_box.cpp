#include "cluster_box.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace pretouch::planning {
namespace {

struct Extent {
  double lo, hi, all_lo, all_hi;
};

// Per-dimension trim through a weighted histogram (O(n), no sort): a tail of `fraction` of the
// weight is dropped only when it is spread over more than `span` (a stray cluster of cells, not
// the object's own end).
Extent trimmedExtent(const std::vector<Vec3>& coords, int dim, const ProbabilisticCloud& cloud,
                     bool weighted, double total_w, const ClusterBoxOptions& o, double bin_m) {
  Extent e{0, 0, 0, 0};
  e.all_lo = std::numeric_limits<double>::infinity();
  e.all_hi = -e.all_lo;
  for (const Vec3& c : coords)
    e.all_lo = std::min(e.all_lo, c[dim]), e.all_hi = std::max(e.all_hi, c[dim]);
  e.lo = e.all_lo;
  e.hi = e.all_hi;
  const double range = e.all_hi - e.all_lo;
  if (range <= o.trim_span_m || o.trim_fraction <= 0.0) return e;
  const std::size_t nb =
      std::min<std::size_t>(8192, static_cast<std::size_t>(std::ceil(range / bin_m)) + 1);
  const double width = range / static_cast<double>(nb);
  std::vector<double> hist(nb, 0.0);
  for (std::size_t i = 0; i < coords.size(); ++i) {
    const auto b = std::min<std::size_t>(
        nb - 1, static_cast<std::size_t>((coords[i][dim] - e.all_lo) / width));
    hist[b] += weighted ? std::clamp(cloud.points[i].p, 0.0, 1.0) : 1.0;
  }
  const double tail = o.trim_fraction * total_w;
  double acc = 0.0;
  for (std::size_t b = 0; b < nb; ++b) {
    acc += hist[b];
    if (acc >= tail) {
      const double inner = e.all_lo + width * static_cast<double>(b);
      if (inner - e.all_lo > o.trim_span_m) e.lo = inner - o.trim_margin_m;
      break;
    }
  }
  acc = 0.0;
  for (std::size_t b = nb; b-- > 0;) {
    acc += hist[b];
    if (acc >= tail) {
      const double inner = e.all_lo + width * static_cast<double>(b + 1);
      if (e.all_hi - inner > o.trim_span_m) e.hi = inner + o.trim_margin_m;
      break;
    }
  }
  return e;
}

// The major side's direction of the smallest-area rectangle around the selected points' plane
// coordinates (1.5 degree steps; at most about 4000 points sampled evenly).
template <class Keep>
Eigen::Vector2d smallestRectangleAxis(const std::vector<Vec3>& abh, Keep keep) {
  const std::size_t stride = std::max<std::size_t>(1, abh.size() / 4000);
  Eigen::Vector2d major = Eigen::Vector2d::UnitX();
  double best_area = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 60; ++k) {
    const double th = k * M_PI / 120.0;
    const double c = std::cos(th), s = std::sin(th);
    double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
    for (std::size_t i = 0; i < abh.size(); i += stride) {
      if (!keep(i)) continue;
      const double u = c * abh[i].x() + s * abh[i].y(), v = -s * abh[i].x() + c * abh[i].y();
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    if (u1 < u0) return major;                                     // nothing selected
    const double area = (u1 - u0) * (v1 - v0) * (1.0 + 1e-9 * k);  // ties keep the first angle
    if (area < best_area) {
      best_area = area;
      major = (u1 - u0 >= v1 - v0) ? Eigen::Vector2d(c, s) : Eigen::Vector2d(-s, c);
    }
  }
  return major;
}

}  // namespace

ClusterBox computeClusterBox(const ProbabilisticCloud& cloud, const TablePlane& table,
                             const ClusterBoxOptions& o, std::vector<Vec3>* box_coords) {
  ClusterBox box;
  const std::size_t n = cloud.size();
  box.points = n;
  if (n < std::max<std::size_t>(o.min_points, 2)) {
    box.why_invalid = "the cloud has " + std::to_string(n) + " points; at least " +
                      std::to_string(std::max<std::size_t>(o.min_points, 2)) +
                      " are needed for a box";
    return box;
  }
  const double nn = table.normal.norm();
  const Vec3 normal = table.normal / nn;
  const double offset = table.offset_m / nn;
  const Eigen::Matrix3d basis = frameFromZ(normal, Vec3::UnitX());
  const Vec3 e1 = basis.col(0), e2 = basis.col(1);
  const Vec3 plane_point = -offset * normal;

  // Plane coordinates (a, b, height), later turned into box coordinates in place.
  std::vector<Vec3> local;
  std::vector<Vec3>& abh = box_coords ? *box_coords : local;
  abh.resize(n);
  auto weight = [&](std::size_t i) {
    return o.weighted ? std::clamp(cloud.points[i].p, 0.0, 1.0) : 1.0;
  };
  double sw = 0.0;
  Vec3 mean = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = cloud.points[i].position_m - plane_point;
    abh[i] = Vec3(e1.dot(d), e2.dot(d), normal.dot(d));
    const double w = weight(i);
    sw += w;
    mean += w * abh[i];
  }
  if (!(sw > 0.0)) {
    box.why_invalid = "the cloud's points have no weight (every p is 0)";
    return box;
  }
  mean /= sw;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = abh[i] - mean;
    cov += weight(i) * d * d.transpose();
  }
  cov /= sw;
  box.total_weight = sw;
  box.mass_centre_height_m = mean.z();

  // A flat or linear cloud has no thickness in some direction: no box to grasp around.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es3(cov);
  const double thinnest = std::sqrt(std::max(0.0, es3.eigenvalues()(0)));
  if (thinnest < o.min_thickness_m) {
    box.why_invalid = "the cloud is flat or linear (thinnest spread " +
                      std::to_string(thinnest * 1000.0) + " mm < min_thickness_m)";
    return box;
  }

  // 2-D principal axes in the table plane.
  Eigen::Matrix2d c2 = cov.topLeftCorner<2, 2>();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es2(c2);
  Eigen::Vector2d major = es2.eigenvectors().col(1);
  const double l_min = std::max(0.0, es2.eigenvalues()(0)),
               l_max = std::max(1e-300, es2.eigenvalues()(1));
  if (o.axes == ClusterBoxOptions::Axes::outline) {
    // The occlusion prior smears every surface along its camera ray, so the spread of all points
    // leans toward the view direction. The cells the sensor itself saw (the highest p) keep the
    // object's outline; their smallest enclosing rectangle gives the axes.
    std::vector<double> ps(n);
    for (std::size_t i = 0; i < n; ++i) ps[i] = cloud.points[i].p;
    const std::size_t q = static_cast<std::size_t>(
        std::floor((1.0 - o.outline_top_fraction) * static_cast<double>(n - 1)));
    std::nth_element(ps.begin(), ps.begin() + static_cast<std::ptrdiff_t>(q), ps.end());
    const double min_p = std::min(o.outline_min_p, ps[q]);
    const Eigen::Vector2d a =
        smallestRectangleAxis(abh, [&](std::size_t i) { return cloud.points[i].p >= min_p; });
    // The outline fixes the angle; the spread of all points says which side is the long one
    // (a half-seen object's outline may be short along its long side).
    const Eigen::Vector2d b(-a.y(), a.x());
    major = a.dot(c2 * a) >= b.dot(c2 * b) ? a : b;
  } else if (l_min / l_max > o.isotropy_ratio) {
    // Nearly round spread: the principal axes are arbitrary, so take the orientation of the
    // smallest-area enclosing rectangle instead.
    major = smallestRectangleAxis(abh, [](std::size_t) { return true; });
  }
  major.normalize();
  const Eigen::Vector2d minor(-major.y(), major.x());  // x cross y = table normal

  Pose world_T_box = Pose::Identity();
  world_T_box.linear().col(0) = major.x() * e1 + major.y() * e2;
  world_T_box.linear().col(1) = minor.x() * e1 + minor.y() * e2;
  world_T_box.linear().col(2) = normal;
  world_T_box.translation() = plane_point + mean.x() * e1 + mean.y() * e2;
  box.world_T_box = world_T_box;

  for (Vec3& c : abh) {
    const double da = c.x() - mean.x(), db = c.y() - mean.y();
    c = Vec3(major.x() * da + major.y() * db, minor.x() * da + minor.y() * db, c.z());
  }
  const double bin = std::max(1e-4, 0.25 * cloud.resolution_m);
  const Extent eu = trimmedExtent(abh, 0, cloud, o.weighted, sw, o, bin),
               ev = trimmedExtent(abh, 1, cloud, o.weighted, sw, o, bin),
               ez = trimmedExtent(abh, 2, cloud, o.weighted, sw, o, bin);
  box.min_m = Vec3(eu.lo, ev.lo, ez.lo);
  box.max_m = Vec3(eu.hi, ev.hi, ez.hi);
  box.all_min_m = Vec3(eu.all_lo, ev.all_lo, ez.all_lo);
  box.all_max_m = Vec3(eu.all_hi, ev.all_hi, ez.all_hi);
  box.valid = true;
  return box;
}

}  // namespace pretouch::planning
