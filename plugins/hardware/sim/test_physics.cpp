// The physics judge (a lift test in MuJoCo) on the shipped objects, the materials that give it
// mass and friction, and the convex pieces it collides.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "grasp_judge.hpp"
#include "physics_judge.hpp"
#include "sim_hardware.hpp"
#include "test_util.hpp"

using namespace pretouch;
using namespace pretouch::sim;
using pretouch::sim::test::errorOf;
using pretouch::sim::test::sourceConfig;
using pretouch::sim::test::TempDir;

namespace {

constexpr double kTable = 0.75;

Scene sceneOf(const std::string& object) {
  Scene s;
  s.name = object;
  s.table.height_m = kTable;
  SceneObject o;
  o.model = loadObjectModel(sourceConfig("objects/" + object + ".yaml"));
  s.objects.push_back(o);
  return s;
}

Pose placed(const TablePose& p) {
  return makePose(Vec3(p.x_m, p.y_m, kTable), 0, 0, p.yaw_rad);
}

/// A side grasp along +x at height `z_object_m` (object frame): pads centred on the object's
/// axis, or as far in as the palm allows on a part of radius `radius_m` (as test_judge's).
GraspCandidate sideGrasp(const TablePose& p, double z_object_m, double radius_m, double opening_m) {
  const GripperModel g;
  const double depth = std::max(g.pad_centre_x_m, g.finger_start_x_m + radius_m + 0.002);
  GraspCandidate c;
  c.world_T_tool = Pose::Identity();
  c.world_T_tool.translation() = Vec3(p.x_m - depth, p.y_m, kTable + z_object_m);
  c.world_T_pregrasp = c.world_T_tool;
  c.world_T_pregrasp.translation().x() -= 0.10;
  c.approach_dir = Vec3::UnitX();
  c.closing_axis = Vec3::UnitY();
  c.opening_m = opening_m;
  return c;
}

SimWorld worldOf(const Scene& s, const TablePose& p) {
  return SimWorld(s.table, {s.objects[0].model}, {p});
}

void print(const char* what, const PhysicsJudgement& j) {
  std::printf(
      "%s: %s\n  rise %.2f mm, slip %.2f mm, drift %.2f mm, tilt %.2f deg, forces %.2f / %.2f N, "
      "opening %.1f mm, %d steps\n",
      what, j.reason.c_str(), 1e3 * j.object_rise_m, 1e3 * j.slip_m, 1e3 * j.drift_m, j.tilt_deg,
      j.pad_force_n[0], j.pad_force_n[1], 1e3 * j.final_opening_m, j.steps);
}

// The mug's wall pinched at its rim from above, on the side away from the handle (on +x): tool
// x down, tool y (closing) along world +x, the left finger inside the wall, the right outside,
// the pads' centre 8 mm below the rim.
GraspCandidate rimGrasp(const TablePose& pose) {
  const GripperModel gm;
  GraspCandidate g;
  g.world_T_tool = Pose::Identity();
  g.world_T_tool.linear().col(0) = -Vec3::UnitZ();
  g.world_T_tool.linear().col(1) = Vec3::UnitX();
  g.world_T_tool.linear().col(2) = -Vec3::UnitY();
  const double rim_z = kTable + 0.095, wall_r = 0.038;
  g.world_T_tool.translation() =
      Vec3(pose.x_m - wall_r, pose.y_m, rim_z - 0.008 + gm.pad_centre_x_m);
  g.world_T_pregrasp = g.world_T_tool;
  g.world_T_pregrasp.translation().z() += 0.10;
  g.approach_dir = -Vec3::UnitZ();
  g.closing_axis = Vec3::UnitX();
  g.opening_m = 0.03;
  return g;
}

/// `mesh` as OBJ text, its faces in `material` when one is named (a file's `usemtl`).
std::string objText(const TriMesh& mesh, const std::string& mtllib = "",
                    const std::string& material = "") {
  std::ostringstream obj;
  obj.precision(17);
  if (!mtllib.empty()) obj << "mtllib " << mtllib << "\nusemtl " << material << "\n";
  for (const Vec3& v : mesh.vertices) obj << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : mesh.triangles)
    obj << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  return obj.str();
}

/// PRETOUCH_CACHE_DIR set to a fresh directory while alive (the voxel boxes' cache).
struct CacheDir {
  TempDir dir;
  CacheDir() { ::setenv("PRETOUCH_CACHE_DIR", dir.path.c_str(), 1); }
  ~CacheDir() { ::unsetenv("PRETOUCH_CACHE_DIR"); }
};

// The shipped mug's surface as one OBJ file (object frame, its faces in the file's material
// "Glaze") and object files that read it with `collision` (auto, hull or voxels), mapping
// Glaze onto a declared ceramic of 2300 kg/m3.
struct MugMesh {
  TempDir dir;
  MugMesh() {
    dir.write("mug.mtl", "newmtl Glaze\nKd 0.9 0.9 0.9\nd 1.0\n");
    dir.write("mug.obj",
              objText(loadObjectModel(sourceConfig("objects/mug.yaml")).mesh, "mug.mtl", "Glaze"));
  }
  std::string object(const std::string& collision) const {
    return dir.write("mug_" + collision + ".yaml",
                     "name: mug_mesh\nmaterials:\n  ceramic: {density_kg_m3: 2300}\nparts:\n"
                     "  - type: mesh\n    file: mug.obj\n    origin: as_is\n"
                     "    materials: {Glaze: ceramic}\n    collision: " +
                         collision + "\n");
  }
};

Scene sceneOfFile(const std::string& object_yaml) {
  Scene s;
  s.name = "mesh";
  s.table.height_m = kTable;
  SceneObject o;
  o.model = loadObjectModel(object_yaml);
  s.objects.push_back(o);
  return s;
}

}  // namespace

#ifdef PRETOUCH_SIM_HAS_PHYSICS

TEST(PhysicsJudge, ACentredSideGraspLiftsTheBox) {
  const Scene s = sceneOf("box");
  const TablePose pose{0.7, 0.0, 0.0};
  PhysicsJudge judge(s, GripperModel{}, PhysicsJudgeParams{});
  if (const char* dump = std::getenv("PRETOUCH_DUMP_MJCF")) std::ofstream(dump) << judge.mjcf();
  // The box is 6 x 8 x 12 cm: across its 8 cm, halfway up.
  const GraspCandidate g = sideGrasp(pose, 0.06, 0.03, 0.09);
  ASSERT_TRUE(judgeGrasp(worldOf(s, pose), GripperModel{}, g, GraspJudgeParams{}).outcome.success);
  const PhysicsJudgement j = judge.judge({placed(pose)}, g);
  print("box", j);
  EXPECT_TRUE(j.success) << j.reason;
  EXPECT_NEAR(j.object_rise_m, 0.10, 0.005);
  EXPECT_LT(j.tilt_deg, 2.0);
  EXPECT_TRUE(j.pad_contact[0] && j.pad_contact[1]);
  // The force-limited grip: each pad presses with about the set force.
  EXPECT_NEAR(j.pad_force_n[0], 20.0, 4.0);
  EXPECT_NEAR(j.pad_force_n[1], 20.0, 4.0);
  EXPECT_NEAR(j.final_opening_m, 0.08, 0.003);

  // High on the box, only the bottom 2.5 mm of each finger reaches it, below the pads: both
  // judges refuse it (the geometric judge before the lift, the physics judge after it, by the
  // same pad rule), whatever the strip of finger holds.
  const GraspCandidate high = sideGrasp(pose, 0.129, 0.03, 0.09);
  const GraspJudgement high_geo =
      judgeGrasp(worldOf(s, pose), GripperModel{}, high, GraspJudgeParams{});
  EXPECT_FALSE(high_geo.outcome.success);
  EXPECT_NE(high_geo.outcome.reason.find("off its pad"), std::string::npos)
      << high_geo.outcome.reason;
  const PhysicsJudgement h = judge.judge({placed(pose)}, high);
  print("box, high", h);
  EXPECT_FALSE(h.success);
  EXPECT_NE(h.reason.find("pad no longer holds"), std::string::npos) << h.reason;

  // Too weak a grip for the box's weight (about 0.4 kg of cardboard at 700 kg/m3, friction
  // 0.6): it slides out of the hand.
  PhysicsJudgeParams weak;
  weak.grip_force_n = 1.0;
  PhysicsJudge weak_judge(s, GripperModel{}, weak);
  const PhysicsJudgement w = weak_judge.judge({placed(pose)}, g);
  print("box, weak grip", w);
  EXPECT_FALSE(w.success);
  EXPECT_GT(w.slip_m, 0.01);
}

// A simulation that blows up is the judge's fault, not the grasp's: MuJoCo's warning (here its
// accelerations turning non-finite when the hand is driven 10 km up in a tenth of a second at a
// 50 ms step) ends the judgement with an error that names the warning and the phase, never a
// verdict.
TEST(PhysicsJudge, AMuJoCoWarningIsAnErrorNotAVerdict) {
  const Scene s = sceneOf("box");
  const TablePose pose{0.7, 0.0, 0.0};
  PhysicsJudgeParams wild;
  wild.timestep_s = 0.05;
  wild.grip_force_n = 1e5;
  wild.lift_height_m = 1e4;
  wild.lift_time_s = 0.1;
  PhysicsJudge judge(s, GripperModel{}, wild);
  const std::string e =
      test::errorOf([&] { judge.judge({placed(pose)}, sideGrasp(pose, 0.06, 0.03, 0.09)); });
  EXPECT_NE(e.find("MuJoCo warned"), std::string::npos) << e;
  EXPECT_NE(e.find("bad number in qacc"), std::string::npos) << e;
  EXPECT_NE(e.find("during the hold"), std::string::npos) << e;
  EXPECT_NE(e.find("physics_timestep_s"), std::string::npos) << e;
  // The same judge object is usable again: a sane grasp after the blow-up is judged afresh.
  PhysicsJudge sane(s, GripperModel{}, PhysicsJudgeParams{});
  EXPECT_TRUE(sane.judge({placed(pose)}, sideGrasp(pose, 0.06, 0.03, 0.09)).success);
}

TEST(PhysicsJudge, AKnobGraspLiftsThePlungerAndNotTheJug) {
  const Scene s = sceneOf("coffee_press");
  const TablePose pose{0.7, 0.0, 0.4};
  PhysicsJudge judge(s, GripperModel{}, PhysicsJudgeParams{});
  // The knob: 24 mm across, from 235 to 250 mm up.
  const PhysicsJudgement knob = judge.judge({placed(pose)}, sideGrasp(pose, 0.2425, 0.012, 0.05));
  print("knob", knob);
  EXPECT_FALSE(knob.success);
  EXPECT_NE(knob.reason.find("lifted only the plunger"), std::string::npos) << knob.reason;
  EXPECT_LT(std::abs(knob.object_rise_m), 0.003);
  // The glass jug halfway up lifts the press.
  const PhysicsJudgement jug = judge.judge({placed(pose)}, sideGrasp(pose, 0.09, 0.038, 0.085));
  print("jug", jug);
  EXPECT_TRUE(jug.success) << jug.reason;
  EXPECT_NEAR(jug.object_rise_m, 0.10, 0.01);
}

// A pinch at the very top of the tall bottle (its cap, 195 - 215 mm up): the bottle hangs from
// the pads about 0.1 m below. What MuJoCo says is the test's record; the assertions hold the
// verdict to its own numbers and compare with a grasp at the label, which holds it steady.
TEST(PhysicsJudge, APinchAtTheTopOfTheTallBottle) {
  const Scene s = sceneOf("juice_bottle");
  const TablePose pose{0.7, 0.0, 0.0};
  const PhysicsJudgeParams params;
  PhysicsJudge judge(s, GripperModel{}, params);
  const PhysicsJudgement top = judge.judge({placed(pose)}, sideGrasp(pose, 0.205, 0.016, 0.05));
  print("bottle cap", top);
  const PhysicsJudgement label = judge.judge({placed(pose)}, sideGrasp(pose, 0.08, 0.034, 0.085));
  print("bottle label", label);
  EXPECT_TRUE(label.success) << label.reason;
  EXPECT_EQ(top.success, top.pad_contact[0] && top.pad_contact[1] &&
                             top.tilt_deg <= params.tilt_limit_deg &&
                             top.slip_m <= params.slip_limit_m);
  EXPECT_NEAR(top.hand_rise_m, params.lift_height_m, 0.002);
  EXPECT_TRUE(std::isfinite(top.tilt_deg) && std::isfinite(top.slip_m));
}

// The pieces leave the mug open (a convex hull of the whole mug would fill it, and the inner
// finger would start inside it).
TEST(PhysicsJudge, AGraspOnTheMugsRimHolds) {
  const Scene s = sceneOf("mug");
  const TablePose pose{0.7, 0.0, 0.0};
  const GripperModel gm;
  const GraspCandidate g = rimGrasp(pose);
  const GraspJudgement geo = judgeGrasp(worldOf(s, pose), gm, g, GraspJudgeParams{});
  EXPECT_TRUE(geo.approach_clear) << geo.outcome.reason;
  PhysicsJudge judge(s, gm, PhysicsJudgeParams{});
  const PhysicsJudgement j = judge.judge({placed(pose)}, g);
  print("mug rim", j);
  EXPECT_TRUE(j.success) << j.reason;
  // The 4 mm wall, and a little more: a flat finger inside the wall's curve touches it at its
  // edges.
  EXPECT_GT(j.final_opening_m, 0.0035);
  EXPECT_LT(j.final_opening_m, 0.008);
  EXPECT_NEAR(j.object_rise_m, 0.10, 0.01);
}

// The same mug read from a mesh file: as voxel boxes (what `auto` picks for a non-convex mesh)
// the rim grasp holds as on the shipped mug; as its hull, the opening is filled and it does not.
TEST(PhysicsJudge, AGraspOnAMugMeshsRimHoldsUnlessItCollidesAsItsHull) {
  const CacheDir cache;
  const MugMesh mesh;
  const TablePose pose{0.7, 0.0, 0.0};
  const GripperModel gm;
  const GraspCandidate g = rimGrasp(pose);
  const Scene voxels = sceneOfFile(mesh.object("auto"));
  ASSERT_GT(voxels.objects[0].model.pieces.size(), 10u);
  for (const ConvexPiece& p : voxels.objects[0].model.pieces) {
    EXPECT_EQ(p.shape, ConvexPiece::Shape::box);
    EXPECT_EQ(p.material, "ceramic");  // the declared material the file's Glaze maps to
    EXPECT_EQ(p.physics.density_kg_m3, 2300.0);
  }
  const PhysicsJudgement j =
      PhysicsJudge(voxels, gm, PhysicsJudgeParams{}).judge({placed(pose)}, g);
  print("mug mesh rim, voxel boxes", j);
  EXPECT_TRUE(j.success) << j.reason;
  EXPECT_NEAR(j.object_rise_m, 0.10, 0.01);
  // The 4 mm wall, grown by at most a 2 mm voxel on each side.
  EXPECT_GT(j.final_opening_m, 0.0035);
  EXPECT_LT(j.final_opening_m, 0.012);

  const Scene hull = sceneOfFile(mesh.object("hull"));
  ASSERT_EQ(hull.objects[0].model.pieces.size(), 1u);
  bool held = false;
  try {
    const PhysicsJudgement h =
        PhysicsJudge(hull, gm, PhysicsJudgeParams{}).judge({placed(pose)}, g);
    print("mug mesh rim, hull", h);
    held = h.success;
  } catch (const Error& e) {
    std::printf("mug mesh rim, hull: %s\n", e.what());  // a fault is no hold either
  }
  EXPECT_FALSE(held);
}

TEST(PhysicsJudge, TheSameGraspGivesTheSameNumbersBitForBit) {
  const Scene s = sceneOf("juice_bottle");
  const TablePose pose{0.71, 0.01, 0.3};
  const GraspCandidate g = sideGrasp(pose, 0.205, 0.016, 0.05);
  PhysicsJudge a(s, GripperModel{}, PhysicsJudgeParams{});
  const PhysicsJudgement first = a.judge({placed(pose)}, g);
  a.judge({placed(pose)}, sideGrasp(pose, 0.08, 0.034, 0.085));  // state in between
  const PhysicsJudgement again = a.judge({placed(pose)}, g);
  PhysicsJudge b(s, GripperModel{}, PhysicsJudgeParams{});
  const PhysicsJudgement fresh = b.judge({placed(pose)}, g);
  for (const PhysicsJudgement* o : {&again, &fresh}) {
    EXPECT_EQ(std::memcmp(&first.object_rise_m, &o->object_rise_m, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&first.slip_m, &o->slip_m, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&first.drift_m, &o->drift_m, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&first.tilt_deg, &o->tilt_deg, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(first.pad_force_n.data(), o->pad_force_n.data(), 2 * sizeof(double)), 0);
    EXPECT_EQ(first.reason, o->reason);
  }
}

TEST(PhysicsJudge, TheHardwareRecordsBothVerdictsAndPhysicsDecides) {
  TempDir dir;
  const std::string scene =
      dir.write("box_scene.yaml",
                "seed: 3\n"
                "table: {height_m: 0.75, min_xy_m: [0.3, -0.5], max_xy_m: [1.1, 0.5]}\n"
                "camera: {position_m: [0.08, 0, 1.4], look_at_m: [0.68, 0, 0.82]}\n"
                "objects:\n  - model: " +
                    sourceConfig("objects/box.yaml") + "\n    pose: {x_m: 0.7, y_m: 0.0}\n");
  ParamSet p = ParamSet::defaults(SimHardware::schema());
  p.set("scene", scene);
  p.set("judge", std::string("both"));
  p.set("grip_force_n", 1.0);  // too weak: the geometric judge passes it, physics does not
  SimHardware hw(p);
  HardwareContext ctx;
  ASSERT_EQ(hw.configure(ctx), HardwareStatus::ok) << hw.lastError();
  ASSERT_EQ(hw.activate(), HardwareStatus::ok);
  ASSERT_EQ(hw.beginTrial(1), HardwareStatus::ok);
  const GraspOutcome o = hw.executeGrasp(sideGrasp({0.7, 0.0, 0.0}, 0.06, 0.03, 0.09));
  ASSERT_EQ(o.verdicts.size(), 2u);
  EXPECT_EQ(o.verdicts[0].judge, "geometric");
  EXPECT_TRUE(o.verdicts[0].success) << o.verdicts[0].reason;
  EXPECT_EQ(o.verdicts[1].judge, "physics");
  EXPECT_FALSE(o.verdicts[1].success);
  EXPECT_EQ(o.success, o.verdicts[1].success);
  EXPECT_EQ(o.reason, o.verdicts[1].reason);
  bool has_slip = false;
  for (const auto& [name, value] : o.verdicts[1].numbers)
    has_slip = has_slip || (name == "slip_mm" && value > 10.0);
  EXPECT_TRUE(has_slip);
  // An approach into the object is the geometric judge's: no lift test runs.
  GraspCandidate through = sideGrasp({0.7, 0.0, 0.0}, 0.06, 0.03, 0.09);
  through.world_T_tool.translation().x() += 0.03;
  const GraspOutcome d = hw.executeGrasp(through);
  EXPECT_TRUE(d.disturbed);
  EXPECT_TRUE(d.verdicts.empty());
}

#endif  // PRETOUCH_SIM_HAS_PHYSICS

TEST(Materials, DensityAndFrictionComeFromTheFileOrTheirNamesDefaults) {
  TempDir dir;
  const std::string file =
      dir.write("o.yaml",
                "name: o\n"
                "materials:\n"
                "  glass: {transparent: true}\n"
                "  heavy: {density_kg_m3: 5000, friction: 0.3}\n"
                "parts:\n"
                "  - {type: box, size_m: [0.05, 0.05, 0.05], material: glass}\n"
                "  - {type: box, size_m: [0.02, 0.02, 0.02], material: heavy, "
                "offset_m: [0, 0, 0.05]}\n");
  const ObjectModel m = loadObjectModel(file);
  ASSERT_EQ(m.pieces.size(), 2u);
  EXPECT_EQ(m.pieces[0].physics.density_kg_m3, defaultMaterialPhysics("glass").density_kg_m3);
  EXPECT_EQ(m.pieces[0].physics.density_kg_m3, 2500.0);
  EXPECT_EQ(m.pieces[1].physics.density_kg_m3, 5000.0);
  EXPECT_EQ(m.pieces[1].physics.friction, 0.3);
  EXPECT_NEAR(m.pieces[1].object_T_shape.translation().z(), 0.06, 1e-12);
}

TEST(Materials, NonFiniteOrHugeMassAndFrictionAreRefusedWithTheirPlace) {
  TempDir dir;
  for (const auto& [value, line_text] :
       std::vector<std::pair<std::string, std::string>>{{"density_kg_m3: .nan", "density_kg_m3"},
                                                        {"density_kg_m3: 1e30", "density_kg_m3"},
                                                        {"friction: .inf", "friction"},
                                                        {"friction: -0.5", "friction"},
                                                        {"friction: 1e9", "friction"}}) {
    const std::string file = dir.write("bad.yaml",
                                       "name: bad\n"
                                       "materials:\n"
                                       "  glass: {transparent: true, " +
                                           value +
                                           "}\n"
                                           "parts:\n"
                                           "  - {type: box, size_m: [0.05, 0.05, "
                                           "0.05], material: glass}\n");
    const std::string e = errorOf([&] { loadObjectModel(file); });
    EXPECT_NE(e.find(file + ":3:"), std::string::npos) << value << ": " << e;
    EXPECT_NE(e.find("materials.glass." + line_text), std::string::npos) << e;
    EXPECT_TRUE(e.find("out of range") != std::string::npos ||
                e.find("expected a real number") != std::string::npos)
        << e;
  }
}

TEST(ConvexPieces, TheMugsWallIsRingSegmentsAndItsOpeningStaysOpen) {
  const ObjectModel mug = loadObjectModel(sourceConfig("objects/mug.yaml"));
  int wall = 0, floor = 0, handle = 0;
  for (const ConvexPiece& p : mug.pieces) {
    ASSERT_EQ(p.shape, ConvexPiece::Shape::hull);
    double r_min = 1e9, z_min = 1e9, z_max = -1e9;
    for (const Vec3& v : p.vertices_m) {
      r_min = std::min(r_min, std::hypot(v.x(), v.y()));
      z_min = std::min(z_min, v.z());
      z_max = std::max(z_max, v.z());
    }
    if (z_max <= 0.006 + 1e-12)
      ++floor;
    else if (z_min >= 0.006 - 1e-12 && r_min >= 0.036 - 1e-9 && p.vertices_m.size() == 8)
      ++wall;
    else
      ++handle;
  }
  EXPECT_EQ(floor, 1);    // the solid bottom, one frustum
  EXPECT_EQ(wall, 32);    // the wall above it: 32 sectors, none reaching inside 36 mm
  EXPECT_EQ(handle, 32);  // the torus handle: one piece per arc segment
  // Every piece of the press's solid lathe reaches the axis, and the plunger's are its body.
  const ObjectModel press = loadObjectModel(sourceConfig("objects/coffee_press.yaml"));
  EXPECT_EQ(press.pieces.size(), 7u);  // one frustum per slab between its 8 heights
  int plunger = 0;
  for (const ConvexPiece& p : press.pieces) plunger += p.body == 1;
  EXPECT_GE(plunger, 2);
  EXPECT_LT(plunger, static_cast<int>(press.pieces.size()));
}

// The voxel boxes of the mug read from a file: they cover its wall and floor, leave its opening
// and the handle's hole empty, weigh what the mug does give or take the one-voxel skin, and come
// from the disk cache the second time (a garbled cache file is made again, the same).
TEST(ConvexPieces, AMeshFilesMugIsBoxesThatLeaveItsOpeningOpen) {
  const CacheDir cache;
  const ObjectModel mug = loadObjectModel(sourceConfig("objects/mug.yaml"));
  const double h = 0.002;
  bool cached = true;
  const VoxelBoxes v = cachedVoxelBoxes(mug.mesh, h, &cached);
  EXPECT_FALSE(cached);
  ASSERT_EQ(v.boxes.size(), v.material.size());
  const auto inside = [&](const Vec3& x) {
    for (const Box& b : v.boxes)
      if (b.contains(x)) return true;
    return false;
  };
  int opening = 0, wall_missed = 0;
  for (int k = 0; k < 36; ++k) {
    const double a = 2.0 * M_PI * k / 36.0;
    const Vec3 dir(std::cos(a), std::sin(a), 0.0);
    for (double z = 0.010; z < 0.094; z += 0.004) {
      for (double r = 0.0; r < 0.036 - h; r += 0.003) opening += inside(r * dir + Vec3(0, 0, z));
      wall_missed += !inside(0.038 * dir + Vec3(0, 0, z));
    }
  }
  EXPECT_EQ(opening, 0);
  EXPECT_EQ(wall_missed, 0);
  // The handle's hole: 22 mm of clear space between the wall and the tube, at mid-height.
  EXPECT_FALSE(inside(Vec3(0.040 + 0.011, 0.0, 0.050)));
  EXPECT_TRUE(inside(Vec3(0.040 + 0.027, 0.0, 0.050)));  // the tube itself
  EXPECT_TRUE(inside(Vec3(0.0, 0.0, 0.003)));            // the floor
  // Volume: the mug's ceramic (wall, floor, handle) is about 1.2e-4 m3; a 2 mm skin on a surface
  // of about 0.06 m2 adds up to half as much again.
  double volume = 0.0;
  for (const Box& b : v.boxes) volume += b.size().prod();
  EXPECT_NEAR(volume, static_cast<double>(v.solid_voxels) * h * h * h, 1e-9);
  const double ceramic = M_PI * (0.040 * 0.040 - 0.036 * 0.036) * 0.089 +
                         M_PI * 0.040 * 0.040 * 0.006 + M_PI * 0.005 * 0.005 * 0.027 * 3.34;
  EXPECT_GT(volume, ceramic);
  EXPECT_LT(volume, 2.5 * ceramic);
  std::printf("mug mesh: %zu triangles, %zu boxes, %zu voxels, %.1f cm3 (ceramic %.1f cm3)\n",
              mug.mesh.size(), v.boxes.size(), v.solid_voxels, 1e6 * volume, 1e6 * ceramic);

  const VoxelBoxes again = cachedVoxelBoxes(mug.mesh, h, &cached);
  EXPECT_TRUE(cached);
  ASSERT_EQ(again.boxes.size(), v.boxes.size());
  for (std::size_t i = 0; i < v.boxes.size(); ++i) {
    EXPECT_EQ(again.boxes[i].min_m, v.boxes[i].min_m);
    EXPECT_EQ(again.boxes[i].max_m, v.boxes[i].max_m);
  }
  for (const auto& f : std::filesystem::recursive_directory_iterator(cache.dir.path))
    if (f.is_regular_file()) std::ofstream(f.path()) << "pretouch-voxel-boxes 1 zz\n";
  const VoxelBoxes remade = cachedVoxelBoxes(mug.mesh, h, &cached);
  EXPECT_FALSE(cached);
  EXPECT_EQ(remade.boxes.size(), v.boxes.size());
}

// A convex mesh (a box read from a file) keeps colliding as its hull, exactly; `voxels` forces
// boxes, and a voxel size that would make a huge grid is refused with its place.
TEST(ConvexPieces, AConvexMeshIsItsHullAndAHugeGridIsRefused) {
  TempDir dir;
  const TriMesh box = boxMesh(Vec3(0.06, 0.08, 0.12), Material{});
  dir.write("box.obj", objText(box));
  const auto object = [&](const std::string& extra) {
    return dir.write("box.yaml", "name: b\nparts:\n  - type: mesh\n    file: box.obj\n" + extra);
  };
  EXPECT_TRUE(isConvex(box, 1e-5));
  const ObjectModel hull = loadObjectModel(object(""));
  ASSERT_EQ(hull.pieces.size(), 1u);
  EXPECT_EQ(hull.pieces[0].shape, ConvexPiece::Shape::hull);
  const CacheDir cache;
  const ObjectModel boxes = loadObjectModel(object("    collision: voxels\n"));
  EXPECT_EQ(boxes.pieces.size(), 1u);  // an axis-aligned box is one box of voxels
  EXPECT_EQ(boxes.pieces[0].shape, ConvexPiece::Shape::box);
  const std::string e = errorOf(
      [&] { loadObjectModel(object("    collision: voxels\n    collision_voxel_m: 0.0002\n")); });
  EXPECT_NE(e.find("box.yaml:6:"), std::string::npos) << e;
  EXPECT_NE(e.find("raise collision_voxel_m"), std::string::npos) << e;
  const std::string bad = errorOf([&] { loadObjectModel(object("    collision: vhacd\n")); });
  EXPECT_NE(bad.find("box.yaml:5:"), std::string::npos) << bad;
}
