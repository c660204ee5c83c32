// The triangle index against brute force: every query over every triangle, on every shipped
// object and on inputs that break naive trees (one triangle, a stack of identical triangles,
// degenerate triangles, rays along an axis, rays through shared edges).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "scene.hpp"
#include "sim_world.hpp"
#include "test_util.hpp"
#include "triangle_index.hpp"

using namespace pretouch;
using namespace pretouch::sim;
using pretouch::sim::test::sourceConfig;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Soup {
  std::vector<Vec3> v;
  std::vector<std::array<int, 3>> t;
};

// Ray against one triangle, written independently of the index (barycentric solve by Cramer's
// rule in long double, edges inclusive).
double bruteRay(const Soup& s, int i, const Vec3& o, const Vec3& d) {
  using L = long double;
  const Vec3 &a = s.v[s.t[i][0]], &b = s.v[s.t[i][1]], &c = s.v[s.t[i][2]];
  const Eigen::Matrix<L, 3, 1> e1 = (b - a).cast<L>(), e2 = (c - a).cast<L>(), dd = d.cast<L>(),
                               r = (o - a).cast<L>();
  Eigen::Matrix<L, 3, 3> m;
  m.col(0) = -dd, m.col(1) = e1, m.col(2) = e2;
  const L det = m.determinant();
  if (std::abs(det) < 1e-30L) return kInf;
  const Eigen::Matrix<L, 3, 1> x = m.inverse() * r;  // (t, u, v)
  const L eps = 1e-9L;
  if (x(1) < -eps || x(2) < -eps || x(1) + x(2) > 1 + eps || x(0) < 0) return kInf;
  return static_cast<double>(x(0));
}

double bruteFirst(const Soup& s, const Vec3& o, const Vec3& d, double max_t) {
  double best = kInf;
  for (int i = 0; i < static_cast<int>(s.t.size()); ++i) {
    const double t = bruteRay(s, i, o, d);
    if (t <= max_t) best = std::min(best, t);
  }
  return best;
}

double bruteClosest(const Soup& s, const Vec3& p) {
  // Dense barycentric sampling would be approximate; instead the exact distance to each
  // triangle from the point's projection, clamped to the edges when it falls outside.
  double best = kInf;
  for (const auto& tri : s.t) {
    const Vec3 &a = s.v[tri[0]], &b = s.v[tri[1]], &c = s.v[tri[2]];
    const Vec3 n = (b - a).cross(c - a);
    auto seg = [&](const Vec3& x, const Vec3& y) {
      const Vec3 e = y - x;
      const double l2 = e.squaredNorm();
      const double u = l2 > 0 ? std::clamp((p - x).dot(e) / l2, 0.0, 1.0) : 0.0;
      return (x + u * e - p).norm();
    };
    double d = std::min({seg(a, b), seg(b, c), seg(c, a)});
    if (n.squaredNorm() > 0) {
      const Vec3 nn = n.normalized();
      const Vec3 q = p - nn * (p - a).dot(nn);
      const bool inside = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                          (a - c).cross(q - c).dot(n) >= 0;
      if (inside) d = std::min(d, (q - p).norm());
    }
    best = std::min(best, d);
  }
  return best;
}

Soup soupOf(const TriMesh& m) {
  return {m.vertices, m.triangles};
}

// Random rays from around the mesh's bounds towards points inside them; at least
// `min_hit_fraction` of them meet a triangle (a check that the rays test something).
void checkAgainstBruteForce(const Soup& s, int rays, unsigned seed, double min_hit_fraction) {
  const TriangleIndex index(s.v, s.t);
  Vec3 lo = Vec3::Constant(kInf), hi = -lo;
  for (const Vec3& p : s.v) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  const Vec3 margin = Vec3::Constant(0.05 + 0.2 * (hi - lo).maxCoeff());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto inBox = [&](const Vec3& a, const Vec3& b) {
    return Vec3(a + (b - a).cwiseProduct(Vec3(u(rng), u(rng), u(rng))));
  };
  int hits = 0;
  for (int k = 0; k < rays; ++k) {
    const Vec3 o = inBox(lo - margin, hi + margin);
    Vec3 d = inBox(lo, hi) - o;
    if (k % 7 == 0) d = Vec3::Unit(k % 3) * (k % 2 ? 1.0 : -1.0);  // along an axis
    d.normalize();
    const double max_t = k % 5 == 0 ? 0.5 * (hi - lo).norm() : 10.0;
    const double want = bruteFirst(s, o, d, max_t);
    const TriangleIndex::Hit got = index.firstHit(o, d, max_t);
    ASSERT_EQ(got.hit, want < kInf) << "ray " << k << " t " << want;
    if (got.hit) {
      ++hits;
      EXPECT_NEAR(got.t, want, 1e-9) << "ray " << k;
      EXPECT_NEAR(bruteRay(s, got.triangle, o, d), got.t, 1e-9) << "ray " << k;
      const auto all = index.allHits(o, d, max_t);
      ASSERT_FALSE(all.empty());
      EXPECT_NEAR(all.front().t, want, 1e-9);
      for (std::size_t i = 1; i < all.size(); ++i) EXPECT_GT(all[i].t, all[i - 1].t);
    } else {
      EXPECT_TRUE(index.allHits(o, d, max_t).empty());
    }
    Vec3 q;
    const TriangleIndex::Hit c = index.closestPoint(o, &q);
    ASSERT_TRUE(c.hit);
    EXPECT_NEAR(c.t, bruteClosest(s, o), 1e-9) << "point " << k;
    EXPECT_NEAR((q - o).norm(), c.t, 1e-12);
  }
  EXPECT_GE(hits, min_hit_fraction * rays);
}

}  // namespace

TEST(TriangleIndex, AgreesWithBruteForceOnEveryShippedObject) {
  for (const char* name :
       {"coffee_press", "press_jug", "juice_bottle", "box", "mug", "clear_tumbler"}) {
    SCOPED_TRACE(name);
    const Scene scene = loadScene(sourceConfig(std::string("scenes/") + name + ".yaml"));
    const auto world = SimWorld::fromScene(scene, scene.nominalPoses());
    checkAgainstBruteForce(soupOf(world->mesh()), 400, 11, 0.25);
  }
}

TEST(TriangleIndex, DegenerateInputsGiveAnswersNotCrashes) {
  // One triangle.
  Soup one{{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}, {{0, 1, 2}}};
  checkAgainstBruteForce(one, 200, 1, 0.25);
  // A thousand copies of the same triangle: every centre in one place, no split possible.
  Soup stack = one;
  for (int i = 0; i < 1000; ++i) stack.t.push_back({0, 1, 2});
  const TriangleIndex s(stack.v, stack.t);
  const TriangleIndex::Hit h = s.firstHit(Vec3(0.2, 0.2, 1), Vec3(0, 0, -1), 5.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 1.0, 1e-12);
  EXPECT_EQ(h.triangle, 0);  // of equal hits, the lowest index
  EXPECT_EQ(s.allHits(Vec3(0.2, 0.2, 1), Vec3(0, 0, -1), 5.0).size(), 1u);
  // Zero-area triangles (a point, a segment) beside a real one; a row of 100 000 thin slivers
  // along one axis (a deep tree).
  Soup odd = one;
  odd.v.push_back(Vec3(2, 2, 2));
  odd.v.push_back(Vec3(3, 3, 3));
  odd.t.push_back({3, 3, 3});
  odd.t.push_back({3, 4, 4});
  checkAgainstBruteForce(odd, 200, 2, 0.0);  // the bounds reach the point: few rays hit
  Soup row;
  for (int i = 0; i < 100000; ++i) {
    const double x = 1e-3 * i * i;  // ever wider gaps: a lopsided split at every level
    row.v.push_back(Vec3(x, 0, 0)), row.v.push_back(Vec3(x + 1e-4, 0, 0));
    row.v.push_back(Vec3(x, 1, 0));
    row.t.push_back({3 * i, 3 * i + 1, 3 * i + 2});
  }
  const TriangleIndex r(row.v, row.t);
  const TriangleIndex::Hit far =
      r.firstHit(Vec3(1e-3 * 99999.0 * 99999.0 + 5e-5, 0.1, 1), Vec3(0, 0, -1), 2.0);
  ASSERT_TRUE(far.hit);
  EXPECT_EQ(far.triangle, 99999);
  // Empty, and non-finite queries.
  const TriangleIndex none({}, {});
  EXPECT_FALSE(none.firstHit(Vec3::Zero(), Vec3::UnitZ(), 1.0).hit);
  EXPECT_FALSE(none.closestPoint(Vec3::Zero(), nullptr).hit);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const TriangleIndex idx(one.v, one.t);
  EXPECT_FALSE(idx.firstHit(Vec3(nan, 0, 0), Vec3::UnitZ(), 1.0).hit);
  EXPECT_FALSE(idx.firstHit(Vec3(0.2, 0.2, 1), Vec3(0, 0, -1), nan).hit);
  EXPECT_TRUE(idx.allHits(Vec3(0.2, 0.2, 1), Vec3(nan, 0, -1), 5.0).empty());
  EXPECT_FALSE(idx.closestPoint(Vec3(nan, 0, 0), nullptr).hit);
}

TEST(TriangleIndex, RaysThroughEdgesAndCornersAndAlongAxesAreOneHit) {
  // Two triangles of a square meet on its diagonal; the ray goes through the diagonal.
  Soup sq{{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)}, {{0, 1, 2}, {0, 2, 3}}};
  const TriangleIndex idx(sq.v, sq.t);
  for (double x : {0.1, 0.37, 0.5, 0.93}) {
    const TriangleIndex::Hit h = idx.firstHit(Vec3(x, x, 2), Vec3(0, 0, -1), 5.0);
    ASSERT_TRUE(h.hit) << x;
    EXPECT_NEAR(h.t, 2.0, 1e-12);
    EXPECT_EQ(h.triangle, 0);
    EXPECT_EQ(idx.allHits(Vec3(x, x, 2), Vec3(0, 0, -1), 5.0).size(), 1u);
  }
  // Straight down onto a corner, and along the square's edge: the ray lies on the boundary
  // planes of the boxes around it, and -UnitZ has minus-zero components.
  for (const Vec3& o : {Vec3(0, 0, 2), Vec3(1, 1, 2), Vec3(1, 0.5, 2), Vec3(0.5, 0, 2)}) {
    const TriangleIndex::Hit h = idx.firstHit(o, -Vec3::UnitZ(), 5.0);
    ASSERT_TRUE(h.hit) << o.transpose();
    EXPECT_NEAR(h.t, 2.0, 1e-12);
    EXPECT_EQ(idx.allHits(o, -Vec3::UnitZ(), 5.0).size(), 1u) << o.transpose();
  }
  EXPECT_FALSE(idx.firstHit(Vec3(1.5, 0.5, 2), -Vec3::UnitZ(), 5.0).hit);
  EXPECT_FALSE(idx.firstHit(Vec3(-1, 0.5, 0), Vec3::UnitX(), 5.0).hit);  // in their plane: no hit
}
