#include "transparency.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include "pretouch/priors/prior_common.hpp"

namespace pretouch::plugins {

using priors::Sensed;

ParamSchema TransparencyPrior::schema() {
  return {
      realParam("decay_per_m", 4.0, "1/m", 0.0, 1000.0,
                "lambda_trans: p = p0 exp(-lambda x), x from the occupied cell"),
      realParam("extent_m", 0.20, "m", 0.0, 1.0,
                "How far the columns rise and fall along the table normal"),
      realParam("min_p", 0.5, "", 0.5, 1.0, "A column stops once p falls to this"),
      intParam("min_shadow_cells", 20, 1, 1e7, "Shadow clusters with fewer grid points are noise"),
      intParam("shadow_link_cells", 2, 1, 20,
               "Shadow grid points this many cells apart belong to one cluster"),
      priors::ruleParam(),
  };
}

TransparencyPrior::TransparencyPrior(const ParamSet& params)
    : decay_per_m_(params.real("decay_per_m")),
      extent_m_(params.real("extent_m")),
      min_p_(params.real("min_p")),
      min_shadow_cells_(static_cast<int>(params.integer("min_shadow_cells"))),
      shadow_link_cells_(static_cast<int>(params.integer("shadow_link_cells"))),
      rule_(priors::parseRule(params.string("rule"))) {}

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
  const int r = shadow_link_cells_;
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
      if (static_cast<int>(cluster.size()) >= min_shadow_cells_)
        clusters.push_back(std::move(cluster));
    }
  return clusters;
}

PriorStats TransparencyPrior::apply(const DepthFrame& frame, const TabletopSegmentation& scene,
                                    OccupancyMap& map) const {
  PriorStats stats;
  const Vec3 origin = frame.origin_world();
  if (!origin.allFinite() || !scene.table_found || scene.object_pixels.empty()) return stats;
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
  if (occupied.empty()) return stats;

  const auto shadows = findShadows(frame, scene, res);
  if (shadows.empty()) return stats;

  // Columns up and down the table normal; a cell reached from several keeps the largest p.
  const Vec3 n = scene.table.normal.normalized();
  std::unordered_map<CellKey, double, CellKey::KeyHash> column;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  const int steps = static_cast<int>(std::floor(extent_m_ / res + 1e-9));
  // The decay at each step, once instead of per cell (the same values).
  std::vector<double> decay(steps + 1);
  for (int s = 1; s <= steps; ++s) decay[s] = std::exp(-decay_per_m_ * (s * res));
  for (const auto& [key, p0] : occupied) {
    const Vec3 c0 = map.centreOf(key);
    for (const double dir : {1.0, -1.0})
      for (int s = 1; s <= steps; ++s) {
        const double x = s * res;
        const double p = p0 * decay[s];
        if (p <= min_p_) break;
        const Vec3 c = c0 + dir * x * n;
        if (scene.table.height(c) < 0) break;
        CellKey k;
        if (!map.keyOf(c, &k)) break;
        auto [it, inserted] = column.emplace(k, p);
        if (!inserted) it->second = std::max(it->second, p);
        lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
      }
  }
  if (column.empty()) return stats;
  lo -= Vec3::Constant(res), hi += Vec3::Constant(res);

  // Rays from the sensor to the shadow points, clipped to the columns' box; each half of the
  // points on its own thread, the cells in the order of the points.
  std::vector<const Vec3*> targets;
  for (const auto& cluster : shadows)
    for (const Vec3& g : cluster) targets.push_back(&g);
  std::vector<std::pair<CellKey, double>> found[2];
  std::size_t rays[2] = {0, 0};
  priors::inTwoHalves([&](int hh) {
    std::vector<std::pair<CellKey, double>>& cells = found[hh];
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
      ++rays[hh];
      if (t0 > t1) continue;
      if (!tree.computeRayKeys(priors::toOcto(origin + t0 * d), priors::toOcto(origin + t1 * d),
                               ray))
        continue;
      for (const auto& k : ray) {
        const auto it = column.find(k);
        if (it == column.end()) continue;
        // Never over a free cell, nor over what this frame saw occupied.
        if (occupied.count(k) || priors::cellState(ray_search, k).sensed == Sensed::free) continue;
        cells.emplace_back(k, it->second);
      }
    }
  });
  stats.rays = rays[0] + rays[1];
  std::vector<std::pair<CellKey, double>>& cells = found[0];
  cells.insert(cells.end(), found[1].begin(), found[1].end());
  stats.cells_written = cells.empty() ? 0 : map.applyPrior(cells, rule_);
  return stats;
}

}  // namespace pretouch::plugins
