// The whole per-frame perception on the coffee-press frame that `pretouch run
// configs/default.yaml` captures first (sim hardware, built-in scene, trial seed 1, the Kinect
// plugin's defaults, the config's workspace box): Kinect integrate, tabletop segmentation,
// occlusion prior, transparency prior. Stock octomap insertPointCloud(discretize = true) runs
// once on the same cloud for the comparison and the agreement over the workspace's cells.
//
// Prints Google Benchmark's table, then per stage the median wall time and the median CPU time
// of the whole process (on a shared machine wall time also holds other people's work), and
// last the 30 Hz budget:
//   budget_33ms total=<ms> met=<yes|no> [gap=<ms>]
// Usage: bench_perception [--frames N] [--skip-stock] [benchmark flags]

#include <benchmark/benchmark.h>

#include "map_agreement.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "occlusion.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/kinect/kinect_sensor.hpp"
#include "pretouch/perception/tabletop.hpp"
#include "sim_hardware.hpp"
#include "transparency.hpp"

using namespace pretouch;

namespace {

using Clock = std::chrono::steady_clock;

double processCpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Stopwatch {
  Clock::time_point wall = Clock::now();
  double cpu = processCpu_s();
  // Milliseconds since the last lap: {wall, cpu}.
  std::pair<double, double> lap() {
    const auto w = Clock::now();
    const double c = processCpu_s();
    const std::pair<double, double> out{std::chrono::duration<double, std::milli>(w - wall).count(),
                                        1e3 * (c - cpu)};
    wall = w, cpu = c;
    return out;
  }
};

// The workspace of configs/default.yaml (world frame, m).
Box defaultWorkspace() {
  return Box{Vec3(0.30, -0.40, 0.60), Vec3(1.10, 0.40, 1.10)};
}

struct Fixture {
  kinect::KinectSensor kinect{ParamSet::defaults(kinect::KinectSensor::schema())};
  plugins::OcclusionPrior occlusion{ParamSet::defaults(plugins::OcclusionPrior::schema())};
  plugins::TransparencyPrior transparency{ParamSet::defaults(plugins::TransparencyPrior::schema())};
  Box workspace = defaultWorkspace();
  DepthFrame frame;

  Fixture() {
    ParamSet p = ParamSet::defaults(sim::SimHardware::schema());
    sim::SimHardware hw(p);
    HardwareContext ctx;
    ctx.depth = &kinect;
    ctx.seed = 1;
    if (hw.configure(ctx) != HardwareStatus::ok || hw.activate() != HardwareStatus::ok ||
        hw.beginTrial(1) != HardwareStatus::ok)
      throw Error("bench_perception: the sim hardware refused to start: " + hw.lastError());
    frame = hw.captureDepth();
  }
  TabletopParams tabletopParams() const {
    TabletopParams tp;
    tp.workspace = workspace;
    return tp;
  }
};
Fixture& fixture() {
  static Fixture f;
  return f;
}

enum Stage { kIntegrate, kSegment, kOcclusion, kTransparency, kTotal, kStages };
const char* kStageName[kStages] = {"kinect integrate", "tabletop segmentation", "occlusion prior",
                                   "transparency prior", "total"};

struct Figures {
  std::vector<double> wall[kStages], cpu[kStages];
  std::vector<double> steady_wall, steady_cpu;    // integrate into a map that holds the scene
  std::vector<kinect::IntegrateTimings> timings;  // one per frame
  ScanStats scan;
  std::size_t objects = 0, prior_cells = 0;
  std::unique_ptr<OccupancyMap> map;  // the last frame's map after the depth model
  double stock_s = -1, stock_cpu_s = -1;
  std::unique_ptr<octomap::OcTree> stock;
};
Figures& figures() {
  static Figures f;
  return f;
}

// One frame as `pretouch run` perceives it: a fresh map, the depth model, segmentation, priors.
void BM_PerceptionFrame(benchmark::State& state) {
  const Fixture& f = fixture();
  Figures& g = figures();
  for (auto _ : state) {
    state.PauseTiming();
    auto map = std::make_unique<OccupancyMap>();
    auto depth_only = std::make_unique<OccupancyMap>();
    state.ResumeTiming();
    Stopwatch sw;
    kinect::IntegrateTimings timings;
    g.scan = f.kinect.integrate(f.frame, f.workspace, *map, &timings);
    const auto integrate = sw.lap();
    const TabletopSegmentation seg = segmentTabletop(f.frame, f.tabletopParams());
    const auto segment = sw.lap();
    const PriorStats occ = f.occlusion.apply(f.frame, seg, *map);
    const auto occlusion = sw.lap();
    const PriorStats trans = f.transparency.apply(f.frame, seg, *map);
    const auto transparency = sw.lap();
    state.PauseTiming();
    const std::pair<double, double> laps[4] = {integrate, segment, occlusion, transparency};
    double tw = 0, tc = 0;
    for (int s = 0; s < 4; ++s) {
      g.wall[s].push_back(laps[s].first), g.cpu[s].push_back(laps[s].second);
      tw += laps[s].first, tc += laps[s].second;
    }
    g.wall[kTotal].push_back(tw), g.cpu[kTotal].push_back(tc);
    g.timings.push_back(timings);
    g.objects = seg.object_pixels.size();
    g.prior_cells = occ.cells_written + trans.cells_written;
    f.kinect.integrate(f.frame, f.workspace, *depth_only);
    g.map = std::move(depth_only);  // maps are freed here, outside the timing
    state.ResumeTiming();
  }
}

// Steady state at 30 Hz: the map already holds earlier frames of the scene.
void BM_IntegrateExistingMap(benchmark::State& state) {
  const Fixture& f = fixture();
  OccupancyMap map;
  f.kinect.integrate(f.frame, f.workspace, map);
  for (auto _ : state) {
    Stopwatch sw;
    f.kinect.integrate(f.frame, f.workspace, map);
    const auto t = sw.lap();
    figures().steady_wall.push_back(t.first), figures().steady_cpu.push_back(t.second);
  }
}

void BM_StockInsertPointCloud(benchmark::State& state) {
  const Fixture& f = fixture();
  const octomap::Pointcloud cloud = kinect::worldPoints(f.frame);
  const octomap::point3d origin = kinect::sensorOriginWorld(f.frame);
  const OccupancyMapParams p;
  for (auto _ : state) {
    state.PauseTiming();
    auto tree = std::make_unique<octomap::OcTree>(p.resolution_m);
    tree->setProbHit(p.p_hit), tree->setProbMiss(p.p_miss);
    tree->setClampingThresMin(p.clamp_min), tree->setClampingThresMax(p.clamp_max);
    state.ResumeTiming();
    Stopwatch sw;
    tree->insertPointCloud(cloud, origin, f.kinect.options().integration_max_range_m, false, true);
    const auto t = sw.lap();
    state.PauseTiming();
    figures().stock_s = 1e-3 * t.first, figures().stock_cpu_s = 1e-3 * t.second;
    figures().stock = std::move(tree);
    state.ResumeTiming();
  }
}

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Each part's median over the frames: one frame's figures move by milliseconds with whatever
// else runs on the machine.
kinect::IntegrateTimings medianTimings(const std::vector<kinect::IntegrateTimings>& all) {
  kinect::IntegrateTimings m = all.back();
  auto of = [&](double kinect::IntegrateTimings::*field) {
    std::vector<double> v;
    for (const auto& t : all) v.push_back(t.*field);
    m.*field = median(v);
  };
  using T = kinect::IntegrateTimings;
  for (auto field : {&T::keys_s, &T::merge_s, &T::apply_s, &T::keys_cpu_s, &T::keys_cpu_max_s,
                     &T::endpoints_cpu_max_s, &T::merge_cpu_s, &T::apply_cpu_s})
    of(field);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 15;
  bool stock = true;
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc)
      frames = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--skip-stock"))
      stock = false;
    else
      rest.push_back(argv[i]);
  }
  try {
    fixture();
  } catch (const std::exception& e) {
    std::cerr << "bench_perception: " << e.what() << "\n";
    return 2;
  }
  benchmark::RegisterBenchmark("perception/frame", BM_PerceptionFrame)
      ->Iterations(frames)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("kinect_integrate/existing_map", BM_IntegrateExistingMap)
      ->Iterations(frames)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  if (stock)
    benchmark::RegisterBenchmark("insertPointCloud/discretize", BM_StockInsertPointCloud)
        ->Iterations(1)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  int bargc = static_cast<int>(rest.size());
  benchmark::Initialize(&bargc, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();

  const Fixture& f = fixture();
  const Figures& g = figures();
  if (g.wall[kTotal].empty()) {
    std::cerr << "bench_perception: perception/frame did not run; no summary\n";
    return 1;
  }
  const kinect::IntegrateTimings timings = medianTimings(g.timings);
  const Box& ws = f.workspace;
  std::printf("\nframe: sim coffee_press (trial seed 1), %zu pixels, %zu returns, %zu used\n",
              f.frame.points_camera.size(), f.frame.validCount(), g.scan.points_used);
  std::printf("workspace: [%.2f %.2f %.2f] - [%.2f %.2f %.2f] m; map 5 mm\n", ws.min_m.x(),
              ws.min_m.y(), ws.min_m.z(), ws.max_m.x(), ws.max_m.y(), ws.max_m.z());
  std::printf("kinect: %zu rays, %zu walk steps, %zu free + %zu occupied cells updated\n",
              timings.rays, timings.steps, g.scan.free_cells, g.scan.occupied_cells);
  std::printf(
      "  integrate parts (median per part, wall): keys %.2f ms (cpu %.2f summed, busiest thread "
      "%.2f), merge %.2f ms, apply %.2f ms (cpu %.2f)\n",
      1e3 * timings.keys_s, 1e3 * timings.keys_cpu_s, 1e3 * timings.keys_cpu_max_s,
      1e3 * timings.merge_s, 1e3 * timings.apply_s, 1e3 * timings.apply_cpu_s);
  std::printf("    of the keys: endpoints %.2f ms cpu (busiest thread); merge cpu %.2f ms\n",
              1e3 * timings.endpoints_cpu_max_s, 1e3 * timings.merge_cpu_s);
  std::printf("segmentation: %zu objects; priors wrote %zu cells\n", g.objects, g.prior_cells);
  // On an idle 2-core machine the wall time of a frame is about its critical path: the busiest
  // thread of the parallel ray walks, then the serial parts.
  // Segmentation and priors: the smaller of wall and CPU time (segmentation uses two threads).
  auto idle = [&](int s) { return std::min(median(g.wall[s]), median(g.cpu[s])); };
  const double critical =
      1e3 * (timings.keys_cpu_max_s + timings.merge_cpu_s + timings.apply_cpu_s) + idle(kSegment) +
      idle(kOcclusion) + idle(kTransparency);
  std::printf(
      "critical path from cpu times (busiest walk thread + serial parts; about the wall time "
      "on an idle machine): %.2f ms\n",
      critical);
  std::printf("per frame, median of %zu (fresh map each frame):\n", g.wall[kTotal].size());
  for (int s = 0; s < kStages; ++s)
    std::printf("  %-22s wall %8.2f ms   cpu %8.2f ms (all threads)\n", kStageName[s],
                median(g.wall[s]), median(g.cpu[s]));
  std::printf("  first frame of the process (cold: fresh pages, first calls into PCL):");
  for (int s = 0; s < kStages; ++s) std::printf(" %s %.1f", kStageName[s], g.wall[s].front());
  std::printf(" ms wall\n");
  if (!g.steady_wall.empty())
    std::printf("  %-22s wall %8.2f ms   cpu %8.2f ms (map already holds the scene)\n",
                "kinect integrate", median(g.steady_wall), median(g.steady_cpu));
  if (g.stock) {
    const bench::MapAgreement agreement = bench::compareMaps(*g.stock, *g.map->tree(), ws);
    const std::size_t cells = agreement.cells;
    const double a = agreement.fraction();
    const double ours = median(g.wall[kIntegrate]);
    std::printf(
        "stock octomap insertPointCloud(discretize): wall %.1f ms (cpu %.1f), ours %.2f ms: "
        "ratio %.1f\n",
        1e3 * g.stock_s, 1e3 * g.stock_cpu_s, ours, 1e3 * g.stock_s / ours);
    std::printf("agreement with stock over the workspace's %zu cells: %.6f\n", cells, a);
  }
  const double total = median(g.wall[kTotal]);
  if (total <= 33.0)
    std::printf("budget_33ms total=%.2f met=yes\n", total);
  else
    std::printf("budget_33ms total=%.2f met=no gap=%.2f\n", total, total - 33.0);
  return 0;
}
