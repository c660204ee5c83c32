#pragma once

#include <cstdint>
#include <memory>

#include "pretouch/plugin/pretouch_sensor.hpp"
#include "pretouch/seashell/calibration.hpp"
#include "pretouch/seashell/decoder.hpp"
#include "pretouch/seashell/synthesizer.hpp"

namespace pretouch::seashell {

/// The seashell pretouch sensor model (the `seashell` plugin). Frames: the sensor frame has its
/// origin at the cavity opening and z out of the fingertip.
///  - Forward model: the nearest true surface inside a narrow cone around z (transparent
///    surfaces count: sound reflects off glass) sets the cavity's resonance by the calibration;
///    a Synthesizer turns it into gripper buffers.
///  - Signal processing: a Decoder per probe.
///  - Inverse model: on a detection, the cells of the aperture's footprint at the estimated
///    distance get p_hit; without one, every cell of the footprint within range_m gets p_miss.
/// Immutable after construction; const methods are thread-safe.
class SeashellSensor final : public PretouchSensor {
 public:
  /// Throws pretouch::Error if the parameters contradict each other (e.g. a threshold whose
  /// distance lies beyond the sensing range).
  explicit SeashellSensor(const ParamSet& params);
  static ParamSchema schema();

  double readingPeriod_s() const override;
  double sensingRange_m() const override { return s_.range_m; }
  std::unique_ptr<PretouchSource> makeSource(std::uint64_t seed) const override;
  std::unique_ptr<PretouchDecoder> makeDecoder() const override;
  std::size_t integrate(const PretouchMeasurement& m, OccupancyMap& map) const override;

  const DecoderConfig& decoderConfig() const { return s_.decoder; }
  const SynthesizerConfig& synthesizerConfig() const { return s_.synth; }
  const Calibration& calibration() const { return calibration_; }

 private:
  /// The parameters, each declared once (see ParamBinder): the map update's, and the decoder's
  /// and the synthesiser's bound to their own configs.
  struct Settings {
    Settings();
    double range_m = 0.004, aperture_radius_m = 0.002, support_radius_m = 0.015,
           cone_half_angle_rad = 0.15, p_hit = 0.95, p_miss = 0.48;
    double open_pipe_distance_m = 0.011;
    DecoderConfig decoder;
    SynthesizerConfig synth;
    void bind(ParamBinder& b);
  };
  Settings s_;
  Calibration calibration_;
};

/// Converts a seashell stamp in seconds to the gripper's 32-bit microsecond counter (wrapping).
std::uint32_t timestampUs(double stamp_s);

}  // namespace pretouch::seashell
