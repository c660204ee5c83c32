#pragma once

// Synthetic depth frames for the tabletop and prior tests and the priors benchmark: a pinhole
// camera ray-cast against tables and boxes (BoxWorld, beside this file), Kinect-like axial noise,
// transparent surfaces returning nothing; and a reference inverse model with OctoMap's semantics.

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "box_world.hpp"
#include "pretouch/core/depth_frame.hpp"
#include "pretouch/map/occupancy_map.hpp"
#include "pretouch/plugin/depth_sensor.hpp"

namespace pretouch::test {

/// A table top at `table_z_m` and boxes on it, each opaque or transparent.
struct SyntheticScene {
  double table_z_m = 0.75;
  std::vector<std::unique_ptr<BoxWorld>> worlds;
  std::vector<Box> boxes;
  std::vector<bool> transparent;

  explicit SyntheticScene(double table_z = 0.75) : table_z_m(table_z) {}
  void add(const Box& b, bool is_transparent) {
    worlds.push_back(std::make_unique<BoxWorld>(table_z_m, b, is_transparent));
    boxes.push_back(b);
    transparent.push_back(is_transparent);
  }
  /// Nearest surface over all boxes and the table (every BoxWorld holds the same table).
  RayHit cast(const Vec3& o, const Vec3& d, double max_range_m) const {
    RayHit best;
    if (worlds.empty()) {
      const BoxWorld table_only(table_z_m,
                                Box{Vec3(1e3, 1e3, 1e3), Vec3(1e3 + 1e-3, 1e3 + 1e-3, 1e3 + 1e-3)});
      return table_only.castRay(o, d, max_range_m);
    }
    for (const auto& w : worlds) {
      const RayHit h = w->castRay(o, d, max_range_m);
      if (h.hit && (!best.hit || h.distance_m < best.distance_m)) best = h;
    }
    return best;
  }
};

/// A camera at `eye` looking at `target`, image x to the right, y down (optical frame).
inline Pose lookAt(const Vec3& eye, const Vec3& target) {
  const Vec3 f = (target - eye).normalized();
  Vec3 right = f.cross(Vec3::UnitZ());
  if (right.norm() < 1e-9) right = Vec3::UnitY();
  Pose p = Pose::Identity();
  p.linear() = frameFromZ(f, right);
  p.translation() = eye;
  return p;
}

/// Kinect v1 intrinsics scaled to `width_px` (640 gives the real camera).
inline CameraIntrinsics kinectIntrinsics(int width_px = 640) {
  CameraIntrinsics k;
  const double s = width_px / 640.0;
  k.width_px = width_px;
  k.height_px = static_cast<int>(std::lround(480 * s));
  k.fx_px = k.fy_px = 525.0 * s;
  k.cx_px = 0.5 * (k.width_px - 1);
  k.cy_px = 0.5 * (k.height_px - 1);
  return k;
}

/// Ray-casts one frame. `noise` scales the axial noise of Nguyen et al. (sigma_z = 0.0012 +
/// 0.0019 (z - 0.4)^2 m); 0 gives exact depth. Transparent surfaces give no return.
inline DepthFrame renderFrame(const SyntheticScene& scene, const Pose& world_T_camera,
                              const CameraIntrinsics& k, double noise = 1.0,
                              std::uint64_t seed = 1) {
  DepthFrame f;
  f.intrinsics = k;
  f.world_T_camera = world_T_camera;
  f.points_camera.assign(static_cast<std::size_t>(k.width_px) * k.height_px,
                         Vec3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Vec3 o = world_T_camera.translation();
  for (int v = 0; v < k.height_px; ++v)
    for (int u = 0; u < k.width_px; ++u) {
      const Vec3 dc = Vec3((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0);
      const Vec3 dw = (world_T_camera.linear() * dc).normalized();
      const RayHit h = scene.cast(o, dw, k.max_range_m);
      const double n = gauss(rng);
      if (!h.hit || h.material.transparent) continue;
      const Vec3 pc = world_T_camera.inverse() * h.point_m;
      if (pc.norm() < k.min_range_m || pc.z() <= 0) continue;
      const double z = pc.z() + noise * n * (0.0012 + 0.0019 * std::pow(pc.z() - 0.4, 2));
      f.points_camera[static_cast<std::size_t>(v) * k.width_px + u] = (dc * z).cast<float>();
    }
  return f;
}

/// The inverse model with OctoMap's insertPointCloud semantics (each cell once, occupied wins,
/// NaN ignored, rays beyond `max_range_m` truncated and their end not occupied), restricted to
/// `workspace` so tests stay fast. Stands in for the Kinect plugin in the priors' own tests.
inline ScanStats referenceIntegrate(const DepthFrame& frame, const Box& workspace,
                                    OccupancyMap& map, double max_range_m = 2.0) {
  ScanStats s;
  s.points_in = frame.points_camera.size();
  const auto tree = map.tree();
  CellKeySet free, occupied;
  const Vec3 o = frame.origin_world();
  octomap::KeyRay ray;
  for (const auto& pc : frame.points_camera) {
    if (!pc.allFinite()) continue;
    const Vec3 p = frame.world_T_camera * pc.cast<double>();
    Vec3 d = p - o;
    const double len = d.norm();
    if (len < 1e-9) continue;
    d /= len;
    const bool hit = len <= max_range_m;
    const double end = std::min(len, max_range_m);
    // Clip [0, end] to the workspace.
    double t0 = 0.0, t1 = end;
    for (int a = 0; a < 3 && t0 <= t1; ++a) {
      if (std::abs(d[a]) < 1e-12) {
        if (o[a] < workspace.min_m[a] || o[a] > workspace.max_m[a]) t0 = t1 + 1;
        continue;
      }
      double ta = (workspace.min_m[a] - o[a]) / d[a], tb = (workspace.max_m[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    }
    if (t0 <= t1) {
      const Vec3 a = o + t0 * d, b = o + t1 * d;
      if (tree->computeRayKeys(octomap::point3d(a.x(), a.y(), a.z()),
                               octomap::point3d(b.x(), b.y(), b.z()), ray))
        free.insert(ray.begin(), ray.end());
    }
    CellKey k;
    if (hit && workspace.contains(p) && map.keyOf(p, &k)) {
      occupied.insert(k);
      ++s.points_used;
    }
  }
  s.free_cells = free.size();
  s.occupied_cells = occupied.size();
  s.cells_updated = map.applyScan(free, occupied);
  return s;
}

}  // namespace pretouch::test

namespace pretouch::test {

/// The view the priors' tests share: a camera 1.35 m up at x = 0.3 looking down at a table
/// (z = 0.75) around x = 0.8, and the workspace the reference model integrates.
inline Pose tabletopCamera() {
  return lookAt(Vec3(0.3, 0.0, 1.35), Vec3(0.8, 0.0, 0.78));
}
inline Box tabletopWorkspace() {
  return Box{Vec3(0.65, -0.12, 0.72), Vec3(1.05, 0.12, 0.98)};
}

/// Every cell centre (at `res`) inside `b`.
inline std::vector<Vec3> cellCentresInside(const Box& b, double res) {
  std::vector<Vec3> out;
  auto first = [&](double lo) { return (std::floor(lo / res) + 0.5) * res; };
  for (double x = first(b.min_m.x()); x < b.max_m.x(); x += res)
    for (double y = first(b.min_m.y()); y < b.max_m.y(); y += res)
      for (double z = first(b.min_m.z()); z < b.max_m.z(); z += res)
        if (b.contains(Vec3(x, y, z))) out.emplace_back(x, y, z);
  return out;
}

inline double fractionAbove(const OccupancyMap& map, const std::vector<Vec3>& cells,
                            double p = 0.5) {
  if (cells.empty()) return 0.0;
  std::size_t n = 0;
  for (const auto& c : cells) n += map.probability(c) > p ? 1 : 0;
  return static_cast<double>(n) / cells.size();
}

/// Cells of `after` with p > 0.5 whose key is not among `before`'s: what a prior added.
inline std::vector<ProbabilisticPoint> addedCells(const OccupancyMap& map,
                                                  const ProbabilisticCloud& before,
                                                  const ProbabilisticCloud& after) {
  CellKeySet old;
  CellKey k;
  for (const auto& p : before.points)
    if (map.keyOf(p.position_m, &k)) old.insert(k);
  std::vector<ProbabilisticPoint> out;
  for (const auto& p : after.points)
    if (p.p > 0.5 && map.keyOf(p.position_m, &k) && !old.count(k)) out.push_back(p);
  return out;
}

}  // namespace pretouch::test
