#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pretouch/plugin/pretouch_sensor.hpp"

namespace optical_proximity {

/// One raw reading, 8 bytes (see README.md):
///   byte  0     magic 0x4F ('O'), so a foreign message of the right length is still refused
///   bytes 1..4  timestamp, microseconds, little-endian uint32 (wraps)
///   bytes 5..6  received intensity, little-endian uint16 counts; kFullScaleCounts = a white
///               diffuse surface touching the window; 0xFFFF = the detector saturated
///   byte  7     checksum: the sum of bytes 0..6 modulo 256, XOR 0xFF
inline constexpr std::size_t kReadingBytes = 8;
inline constexpr std::uint8_t kMagic = 0x4F;
inline constexpr double kFullScaleCounts = 40000.0;
inline constexpr std::uint16_t kSaturatedCounts = 0xFFFF;

struct OpticalReading {
  std::uint32_t timestamp_us = 0;
  std::uint16_t counts = 0;
};
std::vector<std::uint8_t> encode(const OpticalReading& r);
/// False (and `why` set) if the bytes are not a valid reading.
bool decode(const std::uint8_t* bytes, std::size_t size, OpticalReading* out, std::string* why);

/// An infrared reflective proximity sensor in the fingertip: an LED and a photodiode side by side
/// behind a window, looking along the sensor z. The received intensity, as a fraction of a white
/// diffuse surface touching the window, is
///   s = rho(material) x cos(incidence) x (d0 / (d + d0))^2
/// for the nearest surface at distance d inside the beam; d0 stands for the emitter-detector
/// geometry that keeps the signal finite at contact. A surface is detected when s >= threshold:
/// painted or plastic surfaces at about 2 cm, glass (rho about 0.04, Fresnel reflection) only
/// when nearly touching. Immutable after construction; const methods are thread-safe.
class OpticalSensor final : public pretouch::PretouchSensor {
 public:
  explicit OpticalSensor(const pretouch::ParamSet& params);
  static pretouch::ParamSchema schema();

  double readingPeriod_s() const override { return s_.period_s; }
  double sensingRange_m() const override { return range_m_; }
  std::unique_ptr<pretouch::PretouchSource> makeSource(std::uint64_t seed) const override;
  std::unique_ptr<pretouch::PretouchDecoder> makeDecoder() const override;
  std::size_t integrate(const pretouch::PretouchMeasurement& m,
                        pretouch::OccupancyMap& map) const override;

  /// Reflectance in the near infrared that the model gives `material`.
  double reflectance(const pretouch::Material& material) const;
  /// Noise-free received intensity (fraction of full scale).
  double intensity(const pretouch::Material& material, double distance_m,
                   double cos_incidence) const;
  /// Distance at which a surface of the assumed reflectance, facing the sensor, gives `signal`:
  /// the estimate the decoder reports.
  double estimatedDistance_m(double signal) const;

  /// The parameters, each declared once: bind() gives both the schema and the reading.
  struct Settings {
    double period_s = 0.01, half_angle_rad = 0.26, falloff_m = 0.005, threshold = 0.02,
           diffuse_rho = 0.5, metal_rho = 0.6, glass_rho = 0.04, assumed_rho = 0.5,
           noise_counts = 40.0;
    int window = 4;
    double aperture_radius_m = 0.004, p_hit = 0.9, p_miss = 0.45;
    void bind(pretouch::ParamBinder& b);
  };

 private:
  Settings s_;
  double range_m_;
};

}  // namespace optical_proximity
