// STL, PLY and OFF through CGAL's polygon soup reader. Its own translation unit: CGAL's I/O
// headers are heavy and nothing else needs them.
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <array>
#include <vector>

#include "object_model.hpp"
#include "pretouch/core/error.hpp"

namespace pretouch::sim {

TriMesh readPolygonSoup(const std::string& path, const Material& material) {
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
  return m;
}

}  // namespace pretouch::sim
