// The oracle-map test: planning on the true surface, the top candidate must be a grasp the
// simulator's judge accepts. Each object's true surface (the sim world's triangles at the pose a
// trial samples) is written into an occupancy map as sensed cells (p at the clamp, no priors, no
// noise), the planner plans on the map's object cloud as the trial loop builds it, and the judge
// (plugins/hardware/sim/grasp_judge.cpp) executes the first candidate. Every shipped scene
// (configs/scenes/*.yaml) is measured, and the real meshes' scenes (configs/scenes/real/) when
// scripts/real-meshes has extracted their files. What is measured: the planner named by
// PRETOUCH_ORACLE_PLANNER, by default surface_grasp, the planner built to this standard (the
// paper's weighted_pca, still the default config's, grasps the glass and the mug on 2-4 % of
// seeds here; docs/architecture.md has the table).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>

#include "grasp_judge.hpp"
#include "pretouch/config/config.hpp"
#include "pretouch/engine/plugin_registry.hpp"
#include "pretouch/engine/trial.hpp"
#include "pretouch/map/occupancy_map.hpp"
#include "pretouch/plugin/grasp_planner.hpp"
#include "scene.hpp"
#include "sim_world.hpp"

using namespace pretouch;
using namespace pretouch::sim;
namespace fs = std::filesystem;

namespace {

constexpr int kSeeds = 50;
constexpr double kRequiredRate = 0.98;
constexpr double kRealMeshFloor = 0.55;

const std::string kSource = PRETOUCH_SOURCE_DIR;

const PluginRegistry& registry() {
  static PluginRegistry r(PluginRegistry::trustedDirs());
  return r;
}

const Config& defaultConfig() {
  static const Config c = loadConfig(kSource + "/configs/default.yaml", registry());
  return c;
}

/// Every cell the objects' surface passes through (triangles sampled at a quarter cell), set to
/// the clamp as if sensed.
OccupancyMap oracleMap(const SimWorld& world, const OccupancyMapParams& params) {
  OccupancyMap map(params);
  const TriMesh& mesh = world.mesh();
  const double step = 0.25 * params.resolution_m;
  CellKeySet keys;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (world.triangleObject()[t] < 0) continue;
    const auto& tri = mesh.triangles[t];
    const Vec3 &a = mesh.vertices[static_cast<std::size_t>(tri[0])],
               &b = mesh.vertices[static_cast<std::size_t>(tri[1])],
               &c = mesh.vertices[static_cast<std::size_t>(tri[2])];
    const double longest = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
    const int n = std::max(1, static_cast<int>(std::ceil(longest / step)));
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n - i; ++j) {
        CellKey k;
        if (map.keyOf(
                a + (b - a) * (static_cast<double>(i) / n) + (c - a) * (static_cast<double>(j) / n),
                &k))
          keys.insert(k);
      }
  }
  std::vector<std::pair<CellKey, double>> cells;
  cells.reserve(keys.size());
  for (const CellKey& k : keys) cells.emplace_back(k, params.clamp_max);
  map.applyProbabilities(cells);
  return map;
}

struct Rate {
  int success = 0, total = 0;
  std::map<std::string, int> reasons;  // why the failures failed
  std::vector<int> failed_seeds;
};

Rate measure(const Scene& scene, const GraspPlanner& planner, int seeds) {
  const Config& cfg = defaultConfig();
  const TablePlane table = TablePlane::horizontal(scene.table.height_m);
  Rate r;
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto world =
        SimWorld::fromScene(scene, scene.samplePoses(static_cast<std::uint64_t>(seed)));
    const OccupancyMap map = oracleMap(*world, cfg.map);
    const ProbabilisticCloud cloud = objectCloud(map, table, cfg.workspace);
    const GraspCandidates cands = planner.plan(cloud, cfg.gripper, table);
    ++r.total;
    std::string why = "no candidate";
    if (!cands.empty()) {
      const GraspJudgement j = judgeGrasp(*world, cfg.gripper, cands.front(), GraspJudgeParams{});
      if (j.outcome.success) {
        ++r.success;
        continue;
      }
      why = cands.front().family + ": " + j.outcome.reason;
    }
    ++r.reasons[why];
    r.failed_seeds.push_back(seed);
  }
  return r;
}

std::string plannerName() {
  const char* env = std::getenv("PRETOUCH_ORACLE_PLANNER");
  return env && *env ? env : "surface_grasp";
}

/// Scenes to measure: every shipped scene, then the real meshes found on this machine, each in
/// the coffee press's scene (same table, camera and pose sampling).
struct Case {
  std::string name, scene_file;
};
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name;
}

/// The scenes of configs/scenes/ (`sub`: of that subfolder).
std::vector<Case> cases(const std::string& sub = "") {
  std::vector<Case> out;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kSource + "/configs/scenes/" + sub))
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) out.push_back({f.stem().string(), f.string()});
  return out;
}

void report(const std::string& name, const Rate& r) {
  std::printf("oracle map, %s: %d/%d = %.1f %%\n", name.c_str(), r.success, r.total,
              100.0 * r.success / std::max(1, r.total));
  for (const auto& [why, count] : r.reasons) std::printf("  %d x %s\n", count, why.c_str());
  std::fflush(stdout);
}

}  // namespace

class OracleMap : public ::testing::TestWithParam<Case> {};

TEST_P(OracleMap, TopCandidateIsJudgedASuccess) {
  const std::string name = plannerName();
  const PluginInfo* info = registry().find(PluginKind::grasp_planner, name);
  ASSERT_NE(info, nullptr) << name;
  const auto planner = registry().create<GraspPlanner>(PluginKind::grasp_planner, name,
                                                       ParamSet::defaults(info->schema));
  const Scene scene = loadScene(GetParam().scene_file);
  const Rate r = measure(scene, planner.get(), kSeeds);
  report(GetParam().name + " (" + name + ")", r);
  EXPECT_GE(r.success, static_cast<int>(std::ceil(kRequiredRate * r.total)))
      << GetParam().name << ": " << r.success << "/" << r.total;
}

INSTANTIATE_TEST_SUITE_P(Shipped, OracleMap, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& i) { return i.param.name; });

/// The real meshes' scenes (configs/scenes/real/), measured when scripts/real-meshes has
/// extracted their files from sweethome3d-furniture (scripts/setup does).
class OracleMapRealMesh : public ::testing::TestWithParam<Case> {};

TEST_P(OracleMapRealMesh, TopCandidateIsJudgedASuccessOften) {
  if (!fs::is_directory(kSource + "/configs/objects/real/meshes"))
    GTEST_SKIP() << "the meshes are not extracted: run scripts/real-meshes";
  const Scene scene = loadScene(GetParam().scene_file);
  const std::string name = plannerName();
  const PluginInfo* info = registry().find(PluginKind::grasp_planner, name);
  ASSERT_NE(info, nullptr) << name;
  const auto planner = registry().create<GraspPlanner>(PluginKind::grasp_planner, name,
                                                       ParamSet::defaults(info->schema));
  const Rate r = measure(scene, planner.get(), kSeeds);
  report(GetParam().name + " (" + name + ")", r);
  // The bottle meets the shipped objects' standard. The press does not yet: its glass is 100 mm
  // across, wider than the hand, and what is left to hold is a knob whose facets' normals the
  // 5 mm cells do not resolve and a curved handle (docs/architecture.md); its floor is what
  // surface_grasp reaches today, so that a planner that loses it fails here.
  const double required = GetParam().name == "sh3d_coffee_press" ? kRealMeshFloor : kRequiredRate;
  EXPECT_GE(r.success, static_cast<int>(std::ceil(required * r.total)))
      << GetParam().name << ": " << r.success << "/" << r.total;
}

INSTANTIATE_TEST_SUITE_P(SweetHome3d, OracleMapRealMesh, ::testing::ValuesIn(cases("real")),
                         [](const ::testing::TestParamInfo<Case>& i) { return i.param.name; });
