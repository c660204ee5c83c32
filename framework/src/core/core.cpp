#include <cmath>
#include <cstdio>
#include <limits>

#include "pretouch/core/cloud.hpp"
#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/core/gripper.hpp"
#include "pretouch/core/pose.hpp"

namespace pretouch {

Error::~Error() = default;

PluginError::PluginError(std::string plugin, const std::string& message)
    : Error("plugin '" + plugin + "': " + message), plugin_(std::move(plugin)) {}
PluginError::~PluginError() = default;

Pose makePose(const Vec3& position_m, double roll_rad, double pitch_rad, double yaw_rad) {
  Pose p = Pose::Identity();
  p.linear() =
      (Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Vec3::UnitY()) *
       Eigen::AngleAxisd(roll_rad, Vec3::UnitX()))
          .toRotationMatrix();
  p.translation() = position_m;
  return p;
}

Eigen::Matrix3d frameFromZ(const Vec3& z_axis, const Vec3& x_hint) {
  const Vec3 z = z_axis.normalized();
  Vec3 x = x_hint - x_hint.dot(z) * z;
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r;
}

Eigen::Matrix3d frameFromXY(const Vec3& x_axis, const Vec3& y_hint) {
  const Vec3 x = x_axis.normalized();
  Vec3 y = y_hint - y_hint.dot(x) * x;
  if (y.norm() < 1e-9) y = x.unitOrthogonal();
  y.normalize();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = x.cross(y);
  return r;
}

std::string describe(const Pose& pose) {
  const Vec3 t = pose.translation() * 1000.0;
  const Vec3 rpy = pose.linear().eulerAngles(2, 1, 0) * (180.0 / M_PI);
  char buf[160];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f) mm | yaw %.1f pitch %.1f roll %.1f deg", t.x(),
                t.y(), t.z(), rpy[0], rpy[1], rpy[2]);
  return buf;
}

std::size_t DepthFrame::validCount() const {
  std::size_t n = 0;
  for (const auto& p : points_camera) n += p.allFinite() ? 1 : 0;
  return n;
}

std::vector<Vec3> DepthFrame::validPointsWorld() const {
  std::vector<Vec3> out;
  out.reserve(points_camera.size());
  for (const auto& p : points_camera)
    if (p.allFinite()) out.push_back(world_T_camera * p.cast<double>());
  return out;
}

double ProbabilisticCloud::mass() const {
  double m = 0;
  for (const auto& p : points) m += p.p;
  return m;
}

double sweepClearance(const ProbabilisticCloud& cloud, const Pose& world_T_frame, const Box& part,
                      const Vec3& dir_world, double min_p) {
  const Pose frame_T_world = world_T_frame.inverse();
  const Vec3 d = world_T_frame.linear().transpose() * dir_world;
  const Vec3 half = Vec3::Constant(0.5 * cloud.resolution_m);
  const Vec3 lo_box = part.min_m - half, hi_box = part.max_m + half;  // part grown by the cell
  double best = std::numeric_limits<double>::infinity();
  for (const auto& pt : cloud.points) {
    if (pt.p < min_p) continue;
    // The cell's centre sits at q - t d in the moving frame: in the grown part for t in [lo, hi].
    const Vec3 q = frame_T_world * pt.position_m;
    double lo = 0.0, hi = best;
    for (int i = 0; i < 3 && lo <= hi; ++i) {
      if (std::abs(d[i]) < 1e-12) {
        if (q[i] < lo_box[i] || q[i] > hi_box[i]) hi = -1.0;
        continue;
      }
      const double a = (q[i] - hi_box[i]) / d[i], b = (q[i] - lo_box[i]) / d[i];
      lo = std::max(lo, std::min(a, b));
      hi = std::min(hi, std::max(a, b));
    }
    if (lo <= hi) best = lo;
  }
  return best;
}

}  // namespace pretouch
