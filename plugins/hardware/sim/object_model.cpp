#include "object_model.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>

#include "pretouch/core/error.hpp"
#include "yaml_reader.hpp"

namespace pretouch::sim {

namespace fs = std::filesystem;

TriMesh latheMesh(const std::vector<std::pair<double, double>>& profile,
                  const std::vector<Material>& band_material, int segments) {
  TriMesh m;
  const std::size_t n = profile.size();
  std::vector<int> band(n);
  for (std::size_t i = 0; i < n; ++i)
    band[i] = m.addMaterial(band_material[std::min(i, band_material.size() - 1)]);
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
  auto add = [&](int a, int b, int c, int mat) {
    if (a == b || b == c || a == c) return;
    m.triangles.push_back({a, b, c});
    m.triangle_material.push_back(mat);
  };
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (apex[i] && apex[i + 1]) continue;
    for (int k = 0; k < segments; ++k) {
      // Counter-clockwise seen from outside, for a profile that goes upwards.
      add(at(i, k), at(i, k + 1), at(i + 1, k + 1), band[i]);
      add(at(i, k), at(i + 1, k + 1), at(i + 1, k), band[i]);
    }
  }
  if (!apex.front()) {
    const int c = static_cast<int>(m.vertices.size());
    m.vertices.emplace_back(0.0, 0.0, profile.front().first);
    for (int k = 0; k < segments; ++k) add(c, at(0, k + 1), at(0, k), band.front());
  }
  if (!apex.back()) {
    const int c = static_cast<int>(m.vertices.size());
    m.vertices.emplace_back(0.0, 0.0, profile.back().first);
    for (int k = 0; k < segments; ++k) add(c, at(n - 1, k), at(n - 1, k + 1), band[n - 1]);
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

Material readMaterial(const ConfigNode& n, const std::string& name, const std::string& path) {
  YamlMap y(n, path);
  y.onlyKeys({"transparent", "conductive", "relative_permittivity"});
  Material m;
  m.name = name;
  m.transparent = y.boolean("transparent", false);
  m.conductive = y.boolean("conductive", false);
  m.relative_permittivity = y.realIn("relative_permittivity", 3.0, 1.0, 1e6);
  return m;
}

using Materials = std::map<std::string, Material>;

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

struct PartResult {
  TriMesh mesh;
  bool closed = false;
};

PartResult readPart(const ConfigNode& n, const std::string& path, const Materials& mats) {
  YamlMap y(n, path);
  const std::string type = y.string("type");
  PartResult out;
  if (type == "lathe") {
    y.onlyKeys({"type", "segments", "profile", "offset_m", "yaw_rad"});
    const int segments = static_cast<int>(y.integer("segments", 48, 3, 4096));
    const ConfigNode& list = y.node("profile");
    if (!list.isSequence() || list.items.size() < 2)
      failAt(list, y.keyPath("profile"),
             "expected a list of at least two {z_m, r_m, material} points, bottom to top");
    std::vector<std::pair<double, double>> profile;
    std::vector<Material> bands;
    for (std::size_t i = 0; i < list.items.size(); ++i) {
      const std::string p = y.keyPath("profile") + "[" + std::to_string(i) + "]";
      YamlMap pt(list.items[i], p);
      pt.onlyKeys({"z_m", "r_m", "material"});
      const double z = pt.real("z_m"), r = pt.realIn("r_m", 0.0, 0.0, 10.0);
      if (!pt.has("r_m")) pt.fail("r_m", "missing required key 'r_m'");
      if (!profile.empty() && z < profile.back().first)
        pt.fail("z_m", "the profile goes downwards (z_m " + std::to_string(z) + " after " +
                           std::to_string(profile.back().first) + "); list points bottom to top");
      profile.emplace_back(z, r);
      const bool last = i + 1 == list.items.size();
      if (pt.has("material"))
        bands.push_back(namedMaterial(pt, "material", mats));
      else if (!last)
        pt.fail("material", "missing 'material' for the band from this point to the next");
      else
        bands.push_back(bands.back());
    }
    out.mesh = latheMesh(profile, bands, segments);
    out.closed = true;
  } else if (type == "box") {
    y.onlyKeys({"type", "size_m", "material", "offset_m", "yaw_rad"});
    const Vec3 s = y.vec3("size_m");
    if ((s.array() <= 0).any()) y.fail("size_m", "every side must be positive");
    out.mesh = boxMesh(s, namedMaterial(y, "material", mats));
    out.closed = true;
  } else if (type == "cylinder") {
    y.onlyKeys({"type", "radius_m", "height_m", "segments", "material", "offset_m", "yaw_rad"});
    const double r = y.realIn("radius_m", 0.0, 1e-4, 10.0),
                 h = y.realIn("height_m", 0.0, 1e-4, 10.0);
    if (!y.has("radius_m")) y.fail("radius_m", "missing required key 'radius_m'");
    if (!y.has("height_m")) y.fail("height_m", "missing required key 'height_m'");
    out.mesh = cylinderMesh(r, h, static_cast<int>(y.integer("segments", 48, 3, 4096)),
                            namedMaterial(y, "material", mats));
    out.closed = true;
  } else if (type == "mesh") {
    y.onlyKeys({"type", "file", "scale", "up_axis", "origin", "transparent_below_opacity",
                "default_material", "materials", "offset_m", "yaw_rad"});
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
      out.mesh = importMesh(file, o);
    } catch (const Error& e) {
      failAt(y.node("file"), y.keyPath("file"), e.what());
    }
    if (y.has("materials")) {
      // Map the file's material names onto declared materials (to set conductivity, permittivity
      // or to overrule the opacity rule).
      YamlMap map(y.node("materials"), y.keyPath("materials"));
      for (const auto& [file_name, node] : map.self().entries) {
        const Material& decl = namedMaterial(map, file_name, mats);
        bool found = false;
        for (Material& m : out.mesh.materials)
          if (m.name == file_name) m = decl, m.name = file_name, found = true;
        if (!found) map.fail(file_name, "the mesh has no material named '" + file_name + "'");
      }
    }
    out.closed = out.mesh.closed();
  } else {
    y.fail("type", "unknown part type '" + type + "'; one of lathe, box, cylinder, mesh");
  }
  const Vec3 offset = y.vec3("offset_m", Vec3::Zero());
  out.mesh.transform(makePose(offset, 0, 0, y.real("yaw_rad", 0.0)));
  return out;
}

}  // namespace

ObjectModel loadObjectModel(const std::string& yaml_path) {
  const ConfigNode root = loadYamlFile(yaml_path);
  YamlMap y(root, "");
  y.onlyKeys({"name", "materials", "parts"});
  ObjectModel model;
  model.file = yaml_path;
  model.name = y.string("name", fs::path(yaml_path).stem().string());
  Materials mats;
  if (y.has("materials")) {
    YamlMap m(y.node("materials"), "materials");
    for (const auto& [name, node] : m.self().entries)
      mats[name] = readMaterial(node, name, m.keyPath(name));
  }
  const ConfigNode& parts = y.node("parts");
  if (!parts.isSequence() || parts.items.empty())
    failAt(parts, "parts", "expected a list of at least one part");
  model.closed = true;
  for (std::size_t i = 0; i < parts.items.size(); ++i) {
    PartResult p = readPart(parts.items[i], "parts[" + std::to_string(i) + "]", mats);
    model.closed = model.closed && p.closed;
    model.mesh.append(p.mesh);
  }
  model.mesh.removeDegenerate();
  return model;
}

}  // namespace pretouch::sim
