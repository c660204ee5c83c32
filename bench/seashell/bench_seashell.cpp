// One seashell update (6 gripper buffers = 1524 samples per channel, about 43.5 ms of audio)
// through the host's signal chain, and the synthesiser that feeds it in simulation. Reports
// the real-time factor: audio duration / processing time (higher is better; 43 at 1 ms).
#include <benchmark/benchmark.h>

#include <ctime>
#include <vector>

#include "pretouch/seashell/decoder.hpp"
#include "pretouch/seashell/synthesizer.hpp"

using namespace pretouch::seashell;

namespace {

constexpr std::uint32_t kBufferUs = SEASHELL_SAMPLES_PER_BUFFER * SEASHELL_SAMPLE_PERIOD_US;
constexpr double kUpdateAudio_s = SEASHELL_BUFFERS_PER_UPDATE * kBufferUs * 1e-6;

// Pre-synthesised buffers, restamped as they are replayed so timestamps keep increasing.
std::vector<std::vector<std::uint8_t>> recording(int buffers) {
  Synthesizer synth({}, 1);
  std::vector<std::vector<std::uint8_t>> out;
  for (int i = 0; i < buffers; ++i) out.push_back(synth.buffer(9000.0, 0));
  return out;
}

void stamp(std::vector<std::uint8_t>& b, std::uint32_t ts) {
  for (int k = 0; k < 4; ++k) b[k] = static_cast<std::uint8_t>(ts >> (8 * k));
}

void BM_DecoderUpdate(benchmark::State& state) {
  auto buffers = recording(SEASHELL_BUFFERS_PER_UPDATE * 8);
  Decoder decoder;
  std::uint32_t ts = 1;
  std::size_t next = 0, estimates = 0;
  const std::clock_t cpu_start = std::clock();
  for (auto _ : state) {
    for (unsigned i = 0; i < SEASHELL_BUFFERS_PER_UPDATE; ++i) {
      auto& b = buffers[next++ % buffers.size()];
      stamp(b, ts += kBufferUs);
      const auto o = decoder.push(b);
      estimates += o.status == DecoderOutput::Status::estimate;
    }
  }
  const double cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  if (estimates != static_cast<std::size_t>(state.iterations()))
    state.SkipWithError("not every 6th buffer gave an estimate");
  // Real-time factor: seconds of audio per second of processor time.
  state.counters["us_per_update"] = 1e6 * cpu_s / static_cast<double>(state.iterations());
  state.counters["realtime_factor"] =
      kUpdateAudio_s * static_cast<double>(state.iterations()) / cpu_s;
  // The budget: one update within 1 ms keeps up with the 23 Hz sensor by a factor above 40.
  if (cpu_s / static_cast<double>(state.iterations()) > 1e-3)
    state.SkipWithError("an update took more than 1 ms");
}
BENCHMARK(BM_DecoderUpdate)->Unit(benchmark::kMicrosecond);

void BM_SynthesiseUpdate(benchmark::State& state) {
  Synthesizer synth({}, 2);
  std::vector<std::uint8_t> out(SEASHELL_BUFFER_BYTES);
  std::uint32_t ts = 0;
  double f = 8000.0;
  const std::clock_t cpu_start = std::clock();
  for (auto _ : state) {
    for (unsigned i = 0; i < SEASHELL_BUFFERS_PER_UPDATE; ++i) {
      f = f > 11000.0 ? 7000.0 : f + 1.0;  // a moving probe retunes the resonator every buffer
      synth.fill(f, ts += kBufferUs, out.data());
    }
    benchmark::DoNotOptimize(out.data());
  }
  const double cpu_s = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  state.counters["realtime_factor"] =
      kUpdateAudio_s * static_cast<double>(state.iterations()) / cpu_s;
}
BENCHMARK(BM_SynthesiseUpdate)->Unit(benchmark::kMicrosecond);

void BM_DecoderConstruction(benchmark::State& state) {
  // FFTW plans once per decoder, i.e. once per probe.
  for (auto _ : state) {
    Decoder d;
    benchmark::DoNotOptimize(&d);
  }
}
BENCHMARK(BM_DecoderConstruction)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
