#include "optical_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>
#include <random>
#include <string>
#include <utility>

#include "pretouch/core/error.hpp"
#include "pretouch/map/aperture.hpp"
#include "pretouch/plugin/reading_order.hpp"

namespace optical_proximity {

using pretouch::Error;
using pretouch::GroundTruth;
using pretouch::Material;
using pretouch::PretouchMeasurement;
using pretouch::RawReading;
using pretouch::RayHit;
using pretouch::Vec3;

namespace {

// The forward model looks this far; the constructor checks that no surface beyond it could
// reach the threshold, so nothing is lost by not looking further.
constexpr double kLookahead_m = 0.10;

std::uint8_t checksum(const std::uint8_t* b) {
  unsigned sum = 0;
  for (int i = 0; i < 7; ++i) sum += b[i];
  return static_cast<std::uint8_t>((sum & 0xFFu) ^ 0xFFu);
}

double reflectanceModel(const OpticalSensor::Settings& s, const Material& m) {
  if (m.transparent) return s.glass_rho;
  if (m.conductive) return s.metal_rho;
  return s.diffuse_rho;
}

double intensityModel(const OpticalSensor::Settings& s, double rho, double d, double cos_inc) {
  d = std::max(0.0, d);
  const double f = s.falloff_m / (d + s.falloff_m);
  return rho * std::clamp(cos_inc, 0.0, 1.0) * f * f;
}

// Inverts the model for a surface of reflectance `rho` facing the sensor.
double distanceFor(const OpticalSensor::Settings& s, double rho, double signal) {
  if (signal >= rho) return 0.0;
  if (signal <= 0.0) return kLookahead_m;
  return std::min(kLookahead_m, s.falloff_m * (std::sqrt(rho / signal) - 1.0));
}

// Sources and decoders copy the settings, so they do not depend on the sensor object.
class OpticalSource final : public pretouch::PretouchSource {
 public:
  OpticalSource(const OpticalSensor::Settings& s, std::uint64_t seed) : s_(s), rng_(seed) {}

  RawReading read(const GroundTruth& world, const pretouch::Pose& world_T_sensor,
                  double stamp_s) override {
    if (!std::isfinite(stamp_s)) throw Error("optical_proximity: reading stamp is not finite");
    const Vec3 origin = world_T_sensor.translation();
    const Vec3 z = world_T_sensor.linear().col(2).normalized();
    const RayHit hit = world.nearestInCone(origin, z, s_.half_angle_rad, kLookahead_m);
    double signal = 0.0;
    if (hit.hit) {
      // The light leaves and returns along the line to the surface point; the surface normal
      // faces the sensor, so the cosine of incidence is the normal against that line.
      const Vec3 to = hit.point_m - origin;
      const double cos_inc = to.norm() > 1e-9 ? -hit.normal.dot(to.normalized()) : 1.0;
      signal = intensityModel(s_, reflectanceModel(s_, hit.material), hit.distance_m, cos_inc);
    }
    const double counts = signal * kFullScaleCounts + s_.noise_counts * normal_(rng_);
    OpticalReading r;
    r.timestamp_us = static_cast<std::uint32_t>(
        static_cast<unsigned long long>(std::llround(stamp_s * 1e6)) & 0xFFFFFFFFull);
    // 0xFFFF is reserved for a saturated detector (ambient light), which this model never is.
    r.counts = static_cast<std::uint16_t>(std::clamp(std::lround(counts), 0L, 0xFFFEL));
    RawReading raw;
    raw.stamp_s = stamp_s;
    raw.world_T_sensor = world_T_sensor;
    raw.bytes = encode(r);
    return raw;
  }

 private:
  OpticalSensor::Settings s_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

// A moving average over `window` readings: it halves the noise at the default of 4 for 30 ms
// of lag, 0.14 mm of travel at the probing speed.
class OpticalDecoder final : public pretouch::PretouchDecoder {
 public:
  explicit OpticalDecoder(const OpticalSensor::Settings& s) : s_(s) {}

  PretouchMeasurement push(const RawReading& raw) override {
    PretouchMeasurement m;
    m.world_T_sensor = raw.world_T_sensor;
    m.stamp_s = raw.stamp_s;
    OpticalReading r;
    if (!decode(raw.bytes.data(), raw.bytes.size(), &r, &m.detail)) {
      m.status = PretouchMeasurement::Status::malformed;
      return m;
    }
    if (std::string why = order_.accept(r.timestamp_us, "optical_proximity reading");
        !why.empty()) {
      m.status = PretouchMeasurement::Status::malformed;
      m.detail = std::move(why);
      return m;
    }
    if (r.counts == kSaturatedCounts) {
      window_.clear();  // the average would mix light from before and after the glare
      m.status = PretouchMeasurement::Status::no_signal;
      m.detail = "optical_proximity detector saturated: strong ambient infrared (sunlight?)";
      return m;
    }
    window_.push_back(r.counts / kFullScaleCounts);
    if (window_.size() > static_cast<std::size_t>(s_.window)) window_.pop_front();
    if (window_.size() < static_cast<std::size_t>(s_.window)) {
      m.status = PretouchMeasurement::Status::warming_up;
      m.detail = "averaging the first readings";
      return m;
    }
    m.status = PretouchMeasurement::Status::ok;
    m.signal = std::accumulate(window_.begin(), window_.end(), 0.0) / window_.size();
    m.detected = m.signal >= s_.threshold;
    m.distance_m = distanceFor(s_, s_.assumed_rho, m.signal);
    return m;
  }

 private:
  OpticalSensor::Settings s_;
  std::deque<double> window_;
  pretouch::ReadingOrder order_;
};

}  // namespace

std::vector<std::uint8_t> encode(const OpticalReading& r) {
  std::vector<std::uint8_t> b(kReadingBytes);
  b[0] = kMagic;
  for (int i = 0; i < 4; ++i) b[1 + i] = static_cast<std::uint8_t>(r.timestamp_us >> (8 * i));
  b[5] = static_cast<std::uint8_t>(r.counts);
  b[6] = static_cast<std::uint8_t>(r.counts >> 8);
  b[7] = checksum(b.data());
  return b;
}

bool decode(const std::uint8_t* b, std::size_t size, OpticalReading* out, std::string* why) {
  if (size != kReadingBytes || !b) {
    *why = "optical_proximity reading of " + std::to_string(size) + " bytes; expected " +
           std::to_string(kReadingBytes) + " (magic, timestamp, counts, checksum)";
    return false;
  }
  if (b[0] != kMagic) {
    *why = "optical_proximity reading does not start with 0x4F: a foreign message";
    return false;
  }
  if (checksum(b) != b[7]) {
    *why = "optical_proximity reading checksum mismatch: corrupted in transit";
    return false;
  }
  out->timestamp_us = static_cast<std::uint32_t>(b[1]) | static_cast<std::uint32_t>(b[2]) << 8 |
                      static_cast<std::uint32_t>(b[3]) << 16 |
                      static_cast<std::uint32_t>(b[4]) << 24;
  out->counts = static_cast<std::uint16_t>(b[5] | b[6] << 8);
  return true;
}

void OpticalSensor::Settings::bind(pretouch::ParamBinder& b) {
  b.real("reading_period_s", period_s, "s", 0.001, 1.0,
         "Time between readings (100 Hz, a typical proximity-chip rate)");
  b.real("beam_half_angle_rad", half_angle_rad, "rad", 0.01, 1.0,
         "Half angle of the emitter's beam around the sensor z");
  b.real("falloff_distance_m", falloff_m, "m", 0.0005, 0.05,
         "d0 of the intensity model rho cos(i) (d0 / (d + d0))^2");
  b.real("threshold", threshold, "", 0.001, 0.9,
         "Detection at this intensity (1 = a white diffuse surface touching)");
  b.real("diffuse_reflectance", diffuse_rho, "", 0.0, 1.0,
         "Near-infrared reflectance of opaque non-metal surfaces (plastic, paint, wood)");
  b.real("metal_reflectance", metal_rho, "", 0.0, 1.0,
         "Near-infrared reflectance of conductive surfaces (brushed steel)");
  b.real("glass_reflectance", glass_rho, "", 0.0, 1.0,
         "Reflectance of transparent surfaces (Fresnel, about 4% for n = 1.5)");
  b.real("assumed_reflectance", assumed_rho, "", 0.01, 1.0,
         "Reflectance the decoder assumes to turn intensity into distance");
  b.real("noise_counts", noise_counts, "counts", 0.0, 5000.0,
         "Simulation: detector noise, RMS (40000 counts = full scale)");
  b.integer("window_readings", window, 1, 64, "Readings averaged into one estimate");
  b.real("aperture_radius_m", aperture_radius_m, "m", 0.0, 0.02,
         "Radius of the window's footprint on the map");
  b.real("p_hit", p_hit, "", 0.5, 0.999, "Occupancy probability written at a detection");
  b.real("p_miss", p_miss, "", 0.001, 0.5,
         "Occupancy probability written within range without a detection");
}

pretouch::ParamSchema OpticalSensor::schema() {
  return pretouch::schemaOf<Settings>();
}

OpticalSensor::OpticalSensor(const pretouch::ParamSet& p)
    : s_(pretouch::fromParams<Settings>(p)), range_m_(0.0) {
  // A white surface is the brightest thing there is: it must fade below the threshold within
  // the distance the forward model looks.
  const double white_m = s_.falloff_m * (std::sqrt(1.0 / s_.threshold) - 1.0);
  if (white_m > kLookahead_m)
    throw Error("optical_proximity: threshold " + std::to_string(s_.threshold) +
                " sees a white surface " + std::to_string(white_m) +
                " m away, beyond the 0.1 m the model looks; raise threshold or lower "
                "falloff_distance_m");
  range_m_ = distanceFor(s_, s_.assumed_rho, s_.threshold);
  if (s_.assumed_rho < s_.threshold)
    throw Error("optical_proximity: assumed_reflectance " + std::to_string(s_.assumed_rho) +
                " is below threshold " + std::to_string(s_.threshold) +
                ", so such a surface is never detected; raise it or lower threshold");
  // The average of `window` readings has noise / sqrt(window); five sigma of it below the
  // threshold keeps false detections in empty space below one in a million readings.
  if (5.0 * s_.noise_counts / std::sqrt(s_.window) > s_.threshold * kFullScaleCounts)
    throw Error("optical_proximity: noise_counts " + std::to_string(s_.noise_counts) +
                " is within 5 sigma of the threshold after averaging, so noise alone would "
                "detect; lower it, raise threshold or raise window_readings");
}

double OpticalSensor::reflectance(const Material& material) const {
  return reflectanceModel(s_, material);
}

double OpticalSensor::intensity(const Material& material, double d, double cos_incidence) const {
  return intensityModel(s_, reflectanceModel(s_, material), d, cos_incidence);
}

double OpticalSensor::estimatedDistance_m(double signal) const {
  return distanceFor(s_, s_.assumed_rho, signal);
}

std::unique_ptr<pretouch::PretouchSource> OpticalSensor::makeSource(std::uint64_t seed) const {
  return std::make_unique<OpticalSource>(s_, seed);
}

std::unique_ptr<pretouch::PretouchDecoder> OpticalSensor::makeDecoder() const {
  return std::make_unique<OpticalDecoder>(s_);
}

std::size_t OpticalSensor::integrate(const PretouchMeasurement& m,
                                     pretouch::OccupancyMap& map) const {
  // The miss is written out to the range of the assumed reflectance. In front of glass that is
  // wrong (glass is seen only within about 2 mm), the same failure the electric-field sensor
  // has and the acoustic one does not.
  return pretouch::integrateApertureMeasurement(m, s_.aperture_radius_m, range_m_, s_.p_hit,
                                                s_.p_miss, map);
}

}  // namespace optical_proximity
