#pragma once

#include <array>
#include <memory>
#include <vector>

#include "pretouch/core/gripper.hpp"

namespace pretouch::sim {

/// Oriented box against triangle surfaces (FCL's OBBRSS bounding volume hierarchy behind a plain
/// interface). One surface per object, so a hit can be attributed. Tests the surface only: a box
/// wholly inside a closed object is not reported here (the world adds an inside test for closed
/// objects). Immutable after construction; queries are const and thread-safe. Move-only.
class BoxCollider {
 public:
  BoxCollider();
  ~BoxCollider();
  BoxCollider(BoxCollider&&) noexcept;
  BoxCollider& operator=(BoxCollider&&) noexcept;

  /// Adds one object's surface (world frame); returns its index.
  int addSurface(const std::vector<Vec3>& vertices,
                 const std::vector<std::array<int, 3>>& triangles);
  /// The first object whose surface the box (`box` in the frame `world_T_box`) touches, or -1.
  int firstHit(const Pose& world_T_box, const Box& box) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pretouch::sim
