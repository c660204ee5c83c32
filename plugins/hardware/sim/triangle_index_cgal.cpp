// The only translation unit that compiles CGAL's AABB tree.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>

#include "triangle_index.hpp"

namespace pretouch::sim {

namespace {
// Plain double arithmetic: ray casting for sensors does not need exact predicates, and the
// filtered kernels cost about twice the time per ray.
using K = CGAL::Simple_cartesian<double>;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

K::Point_3 pt(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}
Vec3 vec(const K::Point_3& p) {
  return {p.x(), p.y(), p.z()};
}

// Distance along the ray to an intersection (a point, or the near end of a coplanar segment).
template <class Variant>
double along(const Variant& v, const Vec3& o, const Vec3& d) {
  if (const K::Point_3* p = boost::get<K::Point_3>(&v)) return (vec(*p) - o).dot(d);
  if (const K::Segment_3* s = boost::get<K::Segment_3>(&v))
    return std::min((vec(s->source()) - o).dot(d), (vec(s->target()) - o).dot(d));
  return -1.0;
}
}  // namespace

struct TriangleIndex::Impl {
  std::vector<Triangle> triangles;
  Tree tree;
};

TriangleIndex::TriangleIndex(const std::vector<Vec3>& vertices,
                             const std::vector<std::array<int, 3>>& tris)
    : impl_(std::make_unique<Impl>()) {
  impl_->triangles.reserve(tris.size());
  for (const auto& t : tris)
    impl_->triangles.emplace_back(pt(vertices[static_cast<std::size_t>(t[0])]),
                                  pt(vertices[static_cast<std::size_t>(t[1])]),
                                  pt(vertices[static_cast<std::size_t>(t[2])]));
  if (impl_->triangles.empty()) return;
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  // Built now, not lazily on the first distance query, so that const queries never write.
  impl_->tree.accelerate_distance_queries();
}

TriangleIndex::~TriangleIndex() = default;
TriangleIndex::TriangleIndex(TriangleIndex&&) noexcept = default;
TriangleIndex& TriangleIndex::operator=(TriangleIndex&&) noexcept = default;

bool TriangleIndex::empty() const {
  return impl_->triangles.empty();
}

TriangleIndex::Hit TriangleIndex::firstHit(const Vec3& o, const Vec3& d, double max_t) const {
  Hit h;
  if (empty()) return h;
  const K::Ray_3 ray(pt(o), K::Vector_3(d.x(), d.y(), d.z()));
  const auto r = impl_->tree.first_intersection(ray);
  if (!r) return h;
  const double t = along(r->first, o, d);
  if (t < 0.0 || t > max_t) return h;
  h.hit = true;
  h.t = t;
  h.triangle = static_cast<int>(r->second - impl_->triangles.cbegin());
  return h;
}

std::vector<TriangleIndex::Hit> TriangleIndex::allHits(const Vec3& o, const Vec3& d,
                                                       double max_t) const {
  std::vector<Hit> out;
  if (empty()) return out;
  const K::Ray_3 ray(pt(o), K::Vector_3(d.x(), d.y(), d.z()));
  using Result = Tree::Intersection_and_primitive_id<K::Ray_3>::Type;
  std::vector<Result> found;
  impl_->tree.all_intersections(ray, std::back_inserter(found));
  for (const auto& r : found) {
    const double t = along(r.first, o, d);
    if (t < 0.0 || t > max_t) continue;
    out.push_back({true, t, static_cast<int>(r.second - impl_->triangles.cbegin())});
  }
  std::sort(out.begin(), out.end(), [](const Hit& a, const Hit& b) { return a.t < b.t; });
  // A ray through a shared edge or vertex meets every triangle around it at the same distance:
  // that is one crossing of the surface, not several.
  std::vector<Hit> merged;
  for (const Hit& h : out)
    if (merged.empty() || h.t - merged.back().t > 1e-9 * std::max(1.0, h.t)) merged.push_back(h);
  return merged;
}

TriangleIndex::Hit TriangleIndex::closestPoint(const Vec3& p, Vec3* point) const {
  Hit h;
  if (empty()) return h;
  const auto r = impl_->tree.closest_point_and_primitive(pt(p));
  h.hit = true;
  h.triangle = static_cast<int>(r.second - impl_->triangles.cbegin());
  if (point) *point = vec(r.first);
  h.t = (vec(r.first) - p).norm();
  return h;
}

}  // namespace pretouch::sim
