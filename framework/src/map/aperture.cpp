#include "pretouch/map/aperture.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace pretouch {

std::size_t integrateApertureMeasurement(const PretouchMeasurement& m, double aperture_radius_m,
                                         double range_m, double p_hit, double p_miss,
                                         OccupancyMap& map) {
  return integrateApertureMeasurement(m, aperture_radius_m, range_m, p_hit, p_miss, 0.0, map);
}

std::size_t integrateApertureMeasurement(const PretouchMeasurement& m, double aperture_radius_m,
                                         double range_m, double p_hit, double p_miss,
                                         double support_radius_m, OccupancyMap& map) {
  if (m.status != PretouchMeasurement::Status::ok) return 0;
  const Vec3 origin = m.world_T_sensor.translation();
  const Vec3 z = m.world_T_sensor.linear().col(2).normalized();
  if (!origin.allFinite() || !z.allFinite()) return 0;
  const Vec3 u = z.unitOrthogonal(), v = z.cross(u);
  // Sample the footprint (a grid a quarter cell apart plus its rim) finer than a cell, so every
  // cell it overlaps is found; the key set then touches each cell once.
  const double step = 0.25 * map.resolution(), r = aperture_radius_m;
  std::vector<Vec3> disc{Vec3::Zero()};
  if (r > 0) {
    const int n = static_cast<int>(std::ceil(r / step));
    for (int i = -n; i <= n; ++i)
      for (int j = -n; j <= n; ++j) {
        const double a = i * r / n, b = j * r / n;
        if (a * a + b * b <= r * r * (1 + 1e-12)) disc.push_back(a * u + b * v);
      }
    const int rim = std::max(16, static_cast<int>(std::ceil(2 * M_PI * r / step)));
    for (int k = 0; k < rim; ++k) {
      const double phi = 2 * M_PI * k / rim;
      disc.push_back(r * (std::cos(phi) * u + std::sin(phi) * v));
    }
  }
  CellKeySet keys;
  auto addLayer = [&](double depth_m) {
    for (const Vec3& d : disc) {
      CellKey k;
      if (map.keyOf(origin + depth_m * z + d, &k)) keys.insert(k);
    }
  };
  if (m.detected) {
    addLayer(std::clamp(m.distance_m, 0.0, range_m));
  } else {
    const int layers = std::max(1, static_cast<int>(std::ceil(range_m / step)));
    for (int l = 0; l <= layers; ++l) addLayer(range_m * l / layers);
  }
  std::vector<std::pair<CellKey, double>> cells;
  cells.reserve(keys.size());
  for (const auto& k : keys) cells.emplace_back(k, m.detected ? p_hit : p_miss);
  if (m.detected && support_radius_m > 0.0) {
    const Vec3 at = origin + std::clamp(m.distance_m, 0.0, range_m) * z;
    const double res = map.resolution(), l_hit = logit(p_hit);
    const int n = static_cast<int>(std::ceil(support_radius_m / res));
    CellKey c0;
    if (map.keyOf(at, &c0)) {
      const Vec3 centre0 = map.centreOf(c0);
      for (int i = -n; i <= n; ++i)
        for (int j = -n; j <= n; ++j)
          for (int k = -n; k <= n; ++k) {
            CellKey key;
            const Vec3 x = centre0 + res * Vec3(i, j, k);
            if (!map.keyOf(x, &key) || keys.count(key)) continue;
            const Vec3 d = x - at;
            const double dist = d.norm();
            // Cells in front of the surface are where the sensor looked through: not supported.
            if (dist >= support_radius_m || d.dot(z) < -0.5 * res) continue;
            if (!(map.probability(key) > 0.5)) continue;
            cells.emplace_back(key, sigmoid(l_hit * (1.0 - dist / support_radius_m)));
          }
    }
  }
  return map.applyProbabilities(cells);
}

}  // namespace pretouch
