#pragma once

#include <cmath>

#include "pretouch/plugin/ground_truth.hpp"

namespace pretouch::test {

/// A minimal ground truth for tests (the contract harness, the seashell's, SyntheticScene's
/// frames): a horizontal table top at `table_z_m` and one axis-aligned box object standing on it.
/// Exact ray casts, no meshes.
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
    double t;
    Vec3 normal;
    if (rayEntersAlignedBox(o, d, object_, &t, &normal) && t < t_best) {
      t_best = t;
      best.hit = true;
      best.distance_m = t;
      best.point_m = o + t * d;
      best.normal = normal;
      best.material = material_;
      best.object_id = 0;
    }
    if (std::abs(d.z()) > 1e-12) {
      const double t_table = (table_z_ - o.z()) / d.z();
      if (t_table > 0 && t_table < t_best) {
        best = RayHit{};
        best.hit = true;
        best.distance_m = t_table;
        best.point_m = o + t_table * d;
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
    return boxOverlapsAlignedBox(world_T_box, box, object_);
  }

 private:
  double table_z_;
  Box object_;
  Material material_;
};

}  // namespace pretouch::test
