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
    if (slab(o, d, table, &t, &n)) take(t, n, table_material, -1);
    if (floor && d.z() < 0) take(-o.z() / d.z(), Vec3::UnitZ(), table_material, -1);
    int id = 0;
    for (const auto& c : cylinders) {
      if (cylinder(o, d, c, &t, &n)) take(t, n, c.material, id);
      ++id;
    }
    for (const auto& s : boxes) {
      if (slab(o, d, s.box, &t, &n)) take(t, n, s.material, id);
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
      if (overlaps(world_T_box, box,
                   Box{c.base_centre_m - r, c.base_centre_m + r + Vec3(0, 0, c.height_m)}))
        return true;
    }
    for (const auto& s : boxes)
      if (overlaps(world_T_box, box, s.box)) return true;
    return false;
  }

 private:
  static bool slab(const Vec3& o, const Vec3& d, const Box& b, double* t_out, Vec3* n_out) {
    double t0 = -std::numeric_limits<double>::infinity(),
           t1 = std::numeric_limits<double>::infinity();
    int axis = -1;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(d[i]) < 1e-15) {
        if (o[i] < b.min_m[i] || o[i] > b.max_m[i]) return false;
        continue;
      }
      double ta = (b.min_m[i] - o[i]) / d[i], tb = (b.max_m[i] - o[i]) / d[i];
      if (ta > tb) std::swap(ta, tb);
      if (ta > t0) t0 = ta, axis = i;
      t1 = std::min(t1, tb);
    }
    if (axis < 0 || t0 > t1 || t0 <= 0) return false;  // missed, or the origin is inside
    *t_out = t0;
    *n_out = Vec3::Unit(axis);
    return true;
  }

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

  // Separating-axis test of an oriented box against an axis-aligned one.
  static bool overlaps(const Pose& world_T_box, const Box& box, const Box& aabb) {
    const Eigen::Matrix3d r = world_T_box.linear();
    const Vec3 a_c = world_T_box * box.centre(), a_h = 0.5 * box.size();
    const Vec3 b_c = aabb.centre(), b_h = 0.5 * aabb.size();
    const Vec3 t = b_c - a_c;
    auto separated = [&](const Vec3& axis) {
      if (axis.squaredNorm() < 1e-12) return false;
      double ra = 0;
      for (int i = 0; i < 3; ++i) ra += std::abs(a_h[i] * r.col(i).dot(axis));
      const double rb = std::abs(b_h.x() * axis.x()) + std::abs(b_h.y() * axis.y()) +
                        std::abs(b_h.z() * axis.z());
      return std::abs(t.dot(axis)) > ra + rb;
    };
    for (int i = 0; i < 3; ++i) {
      if (separated(r.col(i)) || separated(Vec3::Unit(i))) return false;
      for (int j = 0; j < 3; ++j)
        if (separated(r.col(i).cross(Vec3::Unit(j)))) return false;
    }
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
