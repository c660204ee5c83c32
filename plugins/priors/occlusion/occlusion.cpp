#include "occlusion.hpp"

#include <cmath>
#include <limits>
#include <unordered_map>

#include "pretouch/priors/depth_bound.hpp"
#include "pretouch/priors/prior_common.hpp"

namespace pretouch::plugins {

using priors::Sensed;

void OcclusionPrior::Settings::bind(ParamBinder& b) {
  b.real("decay_per_m", decay_per_m, "1/m", 0.0, 1000.0,
         "lambda_occ: p = p0 exp(-lambda x) behind the surface");
  b.real("max_depth_m", max_depth_m, "m", 0.0, 2.0, "No cell further than this behind the surface");
  b.real("min_p", min_p, "", 0.5, 1.0,
         "A ray stops once p falls to this (0.5: only possibly-occupied cells)");
  b.real("depth_per_width", depth_per_width, "", 0.0, 10.0,
         "No cell further behind the object's nearest point, along the line of sight, "
         "than this times its width across it (or than what was seen of its top): "
         "objects about as deep as wide; 0: no such bound (the paper's)");
  b.choice("depth_shape", depth_shape,
           {{"mirror", priors::DepthBound::Shape::mirror}, {"box", priors::DepthBound::Shape::box}},
           "mirror: the back is the seen front reflected through the object's centre (a box "
           "turned 45 deg is a diamond), as deep as wide when the front gives no depth; box: "
           "always as deep as wide, the rectangle along the line of sight");
  b.real("free_tolerance_m", free_tolerance_m, "m", 0.0, 1.0,
         "A cell sensed free this far behind the surface ends the ray (nearer ones are "
         "skipped as noise)");
  priors::bindRule(b, rule);
}

ParamSchema OcclusionPrior::schema() {
  return schemaOf<Settings>();
}

OcclusionPrior::OcclusionPrior(const ParamSet& params) : s_(fromParams<Settings>(params)) {}

double OcclusionPrior::decay(double p0, double decay_per_m, double x_m) {
  return p0 * std::exp(-decay_per_m * x_m);
}

PriorStats OcclusionPrior::apply(const DepthFrame& frame, const TabletopSegmentation& scene,
                                 OccupancyMap& map) const {
  PriorStats stats;
  const Vec3 origin = frame.origin_world();
  if (!origin.allFinite()) return stats;
  const auto tree_ptr = map.tree();
  const octomap::OcTree& tree = *tree_ptr;

  // Sensed surface cells of the objects, each with the mean of its points.
  struct Acc {
    Vec3 sum = Vec3::Zero();
    int n = 0;
    std::size_t object = 0;
  };
  std::unordered_map<CellKey, Acc, CellKey::KeyHash> surface;
  // Each object's bound on how far behind its seen surface it can reach.
  std::vector<priors::DepthBound> bounds;
  std::vector<Vec3> seen;
  for (std::size_t o = 0; o < scene.object_pixels.size(); ++o) {
    seen.clear();
    for (int i : scene.object_pixels[o]) {
      Vec3 p;
      CellKey k;
      if (!priors::pixelWorld(frame, i, &p) || !map.keyOf(p, &k)) continue;
      seen.push_back(p);
      Acc& a = surface[k];
      if (a.n == 0) a.object = o;
      a.sum += p;
      ++a.n;
    }
    bounds.emplace_back(seen, origin, scene.table, s_.depth_per_width, map.resolution(),
                        /*points_on_object=*/true, s_.depth_shape);
  }

  // One ray per surface cell; each half of the cells on its own thread, the cells found joined
  // in the single loop's order.
  std::vector<const std::pair<const CellKey, Acc>*> sources;
  sources.reserve(surface.size());
  for (const auto& entry : surface) sources.push_back(&entry);
  std::vector<std::pair<CellKey, double>> found[2];
  std::size_t rays[2] = {0, 0};
  priors::inTwoHalves([&](int half) {
    std::vector<std::pair<CellKey, double>>& cells = found[half];
    octomap::KeyRay ray;
    CellSearch search(tree);  // a ray's cells share most of their descent from the root
    for (std::size_t j = sources.size() * half / 2, j1 = sources.size() * (half + 1) / 2; j < j1;
         ++j) {
      const auto& [key, acc] = *sources[j];
      const priors::DepthBound& bound = bounds[acc.object];
      const priors::CellState s0 = priors::cellState(search, key);
      if (s0.sensed != Sensed::occupied) continue;  // the scan did not keep this cell occupied
      const Vec3 p = acc.sum / acc.n;
      Vec3 d = p - origin;
      if (d.norm() < 1e-9) continue;
      d.normalize();
      // Length behind the surface: to the table plane (if the ray descends towards it), capped.
      double length = s_.max_depth_m;
      if (scene.table_found) {
        const double h = scene.table.height(p), down = -scene.table.normal.dot(d);
        if (h <= 0) continue;  // the point is on or under the table
        if (down > 1e-9) length = std::min(length, h / down);
      }
      if (!(length > 0)) continue;
      const Vec3 end = p + length * d;
      if (!tree.computeRayKeys(priors::toOcto(p), priors::toOcto(end), ray)) continue;
      ++rays[half];
      Vec3 start = p;
      double p0 = s0.p;
      for (const auto& k : ray) {
        if (k == key) continue;
        const Vec3 c = map.centreOf(k);
        if (scene.table_found && scene.table.height(c) < 0) break;  // truncated at the table
        if (!bound.contains(c)) break;  // past where an object this wide can reach
        const double x = std::max(0.0, (c - start).dot(d));
        const priors::CellState s = priors::cellState(search, k);
        if (s.sensed == Sensed::occupied &&
            surface.count(k)) {  // another surface of this frame: restart
          start = p + (c - p).dot(d) * d;
          p0 = s.p;
          continue;
        }
        if (s.sensed == Sensed::free) {
          if (x > s_.free_tolerance_m) break;
          continue;
        }
        const double q = decay(p0, s_.decay_per_m, x);
        if (q <= s_.min_p) break;
        cells.emplace_back(k, q);
      }
    }
  });
  stats.rays = rays[0] + rays[1];
  std::vector<std::pair<CellKey, double>>& cells = found[0];
  cells.insert(cells.end(), found[1].begin(), found[1].end());
  stats.cells_written = cells.empty() ? 0 : map.applyPrior(cells, s_.rule);
  return stats;
}

}  // namespace pretouch::plugins
