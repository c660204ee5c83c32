// STL, PLY and OFF through CGAL's polygon soup reader. Its own translation unit: CGAL's I/O
// headers are heavy and nothing else needs them.
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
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

// A PLY list is sized from its count before its items are read; a count type of 8 or 16
// unsigned bits bounds it, any other (a signed -1 becomes 2^64 - 1) is checked by walking the
// body here.
struct PlyProperty {
  std::string type;        // scalar type, or the item type of a list
  std::string count_type;  // empty for a scalar
  std::string name;
  int line = 0;  // in the header
};
struct PlyElement {
  std::string name;
  int line = 0;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

int plyTypeBytes(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "double" || t == "float64") return 8;
  return 4;  // int, uint, float and their sized names (the header check refuses the rest)
}

// Reads one binary PLY number of type `t` as a double (its byte order given by `big`).
bool readPlyBinary(std::istream& in, const std::string& t, bool big, double& value) {
  const int n = plyTypeBytes(t);
  unsigned char b[8];
  if (!in.read(reinterpret_cast<char*>(b), n)) return false;
  if (big) std::reverse(b, b + n);  // to the little-endian order of the machines we run on
  const bool is_signed =
      t == "char" || t == "int8" || t == "short" || t == "int16" || t == "int" || t == "int32";
  if (t == "float" || t == "float32") {
    float f;
    std::memcpy(&f, b, 4);
    value = f;
  } else if (t == "double" || t == "float64") {
    std::memcpy(&value, b, 8);
  } else {
    std::uint64_t u = 0;
    std::memcpy(&u, b, static_cast<std::size_t>(n));
    if (is_signed && (b[n - 1] & 0x80)) u |= ~std::uint64_t(0) << (8 * n);
    value = is_signed ? double(static_cast<std::int64_t>(u)) : double(u);
  }
  return true;
}

void checkPlyListCounts(const std::string& path, std::uintmax_t file_bytes, std::istream& in,
                        const std::string& format, const std::vector<PlyElement>& elements) {
  const double bytes = static_cast<double>(file_bytes);
  const bool ascii = format == "ascii", big = format == "binary_big_endian";
  for (std::size_t e = 0; e < elements.size(); ++e)
    for (long long row = 0; !elements[e].properties.empty() && row < elements[e].count; ++row)
      for (const PlyProperty& p : elements[e].properties) {
        double v = 0;
        const bool list = !p.count_type.empty();
        const bool ok =
            ascii ? bool(in >> v) : readPlyBinary(in, list ? p.count_type : p.type, big, v);
        if (!ok) return;  // truncated: CGAL's reader says so
        if (!list) continue;
        if (!(v >= 0 && v <= bytes)) {
          std::ostringstream what;
          what << "mesh file '" << path << "': a PLY list in row " << row + 1 << " of element "
               << e + 1 << " has a count of " << v << " in a file of " << long(bytes)
               << " bytes: the file is corrupt";
          throw Error(what.str());
        }
        for (long long i = 0; i < static_cast<long long>(v); ++i)
          if (!(ascii ? bool(in >> v) : readPlyBinary(in, p.type, big, v))) return;
      }
}

// CGAL's PLY reader trusts the header: it adds a `property` to the last `element` without
// checking there is one, reads a type it does not know through a null buffer, and takes the x, y
// and z of every 'vertex' (or 'vertices') element as floating point without checking. Each is
// a crash on a malformed header, so the header is checked here first.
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
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  static const std::set<std::string> kTypes = {
      "char", "uchar", "short", "ushort", "int",   "uint",   "float",   "double",
      "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
  static const std::set<std::string> kReal = {"float", "double", "float32", "float64"};
  static const std::set<std::string> kBoundedCount = {"uchar", "uint8", "ushort", "uint16"};
  bool lists_unbounded = false;
  std::string format;
  std::vector<PlyElement> elements;
  for (int line_no = 2; std::getline(in, line); ++line_no) {
    const std::string at = path + ":" + std::to_string(line_no) + ": ";
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "end_header") {
      const auto vertices = [](const PlyElement& e) {
        return e.name == "vertex" || e.name == "vertices";
      };
      if (std::none_of(elements.begin(), elements.end(), vertices))
        throw Error(at + "the PLY header declares no 'vertex' element");
      for (const PlyElement& e : elements) {
        if (!vertices(e)) continue;
        for (const char* axis : {"x", "y", "z"}) {
          const auto p = std::find_if(e.properties.begin(), e.properties.end(),
                                      [&](const PlyProperty& q) { return q.name == axis; });
          if (p == e.properties.end() || !p->count_type.empty() || !kReal.count(p->type))
            throw Error(path + ":" + std::to_string(p == e.properties.end() ? e.line : p->line) +
                        ": the PLY '" + e.name +
                        "' element needs float or double properties x, y and z");
        }
      }
      if (lists_unbounded) checkPlyListCounts(path, bytes, in, format, elements);
      return;
    }
    if (word == "format") {
      words >> format;
    } else if (word == "element") {
      PlyElement e;
      e.line = line_no;
      if (!(words >> e.name >> e.count) || e.count < 0)
        throw Error(at + "a PLY 'element' needs a name and a count of at least 0");
      // Every row of an element takes at least a byte, and CGAL steps through every row.
      if (static_cast<std::uintmax_t>(e.count) > bytes)
        throw Error(at + "PLY element '" + e.name + "' counts " + std::to_string(e.count) +
                    " rows in a file of " + std::to_string(bytes) + " bytes: the file is corrupt");
      for (const PlyElement& before : elements)
        if (before.name == e.name)
          throw Error(at + "a second PLY element named '" + e.name + "' (the header is malformed)");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty())
        throw Error(at + "a PLY 'property' before any 'element' (the header is malformed)");
      PlyProperty p;
      p.line = line_no;
      words >> p.type;
      std::vector<std::string> types{p.type};
      if (p.type == "list") {
        words >> p.count_type >> p.type;
        types = {p.count_type, p.type};
        lists_unbounded |= !kBoundedCount.count(p.count_type);
      }
      words >> p.name;
      for (const std::string& t : types)
        if (!kTypes.count(t))
          throw Error(at + "PLY property type '" + t +
                      "' is not one of PLY's (char, uchar, short, ushort, int, uint, float, "
                      "double and their sized names)");
      for (const PlyProperty& before : elements.back().properties)
        if (before.name == p.name)
          throw Error(at + "a second PLY property named '" + p.name + "' on element '" +
                      elements.back().name + "' (the header is malformed)");
      elements.back().properties.push_back(p);
    }
  }
  throw Error(path + ": the PLY header has no end_header line (truncated or malformed)");
}

// CGAL's readers size their arrays from counts in the file before reading what they count (an
// OFF header's vertex and face counts, a face's vertex count): a count of 10^18 in a 100-byte
// file is an allocation that fails or swallows the machine. No count in a file can exceed its
// length in bytes, so the ranges handed to CGAL refuse to grow past that.
thread_local std::uintmax_t tFileBytes = 0;
thread_local const std::string* tFilePath = nullptr;

template <class T>
struct FileBoundedVector : std::vector<T> {
  void resize(std::size_t n) {
    if (n > tFileBytes)
      throw Error("mesh file '" + *tFilePath + "' gives a count of " + std::to_string(n) +
                  " (of vertices, faces or a face's corners) in a file of " +
                  std::to_string(tFileBytes) + " bytes: the file is corrupt");
    std::vector<T>::resize(n);
  }
};

}  // namespace

TriMesh readPolygonSoup(const std::string& path, const Material& material) {
  checkBinaryStlCorners(path);
  checkPlyHeader(path);
  using K = CGAL::Simple_cartesian<double>;
  FileBoundedVector<K::Point_3> points;
  FileBoundedVector<FileBoundedVector<std::size_t>> polygons;
  std::error_code ec;
  tFileBytes = std::filesystem::file_size(path, ec);
  tFilePath = &path;
  bool ok = false;
  try {
    ok = CGAL::IO::read_polygon_soup(path, points, polygons, CGAL::parameters::verbose(false));
  } catch (const Error&) {
    throw;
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
