#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "pretouch/plugin/ground_truth.hpp"

namespace pretouch::kinect {

/// A small analytic tabletop (world frame, z up) for the depth model's tests and benchmark: a
/// floor at z = 0, a table top slab, and upright cylinders and axis-aligned boxes standing on it,
/// each with its own material. Exact ray casts; immutable, so const calls are thread-safe.
class TabletopWorld final : public GroundTruth {
 public:
  struct Cylinder {
    Vec3 base_centre_m;  ///< Centre of the bottom cap.
    double radius_m = 0.05;
    double height_m = 0.2;
    Material material;
  };
  struct Solid {
    Box box;
    Material material;
  };

  Box table{Vec3(0.45, -0.6, 0.72), Vec3(1.25, 0.6, 0.75)};  ///< The top is at table.max_m.z().
  bool floor = true;
  std::vector<Cylinder> cylinders;
  std::vector<Solid> boxes;

  RayHit castRay(const Vec3& o, const Vec3& d, double max_range_m) const override {
    RayHit best;
    double t_best = max_range_m;
    auto take = [&](double t, const Vec3& normal, const Material& m, int id) {
      if (!(t > 1e-9 && t < t_best)) return;
      t_best = t;
      best.hit = true;
      best.distance_m = t;
      best.point_m = o + t * d;
      best.normal = normal.dot(d) > 0 ? -normal : normal;
      best.material = m;
      best.object_id = id;
    };
    Vec3 n;
    double t;
    const Material table_material{"table", false, false, 3.0};
    if (rayEntersAlignedBox(o, d, table, &t, &n)) take(t, n, table_material, -1);
    if (floor && d.z() < 0) take(-o.z() / d.z(), Vec3::UnitZ(), table_material, -1);
    int id = 0;
    for (const auto& c : cylinders) {
      if (cylinder(o, d, c, &t, &n)) take(t, n, c.material, id);
      ++id;
    }
    for (const auto& s : boxes) {
      if (rayEntersAlignedBox(o, d, s.box, &t, &n)) take(t, n, s.material, id);
      ++id;
    }
    return best;
  }

  RayHit nearestInCone(const Vec3& o, const Vec3& d, double, double max_range_m) const override {
    return castRay(o, d, max_range_m);
  }

  double distanceToObjects(const Vec3& p) const override {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& c : cylinders) {
      const double radial =
          std::hypot(p.x() - c.base_centre_m.x(), p.y() - c.base_centre_m.y()) - c.radius_m;
      const double axial =
          std::max(c.base_centre_m.z() - p.z(), p.z() - c.base_centre_m.z() - c.height_m);
      const double dr = std::max(radial, 0.0), da = std::max(axial, 0.0);
      best = std::min(best, (dr > 0 || da > 0) ? std::hypot(dr, da) : std::max(radial, axial));
    }
    for (const auto& s : boxes) {
      const Vec3 q = p.cwiseMax(s.box.min_m).cwiseMin(s.box.max_m);
      best = std::min(best, (p - q).norm());
    }
    return best;
  }

  /// Against the objects' axis-aligned bounds (cylinders by their bounding boxes).
  bool boxHitsObjects(const Pose& world_T_box, const Box& box) const override {
    for (const auto& c : cylinders) {
      const Vec3 r(c.radius_m, c.radius_m, 0);
      if (boxOverlapsAlignedBox(
              world_T_box, box,
              Box{c.base_centre_m - r, c.base_centre_m + r + Vec3(0, 0, c.height_m)}))
        return true;
    }
    for (const auto& s : boxes)
      if (boxOverlapsAlignedBox(world_T_box, box, s.box)) return true;
    return false;
  }

 private:
  static bool cylinder(const Vec3& o, const Vec3& d, const Cylinder& c, double* t_out,
                       Vec3* n_out) {
    const double z0 = c.base_centre_m.z(), z1 = z0 + c.height_m;
    double best = std::numeric_limits<double>::infinity();
    const double ox = o.x() - c.base_centre_m.x(), oy = o.y() - c.base_centre_m.y();
    const double a = d.x() * d.x() + d.y() * d.y();
    if (a > 1e-15) {
      const double b = 2 * (ox * d.x() + oy * d.y()),
                   cc = ox * ox + oy * oy - c.radius_m * c.radius_m;
      const double disc = b * b - 4 * a * cc;
      if (disc >= 0) {
        const double t = (-b - std::sqrt(disc)) / (2 * a);
        const double z = o.z() + t * d.z();
        if (t > 0 && z >= z0 && z <= z1) {
          best = t;
          *n_out = Vec3(ox + t * d.x(), oy + t * d.y(), 0).normalized();
        }
      }
    }
    if (std::abs(d.z()) > 1e-15) {
      for (double zc : {z0, z1}) {
        const double t = (zc - o.z()) / d.z();
        if (t > 0 && t < best && std::hypot(ox + t * d.x(), oy + t * d.y()) <= c.radius_m) {
          best = t;
          *n_out = Vec3::UnitZ();
        }
      }
    }
    if (!std::isfinite(best)) return false;
    *t_out = best;
    return true;
  }
};

/// The benchmark's scene: a table top that fills the whole view (every pixel returns, as in a
/// close tabletop shot) with one opaque cylinder (r = 5 cm, 20 cm tall) at (0.8, 0, table top),
/// seen from a head camera at (0, 0, 1.45) about 1 m away.
inline TabletopWorld benchTabletop() {
  TabletopWorld w;
  w.table = Box{Vec3(0.3, -2.5, 0.72), Vec3(3.6, 2.5, 0.75)};
  TabletopWorld::Cylinder c;
  c.base_centre_m = Vec3(0.8, 0.0, w.table.max_m.z());
  c.radius_m = 0.05;
  c.height_m = 0.2;
  c.material.name = "plastic";
  w.cylinders.push_back(c);
  return w;
}
inline Pose benchCameraPose() {
  const Vec3 eye(0.0, 0.0, 1.45), target(0.8, 0.0, 0.85);
  Pose p = Pose::Identity();
  p.linear() = frameFromZ(target - eye, Vec3(0, -1, 0));
  p.translation() = eye;
  return p;
}
/// 0.6 x 0.6 x 0.3 m around the object, including the table top under it.
inline Box benchWorkspace() {
  return Box{Vec3(0.5, -0.3, 0.73), Vec3(1.1, 0.3, 1.03)};
}

}  // namespace pretouch::kinect
