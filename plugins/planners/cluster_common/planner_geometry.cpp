#include "planner_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "pretouch/core/error.hpp"

namespace pretouch::planning {

void checkCloud(const ProbabilisticCloud& cloud, const std::string& who) {
  if (!(cloud.resolution_m > 0.0) || !std::isfinite(cloud.resolution_m))
    throw Error(who + ": the cloud's resolution_m is " + std::to_string(cloud.resolution_m) +
                "; it must be the positive cell size the points came from");
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const auto& pt = cloud.points[i];
    if (!pt.position_m.allFinite() || !std::isfinite(pt.p))
      throw Error(
          who + ": cloud point " + std::to_string(i) +
          " has a non-finite position or probability; pass the cloud the occupancy map produced "
          "(OccupancyMap::probabilisticCloud) or drop such points first");
  }
}

void checkGripper(const GripperModel& g, const std::string& who) {
  const bool ok = g.max_opening_m > 0.0 && g.min_opening_m >= 0.0 &&
                  g.min_opening_m <= g.max_opening_m && g.finger_end_x_m > g.finger_start_x_m &&
                  g.finger_thickness_m > 0.0 && g.finger_height_m > 0.0 &&
                  (g.palm.max_m.array() > g.palm.min_m.array()).all() && g.pad_length_m > 0.0 &&
                  g.pad_height_m > 0.0 && g.pregrasp_backoff_m >= 0.0;
  if (!ok)
    throw Error(who +
                ": the gripper model is inconsistent (check palm min < max, finger_start_x_m < "
                "finger_end_x_m, "
                "positive finger and pad sizes, 0 <= min_opening_m <= max_opening_m)");
}

Vec3 tableNormal(const TablePlane& table, const std::string& who) {
  const double n = table.normal.norm();
  if (!table.normal.allFinite() || !std::isfinite(table.offset_m) || n < 1e-9)
    throw Error(who +
                ": the table plane has a zero or non-finite normal; pass the plane table "
                "segmentation found");
  return table.normal / n;
}

std::array<Box, 3> gripperBoxes(const GripperModel& g, double opening_m) {
  return {g.palm, g.fingerBox(Finger::left, opening_m), g.fingerBox(Finger::right, opening_m)};
}

double lowestGripperHeight(const GripperModel& g, double opening_m, const Pose& world_T_tool,
                           const TablePlane& table) {
  const Vec3 n = table.normal.normalized();
  const double offset = table.offset_m / table.normal.norm();
  double lowest = std::numeric_limits<double>::infinity();
  for (const Box& b : gripperBoxes(g, opening_m))
    for (int c = 0; c < 8; ++c) {
      const Vec3 corner((c & 1) ? b.max_m.x() : b.min_m.x(), (c & 2) ? b.max_m.y() : b.min_m.y(),
                        (c & 4) ? b.max_m.z() : b.min_m.z());
      lowest = std::min(lowest, n.dot(world_T_tool * corner) + offset);
    }
  return lowest;
}

bool gripperHitsCloud(const GripperModel& g, double opening_m, const Pose& world_T_tool,
                      const ProbabilisticCloud& cloud, double min_p) {
  const Pose tool_T_world = world_T_tool.inverse();
  const auto boxes = gripperBoxes(g, opening_m);
  for (const auto& pt : cloud.points) {
    if (pt.p < min_p) continue;
    const Vec3 q = tool_T_world * pt.position_m;
    for (const Box& b : boxes)
      if (b.contains(q)) return true;
  }
  return false;
}

bool findContacts(const ProbabilisticCloud& cloud, const std::vector<int>* indices,
                  const GripperModel& g, double opening_m, const Pose& world_T_tool,
                  std::array<Vec3, 2>* contacts_world) {
  const Pose tool_T_world = world_T_tool.inverse();
  const Box region = g.closingRegion(opening_m);
  // A cell stands for something anywhere inside it: it is under the pad only when all of it is.
  const double res = cloud.resolution_m;
  const double half_len = 0.5 * (g.pad_length_m - res), half_h = 0.5 * (g.pad_height_m - res);
  struct Seen {
    Vec3 q, world;
    bool under_pad;
  };
  std::vector<Seen> seen;
  auto visit = [&](const ProbabilisticPoint& pt) {
    const Vec3 q = tool_T_world * pt.position_m;
    if (!region.contains(q)) return;
    seen.push_back({q, pt.position_m,
                    std::abs(q.x() - g.pad_centre_x_m) <= half_len && std::abs(q.z()) <= half_h});
  };
  if (indices) {
    for (int i : *indices) visit(cloud.points[static_cast<std::size_t>(i)]);
  } else {
    for (const auto& pt : cloud.points) visit(pt);
  }
  // Each finger meets the outermost cells first (the extreme y; left: largest). Many cells of a
  // flat face tie; of those, the one nearest the pad centre is where the pad lands.
  const double tie_m = 0.25 * res;
  for (int f = 0; f < 2; ++f) {
    const double sign = f == 0 ? 1.0 : -1.0;
    double first = -std::numeric_limits<double>::infinity(), first_pad = first;
    for (const Seen& s : seen) {
      first = std::max(first, sign * s.q.y());
      if (s.under_pad) first_pad = std::max(first_pad, sign * s.q.y());
    }
    if (!std::isfinite(first_pad) || first_pad < first - res) return false;
    double best_d = std::numeric_limits<double>::infinity();
    for (const Seen& s : seen) {
      if (!s.under_pad || sign * s.q.y() < first_pad - tie_m) continue;
      const double d = std::hypot(s.q.x() - g.pad_centre_x_m, s.q.z());
      if (d < best_d) best_d = d, (*contacts_world)[f] = s.world;
    }
  }
  return true;
}

GraspCandidate makeCandidate(const Pose& world_T_tool, const GripperModel& g, double opening_m,
                             double score, std::string family,
                             const std::array<Vec3, 2>& contacts_world) {
  GraspCandidate c;
  c.world_T_tool = world_T_tool;
  c.approach_dir = world_T_tool.linear().col(0).normalized();
  c.closing_axis = world_T_tool.linear().col(1).normalized();
  c.world_T_pregrasp = world_T_tool;
  c.world_T_pregrasp.translation() -= g.pregrasp_backoff_m * c.approach_dir;
  c.opening_m = opening_m;
  c.score = score;
  c.family = std::move(family);
  c.contacts_world = contacts_world;
  return c;
}

ProbabilisticCloud largestComponent(const ProbabilisticCloud& cloud) {
  ProbabilisticCloud out;
  out.resolution_m = cloud.resolution_m;
  const std::size_t n = cloud.points.size();
  if (n == 0) return out;
  auto pack = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    constexpr std::int64_t kOff = 1 << 20;
    return ((i + kOff) << 42) | ((j + kOff) << 21) | (k + kOff);
  };
  std::vector<std::array<std::int64_t, 3>> idx(n);
  std::unordered_map<std::int64_t, int> at;
  at.reserve(2 * n);
  for (std::size_t p = 0; p < n; ++p) {
    // Rounded from the first point, not floored from the origin: a cloud whose centres lie on
    // cell boundaries (any lattice but the map's own) must not split between neighbours.
    for (int d = 0; d < 3; ++d)
      idx[p][static_cast<std::size_t>(d)] = static_cast<std::int64_t>(std::llround(
          (cloud.points[p].position_m[d] - cloud.points[0].position_m[d]) / cloud.resolution_m));
    at.emplace(pack(idx[p][0], idx[p][1], idx[p][2]), static_cast<int>(p));
  }
  std::vector<int> label(n, -1), stack;
  std::vector<std::size_t> sizes;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (label[seed] >= 0) continue;
    const int l = static_cast<int>(sizes.size());
    sizes.push_back(0);
    label[seed] = l;
    stack.assign(1, static_cast<int>(seed));
    while (!stack.empty()) {
      const auto& c = idx[static_cast<std::size_t>(stack.back())];
      const std::int64_t ci = c[0], cj = c[1], ck = c[2];
      stack.pop_back();
      ++sizes.back();
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj)
          for (int dk = -1; dk <= 1; ++dk) {
            const auto it = at.find(pack(ci + di, cj + dj, ck + dk));
            if (it == at.end() || label[static_cast<std::size_t>(it->second)] >= 0) continue;
            label[static_cast<std::size_t>(it->second)] = l;
            stack.push_back(it->second);
          }
    }
  }
  const int best = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  for (std::size_t p = 0; p < n; ++p)
    if (label[p] == best) out.points.push_back(cloud.points[p]);
  return out;
}

void rankCandidates(GraspCandidates& candidates, std::size_t max_count) {
  std::stable_sort(
      candidates.begin(), candidates.end(),
      [](const GraspCandidate& a, const GraspCandidate& b) { return a.score > b.score; });
  if (candidates.size() > max_count) candidates.resize(max_count);
}

}  // namespace pretouch::planning
