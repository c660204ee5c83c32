// How long the ompl_fcl motion checker takes on a tabletop map like the paper's coffee press: a
// 10 cm wide, 15 cm tall cylinder of cells on a table, its camera side sensed (p = 0.97) and its
// far side guessed by a prior (p = 0.55), plus the sensed table top.
//
//   ./build/bin/bench_motion
//
// Counters: pose_checks = gripper poses tested per call (each is FCL box-vs-octree and
// box-vs-table queries), waypoints = length of the returned path.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>

#include "ompl_fcl.hpp"

using namespace pretouch;
using plugins::OmplFclMotionChecker;

namespace {

constexpr double kTableZ = 0.75;
constexpr double kOpening = 0.08;
const Vec3 kPressCentre(0.6, 0.0, kTableZ);
constexpr double kPressRadius = 0.05, kPressHeight = 0.15;

OccupancyMap& pressMap() {
  static OccupancyMap map = [] {
    OccupancyMap m;
    const double r = m.resolution();
    std::vector<std::pair<CellKey, double>> cells;
    auto add = [&](const Vec3& x, double p) {
      CellKey k;
      if (m.keyOf(x, &k)) cells.emplace_back(k, p);
    };
    // Table top seen by the camera, 50 x 50 cm around the press.
    for (double x = 0.35; x <= 0.85; x += r)
      for (double y = -0.25; y <= 0.25; y += r) add(Vec3(x, y, kTableZ + 0.5 * r), 0.97);
    // Cylinder wall and lid; the camera looks along +x, so the side with x < centre is sensed.
    for (double z = kTableZ + r; z <= kTableZ + kPressHeight; z += r)
      for (double a = 0.0; a < 2.0 * M_PI; a += 0.5 * r / kPressRadius) {
        const Vec3 x = kPressCentre +
                       Vec3(kPressRadius * std::cos(a), kPressRadius * std::sin(a), z - kTableZ);
        add(x, std::cos(a) < 0.0 ? 0.97 : 0.55);
      }
    for (double x = -kPressRadius; x <= kPressRadius; x += r)
      for (double y = -kPressRadius; y <= kPressRadius; y += r)
        if (x * x + y * y <= kPressRadius * kPressRadius)
          add(kPressCentre + Vec3(x, y, kPressHeight), x < 0.0 ? 0.97 : 0.55);
    m.applyPrior(cells, PriorRule::set);
    return m;
  }();
  return map;
}

std::unique_ptr<OmplFclMotionChecker> makeChecker() {
  auto c =
      std::make_unique<OmplFclMotionChecker>(ParamSet::defaults(OmplFclMotionChecker::schema()));
  c->setEnvironment(pressMap(), TablePlane::horizontal(kTableZ), GripperModel{});
  return c;
}

// Behind the press facing -x, to in front of it facing +x: the straight way passes through it.
const Pose kBehind = makePose(Vec3(0.90, 0.0, 0.82), 0.0, 0.0, M_PI);
const Pose kFront = makePose(Vec3(0.30, 0.0, 0.82));
// A probe approach: 10 cm along +x towards the press, fingertips stopping 1.5 cm short of it.
const Pose kProbeFrom = makePose(Vec3(0.235, 0.0, 0.82)),
           kProbeTo = makePose(Vec3(0.335, 0.0, 0.82));

void BM_SetEnvironment(benchmark::State& state) {
  auto c = makeChecker();
  for (auto _ : state)
    c->setEnvironment(pressMap(), TablePlane::horizontal(kTableZ), GripperModel{});
  state.counters["obstacle_cells"] = static_cast<double>(c->scene().obstacleCells());
}

void BM_PlanPathAroundPress(benchmark::State& state) {
  auto c = makeChecker();
  std::size_t waypoints = 0, checks = 0;
  for (auto _ : state) {
    const std::size_t before = c->scene().poseChecks();
    const MotionPlan p = c->planPath(kBehind, kFront, kOpening);
    if (!p.found) state.SkipWithError(p.reason.c_str());
    waypoints = p.waypoints.size();
    checks = c->scene().poseChecks() - before;
  }
  state.counters["waypoints"] = static_cast<double>(waypoints);
  state.counters["pose_checks"] = static_cast<double>(checks);
}

void BM_PlanPathStraightFree(benchmark::State& state) {
  auto c = makeChecker();
  std::size_t checks = 0;
  for (auto _ : state) {
    const std::size_t before = c->scene().poseChecks();
    const MotionPlan p = c->planPath(kProbeFrom, kProbeTo, kOpening);
    if (!p.found) state.SkipWithError(p.reason.c_str());
    checks = c->scene().poseChecks() - before;
  }
  state.counters["pose_checks"] = static_cast<double>(checks);
}

void BM_SegmentFreeProbe(benchmark::State& state) {
  auto c = makeChecker();
  std::string why;
  std::size_t checks = 0;
  for (auto _ : state) {
    const std::size_t before = c->scene().poseChecks();
    if (!c->segmentFree(kProbeFrom, kProbeTo, kOpening, &why)) state.SkipWithError(why.c_str());
    checks = c->scene().poseChecks() - before;
  }
  state.counters["pose_checks"] = static_cast<double>(checks);
}

void BM_SegmentFreeBlockedWithReason(benchmark::State& state) {
  auto c = makeChecker();
  std::string why;
  for (auto _ : state)
    if (c->segmentFree(kBehind, kFront, kOpening, &why))
      state.SkipWithError("expected a collision");
  static bool printed = false;  // the benchmark body runs several times; say it once
  if (!printed) std::printf("blocked segment: %s\n", why.c_str());
  printed = true;
}

void BM_PoseCheckNextToPress(benchmark::State& state) {
  auto c = makeChecker();
  const Pose p = makePose(
      Vec3(0.36, 0.0, 0.82));  // fingertips 5 mm from the press, envelope over the table cells
  for (auto _ : state) benchmark::DoNotOptimize(c->scene().poseFree(p, kOpening));
}

}  // namespace

BENCHMARK(BM_SetEnvironment)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlanPathAroundPress)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanPathStraightFree)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SegmentFreeProbe)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SegmentFreeBlockedWithReason)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PoseCheckNextToPress)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
