#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pretouch/seashell/calibration.hpp"
#include "pretouch/seashell/wire_protocol.h"

namespace pretouch::seashell {

/// The signal chain's settings (defaults: the authors' host code).
struct DecoderConfig {
  int buffers_per_update = SEASHELL_BUFFERS_PER_UPDATE;  ///< 6 x 254 = 1524 samples per channel.
  int nfft = 1024;              ///< Welch segment length, samples (a power of two).
  double overlap = 0.7;         ///< Welch segment overlap, fraction.
  int smoothing_bins = 61;      ///< Flat moving average over the difference spectrum (odd).
  double peak_min_hz = 6000.0;  ///< Band searched for the resonance.
  double peak_max_hz = 12000.0;
  double process_variance_hz2 = 10.0;       ///< Kalman: 1e-5 kHz^2 per update.
  double measurement_variance_hz2 = 400.0;  ///< Kalman: (0.02 kHz)^2.
  double threshold_hz = 8650.0;        ///< Detection below this filtered frequency (about 2.4 mm).
  double max_clipped_fraction = 0.02;  ///< Samples at 0 or 255 beyond which a buffer is clipped.
  /// A peak less prominent than this (smoothed dB above the band's median) is not a resonance:
  /// the update reports no_signal and the filter keeps its state.
  double min_prominence_db = 3.0;
  /// Below this RMS of the reference channel the room is too quiet for the seashell effect
  /// (no_signal); microphone and converter noise alone are below 1 LSB.
  double min_reference_rms_lsb = 3.0;
  double open_pipe_distance_mm = 11.0;  ///< Calibration saturation, see Calibration.
};

/// Throws pretouch::Error naming the field if a value cannot work.
void validate(const DecoderConfig& config);

/// What one gripper buffer did to the decoder.
struct DecoderOutput {
  enum class Status {
    estimate,    ///< This buffer completed an update: the fields below are fresh.
    warming_up,  ///< Buffer accepted; not enough data for the next update yet.
    malformed,   ///< Buffer rejected (size, timestamp); see detail.
    no_signal,   ///< Buffer well-formed but unusable (all zero, clipped, dead channel); see detail.
  };
  Status status = Status::warming_up;
  std::string detail;
  double raw_peak_hz = 0.0;         ///< Peak of this update's difference spectrum.
  double filtered_hz = 0.0;         ///< Kalman estimate after this update.
  double distance_mm = 0.0;         ///< filtered_hz through the calibration.
  double peak_prominence_db = 0.0;  ///< Peak height above the band's median, smoothed dB.
  bool detected = false;            ///< filtered_hz below the threshold.
  std::uint32_t timestamp_us = 0;   ///< Of the buffer that produced this output.
};

/// Host-side signal processing of the seashell fingertip: gripper buffers in, resonance and
/// distance out. Per update (every `buffers_per_update` accepted buffers): Welch power spectra of
/// both channels (Hann, nfft, overlap; in dB), sensing minus reference, a flat moving average,
/// the maximum in [peak_min_hz, peak_max_hz] refined by a parabola through its neighbours, a 1-D
/// Kalman filter (random walk), the calibration, and the threshold. The FFT plan is made once,
/// at construction. Stateful and not thread-safe; one per probe. Move-only.
class Decoder {
 public:
  explicit Decoder(const DecoderConfig& config = {});
  ~Decoder();
  Decoder(Decoder&&) noexcept;
  Decoder& operator=(Decoder&&) noexcept;

  DecoderOutput push(const std::uint8_t* bytes, std::size_t size);
  DecoderOutput push(const std::vector<std::uint8_t>& bytes) {
    return push(bytes.data(), bytes.size());
  }

  /// Forgets buffered samples, the filter and the last timestamp.
  void reset();

  /// The smoothed difference spectrum (dB) of the last update, one value per FFT bin from 0 Hz
  /// in steps of binWidthHz(); empty before the first update. For plots and tests.
  const std::vector<double>& differenceSpectrumDb() const;
  double binWidthHz() const;
  const DecoderConfig& config() const;
  const Calibration& calibration() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Reads the little-endian timestamp at the start of a buffer (which must hold 4 bytes).
std::uint32_t bufferTimestampUs(const std::uint8_t* bytes);

}  // namespace pretouch::seashell
