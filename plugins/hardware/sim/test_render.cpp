// The shipped scenes as the head Kinect sees them: the sim's captureDepth with the kinect depth
// model, as a trial runs it, with every pixel classified by the sim's own ground truth (the
// first surface along the pixel's ray, its material, and what lies behind transparent parts).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "built_plugins.hpp"
#include "sim_hardware.hpp"
#include "test_util.hpp"

using namespace pretouch;
using namespace pretouch::sim;
using pretouch::sim::test::sourceConfig;

namespace {

/// The kinect plugin as the build ships it, with a record of what the sim asked it to render: the
/// seed lets the test render a reference world with exactly the same per-pixel noise.
class RecordingDepth final : public DepthSensor {
 public:
  explicit RecordingDepth(const ParamSet& params)
      : kinect_(pretouch::test::makeBuiltPlugin<DepthSensor>(PluginKind::depth_sensor, "kinect",
                                                             params)) {}
  DepthFrame render(const GroundTruth& world, const Pose& world_T_camera,
                    std::uint64_t seed) const override {
    last_seed = seed;
    return kinect_->render(world, world_T_camera, seed);
  }
  ScanStats integrate(const DepthFrame& f, const Box& ws, OccupancyMap& map) const override {
    return kinect_->integrate(f, ws, map);
  }
  mutable std::uint64_t last_seed = 0;

 private:
  PluginInstance<DepthSensor> kinect_;
};

/// The scene's table top alone (the objects taken away), to tell the jug's shadow from the
/// table's own missing returns (its far edge, grazing rays).
class TableOnly final : public GroundTruth {
 public:
  explicit TableOnly(const TableSpec& t) : t_(t) {}
  RayHit castRay(const Vec3& o, const Vec3& d_in, double max_range_m) const override {
    RayHit h;
    const Vec3 d = d_in.normalized();
    if (!(d.z() < 0.0) || o.z() <= t_.height_m) return h;
    const double s = (t_.height_m - o.z()) / d.z();
    const Vec3 p = o + s * d;
    if (s > max_range_m || p.x() < t_.min_xy_m.x() || p.x() > t_.max_xy_m.x() ||
        p.y() < t_.min_xy_m.y() || p.y() > t_.max_xy_m.y())
      return h;
    h.hit = true;
    h.distance_m = s;
    h.point_m = p;
    h.normal = Vec3::UnitZ();
    h.material = t_.material;
    return h;
  }
  RayHit nearestInCone(const Vec3& o, const Vec3& d, double, double r) const override {
    return castRay(o, d, r);
  }
  double distanceToObjects(const Vec3&) const override {
    return std::numeric_limits<double>::infinity();
  }
  bool boxHitsObjects(const Pose&, const Box&) const override { return false; }

 private:
  TableSpec t_;
};

/// What the ground truth says about one pixel's ray.
struct PixelTruth {
  RayHit first;          ///< First surface, whatever its material.
  RayHit behind_glass;   ///< First opaque surface (or the table) past transparent parts.
  bool through = false;  ///< The first surface is transparent.
};

struct Classified {
  std::vector<PixelTruth> pixels;
  int width = 0, height = 0;
};

Classified classify(const SimWorld& w, const DepthFrame& f) {
  Classified c;
  c.width = f.intrinsics.width_px;
  c.height = f.intrinsics.height_px;
  c.pixels.resize(static_cast<std::size_t>(c.width * c.height));
  const Vec3 o = f.world_T_camera.translation();
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const Vec3 ray_cam((u - f.intrinsics.cx_px) / f.intrinsics.fx_px,
                         (v - f.intrinsics.cy_px) / f.intrinsics.fy_px, 1.0);
      const Vec3 d = (f.world_T_camera.linear() * ray_cam).normalized();
      PixelTruth& p = c.pixels[static_cast<std::size_t>(v * c.width + u)];
      p.first = w.castRay(o, d, 10.0);
      p.behind_glass = p.first;
      p.through = p.first.hit && p.first.material.transparent;
      // Continue through every transparent crossing to what the glass hides.
      for (int k = 0; k < 16 && p.behind_glass.hit && p.behind_glass.material.transparent; ++k) {
        const RayHit glass = p.behind_glass;
        const Vec3 from = glass.point_m + 1e-6 * d;
        const double used = (from - o).norm();
        p.behind_glass = w.castRay(from, d, 10.0 - used);
        // Glass standing on the table: its base lies in the table top, so the walk steps out of
        // the base already below the top. What the base hides is the table there.
        if (!p.behind_glass.hit && std::abs(glass.point_m.z() - w.table().height_m) < 1e-9) {
          p.behind_glass = glass;
          p.behind_glass.object_id = -1;
          p.behind_glass.material = w.table().material;
        }
      }
    }
  return c;
}

bool returned(const DepthFrame& f, std::size_t i) {
  return f.points_camera[i].allFinite();
}

/// Over the kinect plugin's defaults: without noise, every pixel exact.
ParamSet kinectParams(bool noise) {
  ParamSet p;
  if (!noise) {
    p.set("noise", false);
    p.set("quantise_disparity", false);
    p.set("specular_return_probability", 0.0);
  }
  return p;
}

/// A sim on `scene` for one trial, with the kinect model and the default gripper.
struct Rig {
  RecordingDepth depth;
  std::unique_ptr<SimHardware> hw;
  Rig(const std::string& scene, std::uint64_t trial, bool noise) : depth(kinectParams(noise)) {
    ParamSet p = ParamSet::defaults(SimHardware::schema());
    p.set("scene", scene);
    hw = std::make_unique<SimHardware>(p);
    HardwareContext ctx;
    ctx.depth = &depth;
    ctx.seed = 21;
    EXPECT_EQ(hw->configure(ctx), HardwareStatus::ok) << hw->lastError();
    EXPECT_EQ(hw->activate(), HardwareStatus::ok) << hw->lastError();
    EXPECT_EQ(hw->beginTrial(trial), HardwareStatus::ok) << hw->lastError();
  }
};

/// True if a pixel within `r` px of (u, v) has its first hit on an object.
bool nearObject(const Classified& c, int u, int v, int r) {
  for (int dv = -r; dv <= r; ++dv)
    for (int du = -r; du <= r; ++du) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || vv < 0 || uu >= c.width || vv >= c.height) continue;
      const RayHit& h = c.pixels[static_cast<std::size_t>(vv * c.width + uu)].first;
      if (h.hit && h.object_id >= 0) return true;
    }
  return false;
}

}  // namespace

// Without noise the rendered frame is the ground truth pixel for pixel: the sim hands the kinect
// model the scene's camera in the optical convention the model expects.
TEST(SceneRender, ExactFrameMatchesTheGroundTruthPixelForPixel) {
  for (const char* scene : {"scenes/box.yaml", "scenes/coffee_press.yaml"}) {
    Rig rig(sourceConfig(scene), 3, false);
    const DepthFrame f = rig.hw->captureDepth();
    ASSERT_TRUE(f.organised());
    const Classified c = classify(rig.hw->world(), f);
    std::size_t opaque_object = 0, glass = 0;
    for (std::size_t i = 0; i < c.pixels.size(); ++i) {
      const PixelTruth& p = c.pixels[i];
      if (!p.first.hit || p.through) {
        ASSERT_FALSE(returned(f, i)) << scene << " pixel " << i;
        glass += p.through;
        continue;
      }
      const Vec3 cam = f.world_T_camera.inverse() * p.first.point_m;
      const double incidence = std::acos(std::min(
          1.0, std::abs(p.first.normal.dot((p.first.point_m - f.origin_world()).normalized()))));
      if (incidence > 84.9 * M_PI / 180.0) continue;  // at the grazing cut-off either is right
      ASSERT_TRUE(returned(f, i)) << scene << " pixel " << i;
      EXPECT_NEAR(f.points_camera[i].z(), cam.z(), 1e-5) << scene << " pixel " << i;
      opaque_object += p.first.object_id >= 0;
    }
    if (std::string(scene) == "scenes/box.yaml") {
      EXPECT_GT(opaque_object, 2000u);
      EXPECT_EQ(glass, 0u);
    } else {
      EXPECT_GT(glass, 2000u);
    }
  }
}

// The coffee press through the default (noisy) kinect model: the glass jug gives almost no
// returns, and the table behind it is in shadow, while the same pixels return when the press is
// taken away.
TEST(SceneRender, CoffeePressJugReturnsNothingAndShadowsTheTable) {
  for (std::uint64_t trial : {1u, 2u}) {
    Rig rig(sourceConfig("scenes/coffee_press.yaml"), trial, true);
    const DepthFrame f = rig.hw->captureDepth();
    const Classified c = classify(rig.hw->world(), f);
    const DepthFrame empty =
        rig.depth.render(TableOnly(rig.hw->world().table()), f.world_T_camera, rig.depth.last_seed);

    std::size_t glass = 0, glass_returns = 0;
    std::size_t shadow = 0, shadow_returns = 0, shadow_seen_without_press = 0;
    double y_min = 1e9, y_max = -1e9, x_min = 1e9, x_max = -1e9;
    for (std::size_t i = 0; i < c.pixels.size(); ++i) {
      const PixelTruth& p = c.pixels[i];
      if (!(p.through && p.first.object_id == 0)) continue;
      ++glass;
      glass_returns += returned(f, i);
      if (p.behind_glass.hit && p.behind_glass.object_id == -1) {
        ++shadow;
        shadow_returns += returned(f, i);
        shadow_seen_without_press += returned(empty, i);
        const Vec3& q = p.behind_glass.point_m;
        x_min = std::min(x_min, q.x()), x_max = std::max(x_max, q.x());
        y_min = std::min(y_min, q.y()), y_max = std::max(y_max, q.y());
      }
    }
    std::printf(
        "trial %d: %zu glass pixels, %zu returned; %zu shadow pixels on the table, %zu returned "
        "(%zu without the press); shadow %.0f x %.0f mm\n",
        static_cast<int>(trial), glass, glass_returns, shadow, shadow_returns,
        shadow_seen_without_press, 1000 * (x_max - x_min), 1000 * (y_max - y_min));
    ASSERT_GT(glass, 2000u) << "the jug is a good part of the view";
    EXPECT_LE(glass_returns, glass / 10) << "at least 90 % of the glass returns nothing";
    ASSERT_GT(shadow, 1000u) << "a shadow region on the table";
    EXPECT_LE(shadow_returns, shadow / 10);
    // Without the press the table is seen there: the missing returns are the jug's shadow.
    EXPECT_GE(shadow_seen_without_press, shadow * 9 / 10);
    // The shadow is about as wide as the jug (76 mm) and longer along the line of sight.
    EXPECT_GT(y_max - y_min, 0.05);
    EXPECT_GT(x_max - x_min, 0.05);
  }
}

// The clear tumbler through the default (noisy) kinect model: all glass, so nothing of it
// returns but the odd specular glint, and the table behind it is in shadow, as wide as the
// tumbler (70 mm) and stretched along the line of sight.
TEST(SceneRender, ClearTumblerIsNotSeenOnlyItsShadow) {
  for (std::uint64_t trial : {1u, 2u}) {
    Rig rig(sourceConfig("scenes/clear_tumbler.yaml"), trial, true);
    const DepthFrame f = rig.hw->captureDepth();
    const Classified c = classify(rig.hw->world(), f);
    const DepthFrame empty =
        rig.depth.render(TableOnly(rig.hw->world().table()), f.world_T_camera, rig.depth.last_seed);
    std::size_t glass = 0, returns = 0, shadow = 0, shadow_seen_without = 0, unresolved = 0;
    double y_min = 1e9, y_max = -1e9, x_min = 1e9, x_max = -1e9;
    for (std::size_t i = 0; i < c.pixels.size(); ++i) {
      const PixelTruth& p = c.pixels[i];
      if (!(p.first.hit && p.first.object_id == 0)) continue;
      ASSERT_TRUE(p.through) << "pixel " << i << " sees an opaque part of the tumbler";
      ++glass;
      returns += returned(f, i);
      // Behind the glass is the table (a few rays that graze the 2 mm rim may lose their way
      // through the crossings).
      if (!(p.behind_glass.hit && p.behind_glass.object_id == -1)) {
        ++unresolved;
        continue;
      }
      ++shadow;
      shadow_seen_without += returned(empty, i);
      const Vec3& q = p.behind_glass.point_m;
      x_min = std::min(x_min, q.x()), x_max = std::max(x_max, q.x());
      y_min = std::min(y_min, q.y()), y_max = std::max(y_max, q.y());
    }
    std::printf(
        "trial %d: %zu tumbler pixels, %zu returned; %zu shadow pixels on the table (%zu "
        "unresolved), %.0f x %.0f mm\n",
        static_cast<int>(trial), glass, returns, shadow, unresolved, 1000 * (x_max - x_min),
        1000 * (y_max - y_min));
    ASSERT_GT(glass, 1500u) << "the tumbler is a good part of the view";
    EXPECT_LT(unresolved, glass / 100);
    EXPECT_LE(returns, glass / 10) << "at least 90 % of the glass returns nothing";
    EXPECT_GE(shadow_seen_without, shadow * 9 / 10) << "the missing returns are its shadow";
    EXPECT_GT(y_max - y_min, 0.06);
    EXPECT_LT(y_max - y_min, 0.09);
    EXPECT_GT(x_max - x_min, y_max - y_min);
  }
  // Without noise not one pixel of it returns.
  Rig exact(sourceConfig("scenes/clear_tumbler.yaml"), 3, false);
  const DepthFrame f = exact.hw->captureDepth();
  const Classified c = classify(exact.hw->world(), f);
  std::size_t glass = 0;
  for (std::size_t i = 0; i < c.pixels.size(); ++i)
    if (c.pixels[i].first.hit && c.pixels[i].first.object_id == 0) {
      ++glass;
      EXPECT_FALSE(returned(f, i)) << "pixel " << i;
    }
  EXPECT_GT(glass, 1500u);
}

// Opaque objects through the default kinect model: the object itself returns, and the only
// table pixels without a return are ones the table alone would not return either, or ones at the
// object's silhouette where the lateral noise bends the ray onto the object.
TEST(SceneRender, OpaqueObjectsCastOnlyTheirGeometricShadow) {
  for (const char* scene : {"scenes/box.yaml", "scenes/mug.yaml"}) {
    Rig rig(sourceConfig(scene), 5, true);
    const DepthFrame f = rig.hw->captureDepth();
    const Classified c = classify(rig.hw->world(), f);
    const DepthFrame empty =
        rig.depth.render(TableOnly(rig.hw->world().table()), f.world_T_camera, rig.depth.last_seed);
    std::size_t object = 0, object_missing = 0, table = 0, table_missing = 0, extra_missing = 0;
    for (int v = 0; v < c.height; ++v)
      for (int u = 0; u < c.width; ++u) {
        const std::size_t i = static_cast<std::size_t>(v * c.width + u);
        const PixelTruth& p = c.pixels[i];
        if (!p.first.hit) continue;
        ASSERT_FALSE(p.through) << scene << " has no transparent part";
        if (p.first.object_id >= 0) {
          ++object;
          object_missing += !returned(f, i);
          continue;
        }
        ++table;
        if (returned(f, i) || !returned(empty, i)) continue;
        ++table_missing;
        // A table pixel the object does not occlude, yet no return with the object there:
        // allowed only right at the silhouette.
        if (!nearObject(c, u, v, 3)) ++extra_missing;
      }
    std::printf(
        "%s: %zu object pixels, %zu without return; %zu table pixels, %zu lost to the "
        "object (%zu away from its silhouette)\n",
        scene, object, object_missing, table, table_missing, extra_missing);
    ASSERT_GT(object, 2000u);
    EXPECT_LT(object_missing, object / 50) << scene << ": under 2 % missing on the object";
    EXPECT_EQ(extra_missing, 0u) << scene;
    EXPECT_LT(table_missing, table / 500) << scene;
  }
}
