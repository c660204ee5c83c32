// Camera-frame recordings on top of the world-frame PCD reader.
#include "pretouch/perception/recorded_frame.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <Eigen/Dense>
#include <vector>

#include "pretouch/core/error.hpp"
#include "pretouch/perception/tabletop.hpp"

namespace pretouch {
namespace {

constexpr const char* kPoseForms =
    "expected x,y,z,qx,qy,qz,qw (metres and a unit quaternion, e.g. "
    "0.1,0,1.4,-0.65,0.65,-0.27,0.27)"
    " or a file holding a 4x4 world_T_camera matrix (16 numbers, row-major)";

/// Every number in `text`, commas and whitespace separating them, '#' to the end of a line a
/// comment. False when something that is not a number stands between them.
bool readNumbers(const std::string& text, std::vector<double>* out) {
  std::string clean;
  bool comment = false;
  for (char c : text) {
    if (c == '#') comment = true;
    if (c == '\n') comment = false;
    clean += comment || c == ',' ? ' ' : c;
  }
  std::istringstream in(clean);
  std::string word;
  while (in >> word) {
    char* end = nullptr;
    const double v = std::strtod(word.c_str(), &end);
    if (end == word.c_str() || *end != '\0' || !std::isfinite(v)) return false;
    out->push_back(v);
  }
  return true;
}

Pose poseFromMatrix(const std::vector<double>& m, const std::string& source) {
  Eigen::Matrix4d t;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) t(r, c) = m[static_cast<std::size_t>(4 * r + c)];
  if ((t.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    throw Error(source + ": the last row of the 4x4 camera pose must be 0 0 0 1");
  const Eigen::Matrix3d r = t.topLeftCorner<3, 3>();
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-4 || r.determinant() < 0)
    throw Error(source +
                ": the 4x4 camera pose's upper-left 3x3 is not a rotation (R^T R differs "
                "from I by " +
                std::to_string(off) + ", det " + std::to_string(r.determinant()) + ")");
  Pose p = Pose::Identity();
  // Re-orthonormalised so that a matrix printed with 6 digits composes without drift.
  p.linear() = Eigen::Quaterniond(r).normalized().toRotationMatrix();
  p.translation() = t.topRightCorner<3, 1>();
  return p;
}

std::string range(const char* axis, double lo, double hi) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s [%.3f, %.3f]", axis, lo, hi);
  return buf;
}

std::string boxText(const Vec3& lo, const Vec3& hi) {
  return range("x", lo.x(), hi.x()) + " " + range("y", lo.y(), hi.y()) + " " +
         range("z", lo.z(), hi.z()) + " m";
}

}  // namespace

Pose parseCameraPose(const std::string& text) {
  std::error_code ec;
  const bool is_file = !text.empty() && std::filesystem::is_regular_file(text, ec);
  std::string body = text;
  const std::string source = is_file ? text : "--camera-pose '" + text + "'";
  if (is_file) {
    std::ifstream in(text);
    std::stringstream all;
    all << in.rdbuf();
    if (!in && !in.eof()) throw Error(text + ": cannot read the camera pose file");
    body = all.str();
  }
  std::vector<double> v;
  if (!readNumbers(body, &v)) throw Error(source + ": not a list of numbers; " + kPoseForms);
  if (is_file && v.size() == 16) return poseFromMatrix(v, source);
  if (v.size() != 7)
    throw Error(source + ": " + std::to_string(v.size()) + " numbers; " + kPoseForms);
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // Eigen's constructor takes w first.
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > 1e-3)
    throw Error(source + ": the quaternion's length is " + std::to_string(norm) +
                ", not 1 (order qx,qy,qz,qw)");
  Pose p = Pose::Identity();
  p.linear() = q.normalized().toRotationMatrix();
  p.translation() = Vec3(v[0], v[1], v[2]);
  return p;
}

DepthFrame loadCameraFramePcd(const std::string& path, const Pose& world_T_camera) {
  if (!world_T_camera.matrix().allFinite()) throw Error(path + ": the camera pose is not finite");
  // In the file's own frame the camera stands at the origin; the reader fits its orientation
  // there (identity for a driver's optical-frame cloud), and the given pose maps that frame to
  // the world.
  DepthFrame frame = loadDepthFramePcd(path, Vec3::Zero());
  frame.world_T_camera = world_T_camera * frame.world_T_camera;
  return frame;
}

DepthFrame depthFrameFromOrganised(std::vector<Vec3f> points, int width, int height,
                                   const Pose& world_T_camera, double stamp_s) {
  if (width <= 0 || height <= 1 || points.size() != std::size_t(width) * std::size_t(height))
    throw Error("the cloud is not organised (height " + std::to_string(height) +
                "); the depth model needs the camera's pixel grid");
  // Least squares per image axis: [x/z 1] [f c]^T = u.
  Eigen::Matrix2d au = Eigen::Matrix2d::Zero(), av = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
  std::size_t n = 0;
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const Vec3f& p = points[std::size_t(v) * width + u];
      if (!p.allFinite() || !(p.z() > 0)) continue;
      const Eigen::Vector2d ru(p.x() / p.z(), 1.0), rv(p.y() / p.z(), 1.0);
      au += ru * ru.transpose(), bu += ru * u;
      av += rv * rv.transpose(), bv += rv * v;
      ++n;
    }
  if (n < 100)
    throw Error("the cloud holds " + std::to_string(n) +
                " returns, too few to fit the camera's intrinsics");
  const Eigen::Vector2d ku = au.ldlt().solve(bu), kv = av.ldlt().solve(bv);
  DepthFrame f;
  f.intrinsics.width_px = width;
  f.intrinsics.height_px = height;
  f.intrinsics.fx_px = ku(0), f.intrinsics.cx_px = ku(1);
  f.intrinsics.fy_px = kv(0), f.intrinsics.cy_px = kv(1);
  f.world_T_camera = world_T_camera;
  f.stamp_s = stamp_s;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (auto& p : points)
    if (!p.allFinite() || !(p.z() > 0)) p = Vec3f::Constant(nan);
  f.points_camera = std::move(points);
  return f;
}

std::string describeFrameAgainstWorkspace(const DepthFrame& frame, const Box& workspace,
                                          std::size_t* inside) {
  const double inf = std::numeric_limits<double>::infinity();
  Vec3 lo = Vec3::Constant(inf), hi = Vec3::Constant(-inf);
  std::size_t n = 0, in = 0;
  const bool crop = !(workspace.min_m == workspace.max_m);
  for (const auto& p : frame.points_camera) {
    if (!p.allFinite()) continue;
    const Vec3 w = frame.world_T_camera * p.cast<double>();
    lo = lo.cwiseMin(w);
    hi = hi.cwiseMax(w);
    ++n;
    in += !crop || workspace.contains(w) ? 1 : 0;
  }
  if (inside) *inside = in;
  std::string text =
      std::to_string(n) + " points with a return, " + std::to_string(in) + " inside the workspace";
  if (n > 0) text += "; they lie in " + boxText(lo, hi);
  text += crop ? "; the workspace is " + boxText(workspace.min_m, workspace.max_m)
               : "; no workspace box (no crop)";
  const Vec3 c = frame.origin_world();
  char buf[128];
  std::snprintf(buf, sizeof buf, "; the camera stands at (%.3f, %.3f, %.3f) m", c.x(), c.y(),
                c.z());
  return text + buf;
}

}  // namespace pretouch
