#include <gtest/gtest.h>

#include <cmath>

#include "box_world.hpp"
#include "pretouch/core/error.hpp"
#include "pretouch/seashell/seashell_sensor.hpp"

using namespace pretouch;
using seashell::SeashellSensor;

namespace {

ParamSet defaults() {
  return ParamSet::defaults(SeashellSensor::schema());
}

// A 10 x 10 x 10 cm box on a table at z = 0; its top face is at z = 0.1.
test::BoxWorld boxWorld(bool glass) {
  return test::BoxWorld(0.0, Box{Vec3(0.5, -0.05, 0.0), Vec3(0.6, 0.05, 0.1)}, glass);
}

// The sensor above the box's top face, looking down (sensor z = world -z), `gap_m` away.
Pose above(double gap_m) {
  return makePose(Vec3(0.55, 0.0, 0.1 + gap_m), M_PI, 0.0, 0.0);
}

PretouchMeasurement holdAt(const SeashellSensor& s, const GroundTruth& world, const Pose& pose,
                           std::uint64_t seed, int readings) {
  auto source = s.makeSource(seed);
  auto decoder = s.makeDecoder();
  PretouchMeasurement last;
  for (int i = 0; i < readings; ++i) {
    const auto m = decoder->push(source->read(world, pose, 0.5 + i * s.readingPeriod_s()));
    if (m.status == PretouchMeasurement::Status::ok) last = m;
    EXPECT_TRUE(m.status == PretouchMeasurement::Status::ok ||
                m.status == PretouchMeasurement::Status::warming_up)
        << m.detail;
  }
  return last;
}

}  // namespace

TEST(SeashellSensor, DeclaresItsRatesAndRange) {
  const SeashellSensor s(defaults());
  EXPECT_NEAR(s.readingPeriod_s(), 254 * 28e-6, 1e-12);
  EXPECT_DOUBLE_EQ(s.sensingRange_m(), 0.004);
  EXPECT_DOUBLE_EQ(s.decoderConfig().threshold_hz, 9300.0);
  // The resonator is tuned for the decoder's own smoothing width (61 bins of fs / 1024).
  EXPECT_NEAR(s.synthesizerConfig().smoothing_half_width_hz, 30.5 * 1e6 / 28 / 1024, 1e-9);
}

TEST(SeashellSensor, RefusesParametersThatContradictEachOther) {
  ParamSet p = defaults();
  p.set("threshold_hz", 9500.0);  // about 4.6 mm, beyond the 4 mm range
  EXPECT_THROW(SeashellSensor{p}, Error);
  p = defaults();
  p.set("peak_min_hz", 12500.0);
  EXPECT_THROW(SeashellSensor{p}, Error);
  p = defaults();
  p.set("smoothing_bins", std::int64_t{60});
  EXPECT_THROW(SeashellSensor{p}, Error);
  p = defaults();
  p.set("ambient_low_hz", 14000.0);
  EXPECT_THROW(SeashellSensor{p}, Error);
  p = defaults();
  p.set("range_m", 0.012);
  p.set("threshold_hz", 10950.0);  // above the open-pipe frequency: would always detect
  EXPECT_THROW(SeashellSensor{p}, Error);
}

TEST(SeashellSensor, SeesGlassAndOpaqueSurfacesAlike) {
  const SeashellSensor s(defaults());
  for (bool glass : {false, true}) {
    const auto world = boxWorld(glass);
    for (double gap_mm : {1.0, 2.0, 3.0, 3.5, 4.5, 5.0}) {
      const auto m = holdAt(s, world, above(gap_mm * 1e-3), 17, 60);
      ASSERT_EQ(m.status, PretouchMeasurement::Status::ok);
      EXPECT_NEAR(m.distance_m, gap_mm * 1e-3, 0.5e-3) << (glass ? "glass " : "opaque ") << gap_mm;
      EXPECT_EQ(m.detected, gap_mm <= 4.0) << gap_mm;  // the threshold: 9300 Hz, 4 mm
    }
    EXPECT_FALSE(holdAt(s, world, above(0.009), 18, 60).detected);
  }
}

TEST(SeashellSensor, AProbeApproachingAtConstantSpeedStopsBeforeContact) {
  const SeashellSensor s(defaults());
  const auto world = boxWorld(true);
  const double speed_m_per_s = 0.0047;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    auto source = s.makeSource(seed);
    auto decoder = s.makeDecoder();
    double gap_m = 0.012;
    bool detected = false;
    for (int i = 0; i < 2000 && gap_m > 0 && !detected; ++i) {
      detected = decoder->push(source->read(world, above(gap_m), i * s.readingPeriod_s())).detected;
      if (!detected) gap_m -= speed_m_per_s * s.readingPeriod_s();
    }
    ASSERT_TRUE(detected) << seed;
    // The Kalman filter lags the approach, so detection comes later than the 4 mm of the
    // threshold, never at contact.
    EXPECT_GT(gap_m, 0.0015) << seed;
    EXPECT_LT(gap_m, 0.0041) << seed;
  }
}

TEST(SeashellSensor, InverseModelWritesTheFootprintAtTheDetectedDistance) {
  const SeashellSensor s(defaults());
  // Opening at a cell corner in x and y, looking along +z: the 2 mm footprint covers 2 x 2 cells.
  const Pose pose = makePose(Vec3(0.010, 0.010, 0.0125));
  PretouchMeasurement m;
  m.status = PretouchMeasurement::Status::ok;
  m.world_T_sensor = pose;
  m.detected = true;
  m.distance_m = 0.002;
  OccupancyMap map;
  EXPECT_EQ(s.integrate(m, map), 4u);
  for (double x : {0.0075, 0.0125})
    for (double y : {0.0075, 0.0125}) {
      EXPECT_NEAR(map.probability(Vec3(x, y, 0.0145)), 0.95, 1e-3);
      EXPECT_DOUBLE_EQ(map.probability(Vec3(x, y, 0.0175)), 0.5);  // beyond the surface: untouched
    }
  EXPECT_DOUBLE_EQ(map.probability(Vec3(0.0175, 0.0125, 0.0145)), 0.5);  // outside the footprint
}

TEST(SeashellSensor, ADetectionSupportsTheHypothesisAroundIt) {
  const SeashellSensor s(defaults());
  // A hypothesised slab (p 0.6, as a prior leaves it) at z 0.010 - 0.020, and one hypothesised
  // cell in front of it; the sensor looks along +z from z = 0.0125 - 0.002 and detects at 2 mm.
  OccupancyMap map;
  std::vector<std::pair<CellKey, double>> prior;
  for (int i = -8; i <= 8; ++i)
    for (int j = -8; j <= 8; ++j)
      for (double z : {0.0125, 0.0175}) {
        CellKey k;
        ASSERT_TRUE(map.keyOf(Vec3(0.0125 + 0.005 * i, 0.0125 + 0.005 * j, z), &k));
        prior.emplace_back(k, 0.6);
      }
  CellKey front;
  ASSERT_TRUE(map.keyOf(Vec3(0.0225, 0.0125, 0.0075), &front));
  prior.emplace_back(front, 0.6);
  map.applyPrior(prior, PriorRule::set);
  PretouchMeasurement m;
  m.status = PretouchMeasurement::Status::ok;
  m.world_T_sensor = makePose(Vec3(0.0125, 0.0125, 0.0105));
  m.detected = true;
  m.distance_m = 0.002;
  s.integrate(m, map);
  const double at = map.probability(Vec3(0.0125, 0.0125, 0.0125));
  const double near = map.probability(Vec3(0.0175, 0.0125, 0.0125));  // 5 mm off
  const double far = map.probability(Vec3(0.0225, 0.0125, 0.0125));   // 10 mm off
  EXPECT_GT(at, 0.95);
  EXPECT_GT(near, 0.8);
  EXPECT_GT(near, far);
  EXPECT_GT(far, 0.6);
  EXPECT_NEAR(map.probability(Vec3(0.0325, 0.0125, 0.0125)), 0.6, 1e-6);  // beyond 15 mm
  EXPECT_NEAR(map.probability(Vec3(0.0225, 0.0125, 0.0075)), 0.6, 1e-6);  // in front of the surface
  EXPECT_DOUBLE_EQ(map.probability(Vec3(0.0175, 0.0125, 0.0225)), 0.5);   // free stays free
  ParamSet p = defaults();
  p.set("support_radius_m", 0.0);
  OccupancyMap plain;
  plain.applyPrior(prior, PriorRule::set);
  SeashellSensor(p).integrate(m, plain);
  EXPECT_NEAR(plain.probability(Vec3(0.0175, 0.0125, 0.0125)), 0.6, 1e-6);
}

TEST(SeashellSensor, InverseModelClearsTheRangeWithoutADetection) {
  const SeashellSensor s(defaults());
  PretouchMeasurement m;
  m.status = PretouchMeasurement::Status::ok;
  m.world_T_sensor = makePose(Vec3(0.010, 0.010, 0.0125));
  m.detected = false;
  m.distance_m = 0.011;
  OccupancyMap map;
  // 4 mm from z = 12.5 mm spans the cells of z 10-15 and 15-20 mm: 2 layers of 2 x 2.
  EXPECT_EQ(s.integrate(m, map), 8u);
  EXPECT_NEAR(map.probability(Vec3(0.0075, 0.0125, 0.0125)), 0.48, 1e-3);
  EXPECT_NEAR(map.probability(Vec3(0.0125, 0.0075, 0.0175)), 0.48, 1e-3);
  EXPECT_DOUBLE_EQ(map.probability(Vec3(0.0125, 0.0125, 0.0225)), 0.5);
  // The same reading twice moves the cells again (evidence accumulates in log-odds).
  s.integrate(m, map);
  EXPECT_NEAR(map.probability(Vec3(0.0075, 0.0125, 0.0125)), sigmoid(2 * logit(0.48)), 1e-3);
  // Readings that are not estimates write nothing.
  for (auto st : {PretouchMeasurement::Status::warming_up, PretouchMeasurement::Status::malformed,
                  PretouchMeasurement::Status::no_signal}) {
    m.status = st;
    m.detected = true;
    EXPECT_EQ(s.integrate(m, map), 0u);
  }
}

TEST(SeashellSensor, InverseModelFollowsTheSensorsOrientation) {
  const SeashellSensor s(defaults());
  PretouchMeasurement m;
  m.status = PretouchMeasurement::Status::ok;
  m.world_T_sensor =
      makePose(Vec3(0.0125, 0.0125, 0.0125), 0.0, M_PI / 2, 0.0);  // sensor z = world +x
  m.detected = true;
  m.distance_m = 0.003;
  OccupancyMap map;
  ParamSet p = defaults();
  p.set("aperture_radius_m", 0.0);
  const SeashellSensor narrow(p);
  EXPECT_EQ(narrow.integrate(m, map), 1u);
  EXPECT_NEAR(map.probability(Vec3(0.0155, 0.0125, 0.0125)), 0.95, 1e-3);
}
