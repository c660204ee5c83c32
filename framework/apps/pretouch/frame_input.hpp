#pragma once

// Where `perceive` and `plan` take their depth frame from (a simulated scene, or a recorded
// cloud in the world or the camera frame) and the perception both run on it.

#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "commands.hpp"
#include "pretouch/engine/engine.hpp"
#include "pretouch/map/occupancy_map.hpp"

namespace pretouch::cli {

/// The frame options shared by the commands that perceive one frame.
struct FrameInput {
  PluginOptions plugins;
  std::string config, scene, cloud, sensor_origin, camera_pose, workspace;
  std::string bag, topic = "/head_mount_kinect/depth_registered/points", base_frame = "base_link";
  int index = 0;
  bool live = false;  ///< Capture from the config's hardware (a robot, or the sim as configured).
  /// Registers the options on `cmd`.
  void add(CLI::App& cmd);
  /// "" when the options name one frame, else what to give.
  std::string missing() const;
};

/// A config loaded for a frame: --scene and --workspace applied to it.
struct FramePipeline {
  std::string config_path;
  std::unique_ptr<PluginRegistry> registry;
  Config config;
};
FramePipeline loadFramePipeline(const FrameInput& in);

/// The frame after the depth model, the segmentation and the priors.
struct Perceived {
  DepthFrame frame;
  OccupancyMap map;
  CellKeySet sensed;  ///< The cells the depth model left occupied, before the priors.
  ScanStats scan;     ///< Of the last integration.
  TabletopSegmentation seg;
  int integrations = 0;
  std::size_t occupied_after_depth = 0, occupied_after_priors = 0, prior_cells = 0;
  double ms_capture = 0, ms_integrate = 0, ms_segment = 0;
  std::vector<std::pair<std::string, double>> prior_ms;
  /// For a world-frame PCD: how many of the file's points became pixels, and why the others
  /// were dropped (PcdLoadReport::summary); empty for other inputs.
  std::string load_report;
};

/// A frame that gave nothing to perceive (no return in the workspace, no table): the message
/// names the numbers. Commands print it and exit kExitFailure.
struct EmptyFrameError : Error {
  using Error::Error;
};

/// Captures or loads the frame, integrates it `integrations` times (a recorded frame stands for
/// as many identical ones), checks that returns fall in the workspace, segments the table, runs
/// the priors. Throws EmptyFrameError when no return falls in the workspace or no table is
/// found, Error/PluginError on bad files or plugin failures.
/// A simulated scene is set up as for trial seed `trial_seed`, its hardware seeded with
/// `hardware_seed`.
Perceived perceiveFrame(Engine& engine, const FrameInput& in, int integrations,
                        std::uint64_t trial_seed, std::uint64_t hardware_seed);

/// The perception summary `perceive` prints (and `plan` before its candidates).
void printPerceived(const Perceived& p, const Engine& engine, bool from_scene);

}  // namespace pretouch::cli
