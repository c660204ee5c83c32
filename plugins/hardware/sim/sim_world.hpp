#pragma once

#include <memory>
#include <string>
#include <vector>

#include "box_collider.hpp"
#include "scene.hpp"
#include "triangle_index.hpp"

namespace pretouch::sim {

/// The true world of one trial: the table top and the objects placed at their trial poses, all
/// in the world frame. Immutable once built; every query is const and thread-safe (the indices
/// are built in the constructor). Move-only.
class SimWorld final : public GroundTruth {
 public:
  struct Placed {
    std::string name;
    Pose world_T_object = Pose::Identity();
    bool closed = false;
    std::vector<Body> bodies{Body{}};  ///< As ObjectModel::bodies.
  };
  /// A ray's first surface and which body of its object that surface belongs to.
  struct BodyHit {
    RayHit ray;
    int body = -1;  ///< Index into objects()[ray.object_id].bodies; -1 for the table or no hit.
  };

  SimWorld(const TableSpec& table, const std::vector<ObjectModel>& models,
           const std::vector<TablePose>& poses);
  /// The scene at the given poses.
  static std::unique_ptr<SimWorld> fromScene(const Scene& scene,
                                             const std::vector<TablePose>& poses);

  RayHit castRay(const Vec3& origin_m, const Vec3& direction, double max_range_m) const override;
  /// castRay(), naming the body hit too.
  BodyHit castRayToBody(const Vec3& origin_m, const Vec3& direction, double max_range_m) const;
  /// Samples rays on rings inside the cone (see docs/simulation.md) and also considers the
  /// closest surface point when it lies inside the cone; returns the nearest.
  RayHit nearestInCone(const Vec3& origin_m, const Vec3& direction, double half_angle_rad,
                       double max_range_m) const override;
  double distanceToObjects(const Vec3& point_m) const override;
  bool boxHitsObjects(const Pose& world_T_box, const Box& box) const override;

  /// The object the box touches (surface contact, or inside a closed object), or -1.
  int boxHitObject(const Pose& world_T_box, const Box& box) const;
  /// True if the box reaches below the table top within the table's extent.
  bool boxHitsTable(const Pose& world_T_box, const Box& box) const;
  /// Every object surface crossing along the ray (the table excluded), nearest first.
  std::vector<RayHit> castRayThrough(const Vec3& origin_m, const Vec3& direction,
                                     double max_range_m) const;
  /// True if `p` lies inside a closed object (ray parity, counted per part, so that parts may
  /// overlap); false for open meshes.
  bool insideObject(const Vec3& p, int* object_id = nullptr) const;

  const TableSpec& table() const { return table_; }
  const std::vector<Placed>& objects() const { return placed_; }
  const TriMesh& mesh() const { return mesh_; }  ///< All objects, world frame.
  /// Object index of each triangle of mesh().
  const std::vector<int>& triangleObject() const { return triangle_object_; }

 private:
  RayHit hitFromTriangle(const TriangleIndex::Hit& h, const Vec3& o, const Vec3& d) const;
  RayHit tableHit(const Vec3& o, const Vec3& d, double max_range_m) const;

  TableSpec table_;
  std::vector<Placed> placed_;
  std::vector<int> triangle_object_;  // declared before mesh_: the mesh's builder fills it
  TriMesh mesh_;
  std::vector<Vec3> triangle_normal_;  ///< Unit, as wound.
  TriangleIndex index_;
  BoxCollider collider_;
};

}  // namespace pretouch::sim
