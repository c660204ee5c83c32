#pragma once

#include <cmath>
#include <cstddef>

#include <octomap/OcTree.h>

#include "pretouch/core/gripper.hpp"

namespace pretouch::bench {

/// How two maps compare cell by cell inside a box (both benchmarks' "agreement").
struct MapAgreement {
  std::size_t cells = 0;
  std::size_t same_value = 0;  ///< Both unknown, or both known with equal log-odds.
  std::size_t same_side = 0;   ///< Both on the same side of p = 0.5 (unknown counts as 0.5).
  std::size_t known = 0;       ///< Known in the first map.
  double fraction() const { return cells ? double(same_value) / double(cells) : 1.0; }
};

inline MapAgreement compareMaps(const octomap::OcTree& a, const octomap::OcTree& b,
                                const Box& box) {
  MapAgreement g;
  const auto lo = a.coordToKey(box.min_m.x(), box.min_m.y(), box.min_m.z());
  const auto hi = a.coordToKey(box.max_m.x(), box.max_m.y(), box.max_m.z());
  for (unsigned x = lo[0]; x <= hi[0]; ++x)
    for (unsigned y = lo[1]; y <= hi[1]; ++y)
      for (unsigned z = lo[2]; z <= hi[2]; ++z) {
        const octomap::OcTreeKey k(x, y, z);
        const auto* na = a.search(k);
        const auto* nb = b.search(k);
        ++g.cells;
        const double la = na ? na->getLogOdds() : 0.0, lb = nb ? nb->getLogOdds() : 0.0;
        if (na) ++g.known;
        if ((na != nullptr) == (nb != nullptr) && std::abs(la - lb) < 1e-5) ++g.same_value;
        if ((la > 0) == (lb > 0)) ++g.same_side;
      }
  return g;
}

}  // namespace pretouch::bench
