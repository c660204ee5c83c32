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
  double sensingRange_m() const override { return range_m_; }
  std::unique_ptr<PretouchSource> makeSource(std::uint64_t seed) const override;
  std::unique_ptr<PretouchDecoder> makeDecoder() const override;
  std::size_t integrate(const PretouchMeasurement& m, OccupancyMap& map) const override;

  const DecoderConfig& decoderConfig() const { return decoder_; }
  const SynthesizerConfig& synthesizerConfig() const { return synth_; }
  const Calibration& calibration() const { return calibration_; }

 private:
  double range_m_, aperture_radius_m_, support_radius_m_, cone_half_angle_rad_, p_hit_, p_miss_;
  DecoderConfig decoder_;
  SynthesizerConfig synth_;
  Calibration calibration_;
};

/// Converts a seashell stamp in seconds to the gripper's 32-bit microsecond counter (wrapping).
std::uint32_t timestampUs(double stamp_s);

}  // namespace pretouch::seashell
