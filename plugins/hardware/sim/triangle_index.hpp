#pragma once

#include <array>
#include <memory>
#include <vector>

#include "pretouch/core/pose.hpp"

namespace pretouch::sim {

/// Ray and distance queries over a fixed set of triangles: a bounding volume hierarchy (binned
/// surface-area heuristic, double precision) that answers as CGAL's AABB tree does on the same
/// triangles, faster per query (bench/raycast compares the two). Immutable after construction;
/// every query is const and safe to call from several threads. Move-only.
class TriangleIndex {
 public:
  struct Hit {
    bool hit = false;
    double t = 0.0;     ///< Distance along the (unit) ray.
    int triangle = -1;  ///< Index into the triangles given at construction.
  };

  TriangleIndex(const std::vector<Vec3>& vertices,
                const std::vector<std::array<int, 3>>& triangles);
  ~TriangleIndex();
  TriangleIndex(TriangleIndex&&) noexcept;
  TriangleIndex& operator=(TriangleIndex&&) noexcept;

  bool empty() const;
  /// Nearest triangle along the ray from `origin` in unit `direction`, within `max_t`; of
  /// triangles hit at the same distance (a shared edge), the lowest index.
  Hit firstHit(const Vec3& origin, const Vec3& direction, double max_t) const;
  /// Every crossing along the ray within `max_t`, nearest first.
  std::vector<Hit> allHits(const Vec3& origin, const Vec3& direction, double max_t) const;
  /// Closest surface point to `p`; `triangle` < 0 if the index is empty.
  Hit closestPoint(const Vec3& p, Vec3* point) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pretouch::sim
