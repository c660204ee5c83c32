#include "pretouch/seashell/calibration.hpp"

#include <cmath>
#include <string>

#include "pretouch/core/error.hpp"

namespace pretouch::seashell {

namespace {
// The bracket in which the inverse is searched: the calibration rig measured between these.
constexpr double kSearchLowHz = 5000.0;
constexpr double kSearchHighHz = 12200.0;
}  // namespace

Calibration::Calibration(double open_pipe_distance_mm, const Coefficients& coefficients)
    : c_(coefficients), open_mm_(open_pipe_distance_mm) {
  if (!(open_mm_ > 0.5) || !std::isfinite(open_mm_))
    throw Error(
        "seashell calibration: open_pipe_distance_mm must be a finite distance above 0.5 mm, got " +
        std::to_string(open_mm_));
  if (!(polynomialMm(kSearchLowHz) < 0.0) || !(polynomialMm(kSearchHighHz) > open_mm_))
    throw Error("seashell calibration: the polynomial does not span 0 .. " +
                std::to_string(open_mm_) + " mm between " + std::to_string(kSearchLowHz) + " and " +
                std::to_string(kSearchHighHz) +
                " Hz; lower open_pipe_distance_mm or check the coefficients");
  contact_hz_ = solve(0.0);
  open_hz_ = solve(open_mm_);
  // Monotonic between the two, or the inverse is ambiguous.
  double prev = polynomialMm(contact_hz_);
  for (double f = contact_hz_ + 10.0; f <= open_hz_; f += 10.0) {
    const double d = polynomialMm(f);
    if (d < prev)
      throw Error("seashell calibration: the polynomial decreases near " + std::to_string(f) +
                  " Hz, so distance cannot be inverted; lower open_pipe_distance_mm");
    prev = d;
  }
}

double Calibration::polynomialMm(double f) const {
  double r = 0.0;
  for (double a : c_) r = r * f + a;
  return r;
}

double Calibration::distanceMm(double frequency_hz) const {
  if (!std::isfinite(frequency_hz)) return frequency_hz > 0 ? open_mm_ : 0.0;
  if (frequency_hz <= contact_hz_) return 0.0;
  if (frequency_hz >= open_hz_) return open_mm_;
  return polynomialMm(frequency_hz);
}

double Calibration::frequencyHz(double distance_mm) const {
  if (std::isnan(distance_mm)) return open_hz_;
  if (distance_mm <= 0.0) return contact_hz_;
  if (distance_mm >= open_mm_) return open_hz_;
  return solve(distance_mm);
}

double Calibration::solve(double distance_mm) const {
  // Bisection on the first crossing: the polynomial is increasing over the bracket's useful part.
  double lo = kSearchLowHz, hi = kSearchHighHz;
  for (int i = 0; i < 60 && hi - lo > 1e-6; ++i) {
    const double mid = 0.5 * (lo + hi);
    (polynomialMm(mid) < distance_mm ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace pretouch::seashell
