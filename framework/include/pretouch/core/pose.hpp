#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace pretouch {

/// Positions in metres, unless a name says otherwise.
using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;

/// A rigid transform. `Pose a_T_b` maps coordinates in frame b to frame a. Frames used:
///  - world: the robot base on the floor, x forward, y left, z up (the table top is at z = table
///    height). Every map, cloud, grasp and probe pose is in world unless stated otherwise.
///  - camera optical: z along the optical axis, x right, y down (REP 103 optical convention).
///  - tool (the PR2 wrist roll link): x along the approach, y the closing axis (the left finger
///    on +y), z completing the right-handed frame.
///  - sensor: a pretouch sensor's opening, z out of the fingertip along its sensing direction.
using Pose = Eigen::Isometry3d;

/// A pose from a position and a rotation given as roll, pitch, yaw in radians (ZYX order).
Pose makePose(const Vec3& position_m, double roll_rad = 0, double pitch_rad = 0,
              double yaw_rad = 0);

/// A rotation whose z axis is `z_axis` and whose x axis is as close as possible to `x_hint`.
Eigen::Matrix3d frameFromZ(const Vec3& z_axis, const Vec3& x_hint = Vec3::UnitX());

/// A rotation whose x axis is `x_axis` and whose y axis is as close as possible to `y_hint`.
Eigen::Matrix3d frameFromXY(const Vec3& x_axis, const Vec3& y_hint);

/// "x y z | roll pitch yaw" with millimetres and degrees, for logs.
std::string describe(const Pose& pose);

}  // namespace pretouch
