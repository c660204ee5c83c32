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
  /// Which piece of its object a triangle belongs to: the part of the object file that made it
  /// (each part is its own closed surface, so inside tests count crossings per part) and the body
  /// (see ObjectModel::bodies). Indices are the owning object's.
  struct Owner {
    int part = 0;
    int body = 0;
  };

  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> triangle_material;  ///< Index into `materials`, one per triangle.
  std::vector<Material> materials;
  /// One per triangle, or empty when every triangle is part 0 of body 0 (a mesh made by one
  /// tessellator or read from one file); owner() hides the difference.
  std::vector<Owner> triangle_owner;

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
  Owner owner(std::size_t triangle) const {
    return triangle_owner.empty() ? Owner{} : triangle_owner[triangle];
  }
  /// Sets every triangle's owner.
  void setOwner(const Owner& o) { triangle_owner.assign(triangles.size(), o); }
};

/// Farther than this from an object's origin (after scale), a vertex belongs to no tabletop
/// object: a unit mistake (millimetres read as metres) or a broken file.
constexpr double kMaxObjectCoordinate_m = 10.0;

/// Throws pretouch::Error naming `file` and the first face whose vertex is not finite or lies
/// farther than `max_coordinate_m` from the origin on an axis; `how` ends the message (say, the
/// scale that was applied).
void checkVertices(const TriMesh& mesh, const std::string& file, double max_coordinate_m,
                   const std::string& how = "");

/// Throws pretouch::Error naming `file` and its first triangle when every triangle has zero
/// area (nothing to cast a ray at or grasp).
void checkNotDegenerate(const TriMesh& mesh, const std::string& file);

}  // namespace pretouch::sim
