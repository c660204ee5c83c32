#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "pretouch/core/error.hpp"
#include "pretouch/seashell/decoder.hpp"
#include "pretouch/seashell/synthesizer.hpp"

using namespace pretouch::seashell;
using Status = DecoderOutput::Status;

namespace {

constexpr std::uint32_t kBufferUs = SEASHELL_SAMPLES_PER_BUFFER * SEASHELL_SAMPLE_PERIOD_US;

/// The estimates of `updates` consecutive updates of a fingertip held at `distance_mm`.
std::vector<DecoderOutput> holdAt(double distance_mm, std::uint64_t seed, int updates,
                                  const SynthesizerConfig& sc = {}, const DecoderConfig& dc = {}) {
  Synthesizer synth(sc, seed);
  Decoder decoder(dc);
  const double f = decoder.calibration().frequencyHz(distance_mm);
  std::vector<DecoderOutput> out;
  std::uint32_t ts = 1000 + static_cast<std::uint32_t>(seed);
  while (static_cast<int>(out.size()) < updates) {
    const auto o = decoder.push(synth.buffer(f, ts));
    ts += kBufferUs;
    EXPECT_TRUE(o.status == Status::estimate || o.status == Status::warming_up) << o.detail;
    if (o.status == Status::estimate) out.push_back(o);
    if (o.status != Status::estimate && o.status != Status::warming_up) break;
  }
  return out;
}

}  // namespace

TEST(SeashellDecoder, RecoversTheResonanceWithin50Hz) {
  const Calibration cal;
  double worst_filtered = 0.0, sum_sq_raw = 0.0;
  int raw_n = 0;
  for (double d = 0.5; d <= 10.5; d += 0.5) {
    const double truth = cal.frequencyHz(d);
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const auto est = holdAt(d, seed, 15);
      ASSERT_EQ(est.size(), 15u);
      for (const auto& e : est)
        sum_sq_raw += (e.raw_peak_hz - truth) * (e.raw_peak_hz - truth), ++raw_n;
      const double err = std::abs(est.back().filtered_hz - truth);
      worst_filtered = std::max(worst_filtered, err);
      EXPECT_LT(err, 50.0) << "distance " << d << " mm, truth " << truth << " Hz, seed " << seed;
    }
  }
  std::printf("resonance: worst filtered error %.1f Hz, raw per-update RMS error %.1f Hz\n",
              worst_filtered, std::sqrt(sum_sq_raw / raw_n));
}

TEST(SeashellDecoder, DistanceWithinHalfAMillimetreFrom1To6mm) {
  double worst = 0.0;
  for (double d = 1.0; d <= 6.0 + 1e-9; d += 0.25)
    for (std::uint64_t seed = 100; seed < 110; ++seed) {
      const auto est = holdAt(d, seed, 15);
      ASSERT_FALSE(est.empty());
      const double err = std::abs(est.back().distance_mm - d);
      worst = std::max(worst, err);
      EXPECT_LT(err, 0.5) << "distance " << d << " mm, seed " << seed;
    }
  std::printf("distance: worst error over 1-6 mm %.3f mm\n", worst);
}

namespace {

// Every update of many seeded runs counts, from the first estimate on.
void expectDetectionRates(const SynthesizerConfig& sc, const char* label) {
  int near_total = 0, near_hits = 0, far_total = 0, far_hits = 0;
  std::uint64_t seed = 1000;
  for (double d : {0.5, 1.0, 1.5, 2.0})
    for (int run = 0; run < 40; ++run)
      for (const auto& e : holdAt(d, ++seed, 8, sc)) near_total++, near_hits += e.detected;
  for (double d : {8.0, 9.0, 10.0, 12.0, std::numeric_limits<double>::infinity()})
    for (int run = 0; run < 32; ++run)
      for (const auto& e : holdAt(d, ++seed, 8, sc)) far_total++, far_hits += e.detected;
  const double rate = static_cast<double>(near_hits) / near_total;
  const double false_rate = static_cast<double>(far_hits) / far_total;
  std::printf(
      "detection (%s): %.2f %% of %d updates at <= 2 mm; false %.2f %% of %d updates at >= 8 mm\n",
      label, 100 * rate, near_total, 100 * false_rate, far_total);
  EXPECT_GE(rate, 0.99);
  EXPECT_LE(false_rate, 0.01);
}

}  // namespace

TEST(SeashellDecoder, DetectsNearSurfacesAndNotFarOnes) {
  expectDetectionRates({}, "default noise");
}

TEST(SeashellDecoder, DetectionSurvivesMoreNoiseAndLessAmbientSound) {
  SynthesizerConfig noisy;
  noisy.electronic_noise_lsb = 1.5;
  noisy.ambient_rms_lsb = 8.0;
  expectDetectionRates(noisy, "3x electronic noise, 2/3 ambient");
}

TEST(SeashellDecoder, WarmsUpUntilSixBuffersThenEstimates) {
  Synthesizer synth({}, 5);
  Decoder decoder;
  for (unsigned i = 0; i < 3 * SEASHELL_BUFFERS_PER_UPDATE; ++i) {
    const auto o = decoder.push(synth.buffer(9000.0, 10 + i * kBufferUs));
    const bool last = (i + 1) % SEASHELL_BUFFERS_PER_UPDATE == 0;
    EXPECT_EQ(o.status, last ? Status::estimate : Status::warming_up) << i;
    if (!last) {
      EXPECT_FALSE(o.detected);
    }
  }
  EXPECT_EQ(decoder.differenceSpectrumDb().size(), 513u);
}

TEST(SeashellDecoder, MalformedBuffersGiveAClearStatusAndNeverADetection) {
  Decoder decoder;
  // Prime with a close surface so that a detection would be the easy wrong answer.
  Synthesizer synth({}, 9);
  std::uint32_t ts = 5000;
  const double close_hz = decoder.calibration().frequencyHz(1.0);
  DecoderOutput last;
  for (int i = 0; i < 12; ++i, ts += kBufferUs) last = decoder.push(synth.buffer(close_hz, ts));
  ASSERT_EQ(last.status, Status::estimate);
  ASSERT_TRUE(last.detected);

  auto expect = [](const DecoderOutput& o, Status s, const char* word) {
    EXPECT_EQ(o.status, s) << o.detail;
    EXPECT_FALSE(o.detected);
    EXPECT_NE(o.detail.find(word), std::string::npos) << o.detail;
  };
  auto good = synth.buffer(close_hz, ts);
  expect(decoder.push(good.data(), good.size() - 1), Status::malformed, "511 bytes");
  auto longer = good;
  longer.push_back(7);
  expect(decoder.push(longer), Status::malformed, "513 bytes");
  expect(decoder.push(nullptr, 0), Status::malformed, "0 bytes");
  ASSERT_NE(decoder.push(good).status, Status::malformed);
  expect(decoder.push(good), Status::malformed, "repeated");
  expect(decoder.push(synth.buffer(close_hz, ts - 100)), Status::malformed, "not after");

  std::vector<std::uint8_t> zero(SEASHELL_BUFFER_BYTES, 0);
  ts += kBufferUs;
  zero[0] = static_cast<std::uint8_t>(ts), zero[1] = static_cast<std::uint8_t>(ts >> 8),
  zero[2] = static_cast<std::uint8_t>(ts >> 16), zero[3] = static_cast<std::uint8_t>(ts >> 24);
  expect(decoder.push(zero), Status::no_signal, "zero");
  std::vector<std::uint8_t> all_zero(SEASHELL_BUFFER_BYTES, 0);  // timestamp zero too: out of order
  expect(decoder.push(all_zero), Status::malformed, "not after");

  // Clipped: a loud sensing channel that hits both rails.
  SynthesizerConfig loud;
  loud.ambient_rms_lsb = 90.0;
  Synthesizer blaring(loud, 3);
  ts += kBufferUs;
  expect(decoder.push(blaring.buffer(close_hz, ts)), Status::no_signal, "rails");
  // A stuck channel.
  ts += kBufferUs;
  auto stuck = synth.buffer(close_hz, ts);
  for (unsigned i = 0; i < SEASHELL_SAMPLES_PER_BUFFER; ++i)
    stuck[SEASHELL_TIMESTAMP_BYTES + 2 * i + SEASHELL_CHANNEL_REFERENCE] = 131;
  expect(decoder.push(stuck), Status::no_signal, "stuck");
  // Every bad buffer above was between two updates: none of them may have produced one.
}

TEST(SeashellDecoder, AcceptsATimestampThatWraps) {
  Decoder decoder;
  Synthesizer synth({}, 4);
  std::uint32_t ts = 0xffffffffu - 2 * kBufferUs;
  int estimates = 0;
  for (int i = 0; i < 12; ++i, ts += kBufferUs) {
    const auto o = decoder.push(synth.buffer(9000.0, ts));
    EXPECT_NE(o.status, Status::malformed) << o.detail;
    estimates += o.status == Status::estimate;
  }
  EXPECT_EQ(estimates, 2);
}

TEST(SeashellDecoder, SilenceIsNoSignalNotADetection) {
  SynthesizerConfig quiet;
  quiet.ambient_rms_lsb = 0.0;
  quiet.electronic_noise_lsb = 2.0;
  Synthesizer synth(quiet, 8);
  Decoder decoder;
  int no_signal = 0;
  for (int i = 0; i < 60; ++i) {
    const auto o = decoder.push(synth.buffer(7000.0, 77 + i * kBufferUs));
    EXPECT_FALSE(o.detected);
    no_signal += o.status == Status::no_signal;
  }
  EXPECT_GE(no_signal, 9);  // of 10 updates
}

TEST(SeashellDecoder, RefusesAConfigurationThatCannotWork) {
  DecoderConfig c;
  c.nfft = 1000;
  EXPECT_THROW(Decoder{c}, pretouch::Error);
  c = {};
  c.buffers_per_update = 4;  // 1016 samples < nfft
  EXPECT_THROW(Decoder{c}, pretouch::Error);
  c = {};
  c.smoothing_bins = 60;
  EXPECT_THROW(Decoder{c}, pretouch::Error);
  c = {};
  c.peak_min_hz = 13000;
  EXPECT_THROW(Decoder{c}, pretouch::Error);
}

TEST(SeashellSynthesizer, IsDeterministicForASeedAndContinuous) {
  Synthesizer a({}, 42), b({}, 42), c({}, 43);
  const auto a1 = a.buffer(9000, 0), b1 = b.buffer(9000, 0), c1 = c.buffer(9000, 0);
  EXPECT_EQ(a1, b1);
  EXPECT_NE(a1, c1);
  Synthesizer copy = a;  // a copy continues the same recording
  EXPECT_EQ(a.buffer(9100, kBufferUs), copy.buffer(9100, kBufferUs));
  // Layout: little-endian timestamp, then interleaved pairs around mid-scale.
  const auto buf = a.buffer(9000, 0x01020304u);
  EXPECT_EQ(bufferTimestampUs(buf.data()), 0x01020304u);
  EXPECT_EQ(buf[0], 0x04);
  double mean_s = 0, mean_r = 0, var_r = 0;
  for (unsigned i = 0; i < SEASHELL_SAMPLES_PER_BUFFER; ++i) {
    mean_s += buf[4 + 2 * i];
    mean_r += buf[5 + 2 * i];
  }
  mean_s /= SEASHELL_SAMPLES_PER_BUFFER, mean_r /= SEASHELL_SAMPLES_PER_BUFFER;
  for (unsigned i = 0; i < SEASHELL_SAMPLES_PER_BUFFER; ++i)
    var_r += std::pow(buf[5 + 2 * i] - mean_r, 2);
  EXPECT_NEAR(mean_s, 128.0, 6.0);
  EXPECT_NEAR(mean_r, 128.0, 6.0);
  // Reference RMS: ambient 12 LSB plus a little electronic noise, within the scatter of one buffer.
  EXPECT_NEAR(std::sqrt(var_r / SEASHELL_SAMPLES_PER_BUFFER), 12.0, 3.0);
}

TEST(SeashellSynthesizer, ShapesOnlyTheSensingChannel) {
  // The difference spectrum peaks at the resonance and is flat far from it.
  Synthesizer synth({}, 11);
  Decoder decoder;
  for (unsigned i = 0; i < SEASHELL_BUFFERS_PER_UPDATE * 4; ++i)
    decoder.push(synth.buffer(8000.0, 1 + i * kBufferUs));
  const auto& s = decoder.differenceSpectrumDb();
  const double df = decoder.binWidthHz();
  const double at_peak = s[static_cast<int>(8000 / df)];
  EXPECT_GT(at_peak, s[static_cast<int>(11500 / df)] + 3.0);
  EXPECT_GT(at_peak, s[static_cast<int>(5000 / df)] + 3.0);
  EXPECT_NEAR(s[static_cast<int>(15000 / df)], 0.0, 1.5);  // outside the band: noise against noise
  EXPECT_THROW(synth.buffer(20000.0, 0), pretouch::Error);
  SynthesizerConfig bad;
  bad.ambient_low_hz = 13000;
  EXPECT_THROW(Synthesizer(bad, 1), pretouch::Error);
}
