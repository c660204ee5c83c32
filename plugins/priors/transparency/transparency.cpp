#include "transparency.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "pretouch/priors/depth_bound.hpp"
#include "pretouch/priors/prior_common.hpp"

namespace pretouch::plugins {

using priors::Sensed;

void TransparencyPrior::Settings::bind(ParamBinder& b) {
  b.real("decay_per_m", decay_per_m, "1/m", 0.0, 1000.0,
         "lambda_trans: p = p0 exp(-lambda x), x from the occupied cell");
  b.real("extent_m", extent_m, "m", 0.0, 1.0,
         "How far the columns rise and fall along the table normal");
  b.real("min_p", min_p, "", 0.5, 1.0, "A column stops once p falls to this");
  b.integer("min_shadow_cells", min_shadow_cells, 1, 1e7,
            "Shadow clusters with fewer grid points are noise");
  b.integer("shadow_link_cells", shadow_link_cells, 1, 20,
            "Shadow grid points this many cells apart belong to one cluster");
  b.real("shadow_seed_p", shadow_seed_p, "", 0.5, 1.0,
         "p at the table of the columns raised over a shadow no sensed cell explains "
         "(an object seen not at all); 0.5: such shadows get nothing");
  b.real("depth_per_width", depth_per_width, "", 0.0, 10.0,
         "Columns over a shadow no sensed cell explains rise only within this times the "
         "width of the shadow's near edge (where the object meets the table) behind it, and "
         "over the disc through that edge when it is an arc (a round foot); 0: over the "
         "whole shadow");
  priors::bindRule(b, rule);
}

ParamSchema TransparencyPrior::schema() {
  return schemaOf<Settings>();
}

TransparencyPrior::TransparencyPrior(const ParamSet& params) : s_(fromParams<Settings>(params)) {}

std::vector<std::vector<Vec3>> TransparencyPrior::findShadows(const DepthFrame& frame,
                                                              const TabletopSegmentation& scene,
                                                              double grid_m) const {
  std::vector<std::vector<Vec3>> clusters;
  if (!scene.table_found || !frame.organised() || scene.table_pixels.empty() || !(grid_m > 0))
    return clusters;
  const CameraIntrinsics& k = frame.intrinsics;
  const int w = k.width_px, h = k.height_px;
  if (w <= 0 || h <= 0) return clusters;

  // The table's image footprint: per row and per column, the span of table pixels; and the
  // table points' extent in the plane. Each half of the pixels on its own thread, then the
  // minima and maxima of both.
  struct Footprint {
    std::vector<int> row_lo, row_hi, col_lo, col_hi;
    double a_lo = std::numeric_limits<double>::infinity(), a_hi = -a_lo, b_lo = a_lo, b_hi = -a_lo;
  } half[2];
  const Vec3 n = scene.table.normal.normalized();
  const Eigen::Matrix3d basis = frameFromZ(n);
  const Vec3 e1 = basis.col(0), e2 = basis.col(1), q0 = scene.table.centre_m;
  const std::size_t count = scene.table_pixels.size();
  priors::inTwoHalves([&](int hh) {
    Footprint& f = half[hh];
    f.row_lo.assign(h, w), f.row_hi.assign(h, -1), f.col_lo.assign(w, h), f.col_hi.assign(w, -1);
    int v = 0, row_start = 0;  // pixel i's row, followed along (the pixels come in order)
    for (std::size_t j = count * hh / 2, j1 = count * (hh + 1) / 2; j < j1; ++j) {
      const int i = scene.table_pixels[j];
      Vec3 p;
      if (!priors::pixelWorld(frame, i, &p)) continue;
      if (i < row_start || i >= row_start + w) v = i / w, row_start = v * w;
      const int u = i - row_start;
      f.row_lo[v] = std::min(f.row_lo[v], u), f.row_hi[v] = std::max(f.row_hi[v], u);
      f.col_lo[u] = std::min(f.col_lo[u], v), f.col_hi[u] = std::max(f.col_hi[u], v);
      const double a = (p - q0).dot(e1), b = (p - q0).dot(e2);
      f.a_lo = std::min(f.a_lo, a), f.a_hi = std::max(f.a_hi, a), f.b_lo = std::min(f.b_lo, b),
      f.b_hi = std::max(f.b_hi, b);
    }
  });
  std::vector<int>&row_lo = half[0].row_lo, &row_hi = half[0].row_hi, &col_lo = half[0].col_lo,
  &col_hi = half[0].col_hi;
  for (int v = 0; v < h; ++v)
    row_lo[v] = std::min(row_lo[v], half[1].row_lo[v]),
    row_hi[v] = std::max(row_hi[v], half[1].row_hi[v]);
  for (int u = 0; u < w; ++u)
    col_lo[u] = std::min(col_lo[u], half[1].col_lo[u]),
    col_hi[u] = std::max(col_hi[u], half[1].col_hi[u]);
  const double a_lo = std::min(half[0].a_lo, half[1].a_lo),
               a_hi = std::max(half[0].a_hi, half[1].a_hi),
               b_lo = std::min(half[0].b_lo, half[1].b_lo),
               b_hi = std::max(half[0].b_hi, half[1].b_hi);
  if (!(a_hi >= a_lo && b_hi >= b_lo)) return clusters;
  // Guard against a huge plane: never more than about 4 M grid points.
  double g = grid_m;
  while ((a_hi - a_lo) / g * (b_hi - b_lo) / g > 4e6) g *= 2;
  const int ia0 = static_cast<int>(std::floor(a_lo / g)),
            ib0 = static_cast<int>(std::floor(b_lo / g));
  const int na = static_cast<int>(std::ceil(a_hi / g)) - ia0 + 1,
            nb = static_cast<int>(std::ceil(b_hi / g)) - ib0 + 1;

  const Pose camera_T_world = frame.world_T_camera.inverse();
  std::vector<char> shadow(static_cast<std::size_t>(na) * nb, 0);
  auto pointAt = [&](int ia, int ib) {
    return Vec3(q0 + (ia0 + ia) * g * e1 + (ib0 + ib) * g * e2);
  };
  priors::inTwoHalves([&](int hh) {
    for (int ia = na * hh / 2, ia1 = na * (hh + 1) / 2; ia < ia1; ++ia)
      for (int ib = 0; ib < nb; ++ib) {
        const Vec3 c = camera_T_world * pointAt(ia, ib);
        if (c.z() <= 1e-6) continue;
        const double range = c.norm();
        if (range < k.min_range_m || range > k.max_range_m) continue;
        const long u = std::lround(k.fx_px * c.x() / c.z() + k.cx_px),
                   v = std::lround(k.fy_px * c.y() / c.z() + k.cy_px);
        if (u < 0 || v < 0 || u >= w || v >= h) continue;
        if (u < row_lo[v] || u > row_hi[v] || v < col_lo[u] || v > col_hi[u])
          continue;  // outside the footprint
        if (frame.points_camera[static_cast<std::size_t>(v) * w + u].allFinite())
          continue;  // a return came
        shadow[static_cast<std::size_t>(ia) * nb + ib] = 1;
      }
  });

  // Cluster on the grid: points within shadow_link_cells of each other are connected.
  std::vector<char> seen(shadow.size(), 0);
  const int r = s_.shadow_link_cells;
  for (int ia = 0; ia < na; ++ia)
    for (int ib = 0; ib < nb; ++ib) {
      const std::size_t s = static_cast<std::size_t>(ia) * nb + ib;
      if (!shadow[s] || seen[s]) continue;
      std::vector<Vec3> cluster;
      std::deque<std::pair<int, int>> todo{{ia, ib}};
      seen[s] = 1;
      while (!todo.empty()) {
        const auto [ca, cb] = todo.front();
        todo.pop_front();
        cluster.push_back(pointAt(ca, cb));
        for (int da = -r; da <= r; ++da)
          for (int db = -r; db <= r; ++db) {
            const int xa = ca + da, xb = cb + db;
            if (xa < 0 || xb < 0 || xa >= na || xb >= nb) continue;
            const std::size_t t = static_cast<std::size_t>(xa) * nb + xb;
            if (shadow[t] && !seen[t]) seen[t] = 1, todo.emplace_back(xa, xb);
          }
      }
      if (static_cast<int>(cluster.size()) >= s_.min_shadow_cells)
        clusters.push_back(std::move(cluster));
    }
  return clusters;
}

namespace {

using CellP = std::pair<CellKey, double>;

/// Hypothesised cells with their p, and the box around them (grown by a cell), which the rays
/// are clipped to.
struct Columns {
  std::unordered_map<CellKey, double, CellKey::KeyHash> p;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  void add(const CellKey& k, const Vec3& c, double value) {
    auto [it, inserted] = p.emplace(k, value);
    if (!inserted) it->second = std::max(it->second, value);  // several columns: the largest p
    lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
  }
};

/// The cells where rays from `origin` to `targets` cross `columns`, each with its column's p,
/// in the order of the targets; never a cell the sensor saw free, nor one this frame saw
/// occupied. Each half of the targets on its own thread. `rays` counts the rays cast.
std::vector<CellP> crossColumns(const octomap::OcTree& tree, double res, const Vec3& origin,
                                const std::vector<const Vec3*>& targets, const Columns& columns,
                                const std::unordered_map<CellKey, double, CellKey::KeyHash>& seen,
                                std::size_t& rays) {
  std::vector<CellP> found[2];
  std::size_t counted[2] = {0, 0};
  if (columns.p.empty() || targets.empty()) return {};
  const Vec3 lo = columns.lo - Vec3::Constant(res), hi = columns.hi + Vec3::Constant(res);
  priors::inTwoHalves([&](int hh) {
    std::vector<CellP>& cells = found[hh];
    CellSearch ray_search(tree);  // a ray's cells share most of their descent from the root
    octomap::KeyRay ray;
    for (std::size_t j = targets.size() * hh / 2, j1 = targets.size() * (hh + 1) / 2; j < j1; ++j) {
      const Vec3& g = *targets[j];
      Vec3 d = g - origin;
      const double len = d.norm();
      if (len < 1e-9) continue;
      d /= len;
      double t0 = 0.0, t1 = len;
      for (int a = 0; a < 3 && t0 <= t1; ++a) {
        if (std::abs(d[a]) < 1e-12) {
          if (origin[a] < lo[a] || origin[a] > hi[a]) t0 = t1 + 1;
          continue;
        }
        double ta = (lo[a] - origin[a]) / d[a], tb = (hi[a] - origin[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta), t1 = std::min(t1, tb);
      }
      ++counted[hh];
      if (t0 > t1) continue;
      if (!tree.computeRayKeys(priors::toOcto(origin + t0 * d), priors::toOcto(origin + t1 * d),
                               ray))
        continue;
      for (const auto& k : ray) {
        const auto it = columns.p.find(k);
        if (it == columns.p.end()) continue;
        if (seen.count(k) || priors::cellState(ray_search, k).sensed == Sensed::free) continue;
        cells.emplace_back(k, it->second);
      }
    }
  });
  rays += counted[0] + counted[1];
  found[0].insert(found[0].end(), found[1].begin(), found[1].end());
  return std::move(found[0]);
}

/// The grid points of one shadow, to ask whether a point of the table plane lies in it (laid out
/// as findShadows() lays its grid: in this basis, from the table's centre).
class ShadowCells {
 public:
  ShadowCells(const TabletopSegmentation& scene, const std::vector<Vec3>& shadow, double grid_m)
      : q0_(scene.table.centre_m), g_(grid_m) {
    const Eigen::Matrix3d basis = frameFromZ(scene.table.normal.normalized());
    e1_ = basis.col(0), e2_ = basis.col(1);
    for (const Vec3& s : shadow) cells_.insert(cellOf(s));
  }
  bool contains(const Vec3& p) const { return cells_.count(cellOf(p)) > 0; }

 private:
  std::pair<long, long> cellOf(const Vec3& p) const {
    return {std::lround((p - q0_).dot(e1_) / g_), std::lround((p - q0_).dot(e2_) / g_)};
  }
  Vec3 q0_, e1_, e2_;
  double g_;
  std::set<std::pair<long, long>> cells_;
};

/// The footprint of an object seen not at all, when its shadow's near edge is an arc: the circle
/// through that edge in the table plane (most glassware is round). A single view cannot say how
/// deep such an object is; a round foot says it is as deep as wide, and where its middle is,
/// which a strip as deep as the shadow is wide does not (that strip put the widest part of a
/// tumbler's hypothesis 20 mm behind the glass's, and probes aimed there met the glass with a
/// fingertip's side). An edge that is no arc (a straight front: a box) gives no disc.
class FootDisc {
 public:
  FootDisc(const std::vector<Vec3>& base, const Vec3& sensor, const TablePlane& table, double res) {
    if (base.empty()) return;
    const Vec3 n = table.normal.normalized();
    u_ = n.unitOrthogonal(), v_ = n.cross(u_);
    o_ = base.front();
    // The near half of a round foot lies within its radius (half the edge's width across the
    // line of sight) of its nearest point along that line; a grid point further back (on the
    // shadow's side, where it looked like its edge) is not part of it.
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : base) mean += p;
    mean /= static_cast<double>(base.size());
    Vec3 h = mean - sensor;
    h -= h.dot(n) * n;
    if (!(h.norm() > 1e-6)) return;
    h.normalize();
    const Vec3 a = n.cross(h);
    constexpr double kInf = std::numeric_limits<double>::infinity();
    double h_lo = kInf, a_lo = kInf, a_hi = -kInf;
    for (const Vec3& p : base)
      h_lo = std::min(h_lo, p.dot(h)), a_lo = std::min(a_lo, p.dot(a)),
      a_hi = std::max(a_hi, p.dot(a));
    std::vector<Vec3> pts;
    for (const Vec3& p : base)
      if (p.dot(h) <= h_lo + 0.5 * (a_hi - a_lo) + res) pts.push_back(p);
    // Fit, drop what lies more than a grid step off the circle, fit again.
    double cx = 0, cy = 0, r = 0;
    for (int pass = 0; pass < 2; ++pass) {
      if (pts.size() < 6 || !fit(pts, &cx, &cy, &r)) return;
      std::vector<Vec3> kept;
      for (const Vec3& p : pts)
        if (std::abs(planeDistance(p, cx, cy) - r) <= res) kept.push_back(p);
      pts.swap(kept);
    }
    if (pts.size() < 6 || !fit(pts, &cx, &cy, &r)) return;
    double width = 0.0, sq = 0.0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) width = std::max(width, (pts[i] - pts[j]).norm());
      sq += std::pow(planeDistance(pts[i], cx, cy) - r, 2);
    }
    // A half circle seen from the front spans its diameter; a flatter arc (a larger circle) is
    // a straight edge within the grid's steps, and a poor fit is no arc.
    if (r < 0.4 * width || r > 0.75 * width || std::sqrt(sq / pts.size()) > 0.5 * res) return;
    centre_ = o_ + cx * u_ + cy * v_;
    r_ = r + 0.5 * res;  // the base points are grid points up to half a step inside the edge
    valid_ = true;
  }
  /// Whether `p` (on or above the table) stands over the disc (anywhere, without one).
  bool contains(const Vec3& p) const {
    if (!valid_) return true;
    const Vec3 d = p - centre_;
    return std::hypot(d.dot(u_), d.dot(v_)) <= r_;
  }

 private:
  /// Kasa's algebraic circle fit (x^2 + y^2 + D x + E y + F = 0 in least squares), in the
  /// plane's coordinates about o_ (the first base point).
  bool fit(const std::vector<Vec3>& pts, double* cx, double* cy, double* r) const {
    Eigen::MatrixXd A(pts.size(), 3);
    Eigen::VectorXd b(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Vec3 d = pts[i] - o_;
      const double x = d.dot(u_), y = d.dot(v_);
      A.row(static_cast<Eigen::Index>(i)) << x, y, 1.0;
      b(static_cast<Eigen::Index>(i)) = -(x * x + y * y);
    }
    const Eigen::Vector3d q = A.colPivHouseholderQr().solve(b);
    *cx = -0.5 * q(0), *cy = -0.5 * q(1);
    const double r2 = *cx * *cx + *cy * *cy - q(2);
    if (!(r2 > 0) || !std::isfinite(r2)) return false;
    *r = std::sqrt(r2);
    return true;
  }
  double planeDistance(const Vec3& p, double cx, double cy) const {
    const Vec3 d = p - o_;
    return std::hypot(d.dot(u_) - cx, d.dot(v_) - cy);
  }

  bool valid_ = false;
  Vec3 u_ = Vec3::UnitX(), v_ = Vec3::UnitY(), o_ = Vec3::Zero(), centre_ = Vec3::Zero();
  double r_ = 0.0;
};

}  // namespace

std::vector<Vec3> TransparencyPrior::shadowBase(const DepthFrame& frame,
                                                const TabletopSegmentation& scene,
                                                const std::vector<Vec3>& shadow,
                                                double grid_m) const {
  std::vector<Vec3> base;
  const Vec3 origin = frame.origin_world();
  if (!scene.table_found || !frame.organised() || !origin.allFinite() || !(grid_m > 0)) return base;
  const CameraIntrinsics& k = frame.intrinsics;
  const Vec3 n = scene.table.normal.normalized();
  // Where the sensor stands over the table: the rays into the shadow fan out from above it, so
  // the side of the shadow towards it is where they first reach the table past the object.
  const Vec3 foot = origin - scene.table.height(origin) * n;
  const Pose camera_T_world = frame.world_T_camera.inverse();
  // The table's own returns lie within depth noise of its plane; anything higher is an object.
  const double on_table_m = 2.0 * grid_m;
  // To tell whether another point of the shadow lies nearer the sensor on the same line.
  const ShadowCells in_shadow(scene, shadow, grid_m);
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec3& s : shadow) lo = lo.cwiseMin(s), hi = hi.cwiseMax(s);
  const int across = static_cast<int>(std::ceil((hi - lo).norm() / grid_m));
  for (const Vec3& s : shadow) {
    Vec3 towards = foot - s;
    towards -= towards.dot(n) * n;
    if (towards.norm() < 1e-9) continue;  // right under the sensor: no side faces it
    towards.normalize();
    // The first shadow point on the line from the sensor's foot: the table just before it
    // returned, and no point of the shadow lies nearer on that line (a point on a side of the
    // shadow, where the line runs along its edge, would otherwise look like one).
    const Vec3 q = s + grid_m * towards;
    bool nearest = true;
    for (int i = 1; i <= across && nearest; ++i)
      nearest = !in_shadow.contains(s + i * grid_m * towards);
    if (!nearest) continue;
    const Vec3 c = camera_T_world * q;
    if (c.z() <= 1e-6) continue;
    const long u = std::lround(k.fx_px * c.x() / c.z() + k.cx_px),
               v = std::lround(k.fy_px * c.y() / c.z() + k.cy_px);
    if (u < 0 || v < 0 || u >= k.width_px || v >= k.height_px) continue;
    Vec3 p;
    if (!priors::pixelWorld(frame, v * static_cast<long>(k.width_px) + u, &p)) continue;
    if (std::abs(scene.table.height(p)) <= on_table_m) base.push_back(s);
  }
  return base;
}

PriorStats TransparencyPrior::apply(const DepthFrame& frame, const TabletopSegmentation& scene,
                                    OccupancyMap& map) const {
  PriorStats stats;
  const Vec3 origin = frame.origin_world();
  if (!origin.allFinite() || !scene.table_found) return stats;
  const auto tree_ptr = map.tree();
  const octomap::OcTree& tree = *tree_ptr;
  const double res = map.resolution();

  // Sensed occupied cells of the objects.
  std::unordered_map<CellKey, double, CellKey::KeyHash> occupied;
  CellKeySet looked_up;     // a cell holds several pixels: search the tree once per cell
  CellSearch search(tree);  // neighbouring pixels and a ray's cells share their descent
  for (const auto& object : scene.object_pixels)
    for (int i : object) {
      Vec3 p;
      CellKey key;
      if (!priors::pixelWorld(frame, i, &p) || !map.keyOf(p, &key) || !looked_up.insert(key).second)
        continue;
      const priors::CellState s = priors::cellState(search, key);
      if (s.sensed == Sensed::occupied) occupied.emplace(key, s.p);
    }
  const bool seed_unseen = s_.shadow_seed_p > s_.min_p;
  if (occupied.empty() && !seed_unseen) return stats;

  const auto shadows = findShadows(frame, scene, res);
  if (shadows.empty()) return stats;

  // Columns up and down the table normal from the sensed cells.
  const Vec3 n = scene.table.normal.normalized();
  Columns sensed;
  const int steps = static_cast<int>(std::floor(s_.extent_m / res + 1e-9));
  // The decay at each step, once instead of per cell (the same values).
  std::vector<double> decay(steps + 1);
  for (int s = 1; s <= steps; ++s) decay[s] = std::exp(-s_.decay_per_m * (s * res));
  for (const auto& [key, p0] : occupied) {
    const Vec3 c0 = map.centreOf(key);
    for (const double dir : {1.0, -1.0})
      for (int s = 1; s <= steps; ++s) {
        const double x = s * res;
        const double p = p0 * decay[s];
        if (p <= s_.min_p) break;
        const Vec3 c = c0 + dir * x * n;
        if (scene.table.height(c) < 0) break;
        CellKey k;
        if (!map.keyOf(c, &k)) break;
        sensed.add(k, c, p);
      }
  }

  // Rays from the sensor to each shadow's points, through the columns.
  std::vector<CellP> cells;
  for (const auto& shadow : shadows) {
    std::vector<const Vec3*> targets;
    for (const Vec3& g : shadow) targets.push_back(&g);
    std::vector<CellP> crossed =
        crossColumns(tree, res, origin, targets, sensed, occupied, stats.rays);
    if (crossed.empty() && seed_unseen) {
      // No sensed cell stands in this shadow: the object casting it was not seen at all (all
      // glass). If the shadow begins where the table returned on the side towards the sensor,
      // an object stands there. It is somewhere on the rays into the shadow and stands on the
      // table: columns rise from the shadow's points for as long as the ray from the sensor
      // through them still ends in the shadow (past that the table returned behind them, so
      // nothing stands there), p decaying with the height as along the sensed columns. The rays
      // into the shadow meet these columns above the table.
      Columns unseen;
      const double above = scene.table.height(origin);
      const std::vector<Vec3> base = shadowBase(frame, scene, shadow, res);
      if (!base.empty()) {
        const ShadowCells in_shadow(scene, shadow, res);
        // The object's width is its shadow's where it meets the table, the near edge: the far
        // part is its top's shadow, widened by the top's height toward the sensor (a 70 mm rim
        // 95 mm up casts about 80 mm from the PR2's head), and bounding the depth by that
        // width put the columns a rim's magnification behind the object.
        const priors::DepthBound bound(base, origin, scene.table, s_.depth_per_width, res,
                                       /*points_on_object=*/false);
        const FootDisc foot(base, origin, scene.table, res);
        for (const Vec3& b : shadow)
          for (int s = 0; s <= steps && bound.contains(b) && foot.contains(b); ++s) {
            const double x = (s + 0.5) * res;  // the cells from the table up
            if (x > s_.extent_m || x >= above) break;
            const double p = s_.shadow_seed_p * std::exp(-s_.decay_per_m * x);
            if (p <= s_.min_p) break;
            const Vec3 c = b + x * n;
            if (!in_shadow.contains(origin + (c - origin) * (above / (above - x)))) break;
            CellKey k;
            if (!map.keyOf(c, &k)) break;
            unseen.add(k, c, p);
          }
      }
      crossed = crossColumns(tree, res, origin, targets, unseen, occupied, stats.rays);
    }
    cells.insert(cells.end(), crossed.begin(), crossed.end());
  }
  stats.cells_written = cells.empty() ? 0 : map.applyPrior(cells, s_.rule);
  return stats;
}

}  // namespace pretouch::plugins
