#include <gtest/gtest.h>

#include <cmath>

#include "efield_sensor.hpp"
#include "pretouch/core/error.hpp"

using namespace pretouch;
using efield::EfieldSensor;

namespace {

// A horizontal surface of one material at z = 0 (the half space below it is the object).
class PlaneWorld final : public GroundTruth {
 public:
  explicit PlaneWorld(Material m) : m_(std::move(m)) {}
  RayHit castRay(const Vec3& o, const Vec3& d, double max_range_m) const override {
    RayHit h;
    if (std::abs(d.z()) < 1e-12) return h;
    const double t = -o.z() / d.z();
    if (t < 0 || t > max_range_m) return h;
    h.hit = true, h.distance_m = t, h.point_m = o + t * d, h.normal = Vec3::UnitZ(),
    h.material = m_, h.object_id = 0;
    return h;
  }
  RayHit nearestInCone(const Vec3& o, const Vec3& d, double, double r) const override {
    return castRay(o, d, r);
  }
  double distanceToObjects(const Vec3& p) const override { return std::abs(p.z()); }
  bool boxHitsObjects(const Pose&, const Box&) const override { return false; }

 private:
  Material m_;
};

Material material(const char* name, bool conductive, double eps, bool transparent = false) {
  Material m;
  m.name = name, m.conductive = conductive, m.relative_permittivity = eps,
  m.transparent = transparent;
  return m;
}

ParamSet defaults() {
  return ParamSet::defaults(EfieldSensor::schema());
}

// Fraction of `n` readings at `gap_m` above the plane (sensor looking down) that detect.
double detectionRate(const EfieldSensor& s, const Material& m, double gap_m, int n,
                     double* mean_distance = nullptr) {
  const PlaneWorld world(m);
  auto source = s.makeSource(7);
  auto decoder = s.makeDecoder();
  int hits = 0;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const auto r = decoder->push(
        source->read(world, makePose(Vec3(0, 0, gap_m), M_PI, 0, 0), i * s.readingPeriod_s()));
    EXPECT_EQ(r.status, PretouchMeasurement::Status::ok) << r.detail;
    hits += r.detected;
    sum += r.distance_m;
  }
  if (mean_distance) *mean_distance = sum / n;
  return static_cast<double>(hits) / n;
}

}  // namespace

TEST(Efield, WireFormatRoundTripsAndRejectsCorruption) {
  const efield::EfieldReading r{0xdeadbeef, 12345, efield::kFlagSaturated};
  const auto b = efield::encode(r);
  ASSERT_EQ(b.size(), efield::kReadingBytes);
  EXPECT_EQ(b[0], 0xef);  // little-endian
  efield::EfieldReading back;
  std::string why;
  ASSERT_TRUE(efield::decode(b.data(), b.size(), &back, &why)) << why;
  EXPECT_EQ(back.timestamp_us, r.timestamp_us);
  EXPECT_EQ(back.counts, r.counts);
  EXPECT_EQ(back.flags, r.flags);
  auto bad = b;
  bad[4] ^= 1;
  EXPECT_FALSE(efield::decode(bad.data(), bad.size(), &back, &why));
  EXPECT_NE(why.find("checksum"), std::string::npos);
  const std::vector<std::uint8_t> zeros(8, 0);
  EXPECT_FALSE(efield::decode(zeros.data(), zeros.size(), &back, &why));
}

TEST(Efield, CouplingFallsSteeplyAndDependsOnMaterial) {
  const EfieldSensor s(defaults());
  const auto metal = material("aluminium", true, 1.0), glass = material("glass", false, 6.0, true),
             plastic = material("plastic", false, 2.5), hand = material("human hand", false, 50.0);
  EXPECT_DOUBLE_EQ(s.coupling(metal, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(s.coupling(hand, 0.0), 1.0);
  EXPECT_NEAR(s.coupling(glass, 0.0), 0.15 * 5.0 / 8.0, 1e-12);
  EXPECT_LT(s.coupling(plastic, 0.0), s.coupling(glass, 0.0));
  // (d0 / (d + d0))^2 with d0 = 5 mm: a quarter at 5 mm, a ninth at 10 mm.
  EXPECT_NEAR(s.coupling(metal, 0.005), 0.25, 1e-12);
  EXPECT_NEAR(s.coupling(metal, 0.010), 1.0 / 9.0, 1e-12);
  EXPECT_NEAR(s.conductorDistance_m(0.25), 0.005, 1e-12);
  EXPECT_NEAR(s.sensingRange_m(), 0.005 * (std::sqrt(10.0) - 1.0), 1e-12);  // about 1.1 cm
}

TEST(Efield, DetectsConductorsWithinACentimetreButMissesGlass) {
  const EfieldSensor s(defaults());
  const auto metal = material("steel", true, 1.0), glass = material("glass", false, 6.0, true);
  double d_est = 0;
  EXPECT_EQ(detectionRate(s, metal, 0.005, 200, &d_est), 1.0);
  EXPECT_NEAR(d_est, 0.005, 0.0005);
  EXPECT_EQ(detectionRate(s, metal, 0.020, 200), 0.0);
  // The coffee press: glass gives less coupling at contact than a conductor at 1 cm.
  EXPECT_EQ(detectionRate(s, glass, 0.0005, 200), 0.0);
  EXPECT_EQ(detectionRate(s, material("hand", false, 50.0), 0.004, 200), 1.0);
}

TEST(Efield, MalformedReadingsAreRejectedClearly) {
  const EfieldSensor s(defaults());
  auto decoder = s.makeDecoder();
  RawReading r;
  r.bytes = efield::encode({1000, 60000, 0});
  ASSERT_TRUE(decoder->push(r).detected);
  const auto repeated = decoder->push(r);
  EXPECT_EQ(repeated.status, PretouchMeasurement::Status::malformed);
  EXPECT_FALSE(repeated.detected);
  EXPECT_NE(repeated.detail.find("repeated"), std::string::npos);
  r.bytes = efield::encode({900, 60000, 0});
  EXPECT_EQ(decoder->push(r).status, PretouchMeasurement::Status::malformed);
  r.bytes = efield::encode({2000, 65535, efield::kFlagSaturated});
  const auto sat = decoder->push(r);
  EXPECT_EQ(sat.status, PretouchMeasurement::Status::no_signal);
  EXPECT_FALSE(sat.detected);
  r.bytes.resize(5);
  EXPECT_EQ(decoder->push(r).status, PretouchMeasurement::Status::malformed);
}

TEST(Efield, InverseModelWritesHitsAtTheEstimateAndMissesInRange) {
  ParamSet p = defaults();
  p.set("aperture_radius_m", 0.0);
  const EfieldSensor s(p);
  PretouchMeasurement m;
  m.status = PretouchMeasurement::Status::ok;
  m.world_T_sensor = makePose(Vec3(0.0125, 0.0125, 0.0125));
  m.detected = false;
  OccupancyMap map;
  // An 11 mm range from z = 12.5 mm covers the cells of z 10-15, 15-20 and 20-25 mm.
  EXPECT_EQ(s.integrate(m, map), 3u);
  EXPECT_NEAR(map.probability(Vec3(0.0125, 0.0125, 0.0225)), 0.45, 1e-3);
  EXPECT_DOUBLE_EQ(map.probability(Vec3(0.0125, 0.0125, 0.0275)), 0.5);
  m.detected = true;
  m.distance_m = 0.006;
  OccupancyMap map2;
  EXPECT_EQ(s.integrate(m, map2), 1u);
  EXPECT_NEAR(map2.probability(Vec3(0.0125, 0.0125, 0.0185)), 0.9, 1e-3);
}

TEST(Efield, RefusesANoiseLevelThatWouldDetectByItself) {
  ParamSet p = defaults();
  p.set("noise_counts", 2000.0);
  EXPECT_THROW(EfieldSensor{p}, Error);
  p = defaults();
  p.set("threshold", 0.001);
  p.set("falloff_distance_m", 0.02);  // a conductor would be sensed 60 cm away
  EXPECT_THROW(EfieldSensor{p}, Error);
}
