#pragma once

// Recorded depth frames as a robot gives them: points in the camera's optical frame plus the
// camera's pose in the world (from tf, a calibration, or a file). Built on loadDepthFramePcd(),
// which reads world-frame clouds; this header includes no PCL and no ROS.

#include <string>
#include <vector>

#include "pretouch/core/depth_frame.hpp"
#include "pretouch/core/export.hpp"
#include "pretouch/core/gripper.hpp"

namespace pretouch {

/// Parses a camera pose (world_T_camera-optical) given as "x,y,z,qx,qy,qz,qw" (metres, a unit
/// quaternion in ROS's order), or, when `text` names an existing file, as the 16 numbers of a
/// 4x4 homogeneous matrix in row-major order (whitespace or commas between them; '#' starts a
/// comment). A quaternion within 1e-3 of unit length is normalised, others are refused; a
/// matrix must be a rotation to 1e-4 with a last row of 0 0 0 1. Throws pretouch::Error saying
/// which form was expected.
PRETOUCH_API Pose parseCameraPose(const std::string& text);

/// Reads a PCD cloud whose points are in the camera's optical frame (z forward, x right, y down:
/// the frame a Kinect driver publishes) and places it in the world at `world_T_camera`. The file
/// is read by loadDepthFramePcd() with the sensor at the frame's origin, so organised clouds keep
/// their pixels and fitted intrinsics, and unorganised ones get the same virtual camera, exactly
/// as for a world-frame file; the camera pose is then composed on top. Throws pretouch::Error as
/// loadDepthFramePcd() does.
PRETOUCH_API DepthFrame loadCameraFramePcd(const std::string& path, const Pose& world_T_camera);

/// An organised cloud in the camera's optical frame (a driver's PointCloud2) as a DepthFrame:
/// pinhole intrinsics fitted to the pixels' viewing directions (least squares on u = fx x/z + cx,
/// v = fy y/z + cy), NaN where no return. Throws pretouch::Error when the cloud is not organised
/// or holds fewer than 100 returns to fit on.
PRETOUCH_API DepthFrame depthFrameFromOrganised(std::vector<Vec3f> points_camera, int width_px,
                                                int height_px, const Pose& world_T_camera,
                                                double stamp_s);

/// Where the returns of `frame` lie against `workspace`, for a user whose frame gave nothing:
/// "N points with a return, M inside the workspace; they lie in x [..] y [..] z [..] m; the
/// workspace is x [..] y [..] z [..] m". `inside` (optional) receives M.
PRETOUCH_API std::string describeFrameAgainstWorkspace(const DepthFrame& frame,
                                                       const Box& workspace,
                                                       std::size_t* inside = nullptr);

}  // namespace pretouch
