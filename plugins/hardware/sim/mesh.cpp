#include "mesh.hpp"

#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>

#include "pretouch/core/error.hpp"

namespace pretouch::sim {

int TriMesh::addMaterial(const Material& m) {
  for (std::size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == m.name) return static_cast<int>(i);
  materials.push_back(m);
  return static_cast<int>(materials.size() - 1);
}

void TriMesh::append(const TriMesh& other, const Pose& T) {
  const int base = static_cast<int>(vertices.size());
  // Owners are kept per triangle as soon as either side has any (the default owner otherwise).
  if (!other.triangle_owner.empty() || !triangle_owner.empty()) {
    triangle_owner.resize(triangles.size());
    for (std::size_t t = 0; t < other.triangles.size(); ++t)
      triangle_owner.push_back(other.owner(t));
  }
  for (const Vec3& v : other.vertices) vertices.push_back(T * v);
  std::vector<int> remap(other.materials.size());
  for (std::size_t i = 0; i < other.materials.size(); ++i)
    remap[i] = addMaterial(other.materials[i]);
  for (std::size_t t = 0; t < other.triangles.size(); ++t) {
    const auto& tri = other.triangles[t];
    triangles.push_back({tri[0] + base, tri[1] + base, tri[2] + base});
    triangle_material.push_back(remap.at(static_cast<std::size_t>(other.triangle_material[t])));
  }
}

void TriMesh::transform(const Pose& T) {
  for (Vec3& v : vertices) v = T * v;
}

Box TriMesh::bounds() const {
  Box b{Vec3::Constant(std::numeric_limits<double>::infinity()),
        Vec3::Constant(-std::numeric_limits<double>::infinity())};
  for (const auto& tri : triangles)
    for (int i : tri) {
      b.min_m = b.min_m.cwiseMin(vertices[static_cast<std::size_t>(i)]);
      b.max_m = b.max_m.cwiseMax(vertices[static_cast<std::size_t>(i)]);
    }
  return b;
}

bool TriMesh::closed() const {
  if (triangles.empty()) return false;
  // Vertices may be duplicated at seams (OBJ exporters split them per normal), so edges are
  // compared by position, not by index.
  std::map<std::array<double, 3>, int> canonical;
  auto key = [&](int i) {
    const Vec3& v = vertices[static_cast<std::size_t>(i)];
    const std::array<double, 3> k{std::round(v.x() * 1e7), std::round(v.y() * 1e7),
                                  std::round(v.z() * 1e7)};
    return canonical.emplace(k, static_cast<int>(canonical.size())).first->second;
  };
  std::map<std::pair<int, int>, int> edges;
  for (const auto& tri : triangles) {
    const int a = key(tri[0]), b = key(tri[1]), c = key(tri[2]);
    for (auto e : {std::make_pair(a, b), std::make_pair(b, c), std::make_pair(c, a)}) {
      if (e.first > e.second) std::swap(e.first, e.second);
      ++edges[e];
    }
  }
  for (const auto& [e, n] : edges)
    if (n != 2) return false;
  return true;
}

namespace {

double triangleArea_m2(const TriMesh& m, const std::array<int, 3>& tri) {
  const Vec3& a = m.vertices[static_cast<std::size_t>(tri[0])];
  return 0.5 * (m.vertices[static_cast<std::size_t>(tri[1])] - a)
                   .cross(m.vertices[static_cast<std::size_t>(tri[2])] - a)
                   .norm();
}

std::string point(const Vec3& v) {
  std::ostringstream s;
  s.precision(6);
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

}  // namespace

void checkVertices(const TriMesh& mesh, const std::string& file, double max_coordinate_m,
                   const std::string& how) {
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int i : mesh.triangles[t]) {
      const Vec3& v = mesh.vertices[static_cast<std::size_t>(i)];
      const std::string where = "mesh file '" + file + "': face " + std::to_string(t + 1) +
                                ", vertex " + std::to_string(i + 1) + " " + point(v);
      if (!v.allFinite()) throw Error(where + " is not a finite coordinate");
      if (v.cwiseAbs().maxCoeff() > max_coordinate_m) {
        std::ostringstream limit;
        limit << max_coordinate_m;
        throw Error(where + " lies more than " + limit.str() + " m from the object's origin" + how +
                    ": no tabletop object is that large (a unit mistake? set the object's scale)");
      }
    }
}

void checkNotDegenerate(const TriMesh& mesh, const std::string& file) {
  for (const auto& tri : mesh.triangles)
    if (triangleArea_m2(mesh, tri) > 0.5e-14) return;
  if (mesh.triangles.empty()) throw Error("mesh file '" + file + "' has no faces");
  const auto& tri = mesh.triangles.front();
  throw Error("mesh file '" + file + "': all of its " + std::to_string(mesh.triangles.size()) +
              " triangles have zero area (the first, face 1: " +
              point(mesh.vertices[static_cast<std::size_t>(tri[0])]) + " " +
              point(mesh.vertices[static_cast<std::size_t>(tri[1])]) + " " +
              point(mesh.vertices[static_cast<std::size_t>(tri[2])]) + "); nothing to simulate");
}

void TriMesh::removeDegenerate() {
  std::size_t out = 0;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const auto& tri = triangles[t];
    if (triangleArea_m2(*this, tri) <= 0.5e-14) continue;
    triangles[out] = tri;
    triangle_material[out] = triangle_material[t];
    if (!triangle_owner.empty()) triangle_owner[out] = triangle_owner[t];
    ++out;
  }
  triangles.resize(out);
  triangle_material.resize(out);
  if (!triangle_owner.empty()) triangle_owner.resize(out);
}

}  // namespace pretouch::sim
