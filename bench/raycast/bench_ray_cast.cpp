// The sim's ray and closest-point queries against stock CGAL on the same triangles: CGAL's
// AABB_tree (first_intersection of a Ray_3, closest_point_and_primitive after
// accelerate_distance_queries) beside the sim's TriangleIndex. The rays are a camera's: one per
// pixel of a 640x480 frame from the scene's camera pose (the Kinect's load); the points are a
// pretouch sensor's, 1-40 mm off the object's surface. Every answer is compared.
//
//   bench_ray_cast [--stride N]   (every N-th pixel row and column; default 2)
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/error.hpp"
#include "scene.hpp"
#include "sim_world.hpp"
#include "triangle_index.hpp"

using namespace pretouch;
using namespace pretouch::sim;

namespace {

using K = CGAL::Simple_cartesian<double>;
using Triangle = K::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<K, std::vector<Triangle>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
using Clock = std::chrono::steady_clock;

double usPer(Clock::time_point a, Clock::time_point b, std::size_t n) {
  return std::chrono::duration<double, std::micro>(b - a).count() / static_cast<double>(n);
}

double along(const Tree::Intersection_and_primitive_id<K::Ray_3>::Type& r, const Vec3& o,
             const Vec3& d) {
  if (const K::Point_3* p = boost::get<K::Point_3>(&r.first))
    return (Vec3(p->x(), p->y(), p->z()) - o).dot(d);
  if (const K::Segment_3* s = boost::get<K::Segment_3>(&r.first))
    return std::min((Vec3(s->source().x(), s->source().y(), s->source().z()) - o).dot(d),
                    (Vec3(s->target().x(), s->target().y(), s->target().z()) - o).dot(d));
  return -1.0;
}

}  // namespace

int main(int argc, char** argv) {
  int stride = 2;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--stride") == 0 && i + 1 < argc) {
      stride = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: bench_ray_cast [--stride N]\n");
      return 2;
    }
  }
  const std::string dir = std::string(PRETOUCH_SOURCE_DIR) + "/configs/scenes/";
  const char* scenes[] = {"coffee_press", "press_jug", "juice_bottle",
                          "box",          "mug",       "clear_tumbler"};
  std::printf("%-14s %9s %6s | %8s %8s %6s | %8s %8s %6s | %8s %8s %6s | %s\n", "", "", "camera",
              "camera", "camera", "", "probe", "probe", "", "closest", "closest", "", "");
  std::printf("%-14s %9s %6s | %8s %8s %6s | %8s %8s %6s | %8s %8s %6s | %s\n", "object",
              "triangles", "hits", "cgal_us", "ours_us", "ratio", "cgal_us", "ours_us", "ratio",
              "cgal_us", "ours_us", "ratio", "answers");
  bool agree_all = true;
  double sum_cgal = 0, sum_ours = 0;
  try {
    for (const char* name : scenes) {
      const Scene scene = loadScene(dir + name + ".yaml");
      const auto world = SimWorld::fromScene(scene, scene.nominalPoses());
      const TriMesh& m = world->mesh();
      std::vector<Triangle> tris;
      for (const auto& t : m.triangles) {
        auto p = [&](int i) {
          const Vec3& v = m.vertices[static_cast<std::size_t>(i)];
          return K::Point_3(v.x(), v.y(), v.z());
        };
        tris.emplace_back(p(t[0]), p(t[1]), p(t[2]));
      }
      Tree tree(tris.cbegin(), tris.cend());
      tree.build();
      tree.accelerate_distance_queries();
      const TriangleIndex ours(m.vertices, m.triangles);

      // A camera frame of rays from the scene's camera, aimed as the Kinect aims its pixels.
      const Pose cam = scene.world_T_camera;
      const CameraIntrinsics in;  // the Kinect's 640x480 at 525 px
      std::vector<std::pair<Vec3, Vec3>> rays;
      for (int v = 0; v < in.height_px; v += stride)
        for (int u = 0; u < in.width_px; u += stride)
          rays.emplace_back(cam.translation(), (cam.linear() * Vec3((u - in.cx_px) / in.fx_px,
                                                                    (v - in.cy_px) / in.fy_px, 1.0))
                                                   .normalized());
      const double max_t = 5.0;
      std::vector<double> tc(rays.size(), -1), to(rays.size(), -1);
      auto t0 = Clock::now();
      for (std::size_t i = 0; i < rays.size(); ++i) {
        const auto& [o, d] = rays[i];
        const auto r = tree.first_intersection(
            K::Ray_3(K::Point_3(o.x(), o.y(), o.z()), K::Vector_3(d.x(), d.y(), d.z())));
        if (r) {
          const double t = along(*r, o, d);
          if (t >= 0 && t <= max_t) tc[i] = t;
        }
      }
      auto t1 = Clock::now();
      for (std::size_t i = 0; i < rays.size(); ++i) {
        const auto h = ours.firstHit(rays[i].first, rays[i].second, max_t);
        if (h.hit) to[i] = h.t;
      }
      auto t2 = Clock::now();
      std::size_t hits = 0, differ = 0;
      for (std::size_t i = 0; i < rays.size(); ++i) {
        hits += to[i] >= 0;
        differ += (tc[i] >= 0) != (to[i] >= 0) || std::abs(tc[i] - to[i]) > 1e-9;
      }

      // Points 1-40 mm off the surface, as a pretouch sensor sees it.
      std::mt19937 rng(5);
      std::uniform_int_distribution<std::size_t> pick(0, m.triangles.size() - 1);
      std::uniform_real_distribution<double> u01(0.0, 1.0);
      std::vector<Vec3> pts(20000), towards(pts.size());
      for (std::size_t i = 0; i < pts.size(); ++i) {
        Vec3& p = pts[i];
        const auto& t = m.triangles[pick(rng)];
        const Vec3 &a = m.vertices[static_cast<std::size_t>(t[0])],
                   &b = m.vertices[static_cast<std::size_t>(t[1])],
                   &c = m.vertices[static_cast<std::size_t>(t[2])];
        double s = u01(rng), r = u01(rng);
        if (s + r > 1) s = 1 - s, r = 1 - r;
        const Vec3 n = (b - a).cross(c - a).normalized();
        p = a + s * (b - a) + r * (c - a) + n * (0.001 + 0.039 * u01(rng));
        // Back towards the surface, up to 20 degrees off its normal (a sensor's lobe).
        const Vec3 jitter(u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5);
        towards[i] = (-n + 0.7 * jitter).normalized();
      }
      std::vector<double> pc(pts.size(), -1), po(pts.size(), -1);
      auto p0 = Clock::now();
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const Vec3 &o = pts[i], &d = towards[i];
        const auto r = tree.first_intersection(
            K::Ray_3(K::Point_3(o.x(), o.y(), o.z()), K::Vector_3(d.x(), d.y(), d.z())));
        if (r) {
          const double t = along(*r, o, d);
          if (t >= 0 && t <= 0.1) pc[i] = t;
        }
      }
      auto p1 = Clock::now();
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const auto h = ours.firstHit(pts[i], towards[i], 0.1);
        if (h.hit) po[i] = h.t;
      }
      auto p2 = Clock::now();
      for (std::size_t i = 0; i < pts.size(); ++i)
        differ += (pc[i] >= 0) != (po[i] >= 0) || std::abs(pc[i] - po[i]) > 1e-9;
      std::vector<double> dc(pts.size()), dq(pts.size());
      auto t3 = Clock::now();
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const auto q = tree.closest_point(K::Point_3(pts[i].x(), pts[i].y(), pts[i].z()));
        dc[i] = (Vec3(q.x(), q.y(), q.z()) - pts[i]).norm();
      }
      auto t4 = Clock::now();
      for (std::size_t i = 0; i < pts.size(); ++i) dq[i] = ours.closestPoint(pts[i], nullptr).t;
      auto t5 = Clock::now();
      for (std::size_t i = 0; i < pts.size(); ++i) differ += std::abs(dc[i] - dq[i]) > 1e-9;

      agree_all &= differ == 0;
      const double cgal_us = usPer(t0, t1, rays.size()), ours_us = usPer(t1, t2, rays.size());
      const double cgal_cp = usPer(t3, t4, pts.size()), ours_cp = usPer(t4, t5, pts.size());
      const double cgal_pr = usPer(p0, p1, pts.size()), ours_pr = usPer(p1, p2, pts.size());
      sum_cgal += cgal_us + cgal_pr + cgal_cp, sum_ours += ours_us + ours_pr + ours_cp;
      std::printf(
          "%-14s %9zu %5.1f%% | %8.3f %8.3f %5.1fx | %8.3f %8.3f %5.1fx | %8.3f %8.3f %5.1fx | "
          "%s\n",
          name, m.triangles.size(), 100.0 * hits / rays.size(), cgal_us, ours_us, cgal_us / ours_us,
          cgal_pr, ours_pr, cgal_pr / ours_pr, cgal_cp, ours_cp, cgal_cp / ours_cp,
          differ == 0 ? "all equal" : (std::to_string(differ) + " DIFFER").c_str());
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_ray_cast: %s\n", e.what());
    return 1;
  }
  std::printf(
      "\nmicroseconds per query on one core. camera: a ray per pixel of the scene's 640x480 "
      "camera (hits: the share that meets the object); probe: a ray from 1-40 mm off the "
      "surface back towards it; closest: the nearest surface point to the same points. ratio: "
      "CGAL AABB_tree / ours; the three together on all six: %.1fx; answers equal (1e-9 m): "
      "%s\n",
      sum_cgal / sum_ours, agree_all ? "yes" : "NO");
  return agree_all ? 0 : 1;
}
