#pragma once

#include <cmath>
#include <cstdint>

namespace pretouch::kinect {

/// Kinect v1 depth noise and quantisation (published figures; see docs in kinect_sensor.hpp).
/// All angles are incidence angles between the ray and the surface normal, in radians.

/// Axial (depth) standard deviation, Nguyen, Izadi and Lovell 2012: 0.0012 + 0.0019 (z - 0.4)^2 m
/// up to 60 deg of incidence, plus 0.0001 theta^2 / (sqrt(z) (pi/2 - theta)^2) m beyond.
inline double axialSigma_m(double z_m, double theta_rad) {
  double s = 0.0012 + 0.0019 * (z_m - 0.4) * (z_m - 0.4);
  constexpr double kSixtyDeg = M_PI / 3.0;
  if (theta_rad > kSixtyDeg) {
    const double rest =
        std::max(M_PI / 2.0 - theta_rad, 1e-3);  // grazing rays are dropped before this
    s += 0.0001 * theta_rad * theta_rad / (std::sqrt(z_m) * rest * rest);
  }
  return s;
}

/// Lateral standard deviation in pixels (same paper): 0.8 + 0.035 theta / (pi/2 - theta).
inline double lateralSigma_px(double theta_rad) {
  const double rest = std::max(M_PI / 2.0 - theta_rad, 1e-3);
  return 0.8 + 0.035 * theta_rad / rest;
}

/// Depth step of the disparity quantisation at depth z: disparity d = f b / z is reported in
/// steps of `step_px`, so dz = z^2 step / (f b).
inline double depthStep_m(double z_m, double focal_px, double baseline_m, double step_px) {
  return z_m * z_m * step_px / (focal_px * baseline_m);
}

/// Depth after rounding its disparity to the nearest multiple of `step_px`.
inline double quantiseDepth_m(double z_m, double focal_px, double baseline_m, double step_px) {
  const double fb = focal_px * baseline_m;
  const double d = std::round(fb / z_m / step_px) * step_px;
  return d > 0.0 ? fb / d : INFINITY;
}

/// Counter-based random numbers: the value depends only on (seed, pixel, draw), so any
/// split of the image among threads gives the same frame.
inline std::uint64_t mix64(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}
inline double uniform01(std::uint64_t seed, std::uint64_t pixel, std::uint64_t draw) {
  const std::uint64_t h =
      mix64(mix64(seed * 0x9e3779b97f4a7c15ULL + pixel) ^ (draw * 0xd1b54a32d192ed03ULL + 1));
  return (static_cast<double>(h >> 11) + 0.5) * (1.0 / 9007199254740992.0);  // (0, 1)
}
/// Two independent standard normals (Box-Muller) from draws `draw` and `draw + 1`.
inline void normalPair(std::uint64_t seed, std::uint64_t pixel, std::uint64_t draw, double* a,
                       double* b) {
  const double r = std::sqrt(-2.0 * std::log(uniform01(seed, pixel, draw)));
  const double phi = 2.0 * M_PI * uniform01(seed, pixel, draw + 1);
  *a = r * std::cos(phi);
  *b = r * std::sin(phi);
}

}  // namespace pretouch::kinect
