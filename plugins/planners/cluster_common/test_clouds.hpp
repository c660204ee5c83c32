#pragma once

// Hand-made probabilistic clouds for the planners' tests and the planning benchmark: objects
// standing on a horizontal table, cells on a world-aligned lattice of the cloud's resolution
// (as the occupancy map produces them), each cell's p given by a function of its position.

#include <cmath>
#include <functional>

#include "planner_geometry.hpp"

namespace pretouch::planning::test {

using PFn = std::function<double(const Vec3&)>;
inline PFn constantP(double p) {
  return [p](const Vec3&) { return p; };
}

/// Cells of an axis-aligned box standing on the table (z from table_z_m), footprint centred at
/// (cx, cy); `solid` fills it, otherwise only the outer layer of cells (open at the bottom).
inline ProbabilisticCloud boxCloud(double cx, double cy, double table_z_m, const Vec3& size_m,
                                   bool solid, const PFn& p, double res = 0.005) {
  ProbabilisticCloud c;
  c.resolution_m = res;
  const int nx = static_cast<int>(std::lround(size_m.x() / res)),
            ny = static_cast<int>(std::lround(size_m.y() / res)),
            nz = static_cast<int>(std::lround(size_m.z() / res));
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) {
        const bool surface = i == 0 || j == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1;
        if (!solid && !surface) continue;
        const Vec3 x(cx + (i + 0.5 - 0.5 * nx) * res, cy + (j + 0.5 - 0.5 * ny) * res,
                     table_z_m + (k + 0.5) * res);
        c.points.push_back({x, p(x)});
      }
  return c;
}

/// Cells of an upright cylinder on the table, axis through (cx, cy); `solid` fills it,
/// otherwise the cells within one cell of the curved wall plus the top.
inline ProbabilisticCloud cylinderCloud(double cx, double cy, double table_z_m, double radius_m,
                                        double height_m, bool solid, const PFn& p,
                                        double res = 0.005) {
  ProbabilisticCloud c;
  c.resolution_m = res;
  const int nr = static_cast<int>(std::ceil(radius_m / res)) + 1,
            nz = static_cast<int>(std::lround(height_m / res));
  for (int i = -nr; i < nr; ++i)
    for (int j = -nr; j < nr; ++j) {
      const double dx = (i + 0.5) * res, dy = (j + 0.5) * res, r = std::hypot(dx, dy);
      if (r > radius_m) continue;
      for (int k = 0; k < nz; ++k) {
        const bool wall = r > radius_m - res, top = k == nz - 1;
        if (!solid && !wall && !top) continue;
        const Vec3 x(cx + dx, cy + dy, table_z_m + (k + 0.5) * res);
        c.points.push_back({x, p(x)});
      }
    }
  return c;
}

/// True when some point with p >= min_p lies inside the gripper of any candidate, or a gripper
/// corner dips below the table.
inline bool anyCandidateCollides(const GraspCandidates& cands, const ProbabilisticCloud& cloud,
                                 const GripperModel& g, const TablePlane& table,
                                 double min_p = 0.5) {
  for (const auto& c : cands) {
    if (gripperHitsCloud(g, c.opening_m, c.world_T_tool, cloud, min_p)) return true;
    if (lowestGripperHeight(g, c.opening_m, c.world_T_tool, table) < 0.0) return true;
  }
  return false;
}

}  // namespace pretouch::planning::test
