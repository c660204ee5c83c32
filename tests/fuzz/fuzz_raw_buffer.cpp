// Any bytes given to the pretouch sensors' raw-buffer decoders (what a fingertip sends over the
// gripper's bus, or a bag replays) must end in a status, never a crash; an estimate must be
// finite, and a buffer the e-field decoder accepts must encode back to the same bytes.
// The first byte picks the decoder and how the rest is cut into buffers:
//   bit 0 clear: seashell; bit 1 clear: the rest as sample bytes of well-formed buffers (the
//   harness writes increasing timestamps, so the spectra, the filter and the calibration run),
//   bit 1 set: the rest as raw buffers, each a length byte and that many bytes.
//   bit 0 set: e-field, the rest in 8-byte messages (bit 1 set: a length byte before each).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "efield_sensor.hpp"
#include "pretouch/seashell/decoder.hpp"

using namespace pretouch;

namespace {

// Cuts `data` into buffers of a length byte (scaled by `unit`) and that many bytes.
std::vector<std::vector<std::uint8_t>> lengthPrefixed(const std::uint8_t* data, std::size_t size,
                                                      std::size_t unit) {
  std::vector<std::vector<std::uint8_t>> out;
  for (std::size_t i = 0; i < size;) {
    const std::size_t n = std::min<std::size_t>(data[i] * unit, size - i - 1);
    out.emplace_back(data + i + 1, data + i + 1 + n);
    i += 1 + n;
  }
  return out;
}

void checkSeashell(const std::vector<std::vector<std::uint8_t>>& buffers) {
  seashell::Decoder decoder;
  for (const auto& b : buffers) {
    const seashell::DecoderOutput o = decoder.push(b.data(), b.size());
    if (o.status == seashell::DecoderOutput::Status::estimate &&
        !(std::isfinite(o.filtered_hz) && std::isfinite(o.distance_mm) &&
          std::isfinite(o.raw_peak_hz)))
      std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::uint8_t mode = data[0];
  const std::uint8_t* rest = data + 1;
  const std::size_t n = size - 1;
  if (mode & 1) {
    const auto messages = (mode & 2) ? lengthPrefixed(rest, n, 1) : [&] {
      std::vector<std::vector<std::uint8_t>> m;
      for (std::size_t i = 0; i < n; i += efield::kReadingBytes)
        m.emplace_back(rest + i, rest + std::min(n, i + efield::kReadingBytes));
      return m;
    }();
    for (const auto& m : messages) {
      efield::EfieldReading r;
      std::string why;
      if (efield::decode(m.data(), m.size(), &r, &why) && efield::encode(r) != m) std::abort();
    }
    return 0;
  }
  if (mode & 2) {
    checkSeashell(lengthPrefixed(rest, n, 4));
    return 0;
  }
  // Well-formed buffers: timestamps one buffer apart, samples cycled from the input, enough
  // buffers for two updates.
  std::vector<std::vector<std::uint8_t>> buffers(2 * SEASHELL_BUFFERS_PER_UPDATE);
  std::size_t k = 0;
  for (std::size_t b = 0; b < buffers.size(); ++b) {
    auto& buf = buffers[b];
    buf.resize(SEASHELL_BUFFER_BYTES);
    const std::uint32_t t = 1000u + static_cast<std::uint32_t>(b) * SEASHELL_SAMPLES_PER_BUFFER *
                                        SEASHELL_SAMPLE_PERIOD_US;
    for (int i = 0; i < 4; ++i) buf[static_cast<std::size_t>(i)] = (t >> (8 * i)) & 0xff;
    for (std::size_t i = SEASHELL_TIMESTAMP_BYTES; i < buf.size(); ++i) buf[i] = rest[k++ % n];
  }
  checkSeashell(buffers);
  return 0;
}
