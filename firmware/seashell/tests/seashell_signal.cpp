#include "seashell_signal.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>

namespace seashell_test {

TwoChannel synthesise(std::size_t samples, double rate_hz, double resonance_hz, double q,
                      uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double pi = std::acos(-1.0);
  const double r = std::exp(-pi * resonance_hz / (q * rate_hz));  // pole radius from bandwidth f0/Q
  const double a1 = 2.0 * r * std::cos(2.0 * pi * resonance_hz / rate_hz);
  const double a2 = -r * r;
  std::vector<double> ambient(samples), cavity(samples);
  double y1 = 0.0, y2 = 0.0;
  // Let the resonator settle before recording.
  for (std::size_t i = 0; i < samples + 2000; ++i) {
    const double x = noise(rng);
    const double y = (1.0 - r) * x + a1 * y1 + a2 * y2;
    y2 = y1;
    y1 = y;
    if (i >= 2000) {
      ambient[i - 2000] = x;
      cavity[i - 2000] = y;
    }
  }
  auto rms = [](const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x * x;
    return std::sqrt(s / static_cast<double>(v.size()));
  };
  const double cavity_gain = 1.0 / rms(cavity);
  auto quantise = [](double x) {
    return static_cast<uint8_t>(std::clamp(std::lround(128.0 + 28.0 * x), 1L, 254L));
  };
  TwoChannel out;
  out.sensing.reserve(samples);
  out.reference.reserve(samples);
  for (std::size_t i = 0; i < samples; ++i) {
    out.sensing.push_back(quantise(0.9 * cavity_gain * cavity[i] + 0.2 * ambient[i]));
    out.reference.push_back(quantise(ambient[i]));
  }
  return out;
}

namespace {

// Welch PSD in dB for bins [first, last] only (the band the peak search needs).
std::vector<double> welchDb(const std::vector<uint8_t>& x, std::size_t nfft, std::size_t first,
                            std::size_t last) {
  const double pi = std::acos(-1.0);
  const std::size_t hop = std::max<std::size_t>(1, static_cast<std::size_t>(nfft * 0.3));
  if (x.size() < nfft) throw std::invalid_argument("resonanceHz: fewer samples than nfft");
  std::vector<double> window(nfft);
  for (std::size_t i = 0; i < nfft; ++i) window[i] = 0.5 - 0.5 * std::cos(2.0 * pi * i / nfft);
  std::vector<double> power(last - first + 1, 0.0);
  std::size_t segments = 0;
  std::vector<double> seg(nfft);
  for (std::size_t start = 0; start + nfft <= x.size(); start += hop, ++segments) {
    double mean = 0.0;
    for (std::size_t i = 0; i < nfft; ++i) mean += x[start + i];
    mean /= static_cast<double>(nfft);
    for (std::size_t i = 0; i < nfft; ++i) seg[i] = (x[start + i] - mean) * window[i];
    for (std::size_t k = first; k <= last; ++k) {
      std::complex<double> acc = 0.0;
      const std::complex<double> step = std::polar(1.0, -2.0 * pi * k / nfft);
      std::complex<double> w = 1.0;
      for (std::size_t i = 0; i < nfft; ++i, w *= step) acc += seg[i] * w;
      power[k - first] += std::norm(acc);
    }
  }
  for (double& p : power) p = 10.0 * std::log10(p / segments + 1e-12);
  return power;
}

}  // namespace

double resonanceHz(const std::vector<uint8_t>& sensing, const std::vector<uint8_t>& reference,
                   double rate_hz, std::size_t nfft, std::size_t smooth_bins, double lo_hz,
                   double hi_hz) {
  const double bin_hz = rate_hz / static_cast<double>(nfft);
  const std::size_t half = smooth_bins / 2;
  const std::size_t lo = static_cast<std::size_t>(lo_hz / bin_hz),
                    hi = static_cast<std::size_t>(hi_hz / bin_hz);
  const std::size_t first = lo - half - 1, last = hi + half + 1;
  const auto s = welchDb(sensing, nfft, first, last), r = welchDb(reference, nfft, first, last);
  std::vector<double> diff(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) diff[i] = s[i] - r[i];
  std::vector<double> smooth(diff.size(), 0.0);
  for (std::size_t i = half; i + half < diff.size(); ++i) {
    for (std::size_t j = i - half; j <= i + half; ++j) smooth[i] += diff[j];
    smooth[i] /= static_cast<double>(smooth_bins);
  }
  std::size_t best = lo - first;
  for (std::size_t i = lo - first; i <= hi - first; ++i)
    if (smooth[i] > smooth[best]) best = i;
  const double ym = smooth[best - 1], y0 = smooth[best], yp = smooth[best + 1];
  const double denom = ym - 2.0 * y0 + yp;
  const double offset = denom != 0.0 ? 0.5 * (ym - yp) / denom : 0.0;
  return (static_cast<double>(first + best) + offset) * bin_hz;
}

}  // namespace seashell_test
