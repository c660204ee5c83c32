#pragma once

#include <string>
#include <vector>

#include "mesh.hpp"

namespace pretouch::sim {

/// One object as `configs/objects/*.yaml` describes it, tessellated. Object frame: z up, origin
/// at the centre of the object's footprint on the table (so placing it means setting x, y, yaw
/// on the table top). Copyable value.
struct ObjectModel {
  std::string name;
  std::string file;     ///< The YAML it came from.
  TriMesh mesh;         ///< Object frame.
  bool closed = false;  ///< Every part is a closed surface, so "inside" is defined.
};

/// How a mesh file becomes an object part.
struct MeshImportOptions {
  double scale[3] = {1.0, 1.0, 1.0};
  /// The file's up axis ("x", "y", "z", "-x", "-y", "-z"); mapped to the object's +z.
  std::string up_axis = "z";
  /// "bottom_centre": the footprint centre of the bounds at the origin (objects stand on the
  /// table); "centroid": the bounds centre; "as_is": the file's own origin.
  std::string origin = "bottom_centre";
  /// OBJ/MTL: a material whose opacity (d, or 1 - Tr) is below this is transparent.
  double transparent_below_opacity = 0.9;
  Material default_material;  ///< For faces with no material (and formats without materials).
};

/// Reads an object description. Throws pretouch::Error naming the file, line and key on any
/// problem (unknown key, bad number, profile going downwards, unreadable mesh, ...).
ObjectModel loadObjectModel(const std::string& yaml_path);

/// Tessellators (object frame, z up, base at z = 0 unless the profile says otherwise).
/// `profile` holds (z_m, r_m) points bottom to top; `band_material[i]` paints the band from
/// point i to i + 1, the caps take the first and last band's material.
TriMesh latheMesh(const std::vector<std::pair<double, double>>& profile,
                  const std::vector<Material>& band_material, int segments);
TriMesh boxMesh(const Vec3& size_m, const Material& m);
TriMesh cylinderMesh(double radius_m, double height_m, int segments, const Material& m);

/// Mesh file readers (object frame handling is done by the caller). Throw pretouch::Error with
/// "FILE:LINE: ..." where the format has lines.
TriMesh readObj(const std::string& path, const MeshImportOptions& options);
/// STL, PLY and OFF through CGAL's polygon soup reader (kept in its own translation unit).
TriMesh readPolygonSoup(const std::string& path, const Material& material);
/// Dispatches on the extension, then applies scale, up axis and origin.
TriMesh importMesh(const std::string& path, const MeshImportOptions& options);

}  // namespace pretouch::sim
