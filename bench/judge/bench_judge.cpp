// The sim's grasp judges, timed per grasp on one core: the geometric judge (approach sweep,
// closing, contact rays) and the physics judge's lift test (close, lift 0.10 m in 1 s, hold
// 0.5 s in MuJoCo at 2 ms steps). Side grasps at three heights of every shipped object, at its
// scene's nominal pose; each grasp is judged `--repeats` times and the median is printed, with
// the verdicts and the one-time cost of building the MuJoCo model. The lift test is run twice on
// every grasp and its numbers compared bit for bit.
//
//   bench_judge [--repeats 5]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "grasp_judge.hpp"
#include "physics_judge.hpp"
#include "pretouch/core/error.hpp"
#include "scene.hpp"
#include "sim_world.hpp"

using namespace pretouch;
using namespace pretouch::sim;

namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

/// A side grasp along +x at height `z_m` (object frame) of an object at `p`, whose pads are on
/// the axis or as far in as the palm allows on a part `half_depth_m` deep.
GraspCandidate sideGrasp(const TablePose& p, double table_m, double z_m, double half_depth_m,
                         double opening_m, const GripperModel& g) {
  const double depth = std::max(g.pad_centre_x_m, g.finger_start_x_m + half_depth_m + 0.002);
  GraspCandidate c;
  c.world_T_tool = Pose::Identity();
  c.world_T_tool.translation() = Vec3(p.x_m - depth, p.y_m, table_m + z_m);
  c.world_T_pregrasp = c.world_T_tool;
  c.world_T_pregrasp.translation().x() -= 0.10;
  c.approach_dir = Vec3::UnitX();
  c.closing_axis = Vec3::UnitY();
  c.opening_m = opening_m;
  return c;
}

bool same(const PhysicsJudgement& a, const PhysicsJudgement& b) {
  const double x[] = {a.object_rise_m,  a.slip_m,         a.drift_m,        a.tilt_deg,
                      a.pad_force_n[0], a.pad_force_n[1], a.final_opening_m};
  const double y[] = {b.object_rise_m,  b.slip_m,         b.drift_m,        b.tilt_deg,
                      b.pad_force_n[0], b.pad_force_n[1], b.final_opening_m};
  return std::memcmp(x, y, sizeof x) == 0 && a.success == b.success && a.reason == b.reason;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--repeats") == 0 && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: bench_judge [--repeats N]\n");
      return 2;
    }
  }
  const std::string dir = std::string(PRETOUCH_SOURCE_DIR) + "/configs/scenes/";
  const char* scenes[] = {"coffee_press", "press_jug", "juice_bottle",
                          "box",          "mug",       "clear_tumbler"};
  const GripperModel g;
  std::printf("%-14s %6s %9s %9s %9s  %-9s %-9s %s\n", "object", "z_mm", "geom_ms", "lift_ms",
              "build_ms", "geometric", "physics", "repeats");
  std::vector<double> all_geo, all_phys;
  bool repeatable = true;
  try {
    for (const char* name : scenes) {
      const Scene scene = loadScene(dir + name + ".yaml");
      const std::vector<TablePose> poses = scene.nominalPoses();
      const auto world = SimWorld::fromScene(scene, poses);
      const Box b = scene.objects[0].model.mesh.bounds();
      const double half_y = 0.5 * (b.max_m.y() - b.min_m.y());
      const double half_x = 0.5 * (b.max_m.x() - b.min_m.x());
      const double opening = std::min(g.max_opening_m, 2.0 * half_y + 0.01);
      const auto t0 = Clock::now();
      PhysicsJudge physics(scene, g, PhysicsJudgeParams{});
      const double build_ms = ms(t0, Clock::now());
      std::vector<Pose> placed;
      for (const auto& o : world->objects()) placed.push_back(o.world_T_object);
      for (const double f : {0.25, 0.5, 0.8}) {
        const double z = b.min_m.z() + f * (b.max_m.z() - b.min_m.z());
        const GraspCandidate c = sideGrasp(poses[0], scene.table.height_m, z, half_x, opening, g);
        std::vector<double> geo, phys;
        GraspJudgement gj;
        PhysicsJudgement first, pj;
        for (int k = 0; k < repeats; ++k) {
          auto a = Clock::now();
          gj = judgeGrasp(*world, g, c, GraspJudgeParams{});
          geo.push_back(ms(a, Clock::now()));
          a = Clock::now();
          pj = physics.judge(placed, c);
          phys.push_back(ms(a, Clock::now()));
          if (k == 0) first = pj;
          if (!same(first, pj)) repeatable = false;
        }
        all_geo.push_back(median(geo));
        all_phys.push_back(median(phys));
        std::printf("%-14s %6.0f %9.2f %9.2f %9.1f  %-9s %-9s %s\n", name, 1e3 * z, median(geo),
                    median(phys), build_ms, gj.outcome.success ? "success" : "failure",
                    pj.success ? "success" : "failure",
                    same(first, pj) ? "bit-identical" : "DIFFER");
      }
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_judge: %s\n", e.what());
    return 1;
  }
  std::printf(
      "\nmedian per grasp over all: geometric judge %.2f ms, physics lift test %.2f ms "
      "(%d repeats each); lift test repeatable bit for bit: %s\n",
      median(all_geo), median(all_phys), repeats, repeatable ? "yes" : "NO");
  return repeatable ? 0 : 1;
}
