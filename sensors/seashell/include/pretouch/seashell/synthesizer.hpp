#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "pretouch/seashell/wire_protocol.h"

namespace pretouch::seashell {

/// Sample rate of each channel, from the gripper's 28 us sample period.
inline constexpr double kSampleRateHz = 1.0e6 / SEASHELL_SAMPLE_PERIOD_US;

/// A second-order IIR section in transposed direct form II. Coefficients may change between
/// blocks while the state carries over, which keeps a signal continuous while a resonance moves.
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;  ///< Normalised so that a0 = 1.
  double z1 = 0, z2 = 0;

  double step(double x) {
    const double y = b0 * x + z1;
    z1 = b1 * x - a1 * y + z2;
    z2 = b2 * x - a2 * y;
    return y;
  }
  /// Butterworth-style (q = 1/sqrt 2) sections; frequencies in Hz at `sample_rate_hz`.
  static Biquad lowPass(double cutoff_hz, double q, double sample_rate_hz);
  static Biquad highPass(double cutoff_hz, double q, double sample_rate_hz);
  /// A resonance: unit gain far from `centre_hz`, `gain_db` at it, bandwidth centre_hz / q.
  static Biquad peaking(double centre_hz, double q, double gain_db, double sample_rate_hz);
  /// Replaces the coefficients, keeps the state.
  void setCoefficients(const Biquad& other);
  /// |H| at `frequency_hz`.
  double magnitude(double frequency_hz, double sample_rate_hz) const;
};

/// How the two microphone channels are synthesised.
struct SynthesizerConfig {
  /// RMS of the ambient sound at the reference microphone. The sensing channel is louder (about
  /// 3x with the default cavity), so 12 LSB keeps it clear of the 8-bit rails.
  double ambient_rms_lsb = 12.0;
  double ambient_low_hz = 5500.0;  ///< Band of the ambient noise source.
  double ambient_high_hz = 12500.0;
  /// Independent white noise per channel (amplifier, converter), before rounding to 8 bits
  /// (which adds its own 0.29 LSB).
  double electronic_noise_lsb = 0.5;
  double resonance_q = 5.0;         ///< Quality factor of the cavity.
  double resonance_gain_db = 14.0;  ///< Amplification of the cavity at its resonance.
  /// Half width of the host's flat smoothing of the difference spectrum ((61 / 2 + 0.5) bins of
  /// 34.9 Hz). The calibration maps distance to the frequency the host's pipeline reports, and
  /// that flat average moves the peak of a resonance whose shape is not symmetric in hertz; the
  /// resonator is therefore tuned so that, on noise-free data, the smoothed peak falls on the
  /// requested frequency. 0 tunes the resonator to the requested frequency itself.
  double smoothing_half_width_hz = 30.5 * kSampleRateHz / 1024.0;
};

/// Throws pretouch::Error naming the field if a value is out of its physical range.
void validate(const SynthesizerConfig& config);

/// The fingertip as the gripper sees it: band-limited ambient noise heard by both microphones,
/// the sensing one through the cavity's resonance, each with its own electronic noise, 8-bit
/// unsigned, interleaved into the gripper's buffers. Stateful: the noise and every filter run on
/// across buffers, so consecutive buffers form one continuous recording. Deterministic for a
/// seed. Copyable (a copy continues the same recording independently); not thread-safe.
class Synthesizer {
 public:
  Synthesizer(const SynthesizerConfig& config, std::uint64_t seed);

  /// One gripper buffer (SEASHELL_BUFFER_BYTES) with the cavity resonating at `resonance_hz`,
  /// stamped `timestamp_us` (the first sample's time).
  std::vector<std::uint8_t> buffer(double resonance_hz, std::uint32_t timestamp_us);
  /// The same into `out`, which must hold SEASHELL_BUFFER_BYTES.
  void fill(double resonance_hz, std::uint32_t timestamp_us, std::uint8_t* out);

  const SynthesizerConfig& config() const { return config_; }
  /// Where the resonator is tuned for an apparent resonance at `resonance_hz` (see
  /// SynthesizerConfig::smoothing_half_width_hz).
  double resonatorCentreHz(double resonance_hz) const;

 private:
  SynthesizerConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Biquad band_[4];  ///< Ambient band-pass: two high-pass then two low-pass sections.
  Biquad resonator_;
  double ambient_scale_;  ///< White-noise sigma that gives ambient_rms_lsb after the band-pass.
  double current_hz_ = -1.0;
};

/// Writes a little-endian timestamp and interleaved samples as the gripper packs them.
void packBuffer(std::uint32_t timestamp_us, const std::uint8_t* sensing,
                const std::uint8_t* reference, std::uint8_t* out);

}  // namespace pretouch::seashell
