// Convex decomposition by construction, for the physics judge: a lathe's profile polygon is cut
// into horizontal slabs, in each of which the solid is a set of trapezoids (two profile edges
// bound each); a trapezoid turned about the axis is a frustum (when it reaches the axis) or a
// ring, and a ring cut into sectors is a set of convex pieces. Cheaper and exact where a general
// decomposition (HACD, V-HACD) only approximates.

#include <algorithm>
#include <cmath>
#include <map>

#include "object_model.hpp"

namespace pretouch::sim {

MaterialPhysics defaultMaterialPhysics(const std::string& name) {
  // Densities: usual handbook values (soda-lime glass 2,500; carbon steel 7,850; PET 1,380;
  // paperboard about 700; glazed ceramic/stoneware 2,400; polypropylene-like plastic 950).
  // Friction: dry static coefficients against rubber pads, middle of the handbook ranges.
  // docs/simulation.md cites the sources.
  static const std::map<std::string, MaterialPhysics> known = {
      {"glass", {2500.0, 0.6}},    {"steel", {7850.0, 0.6}},   {"pet", {1380.0, 0.5}},
      {"cardboard", {700.0, 0.6}}, {"ceramic", {2400.0, 0.6}}, {"plastic", {950.0, 0.5}},
  };
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const auto it = known.find(lower);
  return it == known.end() ? MaterialPhysics{} : it->second;
}

std::vector<ConvexPiece> latheConvexPieces(const std::vector<std::pair<double, double>>& profile,
                                           const std::vector<std::string>& band_material,
                                           const std::vector<int>& band_body, int segments) {
  // The closed polygon in the r-z half plane: the profile, a cap from its last point to the axis,
  // the axis back down (or up), a cap to the first point. Edge i runs from point i to i + 1; an
  // edge on the axis or a cap carries no band (-1).
  struct Pt {
    double z, r;
  };
  std::vector<Pt> loop;
  std::vector<int> band;  // of the edge starting at loop[i]
  const std::size_t n = profile.size();
  for (std::size_t i = 0; i < n; ++i) {
    loop.push_back({profile[i].first, profile[i].second});
    band.push_back(i + 1 < n ? static_cast<int>(i) : -1);
  }
  if (profile.back().second > 0.0) {
    loop.push_back({profile.back().first, 0.0});
    band.push_back(-1);
  }
  if (profile.front().second > 0.0) {
    loop.push_back({profile.front().first, 0.0});
    band.push_back(-1);
  }
  std::vector<double> levels;
  for (const Pt& p : loop) levels.push_back(p.z);
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());

  std::vector<ConvexPiece> out;
  auto ringPoint = [&](double r, double z, int k) {
    const double a = 2.0 * M_PI * k / segments;
    return Vec3(r * std::cos(a), r * std::sin(a), z);
  };
  for (std::size_t s = 0; s + 1 < levels.size(); ++s) {
    const double z0 = levels[s], z1 = levels[s + 1], zm = 0.5 * (z0 + z1);
    struct Crossing {
      double r_mid, r0, r1;
      int band;
    };
    std::vector<Crossing> cross;
    for (std::size_t e = 0; e < loop.size(); ++e) {
      const Pt& a = loop[e];
      const Pt& b = loop[(e + 1) % loop.size()];
      if (!((a.z < zm && b.z > zm) || (a.z > zm && b.z < zm))) continue;
      auto at = [&](double z) { return a.r + (b.r - a.r) * (z - a.z) / (b.z - a.z); };
      cross.push_back({at(zm), at(z0), at(z1), band[e]});
    }
    std::sort(cross.begin(), cross.end(),
              [](const Crossing& x, const Crossing& y) { return x.r_mid < y.r_mid; });
    for (std::size_t c = 0; c + 1 < cross.size(); c += 2) {
      const Crossing& in = cross[c];
      const Crossing& outer = cross[c + 1];
      // The outer edge always carries a band (the axis is the leftmost edge there is); the inner
      // one may be the axis.
      const int b = outer.band >= 0 ? outer.band : std::max(in.band, 0);
      ConvexPiece proto;
      proto.material = band_material[std::min<std::size_t>(b, band_material.size() - 1)];
      proto.body =
          band_body.empty() ? 0 : band_body[std::min<std::size_t>(b, band_body.size() - 1)];
      const bool solid = in.r0 <= 1e-12 && in.r1 <= 1e-12;
      if (solid) {
        ConvexPiece p = proto;
        for (int k = 0; k < segments; ++k) {
          if (outer.r0 > 1e-12) p.vertices_m.push_back(ringPoint(outer.r0, z0, k));
          if (outer.r1 > 1e-12) p.vertices_m.push_back(ringPoint(outer.r1, z1, k));
        }
        if (outer.r0 <= 1e-12) p.vertices_m.emplace_back(0.0, 0.0, z0);
        if (outer.r1 <= 1e-12) p.vertices_m.emplace_back(0.0, 0.0, z1);
        out.push_back(std::move(p));
        continue;
      }
      for (int k = 0; k < segments; ++k) {
        ConvexPiece p = proto;
        for (const int kk : {k, k + 1}) {
          p.vertices_m.push_back(ringPoint(in.r0, z0, kk));
          p.vertices_m.push_back(ringPoint(in.r1, z1, kk));
          p.vertices_m.push_back(ringPoint(outer.r0, z0, kk));
          p.vertices_m.push_back(ringPoint(outer.r1, z1, kk));
        }
        out.push_back(std::move(p));
      }
    }
  }
  // A ring segment whose inner radius is zero at one end repeats that point; the hull needs each
  // point once.
  for (ConvexPiece& p : out) {
    std::vector<Vec3> unique;
    for (const Vec3& v : p.vertices_m)
      if (std::none_of(unique.begin(), unique.end(),
                       [&](const Vec3& u) { return (u - v).squaredNorm() < 1e-18; }))
        unique.push_back(v);
    p.vertices_m = std::move(unique);
  }
  return out;
}

}  // namespace pretouch::sim
