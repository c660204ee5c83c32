#pragma once

#include <array>

namespace pretouch::seashell {

/// The map between the cavity's resonant frequency and the distance from its opening to a
/// surface, from the desktop calibration rig of the seashell fingertip:
///   distance_mm = polyval(coefficients, f_Hz)
/// (1 mm ~ 7.1 kHz, 2 mm ~ 8.36 kHz, 4 mm ~ 9.30 kHz, 10 mm ~ 10.7 kHz). The polynomial rises
/// monotonically from 0 mm near 6.5 kHz to about 14.7 mm near 12.2 kHz; physically the
/// resonance stops moving once the surface is a few pipe diameters away, so beyond
/// `open_pipe_distance_mm` the frequency is held at the open-pipe value. Immutable value type;
/// every method is const and thread-safe.
class Calibration {
 public:
  /// Highest power first, as polyval takes them.
  using Coefficients = std::array<double, 5>;
  static constexpr Coefficients kDefaultCoefficients = {-8.49877e-14, 3.10679e-9, -4.14966e-5,
                                                        0.242262, -523.219};

  /// Throws pretouch::Error if the polynomial is not monotonic increasing between 0 mm and
  /// `open_pipe_distance_mm` (which it must be to be inverted).
  explicit Calibration(double open_pipe_distance_mm = 11.0,
                       const Coefficients& coefficients = kDefaultCoefficients);

  /// The polynomial itself (no clamping), millimetres.
  double polynomialMm(double frequency_hz) const;
  /// Distance for a measured frequency, clamped to [0, open_pipe_distance_mm].
  double distanceMm(double frequency_hz) const;
  /// Resonant frequency at a distance (inverse of the polynomial, found by bisection); distances
  /// beyond open_pipe_distance_mm (including +inf) give the open-pipe frequency, below 0 the
  /// contact frequency.
  double frequencyHz(double distance_mm) const;

  double contactFrequencyHz() const { return contact_hz_; }
  double openPipeFrequencyHz() const { return open_hz_; }
  double openPipeDistanceMm() const { return open_mm_; }

 private:
  double solve(double distance_mm) const;

  Coefficients c_;
  double open_mm_;
  double contact_hz_ = 0.0;  ///< Where the polynomial reads 0 mm.
  double open_hz_ = 0.0;     ///< Where it reads open_mm_.
};

}  // namespace pretouch::seashell
