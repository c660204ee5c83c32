#pragma once

#include <memory>

#include <octomap/Pointcloud.h>

#include "pretouch/plugin/depth_sensor.hpp"

namespace pretouch::kinect {

/// Everything the Kinect models need; the plugin fills it from its parameters (see schema()).
struct KinectOptions {
  CameraIntrinsics intrinsics;       ///< 640 x 480, fx = fy = 525 px, range 0.5 - 4 m (depth).
  bool noise = true;                 ///< Axial and lateral noise on (quantisation is separate).
  bool quantise_disparity = true;    ///< Depth through disparity d = f b / z in fixed steps.
  double baseline_m = 0.075;         ///< Projector-camera baseline.
  double disparity_step_px = 0.125;  ///< 1/8 px sub-pixel disparity steps.
  double specular_return_probability = 0.01;  ///< Chance that a transparent surface returns depth.
  double max_incidence_deg = 85.0;            ///< Steeper (grazing) hits give no return.
  double integration_max_range_m = 4.0;       ///< Euclidean, as octomap's maxrange; < 0: no limit.
  int threads = 2;
  /// Every parameter, bound to its field (the schema and the reading; see ParamBinder).
  void bind(ParamBinder& b);
};

/// Where the inverse model's time went, for benchmarks.
struct IntegrateTimings {
  double keys_s = 0.0;          ///< Endpoints, ray walks and per-thread cell marks.
  double merge_s = 0.0;         ///< Merging the threads' marks into one ordered block list.
  double apply_s = 0.0;         ///< Writing the cells into the map.
  double keys_cpu_s = 0.0;      ///< CPU time of the key phase, summed over threads.
  double keys_cpu_max_s = 0.0;  ///< ... of its busiest thread (the wall time on an idle machine).
  double endpoints_cpu_max_s = 0.0;  ///< Of that, the endpoint pass (busiest thread).
  double merge_cpu_s = 0.0;
  double apply_cpu_s = 0.0;
  std::size_t rays = 0;   ///< Rays cast (endpoint cells after the per-thread dedupe).
  std::size_t steps = 0;  ///< Voxel-walk steps inside the clip box, all rays.
};

namespace detail {
struct IntegrateScratch;  // buffers one integrate call leaves to the next
std::shared_ptr<IntegrateScratch> makeIntegrateScratch();
}  // namespace detail

/// The Kinect v1 as a DepthSensor.
///
/// Forward model (render): one ray per pixel through GroundTruth::castRay from the camera pose
/// (optical frame: z forward, x right, y down). An opaque hit gives the depth z of the hit with
/// Nguyen-Izadi-Lovell axial noise (the Gaussian added before quantisation is reduced so that
/// the quantised output has the published spread, which was measured on quantised output),
/// lateral noise (the ray leaves through a pixel jittered by sigma_L), then disparity
/// quantisation; the point is reported at its own pixel's ray with that depth. Transparent
/// surfaces give no return except with `specular_return_probability`; no return nearer than
/// min range or beyond max range (both on depth z). Random numbers are counter-based per pixel,
/// so the frame depends on the seed only, not on the number of threads.
///
/// Inverse model (integrate): OctoMap's beam model as insertPointCloud(discretize = true,
/// maxrange = integration_max_range_m) computes it: endpoints are made unique by cell and moved
/// to the cell centre; each endpoint cell is occupied, the cells of the ray from the sensor to it
/// (walked exactly as octomap's computeRayKeys, origin cell included, end cell excluded) are
/// free; a point beyond max range only casts a free ray to max range; occupied wins; each cell is
/// updated once with the map's p_hit / p_miss. Rays are clipped to the workspace box and only
/// cells inside it are written. Non-finite points and points behind the camera (z <= 0) are
/// ignored. Immutable after construction; render and integrate are const and reentrant.
class KinectSensor final : public DepthSensor {
 public:
  explicit KinectSensor(const ParamSet& params);
  explicit KinectSensor(const KinectOptions& options);
  static ParamSchema schema();
  const KinectOptions& options() const { return options_; }

  DepthFrame render(const GroundTruth& world, const Pose& world_T_camera,
                    std::uint64_t seed) const override;
  ScanStats integrate(const DepthFrame& frame, const Box& workspace_world,
                      OccupancyMap& map) const override;
  ScanStats integrate(const DepthFrame& frame, const Box& workspace_world, OccupancyMap& map,
                      IntegrateTimings* timings) const;

 private:
  KinectOptions options_;
  // integrate()'s large buffers, kept between calls (guarded inside; a concurrent call makes its
  // own), so that a frame does not pay for fresh pages. Copies share them.
  std::shared_ptr<detail::IntegrateScratch> scratch_ = detail::makeIntegrateScratch();
};

/// The points the inverse model uses, in the world frame and in octomap's float type, in pixel
/// order (non-finite and behind-camera points left out). Handing this cloud and
/// `sensorOriginWorld(frame)` to octomap's insertPointCloud gives the reference map.
octomap::Pointcloud worldPoints(const DepthFrame& frame);
octomap::point3d sensorOriginWorld(const DepthFrame& frame);

}  // namespace pretouch::kinect
