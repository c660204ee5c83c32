// The bound on how far behind what was seen an object reaches (priors::DepthBound).
#include <gtest/gtest.h>

#include "pretouch/priors/depth_bound.hpp"

using namespace pretouch;
using priors::DepthBound;

namespace {

TablePlane tableAt(double z) {
  TablePlane t;
  t.normal = Vec3::UnitZ();
  t.offset_m = -z;
  return t;
}

/// The front face of an object 60 mm wide (world y) at x = 0.70, seen from a sensor up and
/// behind along -x.
std::vector<Vec3> frontFace() {
  std::vector<Vec3> pts;
  for (double y = -0.03; y <= 0.03 + 1e-9; y += 0.005)
    for (double z = 0.76; z <= 0.85; z += 0.01) pts.emplace_back(0.70, y, z);
  return pts;
}

const Vec3 kSensor(0.0, 0.0, 1.4);

}  // namespace

TEST(DepthBound, ReachesAsFarBehindTheNearestPointAsTheObjectIsWide) {
  const DepthBound b(frontFace(), kSensor, tableAt(0.75), 1.0, 0.005, true);
  ASSERT_TRUE(b.valid());
  EXPECT_NEAR(b.depth_m(), 0.06 + 0.01, 1e-9);  // the width plus the margin at both ends
  EXPECT_TRUE(b.contains(Vec3(0.70, 0.0, 0.80)));
  EXPECT_TRUE(b.contains(Vec3(0.76, 0.03, 0.80)));
  EXPECT_FALSE(b.contains(Vec3(0.77, 0.0, 0.80))) << "past 60 mm and the margin";
  EXPECT_FALSE(b.contains(Vec3(0.72, 0.04, 0.80))) << "beside the object";
  EXPECT_FALSE(b.contains(Vec3(0.69, 0.0, 0.80))) << "in front of what was seen";
  // Heights do not matter: the bound is a footprint on the table.
  EXPECT_TRUE(b.contains(Vec3(0.72, 0.0, 2.0)));
}

TEST(DepthBound, WhatWasSeenOfTheTopIsNeverCut) {
  std::vector<Vec3> pts = frontFace();
  pts.emplace_back(0.80, 0.0, 0.85);  // the back edge of a lid, 100 mm behind the front
  const DepthBound on_object(pts, kSensor, tableAt(0.75), 1.0, 0.005, true);
  EXPECT_TRUE(on_object.contains(Vec3(0.80, 0.0, 0.80)));
  // A shadow's far end is where the top's shadow falls, not the object's back: it is cut.
  const DepthBound shadow(pts, kSensor, tableAt(0.75), 1.0, 0.005, false);
  EXPECT_FALSE(shadow.contains(Vec3(0.80, 0.0, 0.80)));
}

TEST(DepthBound, NoBoundWithoutPointsARatioOrASideFacingTheSensor) {
  EXPECT_FALSE(DepthBound({}, kSensor, tableAt(0.75), 1.0, 0.005, true).valid());
  const DepthBound off(frontFace(), kSensor, tableAt(0.75), 0.0, 0.005, true);
  EXPECT_FALSE(off.valid());
  EXPECT_TRUE(off.contains(Vec3(5.0, 5.0, 0.8)));
  const DepthBound under({Vec3(0.0, 0.0, 0.8)}, kSensor, tableAt(0.75), 1.0, 0.005, true);
  EXPECT_FALSE(under.valid());
}
