#pragma once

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

}  // namespace pretouch
