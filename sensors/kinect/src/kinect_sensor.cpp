#include "pretouch/kinect/kinect_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "pretouch/core/error.hpp"
#include "pretouch/core/parallel.hpp"
#include "pretouch/kinect/noise_model.hpp"

namespace pretouch::kinect {

void KinectOptions::bind(ParamBinder& b) {
  b.integer("width_px", intrinsics.width_px, 1, 4096, "Image width in pixels");
  b.integer("height_px", intrinsics.height_px, 1, 4096, "Image height in pixels");
  b.real("fx_px", intrinsics.fx_px, "px", 1.0, 1e5,
         "Focal length along x (Kinect v1: 525 px at 640 x 480)");
  b.real("fy_px", intrinsics.fy_px, "px", 1.0, 1e5, "Focal length along y");
  b.real("cx_px", intrinsics.cx_px, "px", -1e4, 1e4,
         "Principal point x (pixel centres at integers)");
  b.real("cy_px", intrinsics.cy_px, "px", -1e4, 1e4, "Principal point y");
  b.real("min_range_m", intrinsics.min_range_m, "m", 0.0, 100.0,
         "No return at a depth nearer than this");
  b.real("max_range_m", intrinsics.max_range_m, "m", 0.0, 100.0,
         "No return at a depth beyond this");
  b.boolean("noise", noise, "Axial and lateral depth noise (Nguyen, Izadi, Lovell 2012)");
  b.boolean("quantise_disparity", quantise_disparity, "Quantise depth through disparity steps");
  b.real("baseline_m", baseline_m, "m", 1e-3, 1.0, "Projector-camera baseline for disparity");
  b.real("disparity_step_px", disparity_step_px, "px", 1e-4, 10.0, "Disparity quantisation step");
  b.real("specular_return_probability", specular_return_probability, "", 0.0, 1.0,
         "Chance that a transparent surface still returns its depth (a specular highlight)");
  b.real("max_incidence_deg", max_incidence_deg, "deg", 0.0, 90.0,
         "Hits more grazing than this angle to the surface normal give no return");
  b.real("integration_max_range_m", integration_max_range_m, "m", -1.0, 1000.0,
         "Euclidean range beyond which a point only clears space up to this range; < 0: no limit");
  b.integer("threads", threads, 1, 64, "Worker threads for rendering and ray walks");
}

ParamSchema KinectSensor::schema() {
  return schemaOf<KinectOptions>();
}

namespace {

// Draw indices per pixel (each a distinct counter value).
enum Draw : std::uint64_t { kLateral = 0, kAxial = 2, kSpecular = 4 };
}  // namespace

KinectSensor::KinectSensor(const ParamSet& params)
    : KinectSensor(fromParams<KinectOptions>(params)) {}

KinectSensor::KinectSensor(const KinectOptions& options) : options_(options) {
  const auto& in = options_.intrinsics;
  if (in.width_px <= 0 || in.height_px <= 0 || !(in.fx_px > 0) || !(in.fy_px > 0))
    throw Error("kinect: intrinsics need a positive image size and focal lengths");
  if (!(in.min_range_m < in.max_range_m))
    throw Error("kinect: min_range_m must be below max_range_m");
  if (options_.threads < 1) options_.threads = 1;
}

DepthFrame KinectSensor::render(const GroundTruth& world, const Pose& world_T_camera,
                                std::uint64_t seed) const {
  const KinectOptions& o = options_;
  const CameraIntrinsics& in = o.intrinsics;
  DepthFrame frame;
  frame.intrinsics = in;
  frame.world_T_camera = world_T_camera;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  frame.points_camera.assign(static_cast<std::size_t>(in.width_px) * in.height_px,
                             Vec3f::Constant(nan));
  if (!world_T_camera.matrix().allFinite())
    throw Error("kinect render: the camera pose is not finite");

  const Eigen::Matrix3d R = world_T_camera.linear();
  const Vec3 origin = world_T_camera.translation();
  const double max_incidence = o.max_incidence_deg * M_PI / 180.0;
  const double focal = in.fx_px;

  // Casts the ray through (possibly fractional) pixel coordinates (u, v).
  auto cast = [&](double u, double v, double* ray_z) {
    const Vec3 d_cam((u - in.cx_px) / in.fx_px, (v - in.cy_px) / in.fy_px, 1.0);
    const double n = d_cam.norm();
    *ray_z = 1.0 / n;  // depth per metre along the ray
    // Margin beyond max range so that noise and quantisation decide near the limit.
    return world.castRay(origin, R * (d_cam / n), 1.1 * in.max_range_m * n + 0.05);
  };

  auto renderPixel = [&](int u, int v) {
    const std::uint64_t pixel = static_cast<std::uint64_t>(v) * in.width_px + u;
    double ray_z = 1.0;
    double ju = 0.0, jv = 0.0;
    if (o.noise) normalPair(seed, pixel, kLateral, &ju, &jv);
    const double base_sigma = o.noise ? lateralSigma_px(0.0) : 0.0;
    RayHit hit = cast(u + base_sigma * ju, v + base_sigma * jv, &ray_z);
    if (!hit.hit) return;
    const Vec3 dir_world = (hit.point_m - origin).normalized();
    double theta = std::acos(std::min(1.0, std::abs(hit.normal.dot(dir_world))));
    if (o.noise) {
      // The lateral spread grows with the incidence angle: re-cast with the same normals scaled.
      const double sigma = lateralSigma_px(theta);
      if (sigma > 1.01 * base_sigma) {
        hit = cast(u + sigma * ju, v + sigma * jv, &ray_z);
        if (!hit.hit) return;
        theta =
            std::acos(std::min(1.0, std::abs(hit.normal.dot((hit.point_m - origin).normalized()))));
      }
    }
    if (hit.material.transparent &&
        !(o.specular_return_probability > 0 &&
          uniform01(seed, pixel, kSpecular) < o.specular_return_probability))
      return;
    if (theta > max_incidence) return;
    double z = hit.distance_m * ray_z;
    if (o.noise) {
      double sigma = axialSigma_m(z, theta);
      if (o.quantise_disparity) {
        // Nguyen et al. measured quantised output: add only what quantisation does not.
        const double q = depthStep_m(z, focal, o.baseline_m, o.disparity_step_px);
        sigma = std::sqrt(std::max(sigma * sigma - q * q / 12.0, 0.0));
      }
      double a = 0.0, b = 0.0;
      normalPair(seed, pixel, kAxial, &a, &b);
      z += sigma * a;
    }
    if (o.quantise_disparity && z > 0)
      z = quantiseDepth_m(z, focal, o.baseline_m, o.disparity_step_px);
    if (!(z >= in.min_range_m && z <= in.max_range_m)) return;
    frame.points_camera[pixel] =
        Vec3f(static_cast<float>((u - in.cx_px) / in.fx_px * z),
              static_cast<float>((v - in.cy_px) / in.fy_px * z), static_cast<float>(z));
  };

  // Rows interleaved between parts (neighbouring rows cost about the same); each pixel's value
  // depends on its seed only, so the parts may run on fewer threads than asked for.
  const int threads = std::max(1, std::min({o.threads, in.height_px, threadBudget()}));
  auto work = [&](int t) {
    for (int v = t; v < in.height_px; v += threads)
      for (int u = 0; u < in.width_px; ++u) renderPixel(u, v);
  };
  parallelFor(threads, work);
  return frame;
}

ScanStats KinectSensor::integrate(const DepthFrame& frame, const Box& workspace_world,
                                  OccupancyMap& map) const {
  return integrate(frame, workspace_world, map, nullptr);
}

}  // namespace pretouch::kinect
