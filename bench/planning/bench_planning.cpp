// One decision step of the pretouch loop, stage by stage: the probabilistic cloud leaves the
// occupancy map, a planner plans on it, and the stability metrics judge the best candidate.
//
//   bench_planning [--cloud FILE.pcd] [--table_z_m 0.75] [benchmark flags]
//
// Without --cloud it runs on a synthetic coffee press on a table at z = 0.75 m: an upright
// cylinder of 5 mm cells, height 20 cm, whose camera-facing half of the surface is sensed
// (p = 0.97) and whose far half and inside only a prior supports (p = 0.6). At the 5 cm radius
// of a real press the PR2 hand (9 cm opening) cannot close around it, so a 3.5 cm variant runs
// too, where every stage has work to do. --cloud reads an ASCII PCD with fields x y z intensity
// (intensity = p), as OccupancyMap's savePcd writes it.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "cluster_planner.hpp"
#include "knn_mean.hpp"
#include "pad_mass.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/map/occupancy_map.hpp"
#include "test_clouds.hpp"
#ifdef PRETOUCH_BENCH_WITH_HULL
#include "hull_planner.hpp"
#endif

using namespace pretouch;
using namespace pretouch::planning;

namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double g_table_z = 0.75;

ProbabilisticCloud readPcd(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open the cloud file");
  std::string line;
  bool data = false;
  ProbabilisticCloud c;
  while (std::getline(in, line)) {
    if (!data) {
      if (line.rfind("FIELDS", 0) == 0 && line.find("x y z intensity") == std::string::npos)
        throw Error(
            path +
            ": expected FIELDS x y z intensity (intensity = occupancy p), as savePcd writes");
      if (line.rfind("DATA", 0) == 0) {
        if (line.find("ascii") == std::string::npos)
          throw Error(path + ": only DATA ascii PCD files are read");
        data = true;
      }
      continue;
    }
    std::istringstream ss(line);
    double x, y, z, p;
    if (ss >> x >> y >> z >> p) c.points.push_back({Vec3(x, y, z), p});
  }
  if (c.points.empty()) throw Error(path + ": no points read");
  return c;
}

ProbabilisticCloud press(double radius_m) {
  // The camera looks from the robot (world origin) along +x: the half with x < 0.6 faces it.
  const double cx = 0.6, cy = 0.0, res = 0.005;
  return test::cylinderCloud(cx, cy, g_table_z, radius_m, 0.20, true, [&](const Vec3& x) {
    const double r = std::hypot(x.x() - cx, x.y() - cy);
    const bool surface = r > radius_m - res || x.z() > g_table_z + 0.20 - res;
    return surface && x.x() < cx ? 0.97 : 0.6;
  });
}

// The cloud goes into an occupancy map once; each step extracts it again, as the loop does.
struct World {
  std::string name;
  std::unique_ptr<OccupancyMap> map;
  std::size_t points = 0;
};

std::vector<World>& worlds() {
  static std::vector<World> w;
  return w;
}

void addWorld(const std::string& name, const ProbabilisticCloud& cloud) {
  World w;
  w.name = name;
  w.map = std::make_unique<OccupancyMap>();
  std::vector<std::pair<CellKey, double>> cells;
  for (const auto& p : cloud.points) {
    CellKey k;
    if (w.map->keyOf(p.position_m, &k)) cells.emplace_back(k, p.p);
  }
  w.map->applyProbabilities(cells);
  w.points = w.map->probabilisticCloud().size();
  worlds().push_back(std::move(w));
}

template <class Plan>
void decisionStep(benchmark::State& state, const World& world, Plan plan) {
  const GripperModel gripper;
  const TablePlane table = TablePlane::horizontal(g_table_z);
  const plugins::KnnMeanStability knn(ParamSet::defaults(plugins::KnnMeanStability::schema()));
  const plugins::PadMassStability pad(ParamSet::defaults(plugins::PadMassStability::schema()));
  double t_cloud = 0, t_plan = 0, t_knn = 0, t_pad = 0, cands = 0, s_min = 0;
  std::map<std::string, double> inner;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const ProbabilisticCloud cloud = world.map->probabilisticCloud();
    const auto t1 = Clock::now();
    std::map<std::string, double> st;
    const GraspCandidates c = plan(cloud, gripper, table, st);
    const auto t2 = Clock::now();
    double s = 0.0;
    if (!c.empty()) {
      const auto r = knn.evaluate(c.front(), gripper, cloud);
      s = std::min(r.finger[0].s, r.finger[1].s);
      benchmark::DoNotOptimize(r);
    }
    const auto t3 = Clock::now();
    if (!c.empty()) benchmark::DoNotOptimize(pad.evaluate(c.front(), gripper, cloud));
    const auto t4 = Clock::now();
    t_cloud += ms(t0, t1), t_plan += ms(t1, t2), t_knn += ms(t2, t3), t_pad += ms(t3, t4);
    cands += static_cast<double>(c.size());
    s_min += s;
    for (const auto& [k, v] : st) inner[k] += v;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["points"] = static_cast<double>(world.points);
  state.counters["cloud_ms"] = t_cloud / n;
  state.counters["plan_ms"] = t_plan / n;
  state.counters["knn_ms"] = t_knn / n;
  state.counters["padmass_ms"] = t_pad / n;
  state.counters["candidates"] = cands / n;
  state.counters["best_s_knn"] = s_min / n;
  for (const auto& [k, v] : inner) state.counters[k] = v / n;
  state.SetLabel("cloud + plan + knn_mean; pad_mass timed apart");
}

void registerAll() {
  for (const World& w : worlds()) {
    const World* wp = &w;
    // The two cluster planners differ only in whether points count by their probability.
    for (const auto& [name, weighted] : {std::pair<const char*, bool>{"weighted_pca", true},
                                         std::pair<const char*, bool>{"pca_baseline", false}}) {
      const bool wt = weighted;
      benchmark::RegisterBenchmark(
          ("step/" + std::string(name) + "/" + w.name).c_str(),
          [wp, wt](benchmark::State& s) {
            const ClusterGraspPlanner p(ParamSet::defaults(ClusterPlannerOptions::schema()), wt);
            decisionStep(s, *wp,
                         [&](const ProbabilisticCloud& c, const GripperModel& g,
                             const TablePlane& t, std::map<std::string, double>& st) {
                           ClusterPlanStats ps;
                           auto r = p.plan(c, g, t, &ps);
                           st["box_ms"] = ps.box_s * 1e3, st["grid_ms"] = ps.grid_s * 1e3,
                           st["search_ms"] = ps.search_s * 1e3,
                           st["contacts_ms"] = ps.contacts_s * 1e3;
                           return r;
                         });
          })
          ->Unit(benchmark::kMillisecond);
    }
#ifdef PRETOUCH_BENCH_WITH_HULL
    benchmark::RegisterBenchmark(("step/cgal_hull/" + w.name).c_str(), [wp](benchmark::State& s) {
      const HullGraspPlanner p(ParamSet::defaults(HullPlannerOptions::schema()));
      decisionStep(s, *wp,
                   [&](const ProbabilisticCloud& c, const GripperModel& g, const TablePlane& t,
                       std::map<std::string, double>& st) {
                     HullPlanStats ps;
                     auto r = p.plan(c, g, t, &ps);
                     st["hull_ms"] = ps.hull_s * 1e3, st["obb_ms"] = ps.obb_s * 1e3,
                     st["pairs_ms"] = ps.pairs_s * 1e3, st["search_ms"] = ps.search_s * 1e3;
                     return r;
                   });
    })->Unit(benchmark::kMillisecond);
#endif
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> rest;
  std::string cloud_file;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--cloud") == 0 && i + 1 < argc)
      cloud_file = argv[++i];
    else if (std::strcmp(argv[i], "--table_z_m") == 0 && i + 1 < argc)
      g_table_z = std::atof(argv[++i]);
    else
      rest.push_back(argv[i]);
  }
  try {
    if (!cloud_file.empty()) {
      addWorld("file", readPcd(cloud_file));
    } else {
      addWorld("press_r50", press(0.05));
      addWorld("press_r35", press(0.035));
    }
  } catch (const Error& e) {
    std::cerr << "bench_planning: " << e.what() << "\n";
    return 2;
  }
  registerAll();
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
