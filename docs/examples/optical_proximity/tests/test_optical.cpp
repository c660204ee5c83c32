// Checks of the optical proximity model: wire format, intensity, detection by material, the
// decoder's refusals and the inverse model. Plain checks, so the example needs no test framework.
#include <cmath>
#include <cstdio>
#include <string>

#include "optical_sensor.hpp"
#include "pretouch/core/error.hpp"

using namespace pretouch;
using optical_proximity::OpticalSensor;

namespace {

int failures = 0;
#define CHECK(cond)                                                        \
  do {                                                                     \
    if (!(cond)) {                                                         \
      std::printf("%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                          \
    }                                                                      \
  } while (0)
#define CHECK_NEAR(a, b, tol) CHECK(std::abs((a) - (b)) <= (tol))

// A plane of one material through the origin with normal `n`; the sensor looks at it.
class PlaneWorld final : public GroundTruth {
 public:
  PlaneWorld(Material m, Vec3 n = Vec3::UnitZ()) : m_(std::move(m)), n_(n.normalized()) {}
  RayHit castRay(const Vec3& o, const Vec3& d, double max_range_m) const override {
    RayHit h;
    const double den = n_.dot(d);
    if (std::abs(den) < 1e-12) return h;
    const double t = -n_.dot(o) / den;
    if (t < 0 || t > max_range_m) return h;
    h.hit = true, h.distance_m = t, h.point_m = o + t * d;
    h.normal = den < 0 ? n_ : -n_;  // facing the ray's origin
    h.material = m_, h.object_id = 0;
    return h;
  }
  RayHit nearestInCone(const Vec3& o, const Vec3& d, double, double r) const override {
    return castRay(o, d, r);
  }
  double distanceToObjects(const Vec3& p) const override { return std::abs(n_.dot(p)); }
  bool boxHitsObjects(const Pose&, const Box&) const override { return false; }

 private:
  Material m_;
  Vec3 n_;
};

Material material(const char* name, bool transparent, bool conductive) {
  Material m;
  m.name = name, m.transparent = transparent, m.conductive = conductive;
  return m;
}
const Material kPlastic = material("plastic", false, false);
const Material kSteel = material("steel", false, true);
const Material kGlass = material("glass", true, false);

ParamSet defaults() {
  return ParamSet::defaults(OpticalSensor::schema());
}

// Fraction of `n` estimates at `gap_m` above the plane z = 0 (sensor looking down) that detect.
double detectionRate(const OpticalSensor& s, const Material& m, double gap_m, int n,
                     double* mean_distance = nullptr) {
  const PlaneWorld world(m);
  auto source = s.makeSource(7);
  auto decoder = s.makeDecoder();
  int hits = 0, estimates = 0;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const auto r = decoder->push(
        source->read(world, makePose(Vec3(0, 0, gap_m), M_PI, 0, 0), i * s.readingPeriod_s()));
    if (r.status != PretouchMeasurement::Status::ok) {
      CHECK(r.status == PretouchMeasurement::Status::warming_up);
      continue;
    }
    ++estimates, hits += r.detected, sum += r.distance_m;
  }
  CHECK(estimates > 0);
  if (mean_distance) *mean_distance = sum / estimates;
  return static_cast<double>(hits) / estimates;
}

void wireFormat() {
  const optical_proximity::OpticalReading r{0xdeadbeef, 12345};
  const auto b = optical_proximity::encode(r);
  CHECK(b.size() == optical_proximity::kReadingBytes);
  CHECK(b[0] == optical_proximity::kMagic && b[1] == 0xef);  // little-endian after the magic
  optical_proximity::OpticalReading back;
  std::string why;
  CHECK(optical_proximity::decode(b.data(), b.size(), &back, &why));
  CHECK(back.timestamp_us == r.timestamp_us && back.counts == r.counts);
  auto bad = b;
  bad[5] ^= 1;
  CHECK(!optical_proximity::decode(bad.data(), bad.size(), &back, &why));
  CHECK(why.find("checksum") != std::string::npos);
  bad = b;
  bad[0] = 0xA5;
  CHECK(!optical_proximity::decode(bad.data(), bad.size(), &back, &why));
  CHECK(why.find("foreign") != std::string::npos);
}

void intensityModel() {
  const OpticalSensor s(defaults());
  CHECK_NEAR(s.intensity(kPlastic, 0.0, 1.0), 0.5, 1e-12);
  CHECK_NEAR(s.intensity(kSteel, 0.0, 1.0), 0.6, 1e-12);
  CHECK_NEAR(s.intensity(kGlass, 0.0, 1.0), 0.04, 1e-12);
  // (d0 / (d + d0))^2 with d0 = 5 mm: a quarter at 5 mm; cos(60 deg) halves it.
  CHECK_NEAR(s.intensity(kPlastic, 0.005, 1.0), 0.125, 1e-12);
  CHECK_NEAR(s.intensity(kPlastic, 0.005, 0.5), 0.0625, 1e-12);
  CHECK_NEAR(s.estimatedDistance_m(0.125), 0.005, 1e-12);
  // Range for the assumed reflectance 0.5 at threshold 0.02: d0 (sqrt(25) - 1) = 2 cm.
  CHECK_NEAR(s.sensingRange_m(), 0.020, 1e-12);
}

void detectionByMaterial() {
  const OpticalSensor s(defaults());
  double d_est = 0;
  CHECK(detectionRate(s, kPlastic, 0.010, 200, &d_est) == 1.0);
  CHECK_NEAR(d_est, 0.010, 0.0005);
  CHECK(detectionRate(s, kSteel, 0.018, 200) == 1.0);
  CHECK(detectionRate(s, kPlastic, 0.030, 200) == 0.0);
  // Glass: nothing at 5 mm, seen only when nearly touching (within about 2 mm).
  CHECK(detectionRate(s, kGlass, 0.005, 200) == 0.0);
  CHECK(detectionRate(s, kGlass, 0.001, 200) == 1.0);
  // A surface tilted 80 degrees returns too little at 1.5 cm to be seen.
  const PlaneWorld tilted(kPlastic, Vec3(std::sin(1.396), 0, std::cos(1.396)));
  auto source = s.makeSource(1);
  auto decoder = s.makeDecoder();
  int detected = 0;
  for (int i = 0; i < 50; ++i)
    detected += decoder
                    ->push(source->read(tilted, makePose(Vec3(0, 0, 0.015), M_PI, 0, 0),
                                        i * s.readingPeriod_s()))
                    .detected;
  CHECK(detected == 0);
}

void decoderRefusals() {
  const OpticalSensor s(defaults());
  auto decoder = s.makeDecoder();
  RawReading r;
  for (std::size_t n : {0u, 3u, 100000u}) {  // as the framework's contract harness sends
    r.bytes.assign(n, 0x5a);
    const auto m = decoder->push(r);
    CHECK(m.status == PretouchMeasurement::Status::malformed && !m.detected && !m.detail.empty());
  }
  std::uint32_t t = 1000;
  PretouchMeasurement m;
  for (int i = 0; i < 4; ++i) {
    r.bytes = optical_proximity::encode({t += 10000, 30000});
    m = decoder->push(r);
    CHECK((m.status == PretouchMeasurement::Status::ok) == (i == 3));
  }
  CHECK(m.detected);
  m = decoder->push(r);
  CHECK(m.status == PretouchMeasurement::Status::malformed && !m.detected);
  CHECK(m.detail.find("repeated") != std::string::npos);
  r.bytes = optical_proximity::encode({t + 5, optical_proximity::kSaturatedCounts});
  m = decoder->push(r);
  CHECK(m.status == PretouchMeasurement::Status::no_signal && !m.detected);
  r.bytes = optical_proximity::encode({t + 10, 30000});
  CHECK(decoder->push(r).status == PretouchMeasurement::Status::warming_up);  // window reset
}

void inverseModel() {
  ParamSet p = defaults();
  p.set("aperture_radius_m", 0.0);
  const OpticalSensor s(p);
  PretouchMeasurement m;
  m.status = PretouchMeasurement::Status::ok;
  m.world_T_sensor = makePose(Vec3(0.0125, 0.0125, 0.0125));
  OccupancyMap map;
  // A 2 cm range from z = 12.5 mm covers the cells of z 10-15 ... 30-35 mm: five cells.
  CHECK(s.integrate(m, map) == 5u);
  CHECK_NEAR(map.probability(Vec3(0.0125, 0.0125, 0.0275)), 0.45, 1e-3);
  CHECK(map.probability(Vec3(0.0125, 0.0125, 0.0375)) == 0.5);
  m.detected = true;
  m.distance_m = 0.006;
  OccupancyMap map2;
  CHECK(s.integrate(m, map2) == 1u);
  CHECK_NEAR(map2.probability(Vec3(0.0125, 0.0125, 0.0185)), 0.9, 1e-3);
  m.status = PretouchMeasurement::Status::malformed;
  CHECK(s.integrate(m, map2) == 0u);
}

void refusesSettingsThatCannotWork() {
  auto throws = [](ParamSet p) {
    try {
      OpticalSensor s(p);
    } catch (const Error& e) {
      return std::string(e.what()).find("optical_proximity") != std::string::npos;
    }
    return false;
  };
  ParamSet p = defaults();
  p.set("noise_counts", 1000.0);  // noise alone would cross the threshold
  CHECK(throws(p));
  p = defaults();
  p.set("threshold", 0.001);  // a white wall 15 cm away would be a detection
  CHECK(throws(p));
  p = defaults();
  p.set("assumed_reflectance", 0.01);
  CHECK(throws(p));
  CHECK(!throws(defaults()));
}

}  // namespace

int main() {
  wireFormat();
  intensityModel();
  detectionByMaterial();
  decoderRefusals();
  inverseModel();
  refusesSettingsThatCannotWork();
  std::printf("%s\n", failures ? "FAILED" : "all checks passed");
  return failures ? 1 : 0;
}
