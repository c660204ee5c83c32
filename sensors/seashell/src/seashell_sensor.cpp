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

void SeashellSensor::Settings::bind(ParamBinder& b) {
  b.real("range_m", range_m, "m", 0.0005, 0.02,
         "Sensing range in front of the opening updated by the inverse model");
  b.real("aperture_radius_m", aperture_radius_m, "m", 0.0, 0.01,
         "Radius of the opening's footprint on the map");
  b.real("support_radius_m", support_radius_m, "m", 0.0, 0.05,
         "A detection also raises the possibly-occupied cells within this radius, decaying "
         "to 0 at it (the fingertip's width; 0: only the footprint)");
  b.real("cone_half_angle_rad", cone_half_angle_rad, "rad", 0.001, 1.0,
         "Half angle of the cone in which the forward model finds the nearest surface");
  b.real("p_hit", p_hit, "", 0.5, 0.999, "Occupancy probability written at a detected surface");
  b.real("p_miss", p_miss, "", 0.001, 0.5,
         "Occupancy probability written within range without a detection");
  b.real("threshold_hz", decoder.threshold_hz, "Hz", 6000.0, 12000.0,
         "Detection when the filtered resonance falls below this (9300 Hz is about 4 mm, "
         "the paper's sensing range; the authors' code used 8650 Hz, about 2.4 mm)");
  b.integer("buffers_per_update", decoder.buffers_per_update, 1, 1000,
            "Gripper buffers (254 samples each) per spectral estimate");
  b.integer("nfft", decoder.nfft, 64, 8192, "Welch segment length in samples (power of two)");
  b.real("overlap", decoder.overlap, "", 0.0, 0.95, "Welch segment overlap fraction");
  b.integer("smoothing_bins", decoder.smoothing_bins, 1, 4095,
            "Flat moving-average width over the difference spectrum (odd)");
  b.real("peak_min_hz", decoder.peak_min_hz, "Hz", 100.0, 17000.0,
         "Lower edge of the resonance search band");
  b.real("peak_max_hz", decoder.peak_max_hz, "Hz", 100.0, 17000.0,
         "Upper edge of the resonance search band");
  b.real("process_variance_hz2", decoder.process_variance_hz2, "Hz^2", 1e-6, 1e8,
         "Kalman random-walk variance per update");
  b.real("measurement_variance_hz2", decoder.measurement_variance_hz2, "Hz^2", 1e-6, 1e8,
         "Kalman variance of one peak estimate");
  b.real("min_reference_rms_lsb", decoder.min_reference_rms_lsb, "LSB", 0.0, 127.0,
         "Below this reference-channel RMS the room is too quiet for the seashell effect "
         "(no_signal)");
  b.real("min_prominence_db", decoder.min_prominence_db, "dB", 0.0, 40.0,
         "A peak less prominent than this above the band's median is no resonance (no_signal)");
  b.real("max_clipped_fraction", decoder.max_clipped_fraction, "", 0.0, 1.0,
         "Fraction of samples at 0 or 255 that makes a buffer clipped");
  b.real("open_pipe_distance_m", open_pipe_distance_m, "m", 0.002, 0.0145,
         "Distance beyond which the resonance stays at the open-pipe frequency");
  b.real("ambient_rms_lsb", synth.ambient_rms_lsb, "LSB", 0.0, 100.0,
         "Simulation: RMS of the ambient sound at the reference microphone");
  b.real("ambient_low_hz", synth.ambient_low_hz, "Hz", 100.0, 17000.0,
         "Simulation: lower edge of the ambient noise band");
  b.real("ambient_high_hz", synth.ambient_high_hz, "Hz", 100.0, 17000.0,
         "Simulation: upper edge of the ambient noise band");
  b.real("electronic_noise_lsb", synth.electronic_noise_lsb, "LSB", 0.0, 50.0,
         "Simulation: independent noise per channel (RMS)");
  b.real("resonance_q", synth.resonance_q, "", 0.5, 100.0,
         "Simulation: quality factor of the cavity");
  b.real("resonance_gain_db", synth.resonance_gain_db, "dB", 0.0, 40.0,
         "Simulation: amplification at the resonance");
}

SeashellSensor::Settings::Settings() {
  decoder.threshold_hz = 9300.0;  // about 4 mm, the paper's range (the decoder's own: 8650 Hz)
}

ParamSchema SeashellSensor::schema() {
  return schemaOf<Settings>();
}

SeashellSensor::SeashellSensor(const ParamSet& p)
    : s_(fromParams<Settings>(p)), calibration_(1000.0 * s_.open_pipe_distance_m) {
  s_.decoder.open_pipe_distance_mm = 1000.0 * s_.open_pipe_distance_m;
  // The synthesiser tunes its resonator for the host's smoothing (see SynthesizerConfig).
  s_.synth.smoothing_half_width_hz =
      (s_.decoder.smoothing_bins / 2 + 0.5) * kSampleRateHz / s_.decoder.nfft;
  validate(s_.decoder);
  validate(s_.synth);
  const double threshold_m = 1e-3 * calibration_.distanceMm(s_.decoder.threshold_hz);
  if (threshold_m > s_.range_m)
    throw Error("seashell: threshold_hz " + std::to_string(s_.decoder.threshold_hz) + " Hz means " +
                std::to_string(1000 * threshold_m) + " mm, beyond range_m " +
                std::to_string(1000 * s_.range_m) +
                " mm, so detections would fall outside the cells the sensor updates; lower "
                "threshold_hz or raise range_m");
  if (s_.decoder.threshold_hz >= calibration_.openPipeFrequencyHz())
    throw Error("seashell: threshold_hz " + std::to_string(s_.decoder.threshold_hz) +
                " Hz is at or above the open-pipe frequency " +
                std::to_string(calibration_.openPipeFrequencyHz()) +
                " Hz, so the sensor would always detect; lower it");
}

double SeashellSensor::readingPeriod_s() const {
  return SEASHELL_SAMPLES_PER_BUFFER * SEASHELL_SAMPLE_PERIOD_US * 1e-6;
}

std::unique_ptr<PretouchSource> SeashellSensor::makeSource(std::uint64_t seed) const {
  return std::make_unique<SeashellSource>(s_.synth, calibration_, s_.cone_half_angle_rad, seed);
}

std::unique_ptr<PretouchDecoder> SeashellSensor::makeDecoder() const {
  return std::make_unique<SeashellDecoder>(s_.decoder);
}

std::size_t SeashellSensor::integrate(const PretouchMeasurement& m, OccupancyMap& map) const {
  return integrateApertureMeasurement(m, s_.aperture_radius_m, s_.range_m, s_.p_hit, s_.p_miss,
                                      s_.support_radius_m, map);
}

}  // namespace pretouch::seashell
