#include "efield_sensor.hpp"
#include "pretouch/map/aperture.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <random>
#include <string>
#include <utility>

#include "pretouch/core/error.hpp"
#include "pretouch/plugin/reading_order.hpp"

namespace pretouch::efield {

namespace {

constexpr double kLookahead_m = 0.05;
constexpr std::uint8_t kChecksumSeed = 0xA5;

std::uint8_t checksum(const std::uint8_t* b) {
  std::uint8_t x = kChecksumSeed;
  for (int i = 0; i < 7; ++i) x ^= b[i];
  return x;
}

bool namesAPerson(std::string name) {
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* w : {"person", "human", "hand", "skin"})
    if (name.find(w) != std::string::npos) return true;
  return false;
}

double couplingModel(const EfieldSensor::Settings& s, const Material& material, double d) {
  d = std::max(0.0, d);
  return materialCoupling(material, s.dielectric_coupling) *
         std::pow(s.falloff_m / (d + s.falloff_m), s.exponent);
}

double conductorDistanceModel(const EfieldSensor::Settings& s, double c) {
  if (c >= 1.0) return 0.0;
  if (c <= 0.0) return kLookahead_m;
  return std::min(kLookahead_m, s.falloff_m * (std::pow(c, -1.0 / s.exponent) - 1.0));
}

// Sources and decoders copy the settings they need, so they do not depend on the sensor object.
class EfieldSource final : public PretouchSource {
 public:
  EfieldSource(const EfieldSensor::Settings& s, std::uint64_t seed) : s_(s), rng_(seed) {}

  RawReading read(const GroundTruth& world, const Pose& world_T_sensor, double stamp_s) override {
    if (!std::isfinite(stamp_s)) throw Error("efield: reading stamp is not a finite time");
    const Vec3 origin = world_T_sensor.translation();
    const Vec3 z = world_T_sensor.linear().col(2).normalized();
    const RayHit hit = world.nearestInCone(origin, z, s_.cone_half_angle_rad, kLookahead_m);
    const double coupling = hit.hit ? couplingModel(s_, hit.material, hit.distance_m) : 0.0;
    const double counts = coupling * kCountsPerUnit + s_.noise_counts * normal_(rng_);
    EfieldReading r;
    r.timestamp_us = static_cast<std::uint32_t>(
        static_cast<unsigned long long>(std::llround(stamp_s * 1e6)) & 0xffffffffull);
    r.counts = static_cast<std::uint16_t>(std::clamp(std::lround(counts), 0L, 65535L));
    r.flags = counts >= 65535.0 ? kFlagSaturated : 0;
    RawReading raw;
    raw.stamp_s = stamp_s;
    raw.world_T_sensor = world_T_sensor;
    raw.bytes = encode(r);
    return raw;
  }

 private:
  EfieldSensor::Settings s_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

class EfieldDecoder final : public PretouchDecoder {
 public:
  explicit EfieldDecoder(const EfieldSensor::Settings& s) : s_(s) {}

  PretouchMeasurement push(const RawReading& raw) override {
    PretouchMeasurement m;
    m.world_T_sensor = raw.world_T_sensor;
    m.stamp_s = raw.stamp_s;
    EfieldReading r;
    if (!decode(raw.bytes.data(), raw.bytes.size(), &r, &m.detail)) {
      m.status = PretouchMeasurement::Status::malformed;
      return m;
    }
    if (std::string why = order_.accept(r.timestamp_us, "efield reading"); !why.empty()) {
      m.status = PretouchMeasurement::Status::malformed;
      m.detail = std::move(why);
      return m;
    }
    if (r.flags & kFlagSaturated) {
      m.status = PretouchMeasurement::Status::no_signal;
      m.detail = "efield converter saturated: the electrode touches something or is shorted";
      return m;
    }
    m.status = PretouchMeasurement::Status::ok;
    m.signal = r.counts / kCountsPerUnit;
    m.detected = m.signal >= s_.threshold;
    m.distance_m = conductorDistanceModel(s_, m.signal);
    return m;
  }

 private:
  EfieldSensor::Settings s_;
  ReadingOrder order_;
};

}  // namespace

std::vector<std::uint8_t> encode(const EfieldReading& r) {
  std::vector<std::uint8_t> b(kReadingBytes);
  for (int i = 0; i < 4; ++i) b[i] = static_cast<std::uint8_t>(r.timestamp_us >> (8 * i));
  b[4] = static_cast<std::uint8_t>(r.counts), b[5] = static_cast<std::uint8_t>(r.counts >> 8);
  b[6] = r.flags;
  b[7] = checksum(b.data());
  return b;
}

bool decode(const std::uint8_t* b, std::size_t size, EfieldReading* out, std::string* why) {
  if (size != kReadingBytes || !b) {
    *why = "efield reading of " + std::to_string(size) + " bytes; expected " +
           std::to_string(kReadingBytes) +
           " (timestamp, counts, flags, checksum): a truncated or foreign message";
    return false;
  }
  if (checksum(b) != b[7]) {
    *why = "efield reading checksum mismatch: corrupted in transit";
    return false;
  }
  if (b[6] & ~kFlagSaturated) {
    *why = "efield reading has unknown flag bits set: a newer or foreign format";
    return false;
  }
  out->timestamp_us = static_cast<std::uint32_t>(b[0]) | static_cast<std::uint32_t>(b[1]) << 8 |
                      static_cast<std::uint32_t>(b[2]) << 16 |
                      static_cast<std::uint32_t>(b[3]) << 24;
  out->counts = static_cast<std::uint16_t>(b[4] | b[5] << 8);
  out->flags = b[6];
  return true;
}

double materialCoupling(const Material& m, double dielectric_coupling) {
  if (m.conductive || namesAPerson(m.name)) return 1.0;
  const double eps = std::max(1.0, m.relative_permittivity);
  return dielectric_coupling * (eps - 1.0) / (eps + 2.0);
}

void EfieldSensor::Settings::bind(ParamBinder& b) {
  b.real("reading_period_s", period_s, "s", 0.0005, 1.0, "Time between readings");
  b.real("falloff_distance_m", falloff_m, "m", 0.0005, 0.05,
         "d0 of the coupling model (d0 / (d + d0))^n");
  b.real("falloff_exponent", exponent, "", 1.0, 6.0, "n of the coupling model");
  b.real("threshold", threshold, "", 0.001, 0.99,
         "Detection at this coupling (1 = a conductor touching)");
  b.real("dielectric_coupling", dielectric_coupling, "", 0.0, 1.0,
         "Coupling of an ideal dielectric relative to a conductor, times (eps_r - 1) / "
         "(eps_r + 2)");
  b.real("noise_counts", noise_counts, "counts", 0.0, 10000.0,
         "Simulation: converter noise (RMS, 50000 counts = 1)");
  b.real("cone_half_angle_rad", cone_half_angle_rad, "rad", 0.01, 1.5,
         "Half angle of the cone the field reaches into");
  b.real("aperture_radius_m", aperture_radius_m, "m", 0.0, 0.02,
         "Radius of the electrode's footprint on the map");
  b.real("p_hit", p_hit, "", 0.5, 0.999, "Occupancy probability written at a detected surface");
  b.real("p_miss", p_miss, "", 0.001, 0.5,
         "Occupancy probability written within range without a detection");
}

ParamSchema EfieldSensor::schema() {
  return schemaOf<Settings>();
}

EfieldSensor::EfieldSensor(const ParamSet& p) : s_(fromParams<Settings>(p)), range_m_(0.0) {
  range_m_ = conductorDistance_m(s_.threshold);
  if (range_m_ > kLookahead_m)
    throw Error(
        "efield: threshold " + std::to_string(s_.threshold) + " reaches a conductor at " +
        std::to_string(range_m_) +
        " m, beyond the 0.05 m the model looks; raise threshold or lower falloff_distance_m");
  if (s_.noise_counts * 5 > s_.threshold * kCountsPerUnit)
    throw Error("efield: noise_counts " + std::to_string(s_.noise_counts) +
                " is within 5 sigma of the threshold, so noise alone would detect; lower it or "
                "raise threshold");
}

double EfieldSensor::coupling(const Material& material, double d) const {
  return couplingModel(s_, material, d);
}

double EfieldSensor::conductorDistance_m(double c) const {
  return conductorDistanceModel(s_, c);
}

std::unique_ptr<PretouchSource> EfieldSensor::makeSource(std::uint64_t seed) const {
  return std::make_unique<EfieldSource>(s_, seed);
}

std::unique_ptr<PretouchDecoder> EfieldSensor::makeDecoder() const {
  return std::make_unique<EfieldDecoder>(s_);
}

std::size_t EfieldSensor::integrate(const PretouchMeasurement& m, OccupancyMap& map) const {
  // The distance estimate assumes a conductor; for a weaker material the surface is nearer than
  // reported, which only matters for detections (dielectrics rarely give one).
  return integrateApertureMeasurement(m, s_.aperture_radius_m, range_m_, s_.p_hit, s_.p_miss, map);
}

}  // namespace pretouch::efield
