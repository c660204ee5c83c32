// A bounding volume hierarchy over the scene's triangles, in double precision.
//
// The sim casts a ray per camera pixel (twice where the lateral noise grows), 37 rays and one
// closest-point query per pretouch sample, and a fan of rays per judged grasp: about a fifth of
// a trial's time went into them. CGAL's AABB tree answers them as this does, but its
// first_intersection keeps a heap per ray and ignores how far the caller looks; this tree visits
// the nearer child first and prunes at the nearest hit so far (or the caller's limit), 2-5x
// faster per query (bench_ray_cast prints both on every shipped object).
#include <algorithm>
#include <cmath>
#include <limits>

#include "triangle_index.hpp"

namespace pretouch::sim {

namespace {

constexpr int kLeafSize = 4;
constexpr int kBins = 12;
// Past this depth the build splits at the median, which halves what is left: the tree is at
// most kSahDepth + 32 deep for fewer than 2^32 triangles, and a depth-first traversal that
// pushes both children of a node holds at most one entry per level plus one.
constexpr int kSahDepth = 64;
constexpr int kMaxStack = kSahDepth + 34;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Aabb {
  Vec3 lo = Vec3::Constant(kInf), hi = Vec3::Constant(-kInf);
  void grow(const Vec3& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); }
  void grow(const Aabb& b) { lo = lo.cwiseMin(b.lo), hi = hi.cwiseMax(b.hi); }
  double area() const {
    if (!(hi.x() >= lo.x())) return 0.0;
    const Vec3 e = hi - lo;
    return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
  }
  /// Squared distance from p to the box (0 inside).
  double squaredDistance(const Vec3& p) const {
    return (lo - p).cwiseMax(p - hi).cwiseMax(0.0).squaredNorm();
  }
};

// Entry distance of the ray into the box, or +inf if it misses within [0, t_max]. A ray parallel
// to an axis (a zero, or minus zero, component) is inside that slab or not at all: the general
// formula would give 0 * inf there.
inline double slab(const Aabb& b, const Vec3& o, const Vec3& inv_d, double t_max) {
  double t0 = 0.0, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    if (std::isinf(inv_d[a])) {
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return kInf;
      continue;
    }
    double n = (b.lo[a] - o[a]) * inv_d[a], f = (b.hi[a] - o[a]) * inv_d[a];
    if (n > f) std::swap(n, f);
    t0 = n > t0 ? n : t0;  // a NaN (a non-finite ray) leaves the bounds as they were
    t1 = f < t1 ? f : t1;
    if (t0 > t1) return kInf;
  }
  return t0;
}

// Closest point to p on triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5).
Vec3 closestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

struct TriangleIndex::Impl {
  struct Tri {
    Vec3 a, ab, ac;  // a vertex and the two edges from it (what the ray test needs)
  };
  struct Node {
    Aabb box;
    int first = 0;  // a leaf: its first triangle in `order`; an inner node: its left child
    int count = 0;  // triangles of a leaf; 0 for an inner node (right child is first + 1)
  };
  std::vector<Tri> tris;
  std::vector<int> order;  // triangle indices, each leaf's contiguous
  std::vector<Node> nodes;

  /// Makes nodes[id] the node of order[begin, end), and its subtree.
  void fill(int id, int begin, int end, int depth, const std::vector<Aabb>& boxes,
            const std::vector<Vec3>& centre);

  /// Ray against triangle i: the distance t >= 0 along the ray, or +inf. Edges count as hits
  /// with a relative tolerance, so that a ray through a shared edge is not lost between the
  /// two triangles (allHits() merges the double hit).
  double rayTriangle(int i, const Vec3& o, const Vec3& d) const {
    const Tri& t = tris[static_cast<std::size_t>(i)];
    const Vec3 p = d.cross(t.ac);
    const double det = t.ab.dot(p);
    if (std::abs(det) < 1e-300) return kInf;  // the ray lies in the triangle's plane
    const double inv = 1.0 / det;
    const Vec3 s = o - t.a;
    const double u = s.dot(p) * inv;
    constexpr double eps = 1e-12;
    if (u < -eps || u > 1.0 + eps) return kInf;
    const Vec3 q = s.cross(t.ab);
    const double v = d.dot(q) * inv;
    if (v < -eps || u + v > 1.0 + eps) return kInf;
    const double dist = t.ac.dot(q) * inv;
    return dist >= 0.0 ? dist : kInf;
  }
};

void TriangleIndex::Impl::fill(int id, int begin, int end, int depth,
                               const std::vector<Aabb>& boxes, const std::vector<Vec3>& centre) {
  auto tri = [&](int k) { return static_cast<std::size_t>(order[static_cast<std::size_t>(k)]); };
  Aabb box, cbox;
  for (int k = begin; k < end; ++k) box.grow(boxes[tri(k)]), cbox.grow(centre[tri(k)]);
  nodes[static_cast<std::size_t>(id)].box = box;
  const int n = end - begin;
  int axis = 0;
  (cbox.hi - cbox.lo).maxCoeff(&axis);
  const double lo = cbox.lo[axis], extent = cbox.hi[axis] - cbox.lo[axis];
  if (n <= kLeafSize || !(extent > 0.0)) {
    nodes[static_cast<std::size_t>(id)].first = begin;
    nodes[static_cast<std::size_t>(id)].count = n;
    return;
  }
  int* const first = order.data() + begin;
  int* const last = order.data() + end;
  auto along = [&](int t) { return centre[static_cast<std::size_t>(t)][axis]; };
  int mid = begin + n / 2;
  if (depth >= kSahDepth) {
    std::nth_element(first, order.data() + mid, last,
                     [&](int a, int b) { return along(a) < along(b); });
  } else {
    // Binned surface-area heuristic along the widest axis of the centres.
    auto binOf = [&](int t) {
      return std::clamp(static_cast<int>(kBins * (along(t) - lo) / extent), 0, kBins - 1);
    };
    Aabb bin_box[kBins];
    int bin_count[kBins] = {};
    for (int k = begin; k < end; ++k) {
      const int b = binOf(order[static_cast<std::size_t>(k)]);
      bin_box[b].grow(boxes[tri(k)]);
      ++bin_count[b];
    }
    double right_area[kBins] = {};
    int right_count[kBins] = {};
    Aabb acc;
    int cnt = 0;
    for (int b = kBins - 1; b > 0; --b) {
      acc.grow(bin_box[b]);
      cnt += bin_count[b];
      right_area[b] = acc.area();
      right_count[b] = cnt;
    }
    double best_cost = kInf;
    int best_split = -1;
    acc = Aabb();
    cnt = 0;
    for (int b = 1; b < kBins; ++b) {
      acc.grow(bin_box[b - 1]);
      cnt += bin_count[b - 1];
      if (cnt == 0 || right_count[b] == 0) continue;
      const double cost = acc.area() * cnt + right_area[b] * right_count[b];
      if (cost < best_cost) best_cost = cost, best_split = b;
    }
    if (best_split > 0)
      mid = static_cast<int>(
          std::partition(first, last, [&](int t) { return binOf(t) < best_split; }) - order.data());
    if (mid == begin || mid == end) {  // every centre in one bin
      mid = begin + n / 2;
      std::nth_element(first, order.data() + mid, last,
                       [&](int a, int b) { return along(a) < along(b); });
    }
  }
  // The children sit side by side (the right one at left + 1), each subtree after them.
  const int left = static_cast<int>(nodes.size());
  nodes.emplace_back(), nodes.emplace_back();
  nodes[static_cast<std::size_t>(id)].first = left;
  nodes[static_cast<std::size_t>(id)].count = 0;
  fill(left, begin, mid, depth + 1, boxes, centre);
  fill(left + 1, mid, end, depth + 1, boxes, centre);
}

TriangleIndex::TriangleIndex(const std::vector<Vec3>& vertices,
                             const std::vector<std::array<int, 3>>& triangles)
    : impl_(std::make_unique<Impl>()) {
  const std::size_t n = triangles.size();
  if (n == 0) return;
  std::vector<Aabb> boxes(n);
  std::vector<Vec3> centre(n);
  impl_->tris.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& a = vertices[static_cast<std::size_t>(triangles[i][0])];
    const Vec3& b = vertices[static_cast<std::size_t>(triangles[i][1])];
    const Vec3& c = vertices[static_cast<std::size_t>(triangles[i][2])];
    impl_->tris.push_back({a, b - a, c - a});
    boxes[i].grow(a), boxes[i].grow(b), boxes[i].grow(c);
    centre[i] = (a + b + c) / 3.0;
  }
  impl_->order.resize(n);
  for (std::size_t i = 0; i < n; ++i) impl_->order[i] = static_cast<int>(i);
  impl_->nodes.reserve(2 * n + 1);
  impl_->nodes.emplace_back();
  impl_->fill(0, 0, static_cast<int>(n), 0, boxes, centre);
}

TriangleIndex::~TriangleIndex() = default;
TriangleIndex::TriangleIndex(TriangleIndex&&) noexcept = default;
TriangleIndex& TriangleIndex::operator=(TriangleIndex&&) noexcept = default;

bool TriangleIndex::empty() const {
  return impl_->tris.empty();
}

TriangleIndex::Hit TriangleIndex::firstHit(const Vec3& o, const Vec3& d, double max_t) const {
  Hit h;
  if (empty() || !(max_t >= 0.0)) return h;
  const Impl& m = *impl_;
  const Vec3 inv = d.cwiseInverse();
  double best = max_t;
  struct Entry {
    int node;
    double t;  // where the ray enters the node's box
  };
  Entry stack[kMaxStack];
  int top = 0;
  const double t_root = slab(m.nodes[0].box, o, inv, best);
  if (t_root == kInf) return h;
  stack[top++] = {0, t_root};
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.t > best) continue;  // a nearer hit was found after this node was pushed
    const Impl::Node& node = m.nodes[static_cast<std::size_t>(e.node)];
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        const int tri = m.order[static_cast<std::size_t>(k)];
        const double t = m.rayTriangle(tri, o, d);
        // Ties go to the lower index, so that the answer does not depend on the visiting order.
        if (h.hit ? (t < best || (t == best && tri < h.triangle)) : t <= best) {
          best = t;
          h.hit = true, h.t = t, h.triangle = tri;
        }
      }
      continue;
    }
    const int l = node.first, r = node.first + 1;
    const double tl = slab(m.nodes[static_cast<std::size_t>(l)].box, o, inv, best);
    const double tr = slab(m.nodes[static_cast<std::size_t>(r)].box, o, inv, best);
    // The nearer child goes on top, so it is searched first and prunes the farther one.
    if (tl <= tr) {
      if (tr != kInf) stack[top++] = {r, tr};
      if (tl != kInf) stack[top++] = {l, tl};
    } else {
      if (tl != kInf) stack[top++] = {l, tl};
      if (tr != kInf) stack[top++] = {r, tr};
    }
  }
  return h;
}

std::vector<TriangleIndex::Hit> TriangleIndex::allHits(const Vec3& o, const Vec3& d,
                                                       double max_t) const {
  std::vector<Hit> out;
  if (empty() || !(max_t >= 0.0)) return out;
  const Impl& m = *impl_;
  const Vec3 inv = d.cwiseInverse();
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const Impl::Node& node = m.nodes[static_cast<std::size_t>(stack.back())];
    stack.pop_back();
    if (slab(node.box, o, inv, max_t) == kInf) continue;
    if (node.count == 0) {
      stack.push_back(node.first + 1), stack.push_back(node.first);
      continue;
    }
    for (int k = node.first; k < node.first + node.count; ++k) {
      const int tri = m.order[static_cast<std::size_t>(k)];
      const double t = m.rayTriangle(tri, o, d);
      if (t <= max_t) out.push_back({true, t, tri});
    }
  }
  std::sort(out.begin(), out.end(), [](const Hit& a, const Hit& b) {
    return a.t < b.t || (a.t == b.t && a.triangle < b.triangle);
  });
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
  const Impl& m = *impl_;
  double best = kInf;  // squared distance
  Vec3 best_q = Vec3::Zero();
  int stack[kMaxStack];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Impl::Node& node = m.nodes[static_cast<std::size_t>(stack[--top])];
    if (node.box.squaredDistance(p) > best) continue;
    if (node.count > 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        const int tri = m.order[static_cast<std::size_t>(k)];
        const Impl::Tri& t = m.tris[static_cast<std::size_t>(tri)];
        const Vec3 q = closestOnTriangle(p, t.a, t.a + t.ab, t.a + t.ac);
        const double d2 = (q - p).squaredNorm();
        if (d2 < best || (d2 == best && tri < h.triangle)) {
          best = d2, best_q = q;
          h.hit = true, h.triangle = tri;
        }
      }
      continue;
    }
    const int l = node.first, r = node.first + 1;
    const double dl = m.nodes[static_cast<std::size_t>(l)].box.squaredDistance(p);
    const double dr = m.nodes[static_cast<std::size_t>(r)].box.squaredDistance(p);
    if (dl <= dr) {
      stack[top++] = r, stack[top++] = l;
    } else {
      stack[top++] = l, stack[top++] = r;
    }
  }
  h.t = std::sqrt(best);
  if (point) *point = best_q;
  return h;
}

}  // namespace pretouch::sim
