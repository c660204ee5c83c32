// The cloud-to-frame conversion the pr2 plugin and `perceive --bag` use, without ROS running.
#include <gtest/gtest.h>

#include <cmath>

#include "pretouch/core/error.hpp"
#include "pretouch/perception/recorded_frame.hpp"

using namespace pretouch;

namespace {

/// A 64 x 48 pinhole frame of a plane 1.2 m away, every 7th pixel without a return.
std::vector<Vec3f> planeFrame(double fx, double fy, double cx, double cy) {
  std::vector<Vec3f> pts;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      const double z = 1.2 + 0.001 * u;
      if ((u + v) % 7 == 0)
        pts.push_back(Vec3f::Constant(std::nanf("")));
      else
        pts.emplace_back(float((u - cx) / fx * z), float((v - cy) / fy * z), float(z));
    }
  return pts;
}

}  // namespace

TEST(Pr2Frame, FitsTheIntrinsicsAndKeepsTheMissingReturns) {
  Pose pose = Pose::Identity();
  pose.translation() = Vec3(0.08, 0, 1.4);
  const DepthFrame f =
      depthFrameFromOrganised(planeFrame(52.5, 53.0, 31.5, 23.5), 64, 48, pose, 12.5);
  EXPECT_NEAR(f.intrinsics.fx_px, 52.5, 1e-3);
  EXPECT_NEAR(f.intrinsics.fy_px, 53.0, 1e-3);
  EXPECT_NEAR(f.intrinsics.cx_px, 31.5, 1e-3);
  EXPECT_NEAR(f.intrinsics.cy_px, 23.5, 1e-3);
  EXPECT_EQ(f.intrinsics.width_px, 64);
  EXPECT_EQ(f.intrinsics.height_px, 48);
  EXPECT_TRUE(f.organised());
  EXPECT_EQ(f.validCount(), std::size_t(64 * 48 - (64 * 48 + 6) / 7));
  EXPECT_FALSE(f.points_camera[0].allFinite());
  EXPECT_TRUE(f.world_T_camera.isApprox(pose));
  EXPECT_DOUBLE_EQ(f.stamp_s, 12.5);
}

TEST(Pr2Frame, RefusesUnorganisedOrEmptyClouds) {
  auto pts = planeFrame(52.5, 52.5, 31.5, 23.5);
  EXPECT_THROW(depthFrameFromOrganised(pts, 64 * 48, 1, Pose::Identity(), 0), Error);
  EXPECT_THROW(depthFrameFromOrganised(pts, 60, 48, Pose::Identity(), 0), Error);
  std::vector<Vec3f> none(64 * 48, Vec3f::Constant(std::nanf("")));
  EXPECT_THROW(depthFrameFromOrganised(none, 64, 48, Pose::Identity(), 0), Error);
}
