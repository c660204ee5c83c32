#include "object_model.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "pretouch/core/error.hpp"
#include "yaml_reader.hpp"

namespace pretouch::sim {

namespace fs = std::filesystem;

TriMesh latheMesh(const std::vector<std::pair<double, double>>& profile,
                  const std::vector<Material>& band_material, int segments,
                  const std::vector<int>& band_body) {
  TriMesh m;
  const std::size_t n = profile.size();
  std::vector<int> band(n), body(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    band[i] = m.addMaterial(band_material[std::min(i, band_material.size() - 1)]);
    if (!band_body.empty()) body[i] = band_body[std::min(i, band_body.size() - 1)];
  }
  // One ring of `segments` vertices per point, or a single vertex where the radius is zero (an
  // apex).
  std::vector<int> ring_start(n);
  std::vector<bool> apex(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto [z, r] = profile[i];
    ring_start[i] = static_cast<int>(m.vertices.size());
    apex[i] = r <= 0.0;
    if (apex[i]) {
      m.vertices.emplace_back(0.0, 0.0, z);
      continue;
    }
    for (int k = 0; k < segments; ++k) {
      const double a = 2.0 * M_PI * k / segments;
      m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  auto at = [&](std::size_t i, int k) {
    return apex[i] ? ring_start[i] : ring_start[i] + (k % segments);
  };
  auto add = [&](int a, int b, int c, std::size_t i) {
    if (a == b || b == c || a == c) return;
    m.triangles.push_back({a, b, c});
    m.triangle_material.push_back(band[i]);
    if (!band_body.empty()) m.triangle_owner.push_back({0, body[i]});
  };
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (apex[i] && apex[i + 1]) continue;
    for (int k = 0; k < segments; ++k) {
      // Counter-clockwise seen from outside while the solid lies left of the profile's way in
      // the r-z plane: outwards on a band going up, inwards (into the hollow) on one coming down.
      add(at(i, k), at(i, k + 1), at(i + 1, k + 1), i);
      add(at(i, k), at(i + 1, k + 1), at(i + 1, k), i);
    }
  }
  // The caps face down at the first point and up at the last, whichever way the profile ran in
  // between: a counter-clockwise profile has the solid above its first point's cap and below its
  // last point's.
  if (!apex.front()) {
    const int c = static_cast<int>(m.vertices.size());
    m.vertices.emplace_back(0.0, 0.0, profile.front().first);
    for (int k = 0; k < segments; ++k) add(c, at(0, k + 1), at(0, k), 0);
  }
  if (!apex.back()) {
    const int c = static_cast<int>(m.vertices.size());
    m.vertices.emplace_back(0.0, 0.0, profile.back().first);
    for (int k = 0; k < segments; ++k) add(c, at(n - 1, k), at(n - 1, k + 1), n - 1);
  }
  return m;
}

namespace {

using Rz = Eigen::Vector2d;  // a profile point as (r, z)

double cross2(const Rz& a, const Rz& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Side of `v` from the line o -> u: +1 left, -1 right, 0 on it. The tolerance (m^2) is far below
// any band a profile would list and far above rounding on centimetre coordinates.
int side(const Rz& o, const Rz& u, const Rz& v) {
  const double c = cross2(u - o, v - o);
  return c > 1e-14 ? 1 : c < -1e-14 ? -1 : 0;
}

bool withinBox(const Rz& a, const Rz& b, const Rz& p) {
  constexpr double kTol = 1e-9;
  return p.x() >= std::min(a.x(), b.x()) - kTol && p.x() <= std::max(a.x(), b.x()) + kTol &&
         p.y() >= std::min(a.y(), b.y()) - kTol && p.y() <= std::max(a.y(), b.y()) + kTol;
}

// The closed segments [a, b] and [c, d] share a point (touching counts).
bool segmentsMeet(const Rz& a, const Rz& b, const Rz& c, const Rz& d) {
  const int s1 = side(c, d, a), s2 = side(c, d, b), s3 = side(a, b, c), s4 = side(a, b, d);
  if (s1 * s2 < 0 && s3 * s4 < 0) return true;
  return (s1 == 0 && withinBox(c, d, a)) || (s2 == 0 && withinBox(c, d, b)) ||
         (s3 == 0 && withinBox(a, b, c)) || (s4 == 0 && withinBox(a, b, d));
}

}  // namespace

std::optional<ProfileProblem> checkLatheProfile(
    const std::vector<std::pair<double, double>>& profile) {
  const std::size_t n = profile.size();
  for (std::size_t i = 1; i < n; ++i)
    if (profile[i] == profile[i - 1]) return ProfileProblem{"repeats the point before it", i};
  // The polygon the lathe turns: the profile, its top cap to the axis, the axis down (or up) to
  // the first point's height, the bottom cap out to the first point. `from` names the profile
  // point each edge starts at, for messages; `what` the edge.
  std::vector<Rz> loop;
  std::vector<std::size_t> from;
  std::vector<std::string> what;
  for (std::size_t i = 0; i < n; ++i) {
    loop.emplace_back(profile[i].second, profile[i].first);
    from.push_back(i);
    what.push_back(i + 1 < n ? "the band from profile[" + std::to_string(i) + "]" : "the top cap");
  }
  if (profile.back().second > 0.0) {
    loop.emplace_back(0.0, profile.back().first);
    from.push_back(n - 1);
    what.push_back("the axis");
  } else {
    what.back() = "the axis";
  }
  if (profile.front().second > 0.0 && profile.front().first != profile.back().first) {
    loop.emplace_back(0.0, profile.front().first);
    from.push_back(0);
    what.push_back("the bottom cap");
  } else if (profile.front().second > 0.0) {
    // Both ends at one height: the two caps lie on one line and overlap.
    return ProfileProblem{"the profile ends at the height it starts at (z_m " +
                              std::to_string(profile.front().first) +
                              "), where the cap from its first point to the axis lies; end it "
                              "above or below that height",
                          n - 1};
  }
  const std::size_t m = loop.size();
  if (m < 3) return ProfileProblem{"the profile encloses nothing; give it some width", 0};
  auto next = [&](std::size_t e) { return (e + 1) % m; };
  for (std::size_t e = 0; e < m; ++e) {
    // Adjacent edges share a corner; they must not double back along each other.
    const Rz u = loop[next(e)] - loop[e], v = loop[next(next(e))] - loop[next(e)];
    if (std::abs(cross2(u, v)) <= 1e-14 && u.dot(v) < 0.0)
      return ProfileProblem{what[next(e)] + " doubles back along " + what[e], from[next(e)]};
    for (std::size_t f = e + 2; f < m; ++f) {
      if (e == 0 && f == m - 1) continue;  // adjacent across the wrap
      if (segmentsMeet(loop[e], loop[next(e)], loop[f], loop[next(f)]))
        return ProfileProblem{what[f] + " crosses or touches " + what[e] +
                                  "; a lathe profile must not meet itself (it touches the axis "
                                  "only at its ends)",
                              from[f]};
    }
  }
  double area2 = 0.0;
  for (std::size_t e = 0; e < m; ++e) area2 += cross2(loop[e], loop[next(e)]);
  if (area2 < 0.0) {
    std::size_t down = 0;
    for (std::size_t i = 1; i < n && down == 0; ++i)
      if (profile[i].first < profile[i - 1].first) down = i;
    return ProfileProblem{
        "the profile runs clockwise in the r-z plane: it goes downwards on its outside (z_m " +
            std::to_string(profile[down].first) + " after " +
            std::to_string(profile[down == 0 ? 0 : down - 1].first) +
            "); list the outside bottom to top, then, for a hollow object, the inside top to "
            "bottom",
        down};
  }
  return std::nullopt;
}

TriMesh torusMesh(double major_radius_m, double minor_radius_m, double sweep_rad, bool upright,
                  int segments, int tube_segments, const Material& mat) {
  TriMesh m;
  const int id = m.addMaterial(mat);
  const bool full = sweep_rad >= 2.0 * M_PI - 1e-9;
  const int rings = full ? segments : segments + 1;
  // Flat ring coordinates (arc in x-y, symmetric about +x); an upright ring turns them +90 deg
  // about x, so the arc lies in x-z with its ends above and below.
  auto place = [&](const Vec3& p) { return upright ? Vec3(p.x(), -p.z(), p.y()) : p; };
  auto theta = [&](int i) {
    return full ? 2.0 * M_PI * i / segments : -0.5 * sweep_rad + sweep_rad * i / segments;
  };
  for (int i = 0; i < rings; ++i) {
    const Vec3 e_r(std::cos(theta(i)), std::sin(theta(i)), 0.0);
    for (int k = 0; k < tube_segments; ++k) {
      const double phi = 2.0 * M_PI * k / tube_segments;
      m.vertices.push_back(
          place(major_radius_m * e_r +
                minor_radius_m * (std::cos(phi) * e_r + std::sin(phi) * Vec3::UnitZ())));
    }
  }
  auto at = [&](int i, int k) { return (i % rings) * tube_segments + (k % tube_segments); };
  auto add = [&](int a, int b, int c) {
    m.triangles.push_back({a, b, c});
    m.triangle_material.push_back(id);
  };
  // Along the arc then round the tube is counter-clockwise seen from outside (the arc's tangent
  // crossed with the tube's is the outward normal).
  for (int i = 0; i < (full ? rings : rings - 1); ++i)
    for (int k = 0; k < tube_segments; ++k) {
      add(at(i, k), at(i + 1, k), at(i + 1, k + 1));
      add(at(i, k), at(i + 1, k + 1), at(i, k + 1));
    }
  if (!full) {
    // End discs, facing back along the arc at its start and forward at its end.
    for (const int i : {0, rings - 1}) {
      const int c = static_cast<int>(m.vertices.size());
      m.vertices.push_back(
          place(major_radius_m * Vec3(std::cos(theta(i)), std::sin(theta(i)), 0.0)));
      for (int k = 0; k < tube_segments; ++k)
        if (i == 0)
          add(c, at(i, k), at(i, k + 1));
        else
          add(c, at(i, k + 1), at(i, k));
    }
  }
  return m;
}

TriMesh cylinderMesh(double radius_m, double height_m, int segments, const Material& mat) {
  return latheMesh({{0.0, radius_m}, {height_m, radius_m}}, {mat, mat}, segments);
}

TriMesh boxMesh(const Vec3& s, const Material& mat) {
  TriMesh m;
  const int id = m.addMaterial(mat);
  const double hx = 0.5 * s.x(), hy = 0.5 * s.y();
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? hx : -hx, i & 2 ? hy : -hy, i & 4 ? s.z() : 0.0);
  // Each face counter-clockwise seen from outside.
  const int faces[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                            {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangle_material.push_back(id);
  }
  return m;
}

namespace {
std::string scaleNote(const MeshImportOptions& o) {
  if (o.scale[0] == 1.0 && o.scale[1] == 1.0 && o.scale[2] == 1.0) return "";
  std::ostringstream s;
  s << " after scale [" << o.scale[0] << ", " << o.scale[1] << ", " << o.scale[2] << "]";
  return s.str();
}
}  // namespace

TriMesh importMesh(const std::string& path, const MeshImportOptions& o) {
  if (!fs::is_regular_file(path))
    throw Error("mesh file '" + path +
                "' does not exist or is not a file; check the path (relative paths resolve "
                "against the object file's directory)");
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  TriMesh m;
  if (ext == ".obj") {
    m = readObj(path, o);
  } else if (ext == ".stl" || ext == ".ply" || ext == ".off") {
    m = readPolygonSoup(path, o.default_material);
  } else {
    throw Error("mesh file '" + path + "': unsupported extension '" + ext +
                "'; use .obj (with .mtl), .stl, .ply or .off");
  }
  if (m.triangles.empty())
    throw Error("mesh file '" + path + "' has no faces; nothing to simulate");
  // File axes -> object axes: the up axis becomes +z, keeping the frame right-handed.
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  const std::string& u = o.up_axis;
  if (u == "y")
    r << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // (x, y, z) -> (x, -z, y)
  else if (u == "-y")
    r << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  else if (u == "x")
    r << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  else if (u == "-x")
    r << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  else if (u == "-z")
    r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  else if (u != "z")
    throw Error("mesh file '" + path + "': up_axis '" + u + "' is not one of x, y, z, -x, -y, -z");
  for (Vec3& v : m.vertices)
    v = r * Vec3(v.x() * o.scale[0], v.y() * o.scale[1], v.z() * o.scale[2]);
  checkVertices(m, path, kMaxObjectCoordinate_m, scaleNote(o));
  checkNotDegenerate(m, path);
  m.removeDegenerate();
  const Box b = m.bounds();
  Vec3 shift = Vec3::Zero();
  if (o.origin == "bottom_centre")
    shift = Vec3(b.centre().x(), b.centre().y(), b.min_m.z());
  else if (o.origin == "centroid")
    shift = b.centre();
  else if (o.origin != "as_is")
    throw Error("mesh file '" + path + "': origin '" + o.origin +
                "' is not one of bottom_centre, centroid, as_is");
  for (Vec3& v : m.vertices) v -= shift;
  return m;
}

namespace {

Material readMaterial(const ConfigNode& n, const std::string& name, const std::string& path,
                      MaterialPhysics* physics) {
  YamlMap y(n, path);
  y.onlyKeys({"transparent", "conductive", "relative_permittivity", "density_kg_m3", "friction"});
  Material m;
  m.name = name;
  m.transparent = y.boolean("transparent", false);
  m.conductive = y.boolean("conductive", false);
  m.relative_permittivity = y.realIn("relative_permittivity", 3.0, 1.0, 1e6);
  // Bounds that every real solid keeps (aerogel about 1 kg/m3, osmium 22,600 kg/m3; friction
  // coefficients of dry solids stay below about 2): beyond them a value is a typo, and a physics
  // engine would blow up on it.
  *physics = defaultMaterialPhysics(name);
  physics->density_kg_m3 = y.realIn("density_kg_m3", physics->density_kg_m3, 1.0, 25000.0);
  physics->friction = y.realIn("friction", physics->friction, 0.0, 2.0);
  return m;
}

using Materials = std::map<std::string, Material>;
using MaterialsPhysics = std::map<std::string, MaterialPhysics>;

/// How a mesh part collides in the physics judge (`collision`): as its hull when it is convex
/// (exact), else as boxes of voxels (`collision_voxel_m`), which keep a mug's opening and a
/// handle's hole open; `hull` or `voxels` forces one. The mesh is in the part's frame, before
/// its offset. A box takes the material most of its surface came from, by the declared name
/// `declared` maps the file's name to (for its density and friction).
std::vector<ConvexPiece> meshPieces(const YamlMap& y, const TriMesh& mesh,
                                    const std::string& default_material,
                                    const std::map<std::string, std::string>& declared, int body) {
  const std::string mode = y.string("collision", "auto");
  if (mode != "auto" && mode != "hull" && mode != "voxels")
    y.fail("collision", "collision '" + mode +
                            "' is not one of auto (the hull of a convex mesh, voxel boxes "
                            "otherwise), hull or voxels");
  const double voxel_m = y.realIn("collision_voxel_m", 0.002, 0.0002, 0.05);
  // A face off its neighbours' plane by a hundredth of a millimetre is a flat face's rounding.
  const bool hull = mode == "hull" || (mode == "auto" && isConvex(mesh, 1e-5));
  std::vector<ConvexPiece> pieces;
  if (hull) {
    ConvexPiece p;
    p.material = default_material;
    p.body = body;
    p.vertices_m = mesh.vertices;
    pieces.push_back(std::move(p));
    return pieces;
  }
  VoxelBoxes v;
  try {
    v = cachedVoxelBoxes(mesh, voxel_m);
  } catch (const Error& e) {
    y.fail("collision_voxel_m", e.what());
  }
  for (std::size_t i = 0; i < v.boxes.size(); ++i) {
    ConvexPiece p;
    p.shape = ConvexPiece::Shape::box;
    p.object_T_shape = Pose::Identity();
    p.object_T_shape.translation() = v.boxes[i].centre();
    p.half_size_m = 0.5 * v.boxes[i].size();
    if (v.material[i] >= 0) {
      const std::string& name = mesh.materials[static_cast<std::size_t>(v.material[i])].name;
      const auto it = declared.find(name);
      p.material = it != declared.end() ? it->second : name;
    } else {
      p.material = default_material;
    }
    p.body = body;
    pieces.push_back(std::move(p));
  }
  return pieces;
}

/// The pieces of a primitive part, with their materials' physics.
ConvexPiece primitivePiece(ConvexPiece::Shape shape, const Pose& T, const Vec3& half,
                           const std::string& material, int body) {
  ConvexPiece p;
  p.shape = shape;
  p.object_T_shape = T;
  p.half_size_m = half;
  p.material = material;
  p.body = body;
  return p;
}

const Material& namedMaterial(const YamlMap& y, const std::string& key, const Materials& mats) {
  const std::string name = y.string(key);
  auto it = mats.find(name);
  if (it == mats.end()) {
    std::vector<std::string> names;
    for (const auto& [k, v] : mats) names.push_back(k);
    const std::string near = closestMatch(name, names);
    y.fail(key, "unknown material '" + name + "'" +
                    (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                    "; declare it under 'materials:'");
  }
  return it->second;
}

/// The bodies an object file declares, by name, with the object itself as body 0; counts which
/// are used so that a body no part belongs to is reported.
struct Bodies {
  std::vector<Body> list;
  std::vector<const ConfigNode*> declared_at;  // null for body 0
  std::vector<bool> used;

  int named(const YamlMap& y, const std::string& key) {
    const std::string name = y.string(key);
    for (std::size_t i = 0; i < list.size(); ++i)
      if (list[i].name == name) {
        used[i] = true;
        return static_cast<int>(i);
      }
    std::vector<std::string> names;
    for (const Body& b : list) names.push_back(b.name);
    const std::string near = closestMatch(name, names);
    y.fail(key, "unknown body '" + name + "'" +
                    (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                    "; declare it under 'bodies:' (parts that name no body belong to '" +
                    list.front().name + "')");
  }
};

Bodies readBodies(const YamlMap& top, const std::string& object_name) {
  Bodies b;
  b.list.push_back(Body{object_name, false, ""});
  b.declared_at.push_back(nullptr);
  b.used.push_back(false);
  if (!top.has("bodies")) return b;
  YamlMap m(top.node("bodies"), "bodies");
  for (const auto& [name, node] : m.self().entries) {
    if (name == object_name)
      m.fail(name, "'" + name +
                       "' is the object's own name, which is the body of every part that names "
                       "no other; give this body a name of its own");
    YamlMap y(node, m.keyPath(name));
    y.onlyKeys({"detaches", "when_lifted"});
    Body body{name, y.boolean("detaches", false), ""};
    if (y.has("when_lifted")) {
      if (!body.detaches)
        y.fail("when_lifted",
               "only a body that detaches comes away when lifted; set "
               "'detaches: true' or drop 'when_lifted'");
      body.when_lifted = y.string("when_lifted");
      if (body.when_lifted.empty())
        y.fail("when_lifted", "say what the body does, e.g. 'slides out of the lid'");
    } else if (body.detaches) {
      body.when_lifted = "comes away from the rest";
    }
    b.list.push_back(body);
    b.declared_at.push_back(&node);
    b.used.push_back(false);
  }
  return b;
}

struct PartResult {
  TriMesh mesh;
  bool closed = false;
  std::vector<ConvexPiece> pieces;  ///< Object frame once readPart returns.
};

PartResult readPart(const ConfigNode& n, const std::string& path, const Materials& mats,
                    const MaterialsPhysics& physics, Bodies& bodies, int part_index) {
  YamlMap y(n, path);
  const std::string type = y.string("type");
  const int body = y.has("body") ? bodies.named(y, "body") : 0;
  PartResult out;
  TriMesh& mesh = out.mesh;
  // Every tessellated part is closed; a mesh file's is whatever the file holds.
  out.closed = type != "mesh";
  if (type == "lathe") {
    y.onlyKeys({"type", "segments", "profile", "body", "offset_m", "yaw_rad"});
    const int segments = static_cast<int>(y.integer("segments", 48, 3, 4096));
    const ConfigNode& list = y.node("profile");
    if (!list.isSequence() || list.items.size() < 2)
      failAt(list, y.keyPath("profile"),
             "expected a list of at least two {z_m, r_m, material} points: the outside bottom to "
             "top, then any inside top to bottom");
    std::vector<std::pair<double, double>> profile;
    std::vector<Material> bands;
    std::vector<int> band_bodies;
    std::vector<std::string> point_paths;
    for (std::size_t i = 0; i < list.items.size(); ++i) {
      const std::string p = y.keyPath("profile") + "[" + std::to_string(i) + "]";
      YamlMap pt(list.items[i], p);
      pt.onlyKeys({"z_m", "r_m", "material", "body"});
      const double z = pt.real("z_m"), r = pt.realIn("r_m", 0.0, 0.0, 10.0);
      if (!pt.has("r_m")) pt.fail("r_m", "missing required key 'r_m'");
      profile.emplace_back(z, r);
      const bool last = i + 1 == list.items.size();
      if (pt.has("material"))
        bands.push_back(namedMaterial(pt, "material", mats));
      else if (!last)
        pt.fail("material", "missing 'material' for the band from this point to the next");
      else
        bands.push_back(bands.back());
      // A band belongs to the part's body unless it names its own; the last point (the top cap,
      // if any) goes with the band below it, as its material does.
      if (pt.has("body"))
        band_bodies.push_back(bodies.named(pt, "body"));
      else
        band_bodies.push_back(last ? band_bodies.back() : body);
    }
    if (const auto problem = checkLatheProfile(profile)) {
      const ConfigNode& at = list.items[problem->point];
      failAt(at, y.keyPath("profile") + "[" + std::to_string(problem->point) + "]", problem->what);
    }
    mesh = latheMesh(profile, bands, segments, band_bodies);
    for (auto& o : mesh.triangle_owner) o.part = part_index;
    std::vector<std::string> band_names;
    for (const Material& m : bands) band_names.push_back(m.name);
    // The physics model turns the profile with at most 32 sides: at a 0.04 m radius that stays
    // within 0.2 mm of the circle, and keeps the lift test fast.
    out.pieces = latheConvexPieces(profile, band_names, band_bodies, std::min(segments, 32));
  } else if (type == "box") {
    y.onlyKeys({"type", "size_m", "material", "body", "offset_m", "yaw_rad"});
    const Vec3 s = y.vec3("size_m");
    if ((s.array() <= 0).any()) y.fail("size_m", "every side must be positive");
    mesh = boxMesh(s, namedMaterial(y, "material", mats));
    Pose T = Pose::Identity();
    T.translation() = Vec3(0, 0, 0.5 * s.z());  // boxMesh stands on z = 0
    out.pieces.push_back(
        primitivePiece(ConvexPiece::Shape::box, T, 0.5 * s, y.string("material"), body));
  } else if (type == "cylinder") {
    y.onlyKeys(
        {"type", "radius_m", "height_m", "segments", "material", "body", "offset_m", "yaw_rad"});
    const double r = y.realIn("radius_m", 0.0, 1e-4, 10.0),
                 h = y.realIn("height_m", 0.0, 1e-4, 10.0);
    if (!y.has("radius_m")) y.fail("radius_m", "missing required key 'radius_m'");
    if (!y.has("height_m")) y.fail("height_m", "missing required key 'height_m'");
    mesh = cylinderMesh(r, h, static_cast<int>(y.integer("segments", 48, 3, 4096)),
                        namedMaterial(y, "material", mats));
    Pose T = Pose::Identity();
    T.translation() = Vec3(0, 0, 0.5 * h);
    out.pieces.push_back(primitivePiece(ConvexPiece::Shape::cylinder, T, Vec3(r, r, 0.5 * h),
                                        y.string("material"), body));
  } else if (type == "torus") {
    y.onlyKeys({"type", "major_radius_m", "minor_radius_m", "sweep_rad", "axis", "segments",
                "tube_segments", "material", "body", "offset_m", "yaw_rad"});
    if (!y.has("major_radius_m")) y.fail("major_radius_m", "missing required key 'major_radius_m'");
    if (!y.has("minor_radius_m")) y.fail("minor_radius_m", "missing required key 'minor_radius_m'");
    const double major = y.realIn("major_radius_m", 0.0, 1e-4, 10.0),
                 minor = y.realIn("minor_radius_m", 0.0, 1e-4, 10.0);
    if (minor >= major)
      y.fail("minor_radius_m", "the tube (minor_radius_m " + std::to_string(minor) +
                                   ") must be thinner than the arc's radius (major_radius_m " +
                                   std::to_string(major) + "), or the ring passes through itself");
    const double sweep = y.realIn("sweep_rad", 2.0 * M_PI, 1e-3, 2.0 * M_PI + 1e-6);
    const std::string axis = y.string("axis", "z");
    if (axis != "z" && axis != "y")
      y.fail("axis", "axis '" + axis +
                         "' is not one of z (a ring lying flat) or y (upright in the x-z plane, "
                         "like a mug's handle); turn it about z with yaw_rad");
    const int arc_segments = static_cast<int>(y.integer("segments", 48, 3, 4096));
    const int tube_segments = static_cast<int>(y.integer("tube_segments", 16, 3, 4096));
    mesh = torusMesh(major, minor, sweep, axis == "y", arc_segments, tube_segments,
                     namedMaterial(y, "material", mats));
    // The tube between two neighbouring rings of the tessellation is convex up to the bend of
    // one segment (torusMesh lays ring i's vertices at i * tube_segments, ring after ring).
    const bool full = sweep >= 2.0 * M_PI - 1e-9;
    const int rings = full ? arc_segments : arc_segments + 1;
    for (int i = 0; i < arc_segments; ++i) {
      ConvexPiece p;
      p.material = y.string("material");
      p.body = body;
      for (const int ring : {i, (i + 1) % rings})
        for (int k = 0; k < tube_segments; ++k)
          p.vertices_m.push_back(mesh.vertices[static_cast<std::size_t>(ring * tube_segments + k)]);
      out.pieces.push_back(std::move(p));
    }
  } else if (type == "mesh") {
    y.onlyKeys({"type", "file", "scale", "up_axis", "origin", "transparent_below_opacity",
                "default_material", "materials", "body", "offset_m", "yaw_rad", "collision",
                "collision_voxel_m"});
    MeshImportOptions o;
    if (y.has("scale")) {
      const ConfigNode& s = y.node("scale");
      if (s.isSequence()) {
        const auto v = y.reals("scale", 3);
        std::copy(v.begin(), v.end(), o.scale);
      } else {
        o.scale[0] = o.scale[1] = o.scale[2] = y.real("scale");
      }
      if (o.scale[0] <= 0 || o.scale[1] <= 0 || o.scale[2] <= 0)
        y.fail("scale", "scale factors must be positive");
    }
    o.up_axis = y.string("up_axis", "z");
    o.origin = y.string("origin", "bottom_centre");
    o.transparent_below_opacity = y.realIn("transparent_below_opacity", 0.9, 0.0, 1.0);
    if (y.has("default_material")) o.default_material = namedMaterial(y, "default_material", mats);
    const std::string file = y.path("file");
    try {
      mesh = importMesh(file, o);
    } catch (const Error& e) {
      failAt(y.node("file"), y.keyPath("file"), e.what());
    }
    // The declared material each of the file's material names maps to (its physics).
    std::map<std::string, std::string> declared;
    if (y.has("materials")) {
      // Map the file's material names onto declared materials (to set conductivity, permittivity
      // or to overrule the opacity rule).
      YamlMap map(y.node("materials"), y.keyPath("materials"));
      for (const auto& [file_name, node] : map.self().entries) {
        const Material& decl = namedMaterial(map, file_name, mats);
        declared[file_name] = decl.name;
        bool found = false;
        for (Material& m : mesh.materials)
          if (m.name == file_name) m = decl, m.name = file_name, found = true;
        if (!found) map.fail(file_name, "the mesh has no material named '" + file_name + "'");
      }
    }
    out.closed = mesh.closed();
    out.pieces = meshPieces(y, mesh, o.default_material.name, declared, body);
  } else {
    y.fail("type", "unknown part type '" + type + "'; one of lathe, box, cylinder, torus, mesh");
  }
  if (mesh.triangle_owner.empty()) mesh.setOwner({part_index, body});
  const Vec3 offset = y.vec3("offset_m", Vec3::Zero());
  const Pose T = makePose(offset, 0, 0, y.real("yaw_rad", 0.0));
  mesh.transform(T);
  for (ConvexPiece& p : out.pieces) {
    for (Vec3& v : p.vertices_m) v = T * v;
    p.object_T_shape = T * p.object_T_shape;
    const auto it = physics.find(p.material);
    p.physics = it != physics.end() ? it->second : defaultMaterialPhysics(p.material);
  }
  return out;
}

}  // namespace

ObjectModel loadObjectModel(const std::string& yaml_path) {
  const ConfigNode root = loadYamlFile(yaml_path);
  YamlMap y(root, "");
  y.onlyKeys({"name", "materials", "bodies", "parts"});
  ObjectModel model;
  model.file = yaml_path;
  model.name = y.string("name", fs::path(yaml_path).stem().string());
  Materials mats;
  MaterialsPhysics physics;
  if (y.has("materials")) {
    YamlMap m(y.node("materials"), "materials");
    for (const auto& [name, node] : m.self().entries)
      mats[name] = readMaterial(node, name, m.keyPath(name), &physics[name]);
  }
  Bodies bodies = readBodies(y, model.name);
  const ConfigNode& parts = y.node("parts");
  if (!parts.isSequence() || parts.items.empty())
    failAt(parts, "parts", "expected a list of at least one part");
  model.closed = true;
  for (std::size_t i = 0; i < parts.items.size(); ++i) {
    PartResult p = readPart(parts.items[i], "parts[" + std::to_string(i) + "]", mats, physics,
                            bodies, static_cast<int>(i));
    model.closed = model.closed && p.closed;
    model.mesh.append(p.mesh);
    for (ConvexPiece& piece : p.pieces) model.pieces.push_back(std::move(piece));
  }
  model.mesh.removeDegenerate();
  for (std::size_t b = 1; b < bodies.list.size(); ++b)
    if (!bodies.used[b])
      failAt(*bodies.declared_at[b], "bodies." + bodies.list[b].name,
             "no part or band belongs to this body; name it with 'body: " + bodies.list[b].name +
                 "' on a part or a lathe profile point, or drop it");
  bool stays = false;
  for (std::size_t t = 0; t < model.mesh.size(); ++t)
    stays = stays || !bodies.list[static_cast<std::size_t>(model.mesh.owner(t).body)].detaches;
  if (!stays)
    failAt(y.node("bodies"), "bodies",
           "every part belongs to a body that detaches, so nothing would lift the object; "
           "leave the part that holds the rest without a body (or in one that does not detach)");
  model.bodies = bodies.list;
  return model;
}

}  // namespace pretouch::sim
