// Stock octomap insertPointCloud against the Kinect plugin's inverse model on one tabletop
// frame. Prints Google Benchmark's table, then plain figures; the last line is
//   speedup_vs_insertPointCloud_discretized=<x> agreement=<fraction>
// Usage: bench_kinect [--frame FILE.pcd] [--iterations N] [benchmark flags]

#include <benchmark/benchmark.h>

#include "map_agreement.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "pretouch/core/error.hpp"
#include "pretouch/kinect/kinect_sensor.hpp"
#include "pretouch/kinect/tabletop_world.hpp"

using namespace pretouch;
using namespace pretouch::kinect;
using Clock = std::chrono::steady_clock;

namespace {

struct Setup {
  DepthFrame frame;
  Box workspace = benchWorkspace();
  KinectOptions options;
  std::string source = "synthetic tabletop (table + cylinder at 1 m), seed 1";
};
Setup& setup() {
  static Setup s;
  return s;
}

// Minimal PCD reader: FIELDS starting x y z (float), DATA ascii or binary, VIEWPOINT as the
// camera pose (tx ty tz qw qx qy qz), points in the camera optical frame; WIDTH x HEIGHT kept.
DepthFrame readPcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the frame");
  DepthFrame f;
  std::string line, data;
  std::vector<std::string> fields;
  std::vector<int> sizes;
  long width = 0, height = 1, points = 0;
  double vp[7] = {0, 0, 0, 1, 0, 0, 0};
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "FIELDS") {
      for (std::string s; ls >> s;) fields.push_back(s);
    } else if (key == "SIZE") {
      for (int s; ls >> s;) sizes.push_back(s);
    } else if (key == "WIDTH") {
      ls >> width;
    } else if (key == "HEIGHT") {
      ls >> height;
    } else if (key == "POINTS") {
      ls >> points;
    } else if (key == "VIEWPOINT") {
      for (double& v : vp) ls >> v;
    } else if (key == "DATA") {
      ls >> data;
      break;
    }
  }
  if (fields.size() < 3 || fields[0] != "x" || fields[1] != "y" || fields[2] != "z")
    throw Error(path + ": the PCD's first fields must be x y z");
  if (sizes.size() != fields.size()) sizes.assign(fields.size(), 4);
  f.points_camera.resize(points);
  if (data == "ascii") {
    for (long i = 0; i < points && std::getline(in, line); ++i) {
      std::istringstream ls(line);
      std::string x, y, z;
      ls >> x >> y >> z;
      f.points_camera[i] = Vec3f(std::stof(x), std::stof(y), std::stof(z));
    }
  } else if (data == "binary") {
    std::size_t stride = 0;
    for (int s : sizes) stride += s;
    std::vector<char> buf(stride);
    for (long i = 0; i < points; ++i) {
      if (!in.read(buf.data(), stride)) throw Error(path + ": truncated binary data");
      float xyz[3];
      std::memcpy(xyz, buf.data(), sizeof xyz);
      f.points_camera[i] = Vec3f(xyz[0], xyz[1], xyz[2]);
    }
  } else {
    throw Error(path + ": DATA " + data + " is not supported (ascii or binary)");
  }
  f.intrinsics.width_px = static_cast<int>(width);
  f.intrinsics.height_px = static_cast<int>(height);
  f.world_T_camera = Pose::Identity();
  f.world_T_camera.translation() = Vec3(vp[0], vp[1], vp[2]);
  f.world_T_camera.linear() =
      Eigen::Quaterniond(vp[3], vp[4], vp[5], vp[6]).normalized().toRotationMatrix();
  return f;
}

octomap::OcTree stockTree() {
  octomap::OcTree t(0.005);
  const OccupancyMapParams p;
  t.setProbHit(p.p_hit);
  t.setProbMiss(p.p_miss);
  t.setClampingThresMin(p.clamp_min);
  t.setClampingThresMax(p.clamp_max);
  return t;
}

// Figures kept from the benchmark runs for the plain summary.
struct Figures {
  double stock_discrete_s = -1, stock_raw_s = -1;
  std::vector<double> plugin_s;
  IntegrateTimings last_timings;
  ScanStats last_stats;
  std::unique_ptr<octomap::OcTree> stock_discrete, stock_raw;
  std::unique_ptr<OccupancyMap> plugin_map;
  double existing_map_median_s = -1;
};
Figures& figures() {
  static Figures f;
  return f;
}

void stock(benchmark::State& state, bool discretize) {
  const Setup& s = setup();
  const octomap::Pointcloud cloud = worldPoints(s.frame);
  const octomap::point3d origin = sensorOriginWorld(s.frame);
  for (auto _ : state) {
    state.PauseTiming();
    auto tree = std::make_unique<octomap::OcTree>(stockTree());
    state.ResumeTiming();
    const auto t0 = Clock::now();
    tree->insertPointCloud(cloud, origin, s.options.integration_max_range_m, false, discretize);
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    state.PauseTiming();
    (discretize ? figures().stock_discrete_s : figures().stock_raw_s) = dt;
    (discretize ? figures().stock_discrete : figures().stock_raw) = std::move(tree);
    state.ResumeTiming();
  }
  state.counters["points"] = static_cast<double>(cloud.size());
}
void BM_insertPointCloud_discretized(benchmark::State& state) {
  stock(state, true);
}
void BM_insertPointCloud(benchmark::State& state) {
  stock(state, false);
}

void BM_kinect_integrate(benchmark::State& state) {
  const Setup& s = setup();
  const KinectSensor sensor(s.options);
  for (auto _ : state) {
    state.PauseTiming();
    auto map = std::make_unique<OccupancyMap>();
    state.ResumeTiming();
    IntegrateTimings t;
    const auto t0 = Clock::now();
    const ScanStats st = sensor.integrate(s.frame, s.workspace, *map, &t);
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    state.PauseTiming();
    figures().plugin_s.push_back(dt);
    figures().last_timings = t;
    figures().last_stats = st;
    figures().plugin_map = std::move(map);  // the old map is freed here, outside the timing
    state.ResumeTiming();
  }
}

// Steady state: the map already holds earlier frames, so cells exist and nothing is allocated.
void BM_kinect_integrate_existing_map(benchmark::State& state) {
  const Setup& s = setup();
  const KinectSensor sensor(s.options);
  OccupancyMap map;
  sensor.integrate(s.frame, s.workspace, map);
  std::vector<double> times;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    sensor.integrate(s.frame, s.workspace, map);
    times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  figures().existing_map_median_s = times[times.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int iterations = 20;
  std::vector<char*> rest{argv[0]};
  try {
    for (int i = 1; i < argc; ++i) {
      if (!std::strcmp(argv[i], "--frame") && i + 1 < argc) {
        setup().frame = readPcd(argv[++i]);
        setup().source = argv[i];
      } else if (!std::strcmp(argv[i], "--iterations") && i + 1 < argc) {
        iterations = std::max(1, std::atoi(argv[++i]));
      } else {
        rest.push_back(argv[i]);
      }
    }
    if (setup().frame.points_camera.empty())
      setup().frame = KinectSensor(setup().options).render(benchTabletop(), benchCameraPose(), 1);
  } catch (const std::exception& e) {
    std::cerr << "bench_kinect: " << e.what() << "\n";
    return 2;
  }
  benchmark::RegisterBenchmark("insertPointCloud/discretize", BM_insertPointCloud_discretized)
      ->Iterations(1)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("insertPointCloud/raw", BM_insertPointCloud)
      ->Iterations(1)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("kinect_integrate/workspace", BM_kinect_integrate)
      ->Iterations(iterations)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("kinect_integrate/workspace_existing_map",
                               BM_kinect_integrate_existing_map)
      ->Iterations(iterations)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  int bargc = static_cast<int>(rest.size());
  benchmark::Initialize(&bargc, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();

  Figures& f = figures();
  if (f.plugin_s.empty() || !f.stock_discrete || !f.stock_raw) {
    if (!f.plugin_s.empty())
      std::printf(
          "kinect integrate: last run keys %.2f ms, merge %.2f ms, apply %.2f ms; rays %zu, steps "
          "%zu, %zu cells\n",
          1e3 * f.last_timings.keys_s, 1e3 * f.last_timings.merge_s, 1e3 * f.last_timings.apply_s,
          f.last_timings.rays, f.last_timings.steps, f.last_stats.cells_updated);
    std::printf("  cpu: keys %.2f ms (busiest thread %.2f), merge %.2f ms, apply %.2f ms\n",
                1e3 * f.last_timings.keys_cpu_s, 1e3 * f.last_timings.keys_cpu_max_s,
                1e3 * f.last_timings.merge_cpu_s, 1e3 * f.last_timings.apply_cpu_s);
    std::cerr
        << "bench_kinect: run all three benchmarks (no --benchmark_filter) for the summary line\n";
    return 1;
  }
  std::vector<double> p = f.plugin_s;
  std::sort(p.begin(), p.end());
  const double median = p[p.size() / 2];
  const Setup& s = setup();
  const bench::MapAgreement g =
      bench::compareMaps(*f.stock_discrete, *f.plugin_map->tree(), s.workspace);
  const bench::MapAgreement graw =
      bench::compareMaps(*f.stock_raw, *f.plugin_map->tree(), s.workspace);
  const double agreement = g.fraction();
  std::printf("\nframe: %s, %zu valid points of %zu\n", s.source.c_str(), s.frame.validCount(),
              s.frame.points_camera.size());
  std::printf("workspace: [%.3f %.3f %.3f] - [%.3f %.3f %.3f] m, %zu cells of 5 mm\n",
              s.workspace.min_m.x(), s.workspace.min_m.y(), s.workspace.min_m.z(),
              s.workspace.max_m.x(), s.workspace.max_m.y(), s.workspace.max_m.z(), g.cells);
  std::printf("insertPointCloud discretize=true : %9.1f ms\n", 1e3 * f.stock_discrete_s);
  std::printf("insertPointCloud discretize=false: %9.1f ms\n", 1e3 * f.stock_raw_s);
  std::printf("kinect integrate (median of %zu) : %9.2f ms (best %.2f, threads %d)\n", p.size(),
              1e3 * median, 1e3 * p.front(), s.options.threads);
  std::printf(
      "  last run: keys %.2f ms, merge %.2f ms, apply %.2f ms; %zu free + %zu occupied cells, %zu "
      "endpoints in workspace\n",
      1e3 * f.last_timings.keys_s, 1e3 * f.last_timings.merge_s, 1e3 * f.last_timings.apply_s,
      f.last_stats.free_cells, f.last_stats.occupied_cells, f.last_stats.points_used);
  std::printf(
      "  cpu: keys %.2f ms summed over threads (busiest thread %.2f), merge %.2f ms, apply %.2f "
      "ms\n",
      1e3 * f.last_timings.keys_cpu_s, 1e3 * f.last_timings.keys_cpu_max_s,
      1e3 * f.last_timings.merge_cpu_s, 1e3 * f.last_timings.apply_cpu_s);
  std::printf("kinect integrate into a map that already holds the scene (median): %.2f ms\n",
              1e3 * f.existing_map_median_s);
  std::printf("  rays %zu, walk steps in the clip box %zu\n", f.last_timings.rays,
              f.last_timings.steps);
  std::printf(
      "agreement with discretized: %.6f same log-odds, %.6f same side of 0.5 (%zu cells known to "
      "stock)\n",
      agreement, double(g.same_side) / g.cells, g.known);
  std::printf("agreement with raw        : %.6f same log-odds, %.6f same side of 0.5\n",
              double(graw.same_value) / graw.cells, double(graw.same_side) / graw.cells);
  std::printf("speedup vs raw: %.1f\n", f.stock_raw_s / median);
  std::printf("speedup_vs_insertPointCloud_discretized=%.1f agreement=%.6f\n",
              f.stock_discrete_s / median, agreement);
  return 0;
}
