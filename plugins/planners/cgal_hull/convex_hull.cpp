// The only translation unit that compiles CGAL's convex_hull_3.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include "hull_geometry.hpp"

namespace pretouch::planning {

HullMesh convexHull(const std::vector<Vec3>& points) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = K::Point_3;
  using Mesh = CGAL::Surface_mesh<Point>;
  HullMesh out;
  if (points.size() < 4) return out;
  std::vector<Point> pts;
  pts.reserve(points.size());
  for (const Vec3& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  // A hull needs four points not in one plane; CGAL would otherwise return a polygon or segment.
  const auto first_noncoplanar = [&]() {
    for (std::size_t i = 2; i < pts.size(); ++i)
      if (!CGAL::collinear(pts[0], pts[1], pts[i]))
        for (std::size_t j = i + 1; j < pts.size(); ++j)
          if (!CGAL::coplanar(pts[0], pts[1], pts[i], pts[j])) return true;
    return false;
  };
  if (!first_noncoplanar()) return out;
  Mesh mesh;
  CGAL::convex_hull_3(pts.begin(), pts.end(), mesh);
  std::vector<int> index(mesh.number_of_vertices(), -1);
  for (auto v : mesh.vertices()) {
    const Point& p = mesh.point(v);
    index[static_cast<std::size_t>(v.idx())] = static_cast<int>(out.vertices.size());
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : mesh.faces()) {
    std::array<int, 3> tri{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      if (k < 3) tri[static_cast<std::size_t>(k)] = index[static_cast<std::size_t>(v.idx())];
      ++k;
    }
    if (k == 3) out.triangles.push_back(tri);
  }
  if (out.triangles.size() < 4) out = HullMesh{};
  return out;
}

}  // namespace pretouch::planning
