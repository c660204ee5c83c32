// The bound on how far behind what was seen an object reaches (priors::DepthBound).
#include <gtest/gtest.h>

#include <cmath>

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

namespace {

/// What a sensor up and behind along -x sees of a 60 x 80 mm box (lid at z = 0.87) centred at
/// (0.70, 0) and turned by `yaw`: the faces whose outward normal has a -x part, and the lid.
std::vector<Vec3> turnedBox(double yaw) {
  const Vec3 c(0.70, 0.0, 0.0), u(std::cos(yaw), std::sin(yaw), 0), v(-u.y(), u.x(), 0);
  const double hu = 0.03, hv = 0.04;
  struct Face {
    Vec3 normal, along;
    double half, other;
  };
  const Face faces[] = {{u, v, hu, hv}, {-u, v, hu, hv}, {v, u, hv, hu}, {-v, u, hv, hu}};
  std::vector<Vec3> pts;
  for (double s = -1; s <= 1 + 1e-9; s += 0.05)
    for (double t = -1; t <= 1 + 1e-9; t += 0.05) {
      pts.push_back(Vec3(c + s * hu * u + t * hv * v + Vec3(0, 0, 0.87)));  // the lid
      for (const Face& f : faces)
        if (f.normal.x() < -1e-6)
          pts.push_back(Vec3(c + f.half * f.normal + t * f.other * f.along + Vec3(0, 0, 0.80)));
    }
  return pts;
}

/// The front half of a cylinder of radius 34 mm at (0.70, 0), as a depth camera along +x sees it.
std::vector<Vec3> cylinderFront() {
  std::vector<Vec3> pts;
  for (double t = -1.5; t <= 1.5 + 1e-9; t += 0.02)
    for (double z = 0.78; z <= 0.88; z += 0.01)
      pts.emplace_back(0.70 - 0.034 * std::cos(t), 0.034 * std::sin(t), z);
  return pts;
}

}  // namespace

TEST(DepthBound, AMirroredFrontCutsTheCornersBehindATurnedBox) {
  const double yaw = 0.6;
  const std::vector<Vec3> pts = turnedBox(yaw);
  const DepthBound box(pts, kSensor, tableAt(0.75), 1.0, 0.005, true, DepthBound::Shape::box);
  const DepthBound mirror(pts, kSensor, tableAt(0.75), 1.0, 0.005, true, DepthBound::Shape::mirror);
  const Vec3 c(0.70, 0.0, 0.80), u(std::cos(yaw), std::sin(yaw), 0), v(-u.y(), u.x(), 0);
  // Inside the box, near its hidden back faces: in both.
  const Vec3 inside[] = {c + 0.027 * u + 0.037 * v, c + 0.027 * u - 0.037 * v,
                         c - 0.027 * u + 0.037 * v, c + 0.02 * u};
  for (const Vec3& q : inside) EXPECT_TRUE(mirror.contains(q) && box.contains(q)) << q.transpose();
  // Behind a hidden face, 15 mm out, inside the line-of-sight rectangle: only the rectangle.
  int cut = 0, outside = 0;
  for (double t = -0.9; t <= 0.9; t += 0.1) {
    const Vec3 beyond[] = {c + 0.045 * u + t * 0.04 * v, c + 0.055 * v + t * 0.03 * u};
    for (const Vec3& q : beyond) {
      if (q.x() < c.x()) continue;  // a seen face's side
      ++outside;
      if (box.contains(q) && !mirror.contains(q)) ++cut;
      EXPECT_FALSE(mirror.contains(q)) << q.transpose();
    }
  }
  EXPECT_GT(outside, 10);
  EXPECT_GT(cut, outside / 2) << "the rectangle holds most of these";
}

TEST(DepthBound, AMirroredCylinderFrontIsTheWholeCylinder) {
  const DepthBound mirror(cylinderFront(), kSensor, tableAt(0.75), 1.0, 0.005, true,
                          DepthBound::Shape::mirror);
  for (double t = 0; t < 2 * M_PI; t += 0.1) {
    const Vec3 rim(0.70 + 0.034 * std::cos(t), 0.034 * std::sin(t), 0.8);
    EXPECT_TRUE(mirror.contains(rim)) << "the rim at " << t << " rad";
  }
  EXPECT_FALSE(mirror.contains(Vec3(0.70 + 0.034 + 0.012, 0.0, 0.8))) << "past the back";
  EXPECT_FALSE(mirror.contains(Vec3(0.70 + 0.030, 0.030, 0.8))) << "the square's corner";
}

TEST(DepthBound, AFlatFaceSeenHeadOnIsAsDeepAsWideUnderBothShapes) {
  const DepthBound box(frontFace(), kSensor, tableAt(0.75), 1.0, 0.005, true,
                       DepthBound::Shape::box);
  const DepthBound mirror(frontFace(), kSensor, tableAt(0.75), 1.0, 0.005, true,
                          DepthBound::Shape::mirror);
  EXPECT_NEAR(mirror.depth_m(), box.depth_m(), 0.006);
  EXPECT_TRUE(mirror.contains(Vec3(0.755, 0.0, 0.80)));
  EXPECT_FALSE(mirror.contains(Vec3(0.775, 0.0, 0.80)));
}
