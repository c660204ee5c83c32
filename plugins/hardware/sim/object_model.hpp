#pragma once

#include <optional>
#include <string>
#include <vector>

#include "mesh.hpp"

namespace pretouch::sim {

/// A piece of an object that may move apart from the rest: a French press's plunger slides out
/// of its lid, a pot's lid lifts off. Body 0 of every object is the object itself (named like
/// it); a grasp lifts the object only if it holds a body that does not detach. Copyable value.
struct Body {
  std::string name;
  /// Lifted by this body alone, the object stays behind.
  bool detaches = false;
  /// What the body does when it is lifted, for the judge's reasons ("slides out of the lid");
  /// empty unless it detaches.
  std::string when_lifted;
};

/// The mechanical properties of a material (`density_kg_m3`, `friction` in an object file's
/// `materials:`), for the physics judge. Defaults by the material's name (docs/simulation.md
/// gives the values and their source); any other name gets water's density and friction 0.5.
struct MaterialPhysics {
  double density_kg_m3 = 1000.0;
  /// Coulomb coefficient against the gripper's pads and the table top.
  double friction = 0.5;
};
/// The documented default for a material of this name ("glass", "steel", "pet", ...).
MaterialPhysics defaultMaterialPhysics(const std::string& material_name);

/// A convex piece of an object, for a physics engine that collides convex shapes only: the
/// convex hull of `vertices_m` (object frame), made of one material and belonging to one body.
/// Lathes are split by construction into exact pieces (see latheConvexPieces); a mesh part is
/// one piece, its hull, when it is convex, and boxes (voxelBoxes) otherwise.
struct ConvexPiece {
  enum class Shape { hull, box, cylinder };
  Shape shape = Shape::hull;
  std::vector<Vec3> vertices_m;  ///< hull: the points; box, cylinder: unused.
  /// box, cylinder: the primitive's pose in the object frame and its half sizes (box: x, y, z;
  /// cylinder: radius, radius, half height along its z).
  Pose object_T_shape = Pose::Identity();
  Vec3 half_size_m = Vec3::Zero();
  int body = 0;
  std::string material;
  MaterialPhysics physics;
};

/// The convex pieces of a lathe (same profile, band materials and bodies as latheMesh): the
/// profile polygon is cut into horizontal slabs at every point's height, where each stretch of
/// solid is a trapezoid; one that reaches the axis turns into one convex frustum, one that does
/// not (a wall) into `segments` ring segments. Exact for the tessellation with `segments` sides.
/// Each piece takes the material and body of its outer band.
std::vector<ConvexPiece> latheConvexPieces(const std::vector<std::pair<double, double>>& profile,
                                           const std::vector<std::string>& band_material,
                                           const std::vector<int>& band_body, int segments);

/// The solid a mesh bounds, as axis-aligned boxes (object frame) for the physics judge. The mesh
/// is voxelised at `voxel_m`: a voxel is solid when a triangle passes through it or when no path
/// of free voxels leads from it out of the mesh's bounds. Solid voxels are merged greedily into
/// boxes. Conservative: the boxes cover the surface and reach at most one voxel beyond it; a
/// hole in an open mesh wider than a voxel leaves that part a one-voxel shell.
struct VoxelBoxes {
  std::vector<Box> boxes;
  /// Per box: the index into the mesh's materials most of its surface voxels came from, or -1
  /// when no triangle touched it.
  std::vector<int> material;
  std::size_t solid_voxels = 0;
};
/// Throws pretouch::Error when the mesh is empty, `voxel_m` is not positive or the grid would be
/// too large (the message names the size and what to change).
VoxelBoxes voxelBoxes(const TriMesh& mesh, double voxel_m);
/// voxelBoxes(), kept on disk by the mesh's hash (vertices, triangles, materials, voxel size) in
/// $PRETOUCH_CACHE_DIR, else $XDG_CACHE_HOME/pretouch, else ~/.cache/pretouch (under
/// voxel-pieces/); a cache that is missing, stale, garbled or unwritable only costs the time.
/// `from_cache` (optional) says whether the file was used.
VoxelBoxes cachedVoxelBoxes(const TriMesh& mesh, double voxel_m, bool* from_cache = nullptr);
/// A closed mesh with every vertex on one side of each face's plane (within `tolerance_m`):
/// its convex hull is itself. False for a mesh too large to check (faces x vertices > 2e9).
bool isConvex(const TriMesh& mesh, double tolerance_m);

/// One object as `configs/objects/*.yaml` describes it, tessellated. Object frame: z up, origin
/// at the centre of the object's footprint on the table (so placing it means setting x, y, yaw
/// on the table top). Copyable value.
struct ObjectModel {
  std::string name;
  std::string file;  ///< The YAML it came from.
  TriMesh mesh;      ///< Object frame; TriMesh::owner() names each triangle's part and body.
  /// Every part is a closed surface, so "inside" is defined (as inside any one part: parts may
  /// overlap, like a handle whose ends sink into a mug's wall).
  bool closed = false;
  /// Index 0 is the object itself; the rest as the file declares them. Never empty once loaded.
  std::vector<Body> bodies{Body{}};
  /// The object as convex pieces (object frame), with their materials' physics; what the
  /// physics judge collides.
  std::vector<ConvexPiece> pieces;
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
/// `profile` holds (z_m, r_m) points: the outside bottom to top, and for a hollow solid then the
/// inside top to bottom (the solid on the left of the profile's way in the r-z half plane, so
/// the faces wind counter-clockwise seen from outside); a point off the axis at either end is
/// joined to the axis by a flat cap. `band_material[i]` paints the band from point i to i + 1,
/// the caps take the first and last band's material; `band_body[i]` likewise names the band's
/// body (empty: all body 0). checkLatheProfile() says whether a profile makes a closed solid.
TriMesh latheMesh(const std::vector<std::pair<double, double>>& profile,
                  const std::vector<Material>& band_material, int segments,
                  const std::vector<int>& band_body = {});

/// Why a lathe profile (as latheMesh() takes it) does not bound a solid: what is wrong and the
/// profile point where it shows.
struct ProfileProblem {
  std::string what;
  std::size_t point = 0;
};
/// The profile with its caps and the stretch of axis between them must be a simple polygon that
/// runs counter-clockwise in the r-z half plane (r to the right, z up); nothing if it is.
std::optional<ProfileProblem> checkLatheProfile(
    const std::vector<std::pair<double, double>>& profile);

/// A tube of radius `minor_radius_m` swept along an arc of radius `major_radius_m` about the
/// origin: the arc lies in the x-y plane (`upright` false: a ring lying flat) or in the x-z
/// plane (`upright` true: a mug's handle), spanning `sweep_rad` symmetrically about +x. A sweep
/// short of a full turn ends in flat discs, so the surface is always closed.
TriMesh torusMesh(double major_radius_m, double minor_radius_m, double sweep_rad, bool upright,
                  int segments, int tube_segments, const Material& m);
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
