// Ground truth: analytic ray casts, transparency of the shipped objects, distances, collisions,
// thread safety and speed of a full camera frame of rays.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "object_model.hpp"
#include "scene.hpp"
#include "sim_world.hpp"
#include "test_util.hpp"

using namespace pretouch;
using namespace pretouch::sim;
using pretouch::sim::test::sourceConfig;

namespace {

constexpr double kTable = 0.75;

ObjectModel boxModel(const Vec3& size) {
  ObjectModel m;
  m.name = "box";
  m.mesh = boxMesh(size, Material{"cardboard", false, false, 2.0});
  m.closed = m.mesh.closed();
  return m;
}

SimWorld worldWith(const ObjectModel& m, const TablePose& p) {
  TableSpec t;
  t.height_m = kTable;
  return SimWorld(t, {m}, {p});
}

}  // namespace

TEST(Tessellation, ParametricSolidsAreClosedAndSized) {
  const TriMesh box = boxMesh(Vec3(0.06, 0.08, 0.12), Material{});
  EXPECT_TRUE(box.closed());
  EXPECT_EQ(box.size(), 12u);
  EXPECT_NEAR(box.bounds().max_m.z(), 0.12, 1e-12);
  const TriMesh cyl = cylinderMesh(0.04, 0.1, 32, Material{});
  EXPECT_TRUE(cyl.closed());
  EXPECT_EQ(cyl.size(), 4u * 32u);  // two side triangles and two cap triangles per segment
  const ObjectModel press = loadObjectModel(sourceConfig("objects/coffee_press.yaml"));
  EXPECT_TRUE(press.closed);
  EXPECT_NEAR(press.mesh.bounds().min_m.z(), 0.0, 1e-12);
  EXPECT_NEAR(press.mesh.bounds().max_m.z(), 0.252, 1e-9);
}

TEST(GroundTruthRay, BoxFaceAtKnownDistanceWithItsNormal) {
  const SimWorld w = worldWith(boxModel(Vec3(0.06, 0.08, 0.12)), {0.6, 0.0, 0.0});
  // Front face at x = 0.57; from x = 0.40 that is 0.17 m.
  RayHit h = w.castRay(Vec3(0.40, 0.01, 0.80), Vec3::UnitX(), 2.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance_m, 0.17, 1e-9);
  EXPECT_NEAR((h.normal - Vec3(-1, 0, 0)).norm(), 0.0, 1e-9);
  EXPECT_EQ(h.object_id, 0);
  EXPECT_EQ(h.material.name, "cardboard");
  EXPECT_FALSE(h.material.transparent);
  // A direction that is not unit length still gives distances in metres.
  EXPECT_NEAR(w.castRay(Vec3(0.40, 0.01, 0.80), Vec3(2.0, 0, 0), 2.0).distance_m, 0.17, 1e-9);
  // Out of range: no hit.
  EXPECT_FALSE(w.castRay(Vec3(0.40, 0.01, 0.80), Vec3::UnitX(), 0.16).hit);
  // Yawed 90 degrees, the 8 cm side faces the ray: face at x = 0.56.
  const SimWorld yawed = worldWith(boxModel(Vec3(0.06, 0.08, 0.12)), {0.6, 0.0, M_PI / 2});
  h = yawed.castRay(Vec3(0.40, 0.01, 0.80), Vec3::UnitX(), 2.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance_m, 0.16, 1e-9);
  // The top face from above, and the table beside the box.
  h = w.castRay(Vec3(0.60, 0.0, 1.20), -Vec3::UnitZ(), 2.0);
  EXPECT_NEAR(h.distance_m, 1.20 - (kTable + 0.12), 1e-9);
  EXPECT_NEAR(h.normal.z(), 1.0, 1e-9);
  h = w.castRay(Vec3(0.45, 0.30, 1.20), -Vec3::UnitZ(), 2.0);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.object_id, -1);
  EXPECT_NEAR(h.distance_m, 1.20 - kTable, 1e-9);
  // Beyond the table's extent the ray falls to the floor: nothing.
  EXPECT_FALSE(w.castRay(Vec3(0.10, 0.0, 1.20), -Vec3::UnitZ(), 2.0).hit);
}

TEST(GroundTruthRay, CoffeePressGlassIsSeenThroughAndItsBaseIsNot) {
  const SimWorld w =
      worldWith(loadObjectModel(sourceConfig("objects/coffee_press.yaml")), {0.7, 0.0, 0.0});
  const Vec3 o(0.40, 0.0, kTable + 0.10), d = Vec3::UnitX();
  const RayHit near_side = w.castRay(o, d, 2.0);
  ASSERT_TRUE(near_side.hit);
  EXPECT_TRUE(near_side.material.transparent) << near_side.material.name;
  EXPECT_EQ(near_side.material.name, "glass");
  EXPECT_NEAR(near_side.point_m.x(), 0.7 - 0.038, 2e-4);  // the jug radius; 64-segment circle
  // Continue just past the glass: the far side of the jug, glass again, at the other radius.
  const RayHit far_side = w.castRay(near_side.point_m + 1e-6 * d, d, 2.0);
  ASSERT_TRUE(far_side.hit);
  EXPECT_TRUE(far_side.material.transparent);
  EXPECT_NEAR(far_side.point_m.x(), 0.7 + 0.038, 2e-4);
  EXPECT_LT(far_side.normal.x(), -0.99);  // faces the ray's origin
  const auto through = w.castRayThrough(o, d, 2.0);
  ASSERT_EQ(through.size(), 2u);
  EXPECT_LT(through[0].distance_m, through[1].distance_m);
  // The base band right at the bottom is opaque steel, the lid too.
  const RayHit base = w.castRay(Vec3(0.40, 0.0, kTable + 0.006), d, 2.0);
  ASSERT_TRUE(base.hit);
  EXPECT_FALSE(base.material.transparent);
  EXPECT_TRUE(base.material.conductive);
  const RayHit lid = w.castRay(Vec3(0.40, 0.0, kTable + 0.19), d, 2.0);
  ASSERT_TRUE(lid.hit);
  EXPECT_FALSE(lid.material.transparent);
}

TEST(GroundTruthRay, JuiceBottleLabelAndCapAreOpaqueShouldersAndNeckAreNot) {
  const SimWorld w =
      worldWith(loadObjectModel(sourceConfig("objects/juice_bottle.yaml")), {0.7, 0.0, 0.0});
  auto at = [&](double z) { return w.castRay(Vec3(0.40, 0.0, kTable + z), Vec3::UnitX(), 2.0); };
  const RayHit label = at(0.08), shoulder = at(0.14), neck = at(0.185), cap = at(0.205);
  ASSERT_TRUE(label.hit && shoulder.hit && neck.hit && cap.hit);
  EXPECT_FALSE(label.material.transparent);
  EXPECT_EQ(label.material.name, "label");
  EXPECT_NEAR(label.point_m.x(), 0.7 - 0.034, 2e-4);
  EXPECT_TRUE(shoulder.material.transparent);
  EXPECT_TRUE(neck.material.transparent);
  EXPECT_NEAR(neck.point_m.x(), 0.7 - 0.014, 2e-4);
  EXPECT_FALSE(cap.material.transparent);
}

TEST(GroundTruthQueries, DistanceConeAndBoxCollision) {
  const SimWorld w = worldWith(boxModel(Vec3(0.06, 0.06, 0.10)), {0.6, 0.0, 0.0});
  EXPECT_NEAR(w.distanceToObjects(Vec3(0.52, 0.0, 0.80)), 0.05, 1e-9);
  EXPECT_NEAR(w.distanceToObjects(Vec3(0.6, 0.0, 0.90)), 0.05, 1e-9);
  // A cone 20 degrees wide looking 10 degrees off the face normal still finds the perpendicular
  // foot.
  const Vec3 o(0.52, 0.0, 0.80);
  const Vec3 off(std::cos(0.17), std::sin(0.17), 0.0);
  const RayHit straight = w.castRay(o, off, 1.0);
  ASSERT_TRUE(straight.hit);
  EXPECT_GT(straight.distance_m, 0.0505);
  const RayHit cone = w.nearestInCone(o, off, 0.35, 1.0);
  ASSERT_TRUE(cone.hit);
  EXPECT_NEAR(cone.distance_m, 0.05, 1e-6);
  EXPECT_NEAR(cone.point_m.y(), 0.0, 1e-6);
  // A narrow cone cannot see the foot: it reports the nearest sampled ray, farther away.
  EXPECT_GT(w.nearestInCone(o, off, 0.05, 1.0).distance_m, 0.0502);
  // Boxes: overlapping the face, clear of it, and wholly inside the (closed) object.
  const Box small{Vec3(-0.01, -0.01, -0.01), Vec3(0.01, 0.01, 0.01)};
  EXPECT_TRUE(w.boxHitsObjects(makePose(Vec3(0.575, 0.0, 0.80)), small));
  EXPECT_FALSE(w.boxHitsObjects(makePose(Vec3(0.555, 0.0, 0.80)), small));
  EXPECT_TRUE(w.boxHitsObjects(makePose(Vec3(0.60, 0.0, 0.80)), small));
  // Rotated 45 degrees about z, the box's corner reaches 14 mm: it touches at 0.558.
  EXPECT_TRUE(w.boxHitsObjects(makePose(Vec3(0.558, 0.0, 0.80), 0, 0, M_PI / 4), small));
  EXPECT_FALSE(w.boxHitsObjects(makePose(Vec3(0.558, 0.0, 0.80)), small));
  // The table is not an object.
  EXPECT_FALSE(w.boxHitsObjects(makePose(Vec3(0.40, 0.0, 0.75)), small));
  EXPECT_TRUE(w.boxHitsTable(makePose(Vec3(0.40, 0.0, 0.75)), small));
}

// The shipped mug is a mug: hollow and open at the top, 4 mm walls on a flat floor, with a
// handle on its +x side. Placed at (0.7, 0) without yaw, so the handle points along world +x.
TEST(ShippedMug, IsHollowOpenAtTheTopAndHasAHandle) {
  const ObjectModel mug = loadObjectModel(sourceConfig("objects/mug.yaml"));
  EXPECT_TRUE(mug.closed) << "the wall and the handle are each closed: inside is defined";
  const SimWorld w = worldWith(mug, {0.7, 0.0, 0.0});
  const double top = kTable + 0.095, floor = kTable + 0.006;
  // Straight down into the opening, 20 mm off the axis: the first surface is the inside floor,
  // not a lid or the rim's top.
  RayHit h = w.castRay(Vec3(0.7 - 0.02, 0.01, 1.3), -Vec3::UnitZ(), 2.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.point_m.z(), floor, 1e-9);
  EXPECT_EQ(h.object_id, 0);
  EXPECT_GT(h.normal.z(), 0.99);
  // Down onto the wall between 36 and 40 mm from the axis: the rim's top.
  h = w.castRay(Vec3(0.7, -0.038, 1.3), -Vec3::UnitZ(), 2.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.point_m.z(), top, 1e-9);
  // Across the mug at half height, away from the handle (3 mm off the axis, clear of the
  // tessellation's seams): in through the outside wall, out of the inside wall 4 mm in, across
  // the hollow, through the far wall: 4 crossings.
  const auto through = w.castRayThrough(Vec3(0.7 + 0.003, 0.3, kTable + 0.05), -Vec3::UnitY(), 1.0);
  ASSERT_EQ(through.size(), 4u);
  const double outer = std::sqrt(0.040 * 0.040 - 0.003 * 0.003),
               inner = std::sqrt(0.036 * 0.036 - 0.003 * 0.003);
  EXPECT_NEAR(through[0].point_m.y(), outer, 1e-4);
  EXPECT_NEAR(through[1].point_m.y(), inner, 1e-4);
  EXPECT_NEAR(through[2].point_m.y(), -inner, 1e-4);
  EXPECT_NEAR(through[3].point_m.y(), -outer, 1e-4);
  // Inside means inside the ceramic: the wall, the floor and the handle, not the hollow.
  EXPECT_FALSE(w.insideObject(Vec3(0.7, 0.0, kTable + 0.05)));
  EXPECT_FALSE(w.insideObject(Vec3(0.7, 0.0, kTable + 0.090)));
  EXPECT_TRUE(w.insideObject(Vec3(0.7, -0.038, kTable + 0.05)));
  EXPECT_TRUE(w.insideObject(Vec3(0.7 + 0.01, 0.0, kTable + 0.003)));
  EXPECT_TRUE(w.insideObject(Vec3(0.7 + 0.067, 0.0, kTable + 0.05)));  // the handle's grip
  // Where the handle's upper end sinks into the wall both surfaces enclose the point: inside by
  // either part (their crossings added up would be even).
  EXPECT_TRUE(w.insideObject(Vec3(0.7 + 0.0375, 0.0, kTable + 0.0765)));
  // The handle: from +x at half height a ray meets its grip 72 mm from the axis; through the
  // 22 mm hole between the grip and the wall, a ray along y passes.
  h = w.castRay(Vec3(1.0, 0.0, kTable + 0.05), -Vec3::UnitX(), 1.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.point_m.x(), 0.7 + 0.072, 2e-4);
  EXPECT_FALSE(w.castRay(Vec3(0.7 + 0.052, 0.3, kTable + 0.05), -Vec3::UnitY(), 0.6).hit);
  h = w.castRay(Vec3(0.7 + 0.052, 0.3, kTable + 0.078), -Vec3::UnitY(), 0.6);
  ASSERT_TRUE(h.hit) << "above the hole, the handle's top arm";
  EXPECT_EQ(h.object_id, 0);
  const Box b = mug.mesh.bounds();
  EXPECT_NEAR(b.max_m.x(), 0.072, 1e-6);
  EXPECT_NEAR(b.min_m.x(), -0.040, 1e-6);
  EXPECT_NEAR(b.max_m.z(), 0.095, 1e-9);
  // A box in the hollow touches nothing; one astride the wall does.
  const Box small{Vec3(-0.01, -0.01, -0.01), Vec3(0.01, 0.01, 0.01)};
  EXPECT_FALSE(w.boxHitsObjects(makePose(Vec3(0.7, 0.0, kTable + 0.05)), small));
  EXPECT_TRUE(w.boxHitsObjects(makePose(Vec3(0.7, 0.036, kTable + 0.05)), small));
}

TEST(ShippedTumbler, IsAllGlassOpenAtTheTopWithAThickBottom) {
  const ObjectModel tumbler = loadObjectModel(sourceConfig("objects/clear_tumbler.yaml"));
  EXPECT_TRUE(tumbler.closed);
  for (const int id : tumbler.mesh.triangle_material)
    ASSERT_TRUE(tumbler.mesh.materials[static_cast<std::size_t>(id)].transparent);
  const Box b = tumbler.mesh.bounds();
  EXPECT_NEAR(b.size().x(), 0.070, 0.001);
  EXPECT_NEAR(b.size().z(), 0.095, 1e-9);
  const SimWorld w = worldWith(tumbler, {0.7, 0.0, 0.0});
  // Down through the opening: the floor, 12 mm up; through it, its underside on the table.
  const auto down = w.castRayThrough(Vec3(0.71, 0.0, 1.3), -Vec3::UnitZ(), 2.0);
  ASSERT_EQ(down.size(), 2u);
  EXPECT_NEAR(down[0].point_m.z(), kTable + 0.012, 1e-9);
  EXPECT_NEAR(down[1].point_m.z(), kTable, 1e-9);
  // Across at half height: a wall about 2 mm thick.
  const auto across = w.castRayThrough(Vec3(0.7 + 0.003, 0.3, kTable + 0.05), -Vec3::UnitY(), 1.0);
  ASSERT_EQ(across.size(), 4u);
  EXPECT_NEAR(across[0].point_m.y() - across[1].point_m.y(), 0.002, 3e-4);
  EXPECT_FALSE(w.insideObject(Vec3(0.7, 0.0, kTable + 0.05)));
  EXPECT_TRUE(w.insideObject(Vec3(0.7, 0.0, kTable + 0.006)));
}

TEST(GroundTruthQueries, OpenMeshesWork) {
  // A box without its top: not closed, so no inside; its walls still block rays and boxes.
  ObjectModel open = boxModel(Vec3(0.06, 0.06, 0.10));
  TriMesh& m = open.mesh;
  TriMesh kept;
  kept.materials = m.materials;
  kept.vertices = m.vertices;
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    bool top = true;
    for (int i : m.triangles[t]) top = top && m.vertices[static_cast<std::size_t>(i)].z() > 0.05;
    if (top) continue;
    kept.triangles.push_back(m.triangles[t]);
    kept.triangle_material.push_back(m.triangle_material[t]);
  }
  m = kept;
  ASSERT_FALSE(m.closed());
  open.closed = false;
  const SimWorld w = worldWith(open, {0.6, 0.0, 0.0});
  // Looking down into the open top, the ray reaches the bottom.
  const RayHit h = w.castRay(Vec3(0.6, 0.0, 1.2), -Vec3::UnitZ(), 2.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.point_m.z(), kTable, 1e-9);
  EXPECT_EQ(h.object_id, 0);
  EXPECT_FALSE(w.insideObject(Vec3(0.6, 0.0, 0.80)));
  const Box small{Vec3(-0.01, -0.01, -0.01), Vec3(0.01, 0.01, 0.01)};
  EXPECT_TRUE(w.boxHitsObjects(makePose(Vec3(0.575, 0.0, 0.80)), small));
  EXPECT_FALSE(w.boxHitsObjects(makePose(Vec3(0.60, 0.0, 0.80)), small));  // in the open cavity
}

TEST(GroundTruthSpeed, AFullKinectFrameOfRaysIsFastAndThreadSafe) {
  const Scene scene = loadScene(sourceConfig("scenes/coffee_press.yaml"));
  const auto world = SimWorld::fromScene(scene, scene.nominalPoses());
  const int width = 640, height = 480;
  const double f = 525.0, cx = 319.5, cy = 239.5;
  auto render = [&](int row0, int row1, std::vector<float>* depth) {
    for (int v = row0; v < row1; ++v)
      for (int u = 0; u < width; ++u) {
        const Vec3 ray_cam = Vec3((u - cx) / f, (v - cy) / f, 1.0).normalized();
        const RayHit h = world->castRay(scene.world_T_camera.translation(),
                                        scene.world_T_camera.linear() * ray_cam, 4.0);
        (*depth)[static_cast<std::size_t>(v * width + u)] =
            h.hit ? static_cast<float>(h.distance_m) : -1.0f;
      }
  };
  std::vector<float> one(width * height), two(width * height);
  auto t0 = std::chrono::steady_clock::now();
  render(0, height, &one);
  auto t1 = std::chrono::steady_clock::now();
  std::thread a(render, 0, height / 2, &two), b(render, height / 2, height, &two);
  a.join();
  b.join();
  auto t2 = std::chrono::steady_clock::now();
  const double single_s = std::chrono::duration<double>(t1 - t0).count();
  const double dual_s = std::chrono::duration<double>(t2 - t1).count();
  std::printf("640x480 ray casts against %zu triangles: %.3f s on 1 thread, %.3f s on 2 threads\n",
              world->mesh().size(), single_s, dual_s);
  RecordProperty("single_thread_s", std::to_string(single_s));
  RecordProperty("two_threads_s", std::to_string(dual_s));
  EXPECT_EQ(one, two);  // const queries from two threads give the same answers
  std::size_t object = 0, table = 0;
  for (int i = 0; i < width * height; ++i) {
    if (one[static_cast<std::size_t>(i)] < 0) continue;
    ++table;
  }
  // The press stands in the middle of the image.
  const RayHit centre = world->castRay(scene.world_T_camera.translation(),
                                       scene.world_T_camera.linear() * Vec3(0, 0, 1), 4.0);
  object += centre.object_id == 0;
  EXPECT_EQ(object, 1u);
  EXPECT_GT(table, static_cast<std::size_t>(width * height / 2));
  // Loose bound (shared build machines); the measured figure is printed above.
  EXPECT_LT(std::min(single_s, dual_s), 3.0);
}
