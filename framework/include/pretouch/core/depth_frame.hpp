#pragma once

#include <cstdint>
#include <vector>

#include "pretouch/core/pose.hpp"

namespace pretouch {

/// Pinhole intrinsics of a depth camera (Kinect v1 defaults: 640 x 480, fx = fy = 525 px).
struct CameraIntrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 525.0;
  double fy_px = 525.0;
  double cx_px = 319.5;
  double cy_px = 239.5;
  double min_range_m = 0.5;  ///< No return nearer than this (Kinect v1).
  double max_range_m = 4.0;  ///< No return beyond this.
};

/// One depth image as an organised cloud. Copyable value.
///
/// `points_camera` has width_px * height_px entries in row-major order, in the camera optical
/// frame; a pixel without a return holds NaN in all three coordinates (PCL's convention, so a
/// frame written to PCD opens in pcl_viewer as it is).
struct DepthFrame {
  CameraIntrinsics intrinsics;
  Pose world_T_camera = Pose::Identity();  ///< Sensor pose at capture time.
  std::vector<Vec3f> points_camera;
  double stamp_s = 0.0;

  bool organised() const {
    return static_cast<long>(points_camera.size()) ==
           static_cast<long>(intrinsics.width_px) * intrinsics.height_px;
  }
  Vec3 origin_world() const { return world_T_camera.translation(); }
  /// Number of pixels with a finite return.
  std::size_t validCount() const;
  /// The finite points, transformed to the world frame.
  std::vector<Vec3> validPointsWorld() const;
};

}  // namespace pretouch
