#pragma once

// Table and objects in one depth frame, and depth frames to and from PCD files. The
// implementation uses PCL; this header does not, so anything may include it.

#include <string>

#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/export.hpp"
#include "pretouch/core/gripper.hpp"
#include "pretouch/core/table.hpp"

namespace pretouch {

/// Segmentation settings. Defaults are tuned for Kinect v1 frames 0.8 - 1.5 m from a table
/// (axial noise 1-4 mm there) mapped at 5 mm; see the comments for how they relate to the
/// numbers of the authors' code (RANSAC 0.05 m / 10000 iterations / 300 inliers, clusters
/// 0.03 m / 130 points).
struct TabletopParams {
  /// RANSAC inlier band around the plane. Four to five sigma of the Kinect's axial noise at
  /// 1.2 m; the authors' 0.05 m band would swallow the bottom 5 cm of every object.
  double plane_distance_m = 0.01;
  /// RANSAC iterations on the subsample. The table holds most points of a tabletop frame, so a
  /// few hundred samples find it with certainty; the authors' 10000 cost 0.2 s a frame here.
  int ransac_iterations = 200;
  /// The plane's normal must lie within this angle of world up (rejects walls and the floor's
  /// slopes seen at the image edge).
  double max_tilt_rad = 0.26;
  /// RANSAC runs on every n-th pixel in each image direction; the plane is then refit by least
  /// squares on all inliers of the full frame (keeps the fit under a few ms at 640 x 480).
  int ransac_stride_px = 4;
  /// Fewer inliers than this (in the full frame) means no table.
  int min_table_points = 300;
  /// Points between these heights above the plane (and over the table's extent) are object
  /// points. The lower bound equals the inlier band so noise on the table is not an object.
  double min_object_height_m = 0.01;
  double max_object_height_m = 0.50;
  /// Euclidean clustering of object points (the authors' values).
  double cluster_tolerance_m = 0.03;
  int min_object_points = 130;
  /// Only points inside this box (world frame) are considered; min == max means no crop.
  Box workspace;
};

/// Finds the support plane (RANSAC, normal near world up, refit by least squares) and the
/// object clusters above it. Never throws on data: a frame with no table (empty, all NaN, a
/// wall only) gives `table_found == false` and no objects. Pixel indices refer to
/// `frame.points_camera`. Thread-safe (no shared state).
PRETOUCH_API TabletopSegmentation segmentTabletop(const DepthFrame& frame,
                                                  const TabletopParams& params = {});

/// Reads a depth frame from a PCD file whose points are in the world frame (as a recorded
/// Kinect cloud transformed to the robot base is), the sensor standing at `sensor_origin_world`.
///  - Organised clouds (HEIGHT > 1) keep their pixel layout; the camera's orientation and
///    intrinsics are recovered from the pixels' viewing directions (a direct linear fit), so
///    "no return" pixels keep their meaning for the transparency prior.
///  - Unorganised clouds are projected into a virtual 640 x 480 camera at the origin looking at
///    their centroid (nearest point per pixel). Empty pixels there are not evidence of missing
///    returns, so shadows found in such a frame are less reliable.
/// Non-finite coordinates are treated as "no return". Throws pretouch::Error naming the file
/// when it cannot be read, has no x/y/z fields, or holds no finite point in front of the sensor.
PRETOUCH_API DepthFrame loadDepthFramePcd(const std::string& path, const Vec3& sensor_origin_world);

/// What loadDepthFramePcd made of a file's points: every point of the file is counted once, as
/// used (a pixel of the frame) or under the reason it was dropped.
struct PcdLoadReport {
  std::size_t points_in_file = 0;
  bool organised = false;  ///< The file's pixel layout was kept (else: a virtual camera).
  std::size_t used = 0;
  std::size_t non_finite = 0;           ///< NaN or infinite coordinates ("no return").
  std::size_t behind_sensor = 0;        ///< Not in front of the sensor origin.
  std::size_t outside_view = 0;         ///< Outside the virtual camera's image.
  std::size_t behind_nearer_point = 0;  ///< Shared a virtual pixel with a nearer point.
  /// One line: "N points in FILE: U used, D dropped (a non-finite, b behind ..., ...)".
  PRETOUCH_API std::string summary(const std::string& path) const;
};

/// loadDepthFramePcd, also saying how many points it used and why it dropped the others.
/// Reads DATA ascii, binary and binary_compressed; x, y, z as float32 or float64 (TYPE F,
/// SIZE 4 or 8). Throws pretouch::Error naming the file (and the line, for ASCII data) on a
/// field type it cannot read or a data line that is not numbers.
PRETOUCH_API DepthFrame loadDepthFramePcd(const std::string& path, const Vec3& sensor_origin_world,
                                          PcdLoadReport* report);

/// Writes `frame` as a binary PCD in the world frame: organised (WIDTH x HEIGHT as the camera)
/// with NaN where there was no return, VIEWPOINT = the camera pose. pcl_viewer opens it as is
/// and loadDepthFramePcd() reads it back. Throws pretouch::Error on failure.
PRETOUCH_API void saveDepthFramePcd(const DepthFrame& frame, const std::string& path);

}  // namespace pretouch
