// `pretouch perceive`: one frame through the configured depth model and shape priors.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "frame_input.hpp"
#include "pretouch/perception/tabletop.hpp"

namespace pretouch::cli {
namespace {

struct Options {
  FrameInput in;
  std::string depth_out, camera_frame_out, camera_pose_out, map_out, cloud_out;
};

/// world_T_camera as `--camera-pose` takes it: x,y,z,qx,qy,qz,qw.
std::string poseArgument(const Pose& pose) {
  const Eigen::Quaterniond q(pose.linear());
  char buf[200];
  std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", pose.translation().x(),
                pose.translation().y(), pose.translation().z(), q.x(), q.y(), q.z(), q.w());
  return buf;
}

/// The frame as a camera driver gives it: points in the optical frame, the pose kept apart.
void writeCameraFrame(const DepthFrame& frame, const std::string& path) {
  DepthFrame in_camera = frame;
  in_camera.world_T_camera = Pose::Identity();
  saveDepthFramePcd(in_camera, path);
  std::printf("wrote %s (camera optical frame; --camera-pose %s)\n", path.c_str(),
              poseArgument(frame.world_T_camera).c_str());
}

void writePoseMatrix(const Pose& pose, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw Error(path + ": cannot write the camera pose");
  std::fprintf(f, "# world_T_camera (optical frame), row-major; pretouch perceive --camera-pose\n");
  for (int r = 0; r < 4; ++r)
    std::fprintf(f, "%.17g %.17g %.17g %.17g\n", pose.matrix()(r, 0), pose.matrix()(r, 1),
                 pose.matrix()(r, 2), pose.matrix()(r, 3));
  const bool ok = std::fclose(f) == 0;
  if (!ok) throw Error(path + ": cannot write the camera pose");
  std::printf("wrote %s\n", path.c_str());
}

int run(const Options& o) {
  FramePipeline pipe = loadFramePipeline(o.in);
  Engine engine(pipe.config, *pipe.registry);
  // One frame, integrated once: what the camera saw, no more (`plan` integrates it as a trial's
  // setup would).
  const Perceived p = perceiveFrame(engine, o.in, 1, pipe.config.seed, pipe.config.seed);
  printPerceived(p, engine, !o.in.scene.empty());
  if (!o.depth_out.empty())
    saveDepthFramePcd(p.frame, o.depth_out), std::printf("wrote %s\n", o.depth_out.c_str());
  if (!o.camera_frame_out.empty()) writeCameraFrame(p.frame, o.camera_frame_out);
  if (!o.camera_pose_out.empty()) writePoseMatrix(p.frame.world_T_camera, o.camera_pose_out);
  if (!o.map_out.empty()) p.map.save(o.map_out), std::printf("wrote %s\n", o.map_out.c_str());
  if (!o.cloud_out.empty())
    savePcd(p.map.probabilisticCloud(), o.cloud_out),
        std::printf("wrote %s\n", o.cloud_out.c_str());
  return kExitOk;
}

}  // namespace

void addPerceiveCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "perceive",
      "One depth frame through the configured depth model, table segmentation and shape "
      "priors; prints a summary and writes the map");
  auto o = std::make_shared<Options>();
  o->in.add(*cmd);
  cmd->add_option("--depth-out", o->depth_out,
                  "Write the frame as an organised PCD in the world frame (NaN where no return)");
  cmd->add_option("--camera-frame-out", o->camera_frame_out,
                  "Write the frame as an organised PCD in the camera's optical frame (as a driver "
                  "publishes it) and print its --camera-pose");
  cmd->add_option("--camera-pose-out", o->camera_pose_out,
                  "Write the camera's pose as a 4x4 matrix (a --camera-pose file)");
  cmd->add_option("--map-out", o->map_out, "Write the map (.bt or .ot)");
  cmd->add_option("--cloud-out", o->cloud_out,
                  "Write the cells with p > 0.5 as a PCD (intensity = p)");
  cmd->callback([o, &exit_code] {
    if (const std::string why = o->in.missing(); !why.empty())
      throw CLI::ValidationError("perceive", why);
    exit_code = exitCodeOf("perceive", [&] { return run(*o); });
  });
}

}  // namespace pretouch::cli
