// The depth frame of `perceive` and `plan`, and the perception they share.
#include "frame_input.hpp"

#include "bag_frame.hpp"

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "pretouch/core/clock.hpp"
#include "pretouch/engine/trial.hpp"
#include "pretouch/perception/recorded_frame.hpp"
#include "pretouch/perception/tabletop.hpp"

namespace fs = std::filesystem;

namespace pretouch::cli {
namespace {

/// configs/default.yaml of the source tree this binary was built from, else of the install.
std::string defaultConfigPath() {
#ifdef PRETOUCH_SOURCE_DIR
  const fs::path src = fs::path(PRETOUCH_SOURCE_DIR) / "configs" / "default.yaml";
  if (fs::exists(src)) return src.string();
#endif
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed =
        exe.parent_path().parent_path() / "share" / "pretouch" / "configs" / "default.yaml";
    if (fs::exists(installed)) return installed.string();
  }
  throw Error("no default config found; pass --config FILE");
}

/// `n` comma-separated finite numbers, or false.
bool parseNumbers(const std::string& text, std::size_t n, std::vector<double>* out) {
  std::stringstream in(text);
  for (std::size_t i = 0; i < n; ++i) {
    double v = 0;
    if (!(in >> v) || !std::isfinite(v)) return false;
    out->push_back(v);
    char comma = 0;
    if (i + 1 < n && (!(in >> comma) || comma != ',')) return false;
  }
  std::string rest;
  return !(in >> rest);
}

Vec3 parseOrigin(const std::string& text) {
  std::vector<double> v;
  if (!parseNumbers(text, 3, &v))
    throw ConfigError({{SourceMark{}, "--sensor-origin",
                        "'" + text + "' is not X,Y,Z in metres (e.g. 0.3,0,1.35)"}});
  return Vec3(v[0], v[1], v[2]);
}

/// The --workspace box as config YAML, or ConfigError.
std::string workspaceYaml(const std::string& text) {
  std::vector<double> v;
  if (!parseNumbers(text, 6, &v) || !(v[0] < v[3] && v[1] < v[4] && v[2] < v[5]))
    throw ConfigError({{SourceMark{}, "--workspace",
                        "'" + text +
                            "' is not XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX in metres with each min below "
                            "its max (e.g. 0.3,-0.4,0.6,1.1,0.4,1.1)"}});
  std::ostringstream y;
  y.precision(17);
  y << "workspace:\n  min_m: [" << v[0] << ", " << v[1] << ", " << v[2] << "]\n  max_m: [" << v[3]
    << ", " << v[4] << ", " << v[5] << "]\n";
  return y.str();
}

double msSince(SteadyClock::time_point t) {
  return 1e3 * secondsSince(t);
}

}  // namespace

void FrameInput::add(CLI::App& cmd) {
  plugins.add(cmd);
  cmd.add_option("--config", config, "Config file (default: configs/default.yaml)");
  auto* scene_opt = cmd.add_option(
      "--scene", scene, "Scene file for the simulated hardware (overrides hardware.params.scene)");
  auto* cloud_opt = cmd.add_option(
      "--cloud", cloud,
      "A recorded frame (PCD, organised or not; ASCII, binary or binary_compressed): in the world "
      "frame with --sensor-origin, or in the camera's optical frame with --camera-pose");
  auto* origin = cmd.add_option("--sensor-origin", sensor_origin,
                                "World-frame cloud: the sensor's position X,Y,Z in metres");
  auto* pose = cmd.add_option(
      "--camera-pose", camera_pose,
      "Camera-frame cloud: world_T_camera as x,y,z,qx,qy,qz,qw, or a file with a 4x4 matrix");
  auto* bag_opt = cmd.add_option(
      "--bag", bag, "A ROS 1 bag: a PointCloud2 in the camera's optical frame, placed by its tf");
  cmd.add_option("--topic", topic, "With --bag: the cloud's topic")->capture_default_str();
  cmd.add_option("--index", index, "With --bag: which cloud on the topic, 0 the first")
      ->capture_default_str();
  cmd.add_option("--base-frame", base_frame, "With --bag: the world frame in the bag's tf")
      ->capture_default_str();
  auto* live_opt = cmd.add_flag(
      "--live", live, "Capture from the config's hardware (e.g. the pr2 plugin on a robot)");
  bag_opt->excludes(cloud_opt)->excludes(scene_opt);
  live_opt->excludes(cloud_opt)->excludes(scene_opt)->excludes(bag_opt);
  cmd.add_option("--workspace", workspace,
                 "Override the config's workspace box: XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX in metres");
  scene_opt->excludes(cloud_opt);
  origin->needs(cloud_opt);
  pose->needs(cloud_opt);
  origin->excludes(pose);
}

std::string FrameInput::missing() const {
  if (scene.empty() && cloud.empty() && bag.empty() && !live)
    return "give --scene SCENE, --live, --bag FILE.bag [--topic T], or --cloud FRAME.pcd with "
           "--sensor-origin X,Y,Z (world frame) or "
           "--camera-pose x,y,z,qx,qy,qz,qw (camera frame)";
  if (!cloud.empty() && sensor_origin.empty() && camera_pose.empty())
    return "--cloud needs --sensor-origin X,Y,Z (a world-frame cloud) or --camera-pose "
           "x,y,z,qx,qy,qz,qw|FILE (a cloud in the camera's optical frame)";
  return "";
}

FramePipeline loadFramePipeline(const FrameInput& in) {
  FramePipeline out;
  out.config_path = in.config.empty() ? defaultConfigPath() : in.config;
  ConfigNode tree = loadYamlFile(out.config_path);
  if (!in.scene.empty()) {
    const std::string scene = fs::absolute(in.scene).lexically_normal().string();
    if (!fs::exists(scene)) throw Error(in.scene + ": no such scene file");
    mergeInto(tree, parseYaml("hardware:\n  params:\n    scene: \"" + scene + "\"\n", "--scene"));
  }
  if (!in.workspace.empty()) mergeInto(tree, parseYaml(workspaceYaml(in.workspace), "--workspace"));
  out.registry =
      std::make_unique<PluginRegistry>(pluginDirsFor(tree, out.config_path, in.plugins.policy()));
  out.config = buildConfig(tree, out.config_path, *out.registry);
  if (!out.config.depth_sensor.enabled())
    throw Error(out.config_path +
                ": names no depth_sensor; perceive needs one (e.g. depth_sensor: {name: kinect})");
  if ((!in.scene.empty() || in.live) && !out.config.hardware.enabled())
    throw Error(out.config_path +
                ": names no hardware; --scene needs a simulator (e.g. hardware: {name: sim})");
  return out;
}

Perceived perceiveFrame(Engine& engine, const FrameInput& in, int integrations,
                        std::uint64_t trial_seed, std::uint64_t hardware_seed) {
  const Config& config = engine.config();
  Perceived p{DepthFrame{}, OccupancyMap(config.map), {}, {}, {}, 0, 0, 0, 0, 0, 0, 0, {}, {}};
  auto t = SteadyClock::now();
  std::vector<DepthFrame> frames;
  if (!in.scene.empty() || in.live) {
    Hardware& hw = engine.hardware.get();
    HardwareContext ctx;
    ctx.depth = &engine.depth_sensor.get();
    ctx.pretouch = engine.pretouch_sensor ? &engine.pretouch_sensor.get() : nullptr;
    ctx.gripper = config.gripper;
    ctx.seed = hardware_seed;
    auto check = [&](HardwareStatus s, const char* what) {
      if (s != HardwareStatus::ok)
        throw PluginError(engine.hardware.name(),
                          std::string(what) + " returned " + toString(s) + ": " + hw.lastError());
    };
    engine.hardware.call([&](Hardware& h) {
      check(h.configure(ctx), "configure");
      check(h.activate(), "activate");
      check(h.beginTrial(trial_seed), "beginTrial");
      for (int k = 0; k < integrations; ++k) frames.push_back(h.captureDepth());
      h.deactivate();
      return 0;
    });
  } else if (!in.bag.empty()) {
    frames.push_back(loadBagFrame(in.bag, in.topic, in.index, in.base_frame));
  } else if (!in.camera_pose.empty()) {
    frames.push_back(loadCameraFramePcd(in.cloud, parseCameraPose(in.camera_pose)));
  } else {
    PcdLoadReport report;
    frames.push_back(loadDepthFramePcd(in.cloud, parseOrigin(in.sensor_origin), &report));
    p.load_report = report.summary(in.cloud);
  }
  p.ms_capture = msSince(t);
  p.frame = frames.back();

  t = SteadyClock::now();
  for (int k = 0; k < integrations; ++k) {
    const DepthFrame& f =
        frames[std::min<std::size_t>(static_cast<std::size_t>(k), frames.size() - 1)];
    p.scan = engine.depth_sensor.call(
        [&](DepthSensor& d) { return d.integrate(f, config.workspace, p.map); });
    ++p.integrations;
  }
  p.ms_integrate = msSince(t);
  p.occupied_after_depth = p.map.cellsAbove(0.5 + 1e-9);
  p.sensed = occupiedCells(p.map);

  std::size_t inside = 0;
  const std::string where = describeFrameAgainstWorkspace(p.frame, config.workspace, &inside);
  if (inside == 0 || p.scan.points_used == 0)
    throw EmptyFrameError(
        "no point of the frame falls in the workspace (" + std::to_string(p.scan.points_used) +
        " used by the depth model): " + where + ". Check the camera pose, or pass --workspace");

  t = SteadyClock::now();
  TabletopParams tp;
  tp.workspace = config.workspace;
  p.seg = segmentTabletop(p.frame, tp);
  p.ms_segment = msSince(t);
  if (!p.seg.table_found)
    throw EmptyFrameError("no table found in the frame (a plane with at least " +
                          std::to_string(tp.min_table_points) + " points within " +
                          std::to_string(static_cast<int>(tp.max_tilt_rad * 180 / M_PI + 0.5)) +
                          " degrees of world up, inside the workspace): " + where);

  for (const auto& prior : engine.priors) {
    t = SteadyClock::now();
    const PriorStats s =
        prior.call([&](ShapePrior& sp) { return sp.apply(p.frame, p.seg, p.map); });
    p.prior_ms.emplace_back(prior.name(), msSince(t));
    p.prior_cells += s.cells_written;
  }
  p.occupied_after_priors = p.map.cellsAbove(0.5 + 1e-9);
  return p;
}

void printPerceived(const Perceived& p, const Engine& engine, bool from_scene) {
  if (!p.load_report.empty()) std::printf("loaded:           %s\n", p.load_report.c_str());
  std::printf("points in:        %zu (%zu with a return, %zu used)\n", p.frame.points_camera.size(),
              p.frame.validCount(), p.scan.points_used);
  std::printf("cells updated:    %zu by %s%s, %zu by the priors\n", p.scan.cells_updated,
              engine.depth_sensor.name().c_str(),
              p.integrations > 1
                  ? (" (last of " + std::to_string(p.integrations) + " integrations)").c_str()
                  : "",
              p.prior_cells);
  std::printf("table:            found at %.3f m (%zu pixels), %zu objects",
              -p.seg.table.offset_m / p.seg.table.normal.z(), p.seg.table_pixels.size(),
              p.seg.object_pixels.size());
  std::printf("\ncells p > 0.5:    %zu before the priors, %zu after\n", p.occupied_after_depth,
              p.occupied_after_priors);
  std::printf("time [ms]:        %s %.1f, integrate %.1f, segment %.1f",
              from_scene ? "capture" : "load", p.ms_capture, p.ms_integrate, p.ms_segment);
  double total = p.ms_integrate + p.ms_segment;
  for (const auto& [name, ms] : p.prior_ms) std::printf(", %s %.1f", name.c_str(), ms), total += ms;
  std::printf(" (perception %.1f)\n", total);
}

}  // namespace pretouch::cli
