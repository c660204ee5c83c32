#include "scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>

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

/// The largest cos(t) for t in [a, b].
double maxCos(double a, double b) {
  const double two_pi = 2.0 * M_PI;
  if (b - a >= two_pi || std::ceil(a / two_pi) * two_pi <= b) return 1.0;
  return std::max(std::cos(a), std::cos(b));
}

}  // namespace

Footprint footprintOver(const TriMesh& mesh, const std::array<double, 2>& x_m,
                        const std::array<double, 2>& y_m, const std::array<double, 2>& yaw_rad) {
  // A vertex at radius r and angle phi in the object's x-y plane lies, at yaw t, at
  // r cos(t + phi) along world x and r sin(t + phi) = r cos(t + phi - pi/2) along world y: its
  // reach in each direction over the yaw range is a largest cosine over an interval.
  double reach[4] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL};  // +x, -x, +y, -y
  const double turn[4] = {0.0, M_PI, -M_PI / 2, M_PI / 2};
  for (const auto& tri : mesh.triangles)
    for (int i : tri) {
      const Vec3& v = mesh.vertices[static_cast<std::size_t>(i)];
      const double r = std::hypot(v.x(), v.y()), phi = std::atan2(v.y(), v.x());
      for (int d = 0; d < 4; ++d)
        reach[d] =
            std::max(reach[d], r * maxCos(yaw_rad[0] + phi + turn[d], yaw_rad[1] + phi + turn[d]));
    }
  Footprint f;
  f.min_xy_m = {x_m[0] - reach[1], y_m[0] - reach[3]};
  f.max_xy_m = {x_m[1] + reach[0], y_m[1] + reach[2]};
  return f;
}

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

std::vector<std::string> workspaceWarnings(const Scene& scene, const Box& workspace) {
  std::vector<std::string> out;
  if ((workspace.max_m.array() <= workspace.min_m.array()).any()) return out;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    const Box b = o.model.mesh.bounds();
    const Vec3 lo(o.footprint.min_xy_m.x(), o.footprint.min_xy_m.y(),
                  scene.table.height_m + b.min_m.z());
    const Vec3 hi(o.footprint.max_xy_m.x(), o.footprint.max_xy_m.y(),
                  scene.table.height_m + b.max_m.z());
    for (int a = 0; a < 3; ++a) {
      if (lo[a] >= workspace.min_m[a] && hi[a] <= workspace.max_m[a]) continue;
      std::ostringstream m;
      m.precision(3);
      m << scene.file << ": objects[" << i << "] ('" << o.model.name
        << "') can lie outside the config's workspace: it spans "
        << "xyz"[a] << " [" << lo[a] << ", " << hi[a] << "] m over its poses, the workspace ["
        << workspace.min_m[a] << ", " << workspace.max_m[a]
        << "]; the map crops the rest away (widen workspace or move the "
        << "object)";
      out.push_back(m.str());
      break;
    }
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
    const auto add = [](double v, const std::array<double, 2>& r) {
      return std::array<double, 2>{v + r[0], v + r[1]};
    };
    const Footprint f =
        footprintOver(so.model.mesh, add(so.nominal.x_m, so.x_range_m),
                      add(so.nominal.y_m, so.y_range_m), add(so.nominal.yaw_rad, so.yaw_range_rad));
    const TableSpec& tb = s.table;
    const std::string key = o.has("sample") ? "sample" : "pose";
    auto span = [](double lo, double hi) {
      std::ostringstream m;
      m.precision(3);
      m << "[" << lo << ", " << hi << "]";
      return m.str();
    };
    for (int a = 0; a < 2; ++a) {
      const char* axis = a == 0 ? "x" : "y";
      if (f.max_xy_m[a] - f.min_xy_m[a] > tb.max_xy_m[a] - tb.min_xy_m[a])
        o.fail(key, std::string("the object is larger than the table: its footprint spans ") +
                        axis + " " + span(f.min_xy_m[a], f.max_xy_m[a]) +
                        " m over its poses, the table " + span(tb.min_xy_m[a], tb.max_xy_m[a]));
      if (f.min_xy_m[a] < tb.min_xy_m[a] || f.max_xy_m[a] > tb.max_xy_m[a])
        o.fail(key, std::string("the object's poses reach off the table: its footprint spans ") +
                        axis + " " + span(f.min_xy_m[a], f.max_xy_m[a]) +
                        " m (every pose and yaw the sample ranges allow), beyond the table's " +
                        span(tb.min_xy_m[a], tb.max_xy_m[a]) +
                        "; move the pose or narrow the sample range");
    }
    so.footprint = f;
    s.objects.push_back(std::move(so));
  }
  return s;
}

}  // namespace pretouch::sim
