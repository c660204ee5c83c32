// The only translation unit that compiles FCL. FCL rather than CGAL for box-vs-mesh: it tests an
// oriented box against a triangle hierarchy directly (exact separating-axis tests per triangle),
// it is what the motion checker plans with, so the judge and the planner agree on what a
// collision is, and a query costs microseconds.
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/math/bv/OBB.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include "box_collider.hpp"

namespace pretouch::sim {

struct BoxCollider::Impl {
  // Made once: a CollisionObject computes its geometry's bounds over every vertex when it is
  // made, which cost more than the query itself when it was made per query (bench_box_collider).
  // Fixed at the identity, they are only read by a query, so concurrent queries are safe.
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> surfaces;
};

BoxCollider::BoxCollider() : impl_(std::make_unique<Impl>()) {}
BoxCollider::~BoxCollider() = default;
BoxCollider::BoxCollider(BoxCollider&&) noexcept = default;
BoxCollider& BoxCollider::operator=(BoxCollider&&) noexcept = default;

int BoxCollider::addSurface(const std::vector<Vec3>& vertices,
                            const std::vector<std::array<int, 3>>& triangles) {
  auto model = std::make_shared<fcl::BVHModel<fcl::OBBd>>();
  std::vector<fcl::Vector3d> v(vertices.begin(), vertices.end());
  std::vector<fcl::Triangle> t;
  t.reserve(triangles.size());
  for (const auto& tri : triangles)
    t.emplace_back(static_cast<std::size_t>(tri[0]), static_cast<std::size_t>(tri[1]),
                   static_cast<std::size_t>(tri[2]));
  model->beginModel(static_cast<int>(t.size()), static_cast<int>(v.size()));
  model->addSubModel(v, t);
  model->endModel();
  impl_->surfaces.push_back(
      std::make_unique<fcl::CollisionObjectd>(std::move(model), fcl::Transform3d::Identity()));
  return static_cast<int>(impl_->surfaces.size() - 1);
}

int BoxCollider::firstHit(const Pose& world_T_box, const Box& box) const {
  const Vec3 size = box.size().cwiseMax(1e-6);
  auto shape = std::make_shared<fcl::Boxd>(size);
  Pose centre = world_T_box;
  centre.translation() = world_T_box * box.centre();
  const fcl::CollisionObjectd box_obj(shape, centre);
  const fcl::CollisionRequestd request;
  for (std::size_t i = 0; i < impl_->surfaces.size(); ++i) {
    fcl::CollisionResultd result;
    if (fcl::collide(impl_->surfaces[i].get(), &box_obj, request, result) > 0)
      return static_cast<int>(i);
  }
  return -1;
}

}  // namespace pretouch::sim
