#include "pretouch/seashell/decoder.hpp"

#include <dlfcn.h>
#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>
#include <utility>

#include "pretouch/core/error.hpp"
#include "pretouch/plugin/reading_order.hpp"
#include "pretouch/seashell/synthesizer.hpp"

namespace pretouch::seashell {

namespace {

constexpr double kPi = 3.14159265358979323846;

// FFTW's planner is not thread-safe (executing a plan is): serialise plan creation and
// destruction across decoders.
std::mutex& plannerMutex() {
  static std::mutex m;
  return m;
}

// FFTW keeps its planner and twiddle tables in its own globals until fftw_cleanup(), which would
// undo every plan in the process, this plugin's or not. When the last plugin using FFTW is
// unloaded, the dynamic loader unloads FFTW too and those blocks lose their last pointer: a leak
// at exit for LeakSanitizer, and memory a long-running host that reloads plugins never gets
// back. Keeping FFTW loaded for the life of the process (RTLD_NODELETE on the copy already
// mapped) keeps them reachable and lets later loads reuse them. Called under plannerMutex().
void pinFftw() {
  static bool pinned = false;
  if (pinned) return;
  pinned = true;
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&fftw_execute), &info) != 0 && info.dli_fname)
    dlopen(info.dli_fname, RTLD_LAZY | RTLD_NOLOAD | RTLD_NODELETE);
}

void require(bool ok, const std::string& what) {
  if (!ok) throw Error("seashell decoder: " + what);
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

std::uint32_t bufferTimestampUs(const std::uint8_t* b) {
  return static_cast<std::uint32_t>(b[0]) | static_cast<std::uint32_t>(b[1]) << 8 |
         static_cast<std::uint32_t>(b[2]) << 16 | static_cast<std::uint32_t>(b[3]) << 24;
}

void validate(const DecoderConfig& c) {
  const double nyquist = 0.5 * kSampleRateHz;
  require(c.nfft >= 64 && c.nfft <= 8192 && (c.nfft & (c.nfft - 1)) == 0,
          "nfft must be a power of two in [64, 8192], got " + std::to_string(c.nfft));
  require(c.buffers_per_update >= 1 && c.buffers_per_update <= 1000 &&
              c.buffers_per_update * static_cast<int>(SEASHELL_SAMPLES_PER_BUFFER) >= c.nfft,
          "buffers_per_update x " + std::to_string(SEASHELL_SAMPLES_PER_BUFFER) +
              " samples must cover at least one nfft segment (" + std::to_string(c.nfft) +
              "), got " + std::to_string(c.buffers_per_update) + " buffers");
  require(c.overlap >= 0.0 && c.overlap <= 0.95,
          "overlap must lie in [0, 0.95], got " + num(c.overlap));
  require(c.smoothing_bins >= 1 && c.smoothing_bins % 2 == 1 && c.smoothing_bins < c.nfft / 2,
          "smoothing_bins must be odd, at least 1 and below nfft / 2, got " +
              std::to_string(c.smoothing_bins));
  require(c.peak_min_hz > 0 && c.peak_min_hz < c.peak_max_hz && c.peak_max_hz < nyquist,
          "the peak band must satisfy 0 < peak_min_hz < peak_max_hz < " + num(nyquist) +
              " Hz, got " + num(c.peak_min_hz) + " .. " + num(c.peak_max_hz));
  require(c.process_variance_hz2 > 0 && c.measurement_variance_hz2 > 0,
          "the Kalman variances must be positive, got process " + num(c.process_variance_hz2) +
              " Hz^2, measurement " + num(c.measurement_variance_hz2) + " Hz^2");
  require(c.threshold_hz >= c.peak_min_hz && c.threshold_hz <= c.peak_max_hz,
          "threshold_hz must lie inside the peak band, got " + num(c.threshold_hz));
  require(c.max_clipped_fraction >= 0 && c.max_clipped_fraction <= 1,
          "max_clipped_fraction must lie in [0, 1], got " + num(c.max_clipped_fraction));
  require(c.min_reference_rms_lsb >= 0 && c.min_reference_rms_lsb < 128,
          "min_reference_rms_lsb must lie in [0, 128), got " + num(c.min_reference_rms_lsb));
  require(c.min_prominence_db >= 0,
          "min_prominence_db must not be negative, got " + num(c.min_prominence_db));
}

struct Decoder::Impl {
  DecoderConfig config;
  Calibration calibration;
  int step = 0;  // Welch hop, samples
  double bin_hz = 0.0;
  std::vector<double> window;
  double window_power = 0.0;  // sum of w^2
  double* in = nullptr;
  fftw_complex* out = nullptr;
  fftw_plan plan = nullptr;

  std::vector<double> sensing, reference;  // accepted samples of the update being filled
  int buffers = 0;
  ReadingOrder order;

  bool kalman_ready = false;
  double x_hz = 0.0, p_hz2 = 0.0;

  std::vector<double> psd_s, psd_r, diff, smoothed;

  explicit Impl(const DecoderConfig& c) : config(c), calibration(c.open_pipe_distance_mm) {
    validate(config);
    const int n = config.nfft;
    step = std::max(1, n - static_cast<int>(std::floor(config.overlap * n)));
    bin_hz = kSampleRateHz / n;
    window.resize(n);
    for (int i = 0; i < n; ++i) {
      window[i] =
          0.5 - 0.5 * std::cos(2 * kPi * i / n);  // periodic Hann, as spectral estimators use
      window_power += window[i] * window[i];
    }
    std::lock_guard<std::mutex> lock(plannerMutex());
    pinFftw();
    in = fftw_alloc_real(n);
    out = fftw_alloc_complex(n / 2 + 1);
    if (!in || !out) throw Error("seashell decoder: cannot allocate FFT buffers");
    plan = fftw_plan_dft_r2c_1d(n, in, out, FFTW_ESTIMATE);
    if (!plan)
      throw Error("seashell decoder: FFTW could not plan a " + std::to_string(n) + "-point FFT");
    const std::size_t total =
        static_cast<std::size_t>(config.buffers_per_update) * SEASHELL_SAMPLES_PER_BUFFER;
    sensing.reserve(total);
    reference.reserve(total);
    psd_s.assign(n / 2 + 1, 0.0);
    psd_r.assign(n / 2 + 1, 0.0);
    diff.assign(n / 2 + 1, 0.0);
  }

  ~Impl() {
    std::lock_guard<std::mutex> lock(plannerMutex());
    if (plan) fftw_destroy_plan(plan);
    fftw_free(in);
    fftw_free(out);
  }

  // Welch's averaged, one-sided periodogram in dB (power per Hz of the samples in LSB).
  void welchDb(const std::vector<double>& x, std::vector<double>& psd) {
    const int n = config.nfft, bins = n / 2 + 1;
    std::fill(psd.begin(), psd.end(), 0.0);
    int segments = 0;
    for (std::size_t start = 0; start + n <= x.size(); start += step, ++segments) {
      double mean = 0.0;
      for (int i = 0; i < n; ++i) mean += x[start + i];
      mean /= n;
      for (int i = 0; i < n; ++i) in[i] = (x[start + i] - mean) * window[i];
      fftw_execute(plan);
      for (int k = 0; k < bins; ++k) psd[k] += out[k][0] * out[k][0] + out[k][1] * out[k][1];
    }
    const double scale = 1.0 / (std::max(segments, 1) * kSampleRateHz * window_power);
    for (int k = 0; k < bins; ++k) {
      const double one_sided = (k == 0 || k == bins - 1) ? 1.0 : 2.0;
      psd[k] = 10.0 * std::log10(psd[k] * scale * one_sided + 1e-20);
    }
  }

  DecoderOutput update(DecoderOutput o) {
    double mean = 0.0, power = 0.0;
    for (double v : reference) mean += v;
    mean /= static_cast<double>(reference.size());
    for (double v : reference) power += (v - mean) * (v - mean);
    const double reference_rms = std::sqrt(power / static_cast<double>(reference.size()));
    welchDb(sensing, psd_s);
    welchDb(reference, psd_r);
    sensing.clear();
    reference.clear();
    buffers = 0;
    const int bins = config.nfft / 2 + 1;
    for (int k = 0; k < bins; ++k) diff[k] = psd_s[k] - psd_r[k];
    // Flat moving average by prefix sums; near the ends it averages the bins that exist.
    std::vector<double> prefix(bins + 1, 0.0);
    for (int k = 0; k < bins; ++k) prefix[k + 1] = prefix[k] + diff[k];
    smoothed.assign(bins, 0.0);
    const int half = config.smoothing_bins / 2;
    for (int k = 0; k < bins; ++k) {
      const int lo = std::max(0, k - half), hi = std::min(bins - 1, k + half);
      smoothed[k] = (prefix[hi + 1] - prefix[lo]) / (hi - lo + 1);
    }
    const int kmin = std::max(1, static_cast<int>(std::ceil(config.peak_min_hz / bin_hz)));
    const int kmax = std::min(bins - 2, static_cast<int>(std::floor(config.peak_max_hz / bin_hz)));
    int best = kmin;
    for (int k = kmin; k <= kmax; ++k)
      if (smoothed[k] > smoothed[best]) best = k;
    const double a = smoothed[best - 1], b = smoothed[best], c = smoothed[best + 1];
    const double curvature = a - 2 * b + c;
    double offset = curvature < 0 ? 0.5 * (a - c) / curvature : 0.0;
    offset = std::clamp(offset, -0.5, 0.5);
    o.raw_peak_hz = (best + offset) * bin_hz;
    std::vector<double> band(smoothed.begin() + kmin, smoothed.begin() + kmax + 1);
    std::nth_element(band.begin(), band.begin() + band.size() / 2, band.end());
    o.peak_prominence_db = b - band[band.size() / 2];
    if (reference_rms < config.min_reference_rms_lsb) {
      o.status = DecoderOutput::Status::no_signal;
      o.detail = "too quiet: the reference microphone hears " + num(reference_rms) +
                 " LSB RMS (needs " + num(config.min_reference_rms_lsb) +
                 "); the seashell effect needs ambient sound";
      o.filtered_hz = x_hz;
      return o;
    }
    if (o.peak_prominence_db < config.min_prominence_db) {
      o.status = DecoderOutput::Status::no_signal;
      o.detail = "no resonance: the spectral peak stands only " + num(o.peak_prominence_db) +
                 " dB above the band (needs " + num(config.min_prominence_db) +
                 " dB); too little ambient sound for the seashell effect";
      o.filtered_hz = x_hz;
      return o;
    }
    if (!kalman_ready) {
      x_hz = o.raw_peak_hz;
      p_hz2 = config.measurement_variance_hz2;
      kalman_ready = true;
    } else {
      p_hz2 += config.process_variance_hz2;
      const double gain = p_hz2 / (p_hz2 + config.measurement_variance_hz2);
      x_hz += gain * (o.raw_peak_hz - x_hz);
      p_hz2 *= 1.0 - gain;
    }
    o.status = DecoderOutput::Status::estimate;
    o.filtered_hz = x_hz;
    o.distance_mm = calibration.distanceMm(x_hz);
    o.detected = x_hz < config.threshold_hz;
    return o;
  }
};

Decoder::Decoder(const DecoderConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Decoder::~Decoder() = default;
Decoder::Decoder(Decoder&&) noexcept = default;
Decoder& Decoder::operator=(Decoder&&) noexcept = default;

const std::vector<double>& Decoder::differenceSpectrumDb() const {
  return impl_->smoothed;
}
double Decoder::binWidthHz() const {
  return impl_->bin_hz;
}
const DecoderConfig& Decoder::config() const {
  return impl_->config;
}
const Calibration& Decoder::calibration() const {
  return impl_->calibration;
}

void Decoder::reset() {
  impl_->sensing.clear();
  impl_->reference.clear();
  impl_->buffers = 0;
  impl_->order.reset();
  impl_->kalman_ready = false;
  impl_->smoothed.clear();
}

DecoderOutput Decoder::push(const std::uint8_t* bytes, std::size_t size) {
  Impl& s = *impl_;
  DecoderOutput o;
  o.filtered_hz = s.x_hz;
  if (size != SEASHELL_BUFFER_BYTES || (!bytes && size)) {
    o.status = DecoderOutput::Status::malformed;
    o.detail = "seashell buffer of " + std::to_string(size) + " bytes; expected " +
               std::to_string(SEASHELL_BUFFER_BYTES) + " (4-byte timestamp + " +
               std::to_string(SEASHELL_SAMPLES_PER_BUFFER) +
               " sample pairs): a truncated or foreign message";
    return o;
  }
  const std::uint32_t ts = bufferTimestampUs(bytes);
  o.timestamp_us = ts;
  if (std::string why = s.order.accept(ts, "seashell buffer"); !why.empty()) {
    o.status = DecoderOutput::Status::malformed;
    o.detail = std::move(why);
    return o;
  }

  const std::uint8_t* p = bytes + SEASHELL_TIMESTAMP_BYTES;
  const char* names[SEASHELL_CHANNELS] = {"sensing", "reference"};
  for (unsigned ch = 0; ch < SEASHELL_CHANNELS; ++ch) {
    unsigned zeros = 0, rails = 0;
    bool constant = true;
    const std::uint8_t first = p[ch];
    for (unsigned i = 0; i < SEASHELL_SAMPLES_PER_BUFFER; ++i) {
      const std::uint8_t v = p[SEASHELL_CHANNELS * i + ch];
      zeros += v == 0;
      rails += v == 0 || v == 255;
      constant = constant && v == first;
    }
    std::string why;
    if (zeros == SEASHELL_SAMPLES_PER_BUFFER)
      why = std::string("every ") + names[ch] +
            " sample is zero: the fingertip is unpowered or not answering";
    else if (rails > s.config.max_clipped_fraction * SEASHELL_SAMPLES_PER_BUFFER)
      why = std::to_string(rails) + " of " + std::to_string(SEASHELL_SAMPLES_PER_BUFFER) + " " +
            names[ch] +
            " samples at the rails (0 or 255): the amplifier clips (too loud, or amplifier gain "
            "too high)";
    else if (constant)
      why = std::string("the ") + names[ch] + " channel is stuck at " + std::to_string(first) +
            ": microphone or converter dead";
    if (!why.empty()) {
      // The next update must be made of contiguous good audio: start it afresh.
      s.sensing.clear();
      s.reference.clear();
      s.buffers = 0;
      o.status = DecoderOutput::Status::no_signal;
      o.detail = why;
      return o;
    }
  }
  for (unsigned i = 0; i < SEASHELL_SAMPLES_PER_BUFFER; ++i) {
    s.sensing.push_back(static_cast<double>(p[SEASHELL_CHANNELS * i + SEASHELL_CHANNEL_SENSING]));
    s.reference.push_back(
        static_cast<double>(p[SEASHELL_CHANNELS * i + SEASHELL_CHANNEL_REFERENCE]));
  }
  if (++s.buffers < s.config.buffers_per_update) {
    o.status = DecoderOutput::Status::warming_up;
    o.detail = "buffer " + std::to_string(s.buffers) + " of " +
               std::to_string(s.config.buffers_per_update) + " for the next estimate";
    return o;
  }
  return s.update(o);
}

}  // namespace pretouch::seashell
