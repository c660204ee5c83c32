// The judge's and the probes' box queries (a finger or the palm against the objects' surfaces),
// timed against stock FCL on the same meshes and the same boxes: `fcl::collide` with both
// collision objects made per query, as FCL's examples do and the sim once did, beside the sim's
// BoxCollider, which makes the mesh's object once. Every verdict is compared.
//
//   bench_box_collider [--queries 2000]
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "box_collider.hpp"
#include "pretouch/core/error.hpp"
#include "scene.hpp"
#include "sim_world.hpp"

using namespace pretouch;
using namespace pretouch::sim;

namespace {

using Clock = std::chrono::steady_clock;
double usPer(Clock::time_point a, Clock::time_point b, std::size_t n) {
  return std::chrono::duration<double, std::micro>(b - a).count() / static_cast<double>(n);
}

struct Query {
  Pose world_T_box;
  Box box;
};

}  // namespace

int main(int argc, char** argv) {
  std::size_t queries = 2000;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--queries") == 0 && i + 1 < argc) {
      queries = static_cast<std::size_t>(std::max(1, std::atoi(argv[++i])));
    } else {
      std::fprintf(stderr, "usage: bench_box_collider [--queries N]\n");
      return 2;
    }
  }
  const std::string dir = std::string(PRETOUCH_SOURCE_DIR) + "/configs/scenes/";
  const char* scenes[] = {"coffee_press", "press_jug", "juice_bottle",
                          "box",          "mug",       "clear_tumbler"};
  std::printf("%-14s %9s %7s %10s %10s %8s  %s\n", "object", "triangles", "hits", "fcl_us",
              "ours_us", "ratio", "verdicts");
  bool agree_all = true;
  try {
    for (const char* name : scenes) {
      const Scene scene = loadScene(dir + name + ".yaml");
      const auto world = SimWorld::fromScene(scene, scene.nominalPoses());
      const TriMesh& m = world->mesh();
      BoxCollider ours;
      ours.addSurface(m.vertices, m.triangles);
      auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      std::vector<fcl::Vector3d> v(m.vertices.begin(), m.vertices.end());
      std::vector<fcl::Triangle> t;
      for (const auto& tri : m.triangles)
        t.emplace_back(static_cast<std::size_t>(tri[0]), static_cast<std::size_t>(tri[1]),
                       static_cast<std::size_t>(tri[2]));
      model->beginModel(static_cast<int>(t.size()), static_cast<int>(v.size()));
      model->addSubModel(v, t);
      model->endModel();
      // Finger- and palm-sized boxes at random poses around the object (about half touch it).
      const Box b = m.bounds();
      std::mt19937 rng(7);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      std::normal_distribution<double> n(0.0, 1.0);  // a uniformly random rotation
      std::vector<Query> qs(queries);
      for (Query& q : qs) {
        const Vec3 lo = b.min_m - Vec3::Constant(0.03), hi = b.max_m + Vec3::Constant(0.03);
        q.world_T_box = Pose::Identity();
        q.world_T_box.linear() =
            Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
        q.world_T_box.translation() = lo + (hi - lo).cwiseProduct(Vec3(u(rng), u(rng), u(rng)));
        const Vec3 half(0.005 + 0.02 * u(rng), 0.005 + 0.02 * u(rng), 0.01 + 0.03 * u(rng));
        q.box.min_m = -half;
        q.box.max_m = half;
      }
      auto fclBox = [](const Query& q) { return std::make_shared<fcl::Boxd>(q.box.size()); };
      std::vector<char> a(queries), o(queries);
      const fcl::CollisionRequestd request;
      auto t0 = Clock::now();
      for (std::size_t i = 0; i < queries; ++i) {
        const fcl::CollisionObjectd mesh_obj(model, fcl::Transform3d::Identity());
        const fcl::CollisionObjectd box_obj(fclBox(qs[i]), qs[i].world_T_box);
        fcl::CollisionResultd r;
        a[i] = fcl::collide(&mesh_obj, &box_obj, request, r) > 0;
      }
      auto t1 = Clock::now();
      for (std::size_t i = 0; i < queries; ++i)
        o[i] = ours.firstHit(qs[i].world_T_box, qs[i].box) >= 0;
      auto t2 = Clock::now();
      std::size_t hits = 0, differ = 0;
      for (std::size_t i = 0; i < queries; ++i) {
        hits += o[i];
        differ += a[i] != o[i];
      }
      agree_all &= differ == 0;
      const double fcl_us = usPer(t0, t1, queries), ours_us = usPer(t1, t2, queries);
      std::printf("%-14s %9zu %7zu %10.2f %10.2f %7.1fx  %s\n", name, m.triangles.size(), hits,
                  fcl_us, ours_us, fcl_us / ours_us, differ == 0 ? "all equal" : "DIFFER");
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_box_collider: %s\n", e.what());
    return 1;
  }
  std::printf(
      "\nmicroseconds per query on one core; ratio: fcl::collide with its objects made per query "
      "/ ours; verdicts equal on every query: %s\n",
      agree_all ? "yes" : "NO");
  return agree_all ? 0 : 1;
}
