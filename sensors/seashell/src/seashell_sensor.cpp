#include "pretouch/seashell/seashell_sensor.hpp"
#include "pretouch/map/aperture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "pretouch/core/error.hpp"

namespace pretouch::seashell {

namespace {

// How far the forward model looks for a surface: well past the open-pipe distance, so the
// resonance saturates smoothly instead of at an arbitrary cut.
constexpr double kForwardLookahead_m = 0.05;

class SeashellSource final : public PretouchSource {
 public:
  SeashellSource(const SynthesizerConfig& synth, const Calibration& cal, double half_angle_rad,
                 std::uint64_t seed)
      : synth_(synth, seed), calibration_(cal), half_angle_rad_(half_angle_rad) {}

  RawReading read(const GroundTruth& world, const Pose& world_T_sensor, double stamp_s) override {
    const Vec3 origin = world_T_sensor.translation();
    const Vec3 z = world_T_sensor.linear().col(2).normalized();
    const RayHit hit = world.nearestInCone(origin, z, half_angle_rad_, kForwardLookahead_m);
    const double distance_mm =
        hit.hit ? 1000.0 * hit.distance_m : std::numeric_limits<double>::infinity();
    RawReading r;
    r.stamp_s = stamp_s;
    r.world_T_sensor = world_T_sensor;
    r.bytes = synth_.buffer(calibration_.frequencyHz(distance_mm), timestampUs(stamp_s));
    return r;
  }

 private:
  Synthesizer synth_;
  Calibration calibration_;
  double half_angle_rad_;
};

class SeashellDecoder final : public PretouchDecoder {
 public:
  explicit SeashellDecoder(const DecoderConfig& c) : decoder_(c) {}

  PretouchMeasurement push(const RawReading& reading) override {
    const DecoderOutput o = decoder_.push(reading.bytes);
    PretouchMeasurement m;
    m.world_T_sensor = reading.world_T_sensor;
    m.stamp_s = reading.stamp_s;
    m.signal = o.status == DecoderOutput::Status::estimate ? o.filtered_hz : o.raw_peak_hz;
    switch (o.status) {
      case DecoderOutput::Status::estimate:
        m.status = PretouchMeasurement::Status::ok;
        m.detected = o.detected;
        m.distance_m = 1e-3 * o.distance_mm;
        break;
      case DecoderOutput::Status::warming_up:
        m.status = PretouchMeasurement::Status::warming_up;
        break;
      case DecoderOutput::Status::malformed:
        m.status = PretouchMeasurement::Status::malformed;
        break;
      case DecoderOutput::Status::no_signal:
        m.status = PretouchMeasurement::Status::no_signal;
        break;
    }
    if (m.status != PretouchMeasurement::Status::ok) m.detail = o.detail;
    return m;
  }

 private:
  Decoder decoder_;
};

}  // namespace

std::uint32_t timestampUs(double stamp_s) {
  if (!std::isfinite(stamp_s)) throw Error("seashell: reading stamp is not a finite time");
  const long long us = std::llround(stamp_s * 1e6);
  return static_cast<std::uint32_t>(static_cast<unsigned long long>(us) & 0xffffffffull);
}

ParamSchema SeashellSensor::schema() {
  return {
      realParam("range_m", 0.004, "m", 0.0005, 0.02,
                "Sensing range in front of the opening updated by the inverse model"),
      realParam("aperture_radius_m", 0.002, "m", 0.0, 0.01,
                "Radius of the opening's footprint on the map"),
      realParam("support_radius_m", 0.015, "m", 0.0, 0.05,
                "A detection also raises the possibly-occupied cells within this radius, decaying "
                "to 0 at it (the fingertip's width; 0: only the footprint)"),
      realParam("cone_half_angle_rad", 0.15, "rad", 0.001, 1.0,
                "Half angle of the cone in which the forward model finds the nearest surface"),
      realParam("p_hit", 0.95, "", 0.5, 0.999,
                "Occupancy probability written at a detected surface"),
      realParam("p_miss", 0.48, "", 0.001, 0.5,
                "Occupancy probability written within range without a detection"),
      realParam("threshold_hz", 9300.0, "Hz", 6000.0, 12000.0,
                "Detection when the filtered resonance falls below this (9300 Hz is about 4 mm, "
                "the paper's sensing range; the authors' code used 8650 Hz, about 2.4 mm)"),
      intParam("buffers_per_update", SEASHELL_BUFFERS_PER_UPDATE, 1, 1000,
               "Gripper buffers (254 samples each) per spectral estimate"),
      intParam("nfft", 1024, 64, 8192, "Welch segment length in samples (power of two)"),
      realParam("overlap", 0.7, "", 0.0, 0.95, "Welch segment overlap fraction"),
      intParam("smoothing_bins", 61, 1, 4095,
               "Flat moving-average width over the difference spectrum (odd)"),
      realParam("peak_min_hz", 6000.0, "Hz", 100.0, 17000.0,
                "Lower edge of the resonance search band"),
      realParam("peak_max_hz", 12000.0, "Hz", 100.0, 17000.0,
                "Upper edge of the resonance search band"),
      realParam("process_variance_hz2", 10.0, "Hz^2", 1e-6, 1e8,
                "Kalman random-walk variance per update"),
      realParam("measurement_variance_hz2", 400.0, "Hz^2", 1e-6, 1e8,
                "Kalman variance of one peak estimate"),
      realParam("min_reference_rms_lsb", 3.0, "LSB", 0.0, 127.0,
                "Below this reference-channel RMS the room is too quiet for the seashell effect "
                "(no_signal)"),
      realParam(
          "min_prominence_db", 3.0, "dB", 0.0, 40.0,
          "A peak less prominent than this above the band's median is no resonance (no_signal)"),
      realParam("max_clipped_fraction", 0.02, "", 0.0, 1.0,
                "Fraction of samples at 0 or 255 that makes a buffer clipped"),
      realParam("open_pipe_distance_m", 0.011, "m", 0.002, 0.0145,
                "Distance beyond which the resonance stays at the open-pipe frequency"),
      realParam("ambient_rms_lsb", 12.0, "LSB", 0.0, 100.0,
                "Simulation: RMS of the ambient sound at the reference microphone"),
      realParam("ambient_low_hz", 5500.0, "Hz", 100.0, 17000.0,
                "Simulation: lower edge of the ambient noise band"),
      realParam("ambient_high_hz", 12500.0, "Hz", 100.0, 17000.0,
                "Simulation: upper edge of the ambient noise band"),
      realParam("electronic_noise_lsb", 0.5, "LSB", 0.0, 50.0,
                "Simulation: independent noise per channel (RMS)"),
      realParam("resonance_q", 5.0, "", 0.5, 100.0, "Simulation: quality factor of the cavity"),
      realParam("resonance_gain_db", 14.0, "dB", 0.0, 40.0,
                "Simulation: amplification at the resonance"),
  };
}

SeashellSensor::SeashellSensor(const ParamSet& p)
    : range_m_(p.real("range_m")),
      aperture_radius_m_(p.real("aperture_radius_m")),
      support_radius_m_(p.real("support_radius_m")),
      cone_half_angle_rad_(p.real("cone_half_angle_rad")),
      p_hit_(p.real("p_hit")),
      p_miss_(p.real("p_miss")),
      calibration_(1000.0 * p.real("open_pipe_distance_m")) {
  decoder_.buffers_per_update = static_cast<int>(p.integer("buffers_per_update"));
  decoder_.nfft = static_cast<int>(p.integer("nfft"));
  decoder_.overlap = p.real("overlap");
  decoder_.smoothing_bins = static_cast<int>(p.integer("smoothing_bins"));
  decoder_.peak_min_hz = p.real("peak_min_hz");
  decoder_.peak_max_hz = p.real("peak_max_hz");
  decoder_.process_variance_hz2 = p.real("process_variance_hz2");
  decoder_.measurement_variance_hz2 = p.real("measurement_variance_hz2");
  decoder_.threshold_hz = p.real("threshold_hz");
  decoder_.min_prominence_db = p.real("min_prominence_db");
  decoder_.min_reference_rms_lsb = p.real("min_reference_rms_lsb");
  decoder_.max_clipped_fraction = p.real("max_clipped_fraction");
  decoder_.open_pipe_distance_mm = 1000.0 * p.real("open_pipe_distance_m");
  synth_.ambient_rms_lsb = p.real("ambient_rms_lsb");
  synth_.ambient_low_hz = p.real("ambient_low_hz");
  synth_.ambient_high_hz = p.real("ambient_high_hz");
  synth_.electronic_noise_lsb = p.real("electronic_noise_lsb");
  synth_.resonance_q = p.real("resonance_q");
  synth_.resonance_gain_db = p.real("resonance_gain_db");
  // The synthesiser tunes its resonator for the host's smoothing (see SynthesizerConfig).
  synth_.smoothing_half_width_hz =
      (decoder_.smoothing_bins / 2 + 0.5) * kSampleRateHz / decoder_.nfft;
  validate(decoder_);
  validate(synth_);
  const double threshold_m = 1e-3 * calibration_.distanceMm(decoder_.threshold_hz);
  if (threshold_m > range_m_)
    throw Error("seashell: threshold_hz " + std::to_string(decoder_.threshold_hz) + " Hz means " +
                std::to_string(1000 * threshold_m) + " mm, beyond range_m " +
                std::to_string(1000 * range_m_) +
                " mm, so detections would fall outside the cells the sensor updates; lower "
                "threshold_hz or raise range_m");
  if (decoder_.threshold_hz >= calibration_.openPipeFrequencyHz())
    throw Error("seashell: threshold_hz " + std::to_string(decoder_.threshold_hz) +
                " Hz is at or above the open-pipe frequency " +
                std::to_string(calibration_.openPipeFrequencyHz()) +
                " Hz, so the sensor would always detect; lower it");
}

double SeashellSensor::readingPeriod_s() const {
  return SEASHELL_SAMPLES_PER_BUFFER * SEASHELL_SAMPLE_PERIOD_US * 1e-6;
}

std::unique_ptr<PretouchSource> SeashellSensor::makeSource(std::uint64_t seed) const {
  return std::make_unique<SeashellSource>(synth_, calibration_, cone_half_angle_rad_, seed);
}

std::unique_ptr<PretouchDecoder> SeashellSensor::makeDecoder() const {
  return std::make_unique<SeashellDecoder>(decoder_);
}

std::size_t SeashellSensor::integrate(const PretouchMeasurement& m, OccupancyMap& map) const {
  return integrateApertureMeasurement(m, aperture_radius_m_, range_m_, p_hit_, p_miss_,
                                      support_radius_m_, map);
}

}  // namespace pretouch::seashell
