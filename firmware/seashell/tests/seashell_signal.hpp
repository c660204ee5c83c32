// A seashell-like test signal and a small spectral estimate of it, for the firmware-in-the-loop
// test. The reference microphone hears ambient (white, Gaussian) noise; the sensing microphone
// hears the same noise through the cavity's resonance (a two-pole resonator at `resonance_hz`)
// plus a little of the direct noise. Both are quantised like the fingertip's 8-bit ADC.
#pragma once

#include <cstdint>
#include <vector>

namespace seashell_test {

struct TwoChannel {
  std::vector<uint8_t> sensing;
  std::vector<uint8_t> reference;
};

// `samples` per channel at the per-channel rate `rate_hz`; deterministic for a given seed.
TwoChannel synthesise(std::size_t samples, double rate_hz, double resonance_hz, double q,
                      uint32_t seed);

// Resonance estimate from the two channels: Welch PSD (Hann, `nfft`, 70 % overlap) of each, in
// dB, sensing minus reference, smoothed over `smooth_bins`, peak in [lo_hz, hi_hz] refined by a
// parabola through the three bins around it.
double resonanceHz(const std::vector<uint8_t>& sensing, const std::vector<uint8_t>& reference,
                   double rate_hz, std::size_t nfft = 1024, std::size_t smooth_bins = 9,
                   double lo_hz = 6000.0, double hi_hz = 12000.0);

}  // namespace seashell_test
