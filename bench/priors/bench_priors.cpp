// Per-stage times of table segmentation and the two shape priors on a 640 x 480 Kinect-like
// frame of a coffee press made of boxes (opaque base, glass body, opaque lid) beside an opaque
// box. The map is integrated once with OctoMap's semantics (not timed: the depth model is
// benchmarked with its plugin); each prior runs on a fresh copy of that map.
// Last line: `perception_ms segment=<> occlusion=<> transparency=<> total=<>`.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include <unistd.h>

#include "occlusion.hpp"
#include "pretouch/perception/tabletop.hpp"
#include "synthetic_scene.hpp"
#include "transparency.hpp"

using namespace pretouch;

namespace {

struct Fixture {
  DepthFrame frame;
  TabletopSegmentation seg;
  std::string map_file;
  plugins::OcclusionPrior occlusion{ParamSet::defaults(plugins::OcclusionPrior::schema())};
  plugins::TransparencyPrior transparency{ParamSet::defaults(plugins::TransparencyPrior::schema())};

  Fixture() {
    test::SyntheticScene scene;
    scene.add(Box{Vec3(0.76, -0.05, 0.75), Vec3(0.86, 0.05, 0.78)}, false);  // base
    scene.add(Box{Vec3(0.76, -0.05, 0.78), Vec3(0.86, 0.05, 0.93)}, true);   // glass jug
    scene.add(Box{Vec3(0.76, -0.05, 0.93), Vec3(0.86, 0.05, 0.95)}, false);  // lid
    scene.add(Box{Vec3(0.74, 0.10, 0.75), Vec3(0.82, 0.16, 0.87)}, false);   // an opaque box
    frame = test::renderFrame(scene, test::tabletopCamera(), test::kinectIntrinsics(640), 1.0, 1);
    OccupancyMap map;
    test::referenceIntegrate(frame, Box{Vec3(0.5, -0.3, 0.70), Vec3(1.1, 0.3, 1.05)}, map);
    map_file = (std::filesystem::temp_directory_path() /
                ("pretouch_bench_priors_" + std::to_string(::getpid()) + ".ot"))
                   .string();
    map.save(map_file);
    seg = segmentTabletop(frame);
  }
  ~Fixture() { std::filesystem::remove(map_file); }
  OccupancyMap freshMap() const { return OccupancyMap::load(map_file); }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_Segment(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(segmentTabletop(f.frame));
  state.counters["objects"] = static_cast<double>(f.seg.object_pixels.size());
}

template <class Prior>
void runPrior(benchmark::State& state, const Prior& prior) {
  const Fixture& f = fixture();
  PriorStats stats;
  // Maps loaded (and later freed) outside the timed region.
  std::vector<OccupancyMap> maps;
  for (benchmark::IterationCount i = 0; i < state.max_iterations; ++i) maps.push_back(f.freshMap());
  std::size_t next = 0;
  for (auto _ : state) stats = prior.apply(f.frame, f.seg, maps[next++]);
  state.counters["rays"] = static_cast<double>(stats.rays);
  state.counters["cells"] = static_cast<double>(stats.cells_written);
}
void BM_Occlusion(benchmark::State& state) {
  runPrior(state, fixture().occlusion);
}
void BM_Transparency(benchmark::State& state) {
  runPrior(state, fixture().transparency);
}

BENCHMARK(BM_Segment)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(BM_Occlusion)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_Transparency)->Unit(benchmark::kMillisecond)->Iterations(5);

double medianMs(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  // The whole chain in order, as `pretouch perceive` runs it, median of 7 frames.
  const Fixture& f = fixture();
  std::vector<double> seg_ms, occ_ms, trans_ms, total_ms;
  using clock = std::chrono::steady_clock;
  auto ms = [](clock::time_point a, clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  std::vector<OccupancyMap> maps;
  for (int i = 0; i < 7; ++i) maps.push_back(f.freshMap());
  for (int i = 0; i < 7; ++i) {
    OccupancyMap& map = maps[i];
    const auto t0 = clock::now();
    const TabletopSegmentation seg = segmentTabletop(f.frame);
    const auto t1 = clock::now();
    f.occlusion.apply(f.frame, seg, map);
    const auto t2 = clock::now();
    f.transparency.apply(f.frame, seg, map);
    const auto t3 = clock::now();
    seg_ms.push_back(ms(t0, t1)), occ_ms.push_back(ms(t1, t2)), trans_ms.push_back(ms(t2, t3)),
        total_ms.push_back(ms(t0, t3));
  }
  std::printf("perception_ms segment=%.2f occlusion=%.2f transparency=%.2f total=%.2f\n",
              medianMs(seg_ms), medianMs(occ_ms), medianMs(trans_ms), medianMs(total_ms));
  benchmark::Shutdown();
  return 0;
}
