// `pretouch perceive`: one frame through the configured depth model and shape priors.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <unistd.h>

#include "commands.hpp"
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

Vec3 parseOrigin(const std::string& text) {
  std::stringstream in(text);
  Vec3 v;
  char c1 = 0, c2 = 0;
  if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !v.allFinite())
    throw ConfigError({{SourceMark{}, "--sensor-origin",
                        "'" + text + "' is not X,Y,Z in metres (e.g. 0.3,0,1.35)"}});
  return v;
}

struct Options {
  PluginOptions plugins;
  std::string config, scene, cloud, sensor_origin, depth_out, map_out, cloud_out;
};

double msSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

int run(const Options& o) {
  const std::string config_path = o.config.empty() ? defaultConfigPath() : o.config;
  ConfigNode tree = loadYamlFile(config_path);
  if (!o.scene.empty()) {
    const std::string scene = fs::absolute(o.scene).lexically_normal().string();
    if (!fs::exists(scene)) throw Error(o.scene + ": no such scene file");
    mergeInto(tree, parseYaml("hardware:\n  params:\n    scene: \"" + scene + "\"\n", "--scene"));
  }
  auto registry =
      std::make_unique<PluginRegistry>(pluginDirsFor(tree, config_path, o.plugins.policy()));
  const Config config = buildConfig(tree, config_path, *registry);
  if (!config.depth_sensor.enabled())
    throw Error(config_path +
                ": names no depth_sensor; perceive needs one (e.g. depth_sensor: {name: kinect})");
  if (!o.scene.empty() && !config.hardware.enabled())
    throw Error(config_path +
                ": names no hardware; --scene needs a simulator (e.g. hardware: {name: sim})");
  Engine engine(config, *registry);

  using clock = std::chrono::steady_clock;
  auto t = clock::now();
  DepthFrame frame;
  if (!o.scene.empty()) {
    Hardware& hw = engine.hardware.get();
    HardwareContext ctx;
    ctx.depth = &engine.depth_sensor.get();
    ctx.pretouch = engine.pretouch_sensor ? &engine.pretouch_sensor.get() : nullptr;
    ctx.gripper = config.gripper;
    ctx.seed = config.seed;
    auto check = [&](HardwareStatus s, const char* what) {
      if (s != HardwareStatus::ok)
        throw PluginError(engine.hardware.name(),
                          std::string(what) + " returned " + toString(s) + ": " + hw.lastError());
    };
    engine.hardware.call([&](Hardware& h) {
      check(h.configure(ctx), "configure");
      check(h.activate(), "activate");
      check(h.beginTrial(config.seed), "beginTrial");
      frame = h.captureDepth();
      h.deactivate();
      return 0;
    });
  } else {
    frame = loadDepthFramePcd(o.cloud, parseOrigin(o.sensor_origin));
  }
  const double ms_capture = msSince(t);

  OccupancyMap map(config.map);
  t = clock::now();
  const ScanStats scan = engine.depth_sensor.call(
      [&](DepthSensor& d) { return d.integrate(frame, config.workspace, map); });
  const double ms_integrate = msSince(t);
  const std::size_t occupied_before = map.cellsAbove(0.5 + 1e-9);

  t = clock::now();
  TabletopParams tp;
  tp.workspace = config.workspace;
  const TabletopSegmentation seg = segmentTabletop(frame, tp);
  const double ms_segment = msSince(t);

  std::vector<std::pair<std::string, double>> prior_ms;
  std::size_t prior_cells = 0;
  for (const auto& prior : engine.priors) {
    t = clock::now();
    const PriorStats s = prior.call([&](ShapePrior& p) { return p.apply(frame, seg, map); });
    prior_ms.emplace_back(prior.name(), msSince(t));
    prior_cells += s.cells_written;
  }
  const std::size_t occupied_after = map.cellsAbove(0.5 + 1e-9);

  std::printf("points in:        %zu (%zu with a return, %zu used)\n", frame.points_camera.size(),
              frame.validCount(), scan.points_used);
  std::printf("cells updated:    %zu by %s, %zu by the priors\n", scan.cells_updated,
              engine.depth_sensor.name().c_str(), prior_cells);
  std::printf("table:            %s", seg.table_found ? "found" : "not found");
  if (seg.table_found)
    std::printf(" at %.3f m (%zu pixels), %zu objects", -seg.table.offset_m / seg.table.normal.z(),
                seg.table_pixels.size(), seg.object_pixels.size());
  std::printf("\ncells p > 0.5:    %zu before the priors, %zu after\n", occupied_before,
              occupied_after);
  std::printf("time [ms]:        %s %.1f, integrate %.1f, segment %.1f",
              o.scene.empty() ? "load" : "capture", ms_capture, ms_integrate, ms_segment);
  double total_perception = ms_integrate + ms_segment;
  for (const auto& [name, ms] : prior_ms)
    std::printf(", %s %.1f", name.c_str(), ms), total_perception += ms;
  std::printf(" (perception %.1f)\n", total_perception);

  if (!o.depth_out.empty())
    saveDepthFramePcd(frame, o.depth_out), std::printf("wrote %s\n", o.depth_out.c_str());
  if (!o.map_out.empty()) map.save(o.map_out), std::printf("wrote %s\n", o.map_out.c_str());
  if (!o.cloud_out.empty())
    savePcd(map.probabilisticCloud(), o.cloud_out), std::printf("wrote %s\n", o.cloud_out.c_str());
  return kExitOk;
}

}  // namespace

void addPerceiveCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "perceive",
      "One depth frame through the configured depth model, table segmentation and shape "
      "priors; prints a summary and writes the map");
  auto o = std::make_shared<Options>();
  o->plugins.add(*cmd);
  cmd->add_option("--config", o->config, "Config file (default: configs/default.yaml)");
  auto* scene =
      cmd->add_option("--scene", o->scene,
                      "Scene file for the simulated hardware (overrides hardware.params.scene)");
  auto* cloud =
      cmd->add_option("--cloud", o->cloud, "A recorded frame (PCD, world frame, organised or not)");
  auto* origin = cmd->add_option("--sensor-origin", o->sensor_origin,
                                 "Sensor position X,Y,Z in metres (with --cloud)");
  scene->excludes(cloud);
  cloud->needs(origin);
  origin->needs(cloud);
  cmd->add_option("--depth-out", o->depth_out,
                  "Write the frame as an organised PCD (NaN where no return)");
  cmd->add_option("--map-out", o->map_out, "Write the map (.bt or .ot)");
  cmd->add_option("--cloud-out", o->cloud_out,
                  "Write the cells with p > 0.5 as a PCD (intensity = p)");
  cmd->callback([o, &exit_code] {
    if (o->scene.empty() && o->cloud.empty())
      throw CLI::ValidationError("perceive",
                                 "give --scene SCENE or --cloud FRAME.pcd --sensor-origin X,Y,Z");
    try {
      exit_code = run(*o);
    } catch (const ConfigError& e) {
      printDiagnostics(e);
      exit_code = kExitBadConfig;
    } catch (const std::exception& e) {
      std::cerr << "pretouch perceive: " << e.what() << "\n";
      exit_code = kExitFailure;
    }
  });
}

}  // namespace pretouch::cli
