// Wavefront OBJ + MTL reader: positions, polygonal faces (fan-triangulated), materials. Texture
// coordinates, normals, groups and smoothing are read past; transparency comes from each
// material's opacity.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "object_model.hpp"
#include "pretouch/core/error.hpp"
#include "yaml_reader.hpp"

namespace pretouch::sim {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void failLine(const std::string& file, int line, const std::string& what) {
  throw Error(file + ":" + std::to_string(line) + ": " + what);
}

std::string rest(std::istringstream& in) {
  std::string s;
  std::getline(in >> std::ws, s);
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  return s;
}

double number(std::istringstream& in, const std::string& file, int line, const char* what) {
  std::string tok;
  double v = 0;
  if (!(in >> tok) || !parseReal(tok, &v))
    failLine(
        file, line,
        std::string("expected a number for ") + what + (tok.empty() ? "" : ", got '" + tok + "'"));
  return v;
}

/// Materials of one MTL file by name, with transparency from `d` (opacity) or `Tr` (1 - opacity).
std::map<std::string, Material> readMtl(const std::string& path, double transparent_below) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open material library '" + path + "'");
  std::map<std::string, Material> out;
  std::map<std::string, double> opacity;
  std::string current, text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    std::istringstream ls(text);
    std::string tag;
    if (!(ls >> tag) || tag[0] == '#') continue;
    if (tag == "newmtl") {
      current = rest(ls);
      if (current.empty()) failLine(path, line, "newmtl without a name");
      out[current].name = current;
    } else if (tag == "d" || tag == "Tr") {
      if (current.empty()) failLine(path, line, "'" + tag + "' before any newmtl");
      const double v = number(ls, path, line, tag == "d" ? "opacity d" : "transparency Tr");
      if (v < 0.0 || v > 1.0)
        failLine(path, line, tag + " " + std::to_string(v) + " outside [0, 1]");
      // `d` wins when a file gives both (several exporters write a stale Tr).
      if (tag == "d")
        opacity[current] = v;
      else if (!opacity.count(current))
        opacity[current] = 1.0 - v;
    }
  }
  for (auto& [name, m] : out) {
    auto it = opacity.find(name);
    m.transparent = it != opacity.end() && it->second < transparent_below;
    if (m.transparent) m.relative_permittivity = 6.0;  // most transparent props are glass
  }
  return out;
}

/// Index of an OBJ vertex reference "i", "i/t", "i//n" or "i/t/n" (1-based, negative = relative).
int vertexIndex(const std::string& tok, int count, const std::string& file, int line) {
  const std::string head = tok.substr(0, tok.find('/'));
  char* end = nullptr;
  const long v = std::strtol(head.c_str(), &end, 10);
  if (head.empty() || end != head.c_str() + head.size())
    failLine(file, line, "bad face vertex '" + tok + "'");
  const long idx = v > 0 ? v - 1 : count + v;
  if (v == 0 || idx < 0 || idx >= count)
    failLine(file, line,
             "face refers to vertex " + std::to_string(v) + " but only " + std::to_string(count) +
                 " vertices are defined so far");
  return static_cast<int>(idx);
}

}  // namespace

TriMesh readObj(const std::string& path, const MeshImportOptions& options) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open mesh file '" + path + "'");
  TriMesh mesh;
  std::map<std::string, Material> library;
  const int default_id = mesh.addMaterial(options.default_material);
  int current = default_id;
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    std::istringstream ls(text);
    std::string tag;
    if (!(ls >> tag) || tag[0] == '#') continue;
    if (tag == "v") {
      const double x = number(ls, path, line, "x"), y = number(ls, path, line, "y"),
                   z = number(ls, path, line, "z");
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        failLine(path, line,
                 "vertex " + std::to_string(mesh.vertices.size() + 1) +
                     " has a coordinate that is not finite");
      mesh.vertices.emplace_back(x, y, z);
    } else if (tag == "f") {
      std::vector<int> idx;
      std::string tok;
      while (ls >> tok)
        idx.push_back(vertexIndex(tok, static_cast<int>(mesh.vertices.size()), path, line));
      if (idx.size() < 3)
        failLine(path, line, "a face needs at least 3 vertices, got " + std::to_string(idx.size()));
      for (std::size_t i = 1; i + 1 < idx.size(); ++i) {
        mesh.triangles.push_back({idx[0], idx[i], idx[i + 1]});
        mesh.triangle_material.push_back(current);
      }
    } else if (tag == "mtllib") {
      const std::string name = rest(ls);
      const fs::path mtl = fs::path(path).parent_path() / name;
      try {
        for (auto& [k, m] : readMtl(mtl.string(), options.transparent_below_opacity))
          library[k] = m;
      } catch (const Error& e) {
        failLine(path, line, std::string("mtllib '") + name + "': " + e.what());
      }
    } else if (tag == "usemtl") {
      const std::string name = rest(ls);
      auto it = library.find(name);
      if (it == library.end())
        failLine(
            path, line,
            "usemtl '" + name + "' names a material no mtllib defined; add it to the .mtl file");
      current = mesh.addMaterial(it->second);
    }
    // vt, vn, o, g, s, l, p and others do not change the geometry the simulator needs.
  }
  return mesh;
}

}  // namespace pretouch::sim
