#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "pretouch/plugin/ground_truth.hpp"

namespace pretouch::test {

/// A minimal ground truth for contract tests: a horizontal table top at `table_z_m` and one
/// axis-aligned box object standing on it. Exact ray casts, no meshes.
class BoxWorld final : public GroundTruth {
 public:
  BoxWorld(double table_z_m, const Box& object, bool transparent = false)
      : table_z_(table_z_m), object_(object) {
    material_.name = transparent ? "glass" : "plastic";
    material_.transparent = transparent;
  }

  RayHit castRay(const Vec3& o, const Vec3& d, double max_range_m) const override {
    RayHit best;
    double t_best = max_range_m;
    // Slab test against the box.
    double t0 = 0.0, t1 = max_range_m;
    int axis = -1;
    double sign = 1.0;
    bool ok = true;
    for (int i = 0; i < 3 && ok; ++i) {
      if (std::abs(d[i]) < 1e-12) {
        ok = o[i] >= object_.min_m[i] && o[i] <= object_.max_m[i];
        continue;
      }
      double ta = (object_.min_m[i] - o[i]) / d[i], tb = (object_.max_m[i] - o[i]) / d[i];
      double s = -1.0;
      if (ta > tb) std::swap(ta, tb), s = 1.0;
      if (ta > t0) t0 = ta, axis = i, sign = s;
      t1 = std::min(t1, tb);
      ok = t0 <= t1;
    }
    if (ok && axis >= 0 && t0 < t_best) {
      t_best = t0;
      best.hit = true;
      best.distance_m = t0;
      best.point_m = o + t0 * d;
      best.normal = Vec3::Zero();
      best.normal[axis] = sign;
      best.material = material_;
      best.object_id = 0;
    }
    if (std::abs(d.z()) > 1e-12) {
      const double t = (table_z_ - o.z()) / d.z();
      if (t > 0 && t < t_best) {
        best = RayHit{};
        best.hit = true;
        best.distance_m = t;
        best.point_m = o + t * d;
        best.normal = Vec3::UnitZ() * (d.z() < 0 ? 1.0 : -1.0);
        best.object_id = -1;
      }
    }
    return best;
  }

  RayHit nearestInCone(const Vec3& o, const Vec3& d, double, double max_range_m) const override {
    return castRay(o, d, max_range_m);
  }

  double distanceToObjects(const Vec3& p) const override {
    const Vec3 q = p.cwiseMax(object_.min_m).cwiseMin(object_.max_m);
    return (p - q).norm();
  }

  bool boxHitsObjects(const Pose& world_T_box, const Box& box) const override {
    // Separating axis test between two boxes (object axis-aligned in world).
    const Eigen::Matrix3d r = world_T_box.linear();
    const Vec3 a_c = world_T_box * box.centre(), a_h = 0.5 * box.size();
    const Vec3 b_c = object_.centre(), b_h = 0.5 * object_.size();
    const Vec3 t = b_c - a_c;
    auto separated = [&](const Vec3& axis) {
      if (axis.squaredNorm() < 1e-12) return false;
      const double ra = std::abs(a_h.x() * r.col(0).dot(axis)) +
                        std::abs(a_h.y() * r.col(1).dot(axis)) +
                        std::abs(a_h.z() * r.col(2).dot(axis));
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

 private:
  double table_z_;
  Box object_;
  Material material_;
};

}  // namespace pretouch::test
