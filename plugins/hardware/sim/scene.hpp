#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "object_model.hpp"

namespace pretouch::sim {

/// The table: a horizontal top at `height_m` (world z) over an x-y rectangle (world frame).
struct TableSpec {
  double height_m = 0.75;
  Eigen::Vector2d min_xy_m{0.35, -0.60};
  Eigen::Vector2d max_xy_m{1.15, 0.60};
  Material material{"table", false, false, 2.5};
};

/// A pose on the table top: position of the object's footprint centre and yaw about world z.
struct TablePose {
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
};

/// An axis-aligned x-y rectangle (world frame) that an object covers.
struct Footprint {
  Eigen::Vector2d min_xy_m{0.0, 0.0}, max_xy_m{0.0, 0.0};
};

/// One object of a scene: its model, nominal pose and the offsets a trial samples from
/// (uniformly, each range [lo, hi] added to the nominal value).
struct SceneObject {
  ObjectModel model;
  TablePose nominal;
  std::array<double, 2> x_range_m{0.0, 0.0}, y_range_m{0.0, 0.0}, yaw_range_rad{0.0, 0.0};
  /// What the object covers over every pose the ranges allow (footprintOver).
  Footprint footprint;
};

/// The x-y bounds of `mesh` (object frame) placed at every x in x_m, y in y_m and yaw in
/// yaw_rad (closed ranges): exact for the mesh's vertices, whatever the yaw range.
Footprint footprintOver(const TriMesh& mesh, const std::array<double, 2>& x_m,
                        const std::array<double, 2>& y_m, const std::array<double, 2>& yaw_rad);

/// A tabletop scene as `configs/scenes/*.yaml` describes it. Copyable value.
struct Scene {
  std::string name;
  std::string file;
  std::uint64_t seed = 1;
  TableSpec table;
  std::vector<SceneObject> objects;
  /// The head Kinect's optical frame in world (z forward along the optical axis, x right, y down).
  Pose world_T_camera = Pose::Identity();

  /// The object poses of one trial: deterministic in (scene seed, trial seed).
  std::vector<TablePose> samplePoses(std::uint64_t trial_seed) const;
  std::vector<TablePose> nominalPoses() const;
};

/// Reads a scene file (and the object files it names, relative to it). Throws pretouch::Error
/// naming the file, line and key of the first problem.
Scene loadScene(const std::string& yaml_path);

/// One sentence per object that can lie (over the poses its sample ranges allow) partly outside
/// `workspace` (world frame; none when it has no volume): the map crops that part away.
std::vector<std::string> workspaceWarnings(const Scene& scene, const Box& workspace);

/// An optical-frame camera pose looking from `position_m` at `target_m` with world z up.
Pose lookAt(const Vec3& position_m, const Vec3& target_m);

}  // namespace pretouch::sim
