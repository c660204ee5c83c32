#include "pretouch/seashell/synthesizer.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

#include "pretouch/core/error.hpp"

namespace pretouch::seashell {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Coefficients from the well-known bilinear-transform designs (the "audio EQ cookbook" forms).
Biquad normalised(double b0, double b1, double b2, double a0, double a1, double a2) {
  Biquad q;
  q.b0 = b0 / a0, q.b1 = b1 / a0, q.b2 = b2 / a0, q.a1 = a1 / a0, q.a2 = a2 / a0;
  return q;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw Error("seashell synthesizer: " + what);
}

}  // namespace

Biquad Biquad::lowPass(double fc, double q, double fs) {
  const double w = 2 * kPi * fc / fs, c = std::cos(w), alpha = std::sin(w) / (2 * q);
  return normalised((1 - c) / 2, 1 - c, (1 - c) / 2, 1 + alpha, -2 * c, 1 - alpha);
}

Biquad Biquad::highPass(double fc, double q, double fs) {
  const double w = 2 * kPi * fc / fs, c = std::cos(w), alpha = std::sin(w) / (2 * q);
  return normalised((1 + c) / 2, -(1 + c), (1 + c) / 2, 1 + alpha, -2 * c, 1 - alpha);
}

Biquad Biquad::peaking(double f0, double q, double gain_db, double fs) {
  const double a = std::pow(10.0, gain_db / 40.0);
  const double w = 2 * kPi * f0 / fs, c = std::cos(w), alpha = std::sin(w) / (2 * q);
  return normalised(1 + alpha * a, -2 * c, 1 - alpha * a, 1 + alpha / a, -2 * c, 1 - alpha / a);
}

void Biquad::setCoefficients(const Biquad& o) {
  b0 = o.b0, b1 = o.b1, b2 = o.b2, a1 = o.a1, a2 = o.a2;
}

double Biquad::magnitude(double f, double fs) const {
  const std::complex<double> z1 = std::polar(1.0, -2 * kPi * f / fs), z2 = z1 * z1;
  return std::abs((b0 + b1 * z1 + b2 * z2) / (1.0 + a1 * z1 + a2 * z2));
}

void validate(const SynthesizerConfig& c) {
  const double nyquist = 0.5 * kSampleRateHz;
  require(c.ambient_rms_lsb >= 0 && c.ambient_rms_lsb <= 100,
          "ambient_rms_lsb must lie in [0, 100] LSB (128 is full scale), got " +
              std::to_string(c.ambient_rms_lsb));
  require(c.electronic_noise_lsb >= 0 && c.electronic_noise_lsb <= 50,
          "electronic_noise_lsb must lie in [0, 50] LSB, got " +
              std::to_string(c.electronic_noise_lsb));
  require(c.ambient_low_hz > 100 && c.ambient_low_hz < c.ambient_high_hz &&
              c.ambient_high_hz < 0.95 * nyquist,
          "the ambient band must satisfy 100 Hz < ambient_low_hz < ambient_high_hz < " +
              std::to_string(0.95 * nyquist) + " Hz, got " + std::to_string(c.ambient_low_hz) +
              " .. " + std::to_string(c.ambient_high_hz));
  require(c.resonance_q >= 0.5 && c.resonance_q <= 100,
          "resonance_q must lie in [0.5, 100], got " + std::to_string(c.resonance_q));
  require(c.smoothing_half_width_hz >= 0 && c.smoothing_half_width_hz < 0.25 * kSampleRateHz,
          "smoothing_half_width_hz must lie in [0, fs / 4), got " +
              std::to_string(c.smoothing_half_width_hz));
  require(c.resonance_gain_db >= 0 && c.resonance_gain_db <= 40,
          "resonance_gain_db must lie in [0, 40] dB, got " + std::to_string(c.resonance_gain_db));
}

Synthesizer::Synthesizer(const SynthesizerConfig& config, std::uint64_t seed)
    : config_(config), rng_(seed) {
  validate(config_);
  const double q = 1.0 / std::sqrt(2.0);
  band_[0] = band_[1] = Biquad::highPass(config_.ambient_low_hz, q, kSampleRateHz);
  band_[2] = band_[3] = Biquad::lowPass(config_.ambient_high_hz, q, kSampleRateHz);
  // Noise power gain of the band-pass: the energy of its impulse response.
  Biquad probe[4] = {band_[0], band_[1], band_[2], band_[3]};
  double energy = 0.0;
  for (int n = 0; n < 8192; ++n) {
    double y = n == 0 ? 1.0 : 0.0;
    for (auto& s : probe) y = s.step(y);
    energy += y * y;
  }
  ambient_scale_ = config_.ambient_rms_lsb / std::sqrt(energy);
  resonator_ =
      Biquad::peaking(9000.0, config_.resonance_q, config_.resonance_gain_db, kSampleRateHz);
  // Run the filters in so the first buffer is already stationary noise.
  for (int n = 0; n < 2048; ++n) {
    double a = ambient_scale_ * normal_(rng_);
    for (auto& s : band_) a = s.step(a);
    resonator_.step(a);
  }
}

double Synthesizer::resonatorCentreHz(double f) const {
  const double w = config_.smoothing_half_width_hz;
  if (w <= 0 || config_.resonance_gain_db <= 0) return f;
  // A flat moving average of width 2w peaks where the response is equal at both window edges;
  // moving the centre up raises the upper edge and lowers the lower one, so bisect on it.
  const double nyquist = 0.5 * kSampleRateHz;
  if (f - w <= 0 || f + w >= nyquist) return f;
  auto imbalance = [&](double centre) {
    const Biquad h =
        Biquad::peaking(centre, config_.resonance_q, config_.resonance_gain_db, kSampleRateHz);
    return h.magnitude(f + w, kSampleRateHz) - h.magnitude(f - w, kSampleRateHz);
  };
  double lo = std::max(1.0, f - w), hi = std::min(nyquist - 1.0, f + w);
  if (imbalance(lo) > 0 || imbalance(hi) < 0) return f;
  for (int i = 0; i < 50 && hi - lo > 0.01; ++i) {
    const double mid = 0.5 * (lo + hi);
    (imbalance(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::vector<std::uint8_t> Synthesizer::buffer(double resonance_hz, std::uint32_t timestamp_us) {
  std::vector<std::uint8_t> out(SEASHELL_BUFFER_BYTES);
  fill(resonance_hz, timestamp_us, out.data());
  return out;
}

void Synthesizer::fill(double resonance_hz, std::uint32_t timestamp_us, std::uint8_t* out) {
  if (!std::isfinite(resonance_hz) || resonance_hz <= 0 || resonance_hz >= 0.5 * kSampleRateHz)
    throw Error("seashell synthesizer: resonance " + std::to_string(resonance_hz) +
                " Hz is not between 0 and the Nyquist frequency " +
                std::to_string(0.5 * kSampleRateHz) + " Hz");
  if (resonance_hz != current_hz_) {
    resonator_.setCoefficients(Biquad::peaking(resonatorCentreHz(resonance_hz), config_.resonance_q,
                                               config_.resonance_gain_db, kSampleRateHz));
    current_hz_ = resonance_hz;
  }
  auto quantise = [](double v) {
    return static_cast<std::uint8_t>(
        std::clamp(std::lround(SEASHELL_SAMPLE_MIDSCALE + v), 0L, 255L));
  };
  std::uint8_t sensing[SEASHELL_SAMPLES_PER_BUFFER], reference[SEASHELL_SAMPLES_PER_BUFFER];
  for (unsigned i = 0; i < SEASHELL_SAMPLES_PER_BUFFER; ++i) {
    double ambient = ambient_scale_ * normal_(rng_);
    for (auto& s : band_) ambient = s.step(ambient);
    const double in_cavity = resonator_.step(ambient);
    sensing[i] = quantise(in_cavity + config_.electronic_noise_lsb * normal_(rng_));
    reference[i] = quantise(ambient + config_.electronic_noise_lsb * normal_(rng_));
  }
  packBuffer(timestamp_us, sensing, reference, out);
}

void packBuffer(std::uint32_t ts, const std::uint8_t* sensing, const std::uint8_t* reference,
                std::uint8_t* out) {
  for (unsigned b = 0; b < SEASHELL_TIMESTAMP_BYTES; ++b)
    out[b] = static_cast<std::uint8_t>(ts >> (8 * b));
  std::uint8_t* p = out + SEASHELL_TIMESTAMP_BYTES;
  for (unsigned i = 0; i < SEASHELL_SAMPLES_PER_BUFFER; ++i) {
    p[SEASHELL_CHANNELS * i + SEASHELL_CHANNEL_SENSING] = sensing[i];
    p[SEASHELL_CHANNELS * i + SEASHELL_CHANNEL_REFERENCE] = reference[i];
  }
}

}  // namespace pretouch::seashell
