#pragma once

#include <array>
#include <string>
#include <vector>

#include "pretouch/core/gripper.hpp"
#include "pretouch/plugin/ground_truth.hpp"

namespace pretouch::sim {

/// A triangle soup with one material per triangle. Coordinates in metres, in whatever frame the
/// owner states (object frame for models, world frame once placed). Triangles wind
/// counter-clockwise seen from outside where the source says so; open and inconsistently wound
/// meshes are accepted (ray casts flip normals towards the ray, collision tests use the surface).
/// Copyable value.
struct TriMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> triangle_material;  ///< Index into `materials`, one per triangle.
  std::vector<Material> materials;

  /// Index of the material named like `m` (adding it if new).
  int addMaterial(const Material& m);
  /// Appends `other` mapped by `T` (materials merged by name).
  void append(const TriMesh& other, const Pose& T = Pose::Identity());
  void transform(const Pose& T);
  /// Axis-aligned bounds; min > max when empty.
  Box bounds() const;
  /// Every edge is shared by exactly two triangles (a closed 2-manifold surface), so "inside"
  /// means something.
  bool closed() const;
  /// Drops triangles whose area is (numerically) zero.
  void removeDegenerate();
  std::size_t size() const { return triangles.size(); }
};

}  // namespace pretouch::sim
