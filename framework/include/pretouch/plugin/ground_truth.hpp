#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "pretouch/core/export.hpp"
#include "pretouch/core/gripper.hpp"

namespace pretouch {

/// Surface material as far as the sensors care.
struct Material {
  std::string name = "default";
  bool transparent = false;  ///< Depth cameras see through it (no return); sound reflects off it.
  bool conductive = false;   ///< Couples strongly to electric-field sensors.
  double relative_permittivity = 3.0;  ///< Dielectric constant (glass about 5-7, plastic 2-3).
};

struct RayHit {
  bool hit = false;
  double distance_m = 0.0;
  Vec3 point_m = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();  ///< Unit, facing the ray's origin.
  Material material;
  int object_id = -1;  ///< -1 for the table, else the scene object's index.
};

/// The true world, as only a simulator knows it. Sensor forward models read it to produce raw
/// readings; the grasp judge reads it to score outcomes. The planner never sees it.
/// Implementations are immutable during a query; all methods are const and thread-safe.
class PRETOUCH_API GroundTruth {
 public:
  virtual ~GroundTruth();
  /// First surface along the ray from `origin_m` in unit `direction`, within `max_range_m`.
  virtual RayHit castRay(const Vec3& origin_m, const Vec3& direction, double max_range_m) const = 0;
  /// Nearest surface point inside a cone around `direction` (half angle in radians).
  virtual RayHit nearestInCone(const Vec3& origin_m, const Vec3& direction, double half_angle_rad,
                               double max_range_m) const = 0;
  /// Distance from `point_m` to the nearest object surface (not the table); +inf if no object.
  virtual double distanceToObjects(const Vec3& point_m) const = 0;
  /// True if the box (given in the frame `world_T_box`) intersects any object (not the table).
  virtual bool boxHitsObjects(const Pose& world_T_box, const Box& box) const = 0;
};

/// For analytic worlds (the test worlds, the depth model's tabletop): where a ray from `o` along
/// `d` enters the axis-aligned box `b` (slab test), at `*t_m` > 0, with `*normal` the entered
/// face's outward normal. False when it misses, or starts inside or on the box.
inline bool rayEntersAlignedBox(const Vec3& o, const Vec3& d, const Box& b, double* t_m,
                                Vec3* normal) {
  double t0 = -std::numeric_limits<double>::infinity();
  double t1 = std::numeric_limits<double>::infinity();
  int axis = -1;
  double sign = 1.0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) {  // parallel to the slab: inside it or never in the box
      if (o[i] < b.min_m[i] || o[i] > b.max_m[i]) return false;
      continue;
    }
    double ta = (b.min_m[i] - o[i]) / d[i], tb = (b.max_m[i] - o[i]) / d[i];
    double s = -1.0;  // entering through the min face
    if (ta > tb) std::swap(ta, tb), s = 1.0;
    if (ta > t0) t0 = ta, axis = i, sign = s;
    t1 = std::min(t1, tb);
  }
  if (axis < 0 || t0 > t1 || t0 <= 0) return false;
  *t_m = t0;
  *normal = sign * Vec3::Unit(axis);
  return true;
}

/// Whether the box `box`, in the frame `world_T_box`, overlaps the axis-aligned (world frame)
/// box `aligned`: the separating-axis test over both boxes' face normals and the nine crosses of
/// their edges. Boxes that only touch overlap.
inline bool boxOverlapsAlignedBox(const Pose& world_T_box, const Box& box, const Box& aligned) {
  const Eigen::Matrix3d r = world_T_box.linear();
  const Vec3 a_c = world_T_box * box.centre(), a_h = 0.5 * box.size();
  const Vec3 b_c = aligned.centre(), b_h = 0.5 * aligned.size();
  const Vec3 t = b_c - a_c;
  auto separated = [&](const Vec3& axis) {
    if (axis.squaredNorm() < 1e-12) return false;  // parallel edges: no axis
    double ra = 0;
    for (int i = 0; i < 3; ++i) ra += std::abs(a_h[i] * r.col(i).dot(axis));
    const double rb =
        std::abs(b_h.x() * axis.x()) + std::abs(b_h.y() * axis.y()) + std::abs(b_h.z() * axis.z());
    return std::abs(t.dot(axis)) > ra + rb;
  };
  for (int i = 0; i < 3; ++i) {
    if (separated(r.col(i)) || separated(Vec3::Unit(i))) return false;
    for (int j = 0; j < 3; ++j)
      if (separated(r.col(i).cross(Vec3::Unit(j)))) return false;
  }
  return true;
}

}  // namespace pretouch
