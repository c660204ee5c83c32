// STL, PLY and OFF through CGAL's polygon soup reader. Its own translation unit: CGAL's I/O
// headers are heavy and nothing else needs them.
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <vector>

#include "object_model.hpp"
#include "pretouch/core/error.hpp"

namespace pretouch::sim {

namespace {

// A binary STL holds raw floats, and CGAL's reader merges equal points through a comparison
// that NaN defeats (a NaN corner becomes some other vertex): its corners are checked here,
// before CGAL sees them. Files that are not binary STL by their size are left to CGAL.
void checkBinaryStlCorners(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char header[84];
  if (!in.read(header, sizeof header)) return;
  std::uint32_t facets = 0;
  std::memcpy(&facets, header + 80, 4);
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (ec || bytes != 84 + 50 * std::uint64_t(facets)) return;
  char record[50];
  for (std::uint32_t f = 0; f < facets && in.read(record, sizeof record); ++f)
    for (int c = 0; c < 3; ++c) {
      float xyz[3];
      std::memcpy(xyz, record + 12 + 12 * c, 12);
      if (std::isfinite(xyz[0]) && std::isfinite(xyz[1]) && std::isfinite(xyz[2])) continue;
      std::ostringstream where;
      where << "mesh file '" << path << "': binary STL facet " << f + 1 << ", corner " << c + 1
            << " (" << xyz[0] << ", " << xyz[1] << ", " << xyz[2] << ") is not a finite coordinate";
      throw Error(where.str());
    }
}

// CGAL's PLY reader adds a `property` to the last `element` without checking there is one (a
// crash on a header whose property comes first): the header's order is checked here.
void checkPlyHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool named_ply = ext == ".ply";
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) {
    // A .ply file must say so on its first line (CGAL reads on past stray bytes before it).
    if (named_ply)
      throw Error(path + ":1: a PLY file begins with the line 'ply' (truncated or not PLY)");
    return;  // not PLY: CGAL decides
  }
  bool element = false, in_vertex = false;
  std::set<std::string> vertex_coords;  // x, y, z declared as floating point on `vertex`
  for (int line_no = 2; std::getline(in, line); ++line_no) {
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "end_header") {
      // CGAL takes a vertex's x, y and z as float or double without checking them.
      if (vertex_coords.size() != 3)
        throw Error(path + ":" + std::to_string(line_no) +
                    ": the PLY 'vertex' element needs float or double properties x, y and z");
      return;
    }
    if (word == "element") {
      std::string name;
      long long count = -1;
      if (!(words >> name >> count) || count < 0)
        throw Error(path + ":" + std::to_string(line_no) +
                    ": a PLY 'element' needs a name and a count of at least 0");
      element = true;
      in_vertex = name == "vertex";
    } else if (word == "property") {
      if (!element)
        throw Error(path + ":" + std::to_string(line_no) +
                    ": a PLY 'property' before any 'element' (the header is malformed)");
      // CGAL reads a property of a type it does not know through a null buffer: refuse it.
      static const std::set<std::string> kTypes = {
          "char", "uchar", "short", "ushort", "int",   "uint",   "float",   "double",
          "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
      std::string type;
      words >> type;
      std::vector<std::string> types{type};
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type;
        types = {count_type, item_type};
      }
      std::string name;
      words >> name;
      const bool real =
          type == "float" || type == "double" || type == "float32" || type == "float64";
      if (in_vertex && real && (name == "x" || name == "y" || name == "z"))
        vertex_coords.insert(name);
      for (const std::string& t : types)
        if (!kTypes.count(t))
          throw Error(path + ":" + std::to_string(line_no) + ": PLY property type '" + t +
                      "' is not one of PLY's (char, uchar, short, ushort, int, uint, float, "
                      "double and their sized names)");
    }
  }
  throw Error(path + ": the PLY header has no end_header line (truncated or malformed)");
}

}  // namespace

TriMesh readPolygonSoup(const std::string& path, const Material& material) {
  checkBinaryStlCorners(path);
  checkPlyHeader(path);
  using K = CGAL::Simple_cartesian<double>;
  std::vector<K::Point_3> points;
  std::vector<std::vector<std::size_t>> polygons;
  bool ok = false;
  try {
    ok = CGAL::IO::read_polygon_soup(path, points, polygons, CGAL::parameters::verbose(false));
  } catch (const std::exception& e) {
    throw Error("cannot read mesh file '" + path + "': " + e.what());
  }
  if (!ok)
    throw Error("cannot read mesh file '" + path +
                "': the STL/PLY/OFF reader rejected it (truncated or malformed); open it in a mesh "
                "viewer to check");
  TriMesh m;
  const int id = m.addMaterial(material);
  for (const auto& p : points) m.vertices.emplace_back(p.x(), p.y(), p.z());
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const auto& poly = polygons[f];
    for (std::size_t i : poly)
      if (i >= points.size())
        throw Error("mesh file '" + path + "': face " + std::to_string(f) + " refers to vertex " +
                    std::to_string(i) + " of " + std::to_string(points.size()));
    if (poly.size() < 3)
      throw Error("mesh file '" + path + "': face " + std::to_string(f) +
                  " has fewer than 3 vertices");
    for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
      m.triangles.push_back(
          {static_cast<int>(poly[0]), static_cast<int>(poly[i]), static_cast<int>(poly[i + 1])});
      m.triangle_material.push_back(id);
    }
  }
  // A binary STL stores raw floats: NaN and infinity arrive unchecked.
  checkVertices(m, path, std::numeric_limits<double>::infinity());
  return m;
}

}  // namespace pretouch::sim
