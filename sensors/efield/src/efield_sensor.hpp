#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pretouch/plugin/pretouch_sensor.hpp"

namespace pretouch::efield {

/// The stub's raw reading, 8 bytes (see README.md):
///   bytes 0..3  timestamp, microseconds, little-endian uint32 (wraps)
///   bytes 4..5  coupling, little-endian uint16 counts; kCountsPerUnit counts = the coupling of a
///               grounded conductor touching the electrode
///   byte  6     flags: bit 0 = converter saturated; other bits zero
///   byte  7     checksum: XOR of bytes 0..6, XOR 0xA5 (so an all-zero message is invalid)
inline constexpr std::size_t kReadingBytes = 8;
inline constexpr double kCountsPerUnit = 50000.0;
inline constexpr std::uint8_t kFlagSaturated = 0x01;

struct EfieldReading {
  std::uint32_t timestamp_us = 0;
  std::uint16_t counts = 0;
  std::uint8_t flags = 0;
};
std::vector<std::uint8_t> encode(const EfieldReading& r);
/// False (and `why` set) if the bytes are not a valid reading.
bool decode(const std::uint8_t* bytes, std::size_t size, EfieldReading* out, std::string* why);

/// How strongly a material couples to the electrode, relative to a grounded conductor (1):
/// conductors and people 1; dielectrics `dielectric_coupling` x (eps_r - 1) / (eps_r + 2), the
/// Clausius-Mossotti factor of a dielectric's polarisability.
double materialCoupling(const Material& m, double dielectric_coupling);

/// A stub by design: an electric-field (capacitive) pretouch sensor with a simple, real model,
/// present to show how a second modality plugs in and why the seashell sensor exists. Coupling
/// s = materialCoupling x (d0 / (d + d0))^n for the nearest surface at d inside a wide cone
/// around the sensor z; detection when s exceeds a threshold, which a conductor does within
/// about a centimetre and glass never does. Immutable after construction; const methods are
/// thread-safe.
class EfieldSensor final : public PretouchSensor {
 public:
  explicit EfieldSensor(const ParamSet& params);
  static ParamSchema schema();

  double readingPeriod_s() const override { return s_.period_s; }
  double sensingRange_m() const override { return range_m_; }
  std::unique_ptr<PretouchSource> makeSource(std::uint64_t seed) const override;
  std::unique_ptr<PretouchDecoder> makeDecoder() const override;
  std::size_t integrate(const PretouchMeasurement& m, OccupancyMap& map) const override;

  /// Coupling of `material` at `distance_m` (noise-free).
  double coupling(const Material& material, double distance_m) const;
  /// Distance at which a grounded conductor gives `coupling` (the estimate the decoder reports).
  double conductorDistance_m(double coupling) const;

  /// The parameters, each declared once (see ParamBinder).
  struct Settings {
    double period_s = 0.01, falloff_m = 0.005, exponent = 2.0, threshold = 0.1,
           dielectric_coupling = 0.15, noise_counts = 150.0, cone_half_angle_rad = 0.5;
    double aperture_radius_m = 0.005, p_hit = 0.9, p_miss = 0.45;
    void bind(ParamBinder& b);
  };

 private:
  Settings s_;
  double range_m_;
};

}  // namespace pretouch::efield
