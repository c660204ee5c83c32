#include "scene.hpp"

#include <filesystem>
#include <random>

#include "pretouch/core/error.hpp"
#include "yaml_reader.hpp"

namespace pretouch::sim {

namespace fs = std::filesystem;

Pose lookAt(const Vec3& position_m, const Vec3& target_m) {
  const Vec3 z = (target_m - position_m).normalized();
  Vec3 x = z.cross(Vec3::UnitZ());
  if (x.norm() < 1e-9) x = -Vec3::UnitY();  // looking straight down: image x = world -y
  x.normalize();
  Pose p = Pose::Identity();
  p.linear().col(0) = x;
  p.linear().col(1) = z.cross(x);
  p.linear().col(2) = z;
  p.translation() = position_m;
  return p;
}

namespace {

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::array<double, 2> range(const YamlMap& y, const std::string& key) {
  if (!y.has(key)) return {0.0, 0.0};
  const auto v = y.reals(key, 2);
  if (v[0] > v[1]) y.fail(key, "expected [low, high] with low <= high");
  return {v[0], v[1]};
}

}  // namespace

std::vector<TablePose> Scene::nominalPoses() const {
  std::vector<TablePose> out;
  for (const auto& o : objects) out.push_back(o.nominal);
  return out;
}

std::vector<TablePose> Scene::samplePoses(std::uint64_t trial_seed) const {
  std::mt19937_64 rng(splitmix(seed ^ splitmix(trial_seed)));
  auto draw = [&](const std::array<double, 2>& r) {
    return r[0] == r[1] ? r[0] : std::uniform_real_distribution<double>(r[0], r[1])(rng);
  };
  std::vector<TablePose> out;
  for (const auto& o : objects) {
    TablePose p = o.nominal;
    p.x_m += draw(o.x_range_m);
    p.y_m += draw(o.y_range_m);
    p.yaw_rad += draw(o.yaw_range_rad);
    out.push_back(p);
  }
  return out;
}

Scene loadScene(const std::string& yaml_path) {
  const ConfigNode root = loadYamlFile(yaml_path);
  YamlMap y(root, "");
  y.onlyKeys({"name", "seed", "table", "camera", "objects"});
  Scene s;
  s.file = yaml_path;
  s.name = y.string("name", fs::path(yaml_path).stem().string());
  s.seed =
      static_cast<std::uint64_t>(y.integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));

  YamlMap t(y.node("table"), "table");
  t.onlyKeys({"height_m", "min_xy_m", "max_xy_m"});
  s.table.height_m = t.realIn("height_m", 0.75, 0.0, 3.0);
  const auto lo = t.reals("min_xy_m", 2), hi = t.reals("max_xy_m", 2);
  s.table.min_xy_m = {lo[0], lo[1]};
  s.table.max_xy_m = {hi[0], hi[1]};
  if (hi[0] <= lo[0] || hi[1] <= lo[1])
    t.fail("max_xy_m", "the table must extend: max_xy_m must exceed min_xy_m");

  YamlMap c(y.node("camera"), "camera");
  c.onlyKeys({"position_m", "look_at_m"});
  const Vec3 eye = c.vec3("position_m"), target = c.vec3("look_at_m");
  if ((target - eye).norm() < 1e-6)
    c.fail("look_at_m", "the camera must look at a point away from itself");
  s.world_T_camera = lookAt(eye, target);

  const ConfigNode& objects = y.node("objects");
  if (!objects.isSequence() || objects.items.empty())
    failAt(objects, "objects", "expected a list of at least one object");
  for (std::size_t i = 0; i < objects.items.size(); ++i) {
    const std::string path = "objects[" + std::to_string(i) + "]";
    YamlMap o(objects.items[i], path);
    o.onlyKeys({"model", "pose", "sample"});
    SceneObject so;
    const std::string model = o.path("model");
    try {
      so.model = loadObjectModel(model);
    } catch (const Error& e) {
      failAt(o.node("model"), o.keyPath("model"),
             std::string("in object file '") + model + "': " + e.what());
    }
    if (o.has("pose")) {
      YamlMap p(o.node("pose"), o.keyPath("pose"));
      p.onlyKeys({"x_m", "y_m", "yaw_rad"});
      so.nominal = {p.real("x_m", 0.0), p.real("y_m", 0.0), p.real("yaw_rad", 0.0)};
    }
    if (o.has("sample")) {
      YamlMap r(o.node("sample"), o.keyPath("sample"));
      r.onlyKeys({"x_m", "y_m", "yaw_rad"});
      so.x_range_m = range(r, "x_m");
      so.y_range_m = range(r, "y_m");
      so.yaw_range_rad = range(r, "yaw_rad");
    }
    const double x_lo = so.nominal.x_m + so.x_range_m[0], x_hi = so.nominal.x_m + so.x_range_m[1];
    const double y_lo = so.nominal.y_m + so.y_range_m[0], y_hi = so.nominal.y_m + so.y_range_m[1];
    if (x_lo < s.table.min_xy_m.x() || x_hi > s.table.max_xy_m.x() || y_lo < s.table.min_xy_m.y() ||
        y_hi > s.table.max_xy_m.y())
      o.fail(o.has("sample") ? "sample" : "pose",
             "the object's poses reach off the table; keep nominal pose plus "
             "sample range inside table.min_xy_m .. table.max_xy_m");
    s.objects.push_back(std::move(so));
  }
  return s;
}

}  // namespace pretouch::sim
