// Runs the firmware ELF under simavr as the PR2 gripper would drive it: INT0 edges at the slot
// period, the ADC fed from the seashell forward model's synthesiser, an SPI master clocking one
// byte per slot, and status slots for the register file. Checks that every injected sample
// arrives once, in order, on the right channel, at the full rate; that the registers read back;
// that the error counts count; and that the captured stream, packed as the gripper's buffers and
// read by the sensor's own decoder, gives back the synthesised resonance and distance.
//
// simavr 1.6 models neither the SPI slave's shift register (write collisions) nor the clearing
// of SPIF by the SPSR/SPDR read sequence, nor the ADC's auto trigger from INTF0. The harness
// models those pieces of silicon itself: it owns the SPDR read/write hooks, and raises the ADC's
// trigger input at every INT0 edge.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <stdexcept>
#include <string>
#include <vector>

extern "C" {
#include <avr_adc.h>
#include <avr_ioport.h>
#include <avr_spi.h>
#include <sim_avr.h>
#include <sim_elf.h>
}

#include "pretouch/seashell/decoder.hpp"
#include "pretouch/seashell/synthesizer.hpp"
#include "pretouch/seashell/wire_protocol.h"
#include "seashell_cycles.h"

namespace {

namespace ps = pretouch::seashell;

constexpr avr_io_addr_t kSpsr = 0x4D, kSpdr = 0x4E;  // data-space addresses on the ATmega168
constexpr uint8_t kSpif = 0x80, kWcol = 0x40;
constexpr uint32_t kCyclesPerUs = 16;
constexpr uint32_t kBufferUs = SEASHELL_SAMPLES_PER_BUFFER * SEASHELL_SAMPLE_PERIOD_US;

// One gripper slot as the master plays it.
struct Slot {
  bool trigger = true;   // false: a status slot (no INT0 edge)
  bool transfer = true;  // false: the master skips the byte (provokes an overrun)
  uint8_t mosi = SEASHELL_CMD_NOP;
  uint32_t transfer_start = SEASHELL_SAMPLE_READY_US * kCyclesPerUs;  // cycles after slot start
  uint32_t extra_edge = 0;  // >0: a second INT0 edge this many cycles after the first
};

struct Result {
  std::vector<uint8_t> miso;           // one per transferred slot
  std::vector<int> converted_channel;  // mux source at each conversion start, in order
  std::vector<uint8_t> injected;       // code fed into each conversion, in order
  int collisions_seen = 0;             // firmware writes to SPDR during a transfer
};

class Sim {
 public:
  explicit Sim(const std::string& elf) {
    elf_firmware_t fw{};
    if (elf_read_firmware(elf.c_str(), &fw) != 0) throw std::runtime_error("cannot read " + elf);
    avr_ = avr_make_mcu_by_name("atmega168");
    if (!avr_) throw std::runtime_error("simavr has no atmega168");
    avr_init(avr_);
    avr_load_firmware(avr_, &fw);
    avr_->frequency = 16000000;
    avr_->avcc = avr_->vcc = avr_->aref = 5000;
    avr_->log = LOG_ERROR;
    int0_ = avr_io_getirq(avr_, AVR_IOCTL_IOPORT_GETIRQ('D'), 2);
    adc_trigger_ = avr_io_getirq(avr_, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_IN_TRIGGER);
    adc_in_ = avr_io_getirq(avr_, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0);
    avr_irq_register_notify(avr_io_getirq(avr_, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_OUT_TRIGGER),
                            &Sim::onConversionStart, this);
    auto& io = avr_->io[AVR_DATA_TO_IO(kSpdr)];
    io.r.c = &Sim::readSpdr;
    io.r.param = this;
    io.w.c = &Sim::writeSpdr;
    io.w.param = this;
    avr_raise_irq(int0_, 1);
    for (int ch = 0; ch < 2; ++ch) avr_raise_irq(adc_in_ + ch, codeToMillivolts(128));
    runUntil(4000);  // boot: init, the untriggered first conversion
    if (avr_->state != cpu_Running) throw std::runtime_error("firmware did not start");
    armed_ = true;
  }
  ~Sim() { avr_terminate(avr_); }

  // The samples the ADC will see next, per channel (0 sensing, 1 reference).
  void feed(int channel, const std::vector<uint8_t>& codes) {
    source_[channel].insert(source_[channel].end(), codes.begin(), codes.end());
  }

  Result play(const std::vector<Slot>& slots) {
    Result res;
    result_ = &res;
    const uint32_t slot_cycles = SEASHELL_SLOT_PERIOD_US * kCyclesPerUs;
    for (const Slot& s : slots) {
      const avr_cycle_count_t t0 = avr_->cycle + 8;
      if (s.trigger) {
        runUntil(t0);
        edge();
        if (s.extra_edge) {
          runUntil(t0 + s.extra_edge);
          edge();
        }
      }
      if (s.transfer) {
        runUntil(t0 + s.transfer_start);
        in_transfer_ = true;
        const uint8_t out = shift_;
        runUntil(t0 + s.transfer_start + SEASHELL_FW_CYCLES_TRANSFER);
        in_transfer_ = false;
        res.miso.push_back(out);
        received_ = s.mosi;
        avr_->data[kSpsr] |= kSpif;
      }
      runUntil(t0 + slot_cycles - 8);
    }
    result_ = nullptr;
    return res;
  }

  static uint16_t codeToMillivolts(uint8_t code) {
    // ADCH is the 10-bit result >> 2 with simavr's result = mV * 1023 / 5000: aim at the middle
    // of the code's four 10-bit steps.
    return static_cast<uint16_t>(std::ceil((4.0 * code + 2.0) * 5000.0 / 1023.0));
  }

 private:
  void runUntil(avr_cycle_count_t when) {
    while (avr_->cycle < when) {
      const int state = avr_run(avr_);
      if (state == cpu_Done || state == cpu_Crashed) throw std::runtime_error("firmware stopped");
    }
  }
  void edge() {
    avr_raise_irq(int0_, 0);
    // Silicon: INTF0 rising starts the conversion (auto trigger); simavr needs to be told.
    avr_raise_irq(adc_trigger_, 1);
    avr_raise_irq(adc_trigger_, 0);
    avr_raise_irq(int0_, 1);  // the edge detector has latched INTF0 already
  }
  static void onConversionStart(avr_irq_t*, uint32_t value, void* param) {
    auto* self = static_cast<Sim*>(param);
    avr_adc_mux_t mux{};  // simavr packs the 32 bits of its bit fields into the IRQ value
    std::memcpy(&mux, &value, std::min(sizeof mux, sizeof value));
    const int ch = static_cast<int>(mux.src);
    if (!self->armed_ || ch > 1) return;
    uint8_t code = 128;
    if (!self->source_[ch].empty()) {
      code = self->source_[ch].front();
      self->source_[ch].pop_front();
    }
    avr_raise_irq(self->adc_in_ + ch, codeToMillivolts(code));
    if (self->result_) {
      self->result_->converted_channel.push_back(ch);
      self->result_->injected.push_back(code);
    }
  }
  static uint8_t readSpdr(avr_t* avr, avr_io_addr_t, void* param) {
    auto* self = static_cast<Sim*>(param);
    avr->data[kSpsr] &= static_cast<uint8_t>(~(kSpif | kWcol));
    return self->received_;
  }
  static void writeSpdr(avr_t* avr, avr_io_addr_t addr, uint8_t v, void* param) {
    auto* self = static_cast<Sim*>(param);
    avr->data[addr] = v;
    if (self->in_transfer_) {  // the shift register is busy: the write is lost
      avr->data[kSpsr] |= kWcol;
      if (self->result_) ++self->result_->collisions_seen;
      return;
    }
    self->shift_ = v;
  }

  avr_t* avr_ = nullptr;
  avr_irq_t* int0_ = nullptr;
  avr_irq_t* adc_trigger_ = nullptr;
  avr_irq_t* adc_in_ = nullptr;
  std::deque<uint8_t> source_[2];
  Result* result_ = nullptr;
  bool armed_ = false;
  bool in_transfer_ = false;
  uint8_t shift_ = 0;
  uint8_t received_ = 0;
};

// Status slots that read `regs` in order; returns the slots (a sample slot carrying the first
// READ, then one status slot per register).
std::vector<Slot> readSlots(const std::vector<uint8_t>& regs) {
  std::vector<Slot> slots;
  Slot first;
  first.mosi = static_cast<uint8_t>(SEASHELL_CMD_READ | regs.front());
  slots.push_back(first);
  for (std::size_t i = 0; i < regs.size(); ++i) {
    Slot st;
    st.trigger = false;
    st.mosi = i + 1 < regs.size() ? static_cast<uint8_t>(SEASHELL_CMD_READ | regs[i + 1])
                                  : SEASHELL_CMD_NOP;
    slots.push_back(st);
  }
  return slots;
}
// The replies of readSlots(): the status slots' bytes.
std::vector<uint8_t> replies(const Result& r, std::size_t count) {
  return std::vector<uint8_t>(r.miso.end() - static_cast<long>(count), r.miso.end());
}

struct Status {
  uint16_t overrun, conversions;
  uint8_t missed, flags;
};
Status readStatus(Sim& sim) {
  const std::vector<uint8_t> regs = {SEASHELL_REG_OVERRUN_LO,     SEASHELL_REG_OVERRUN_HI,
                                     SEASHELL_REG_CONVERSIONS_LO, SEASHELL_REG_CONVERSIONS_HI,
                                     SEASHELL_REG_MISSED,         SEASHELL_REG_FLAGS};
  const auto r = replies(sim.play(readSlots(regs)), regs.size());
  return {static_cast<uint16_t>(r[0] | r[1] << 8), static_cast<uint16_t>(r[2] | r[3] << 8), r[4],
          r[5]};
}

// Sample slots only, at one transfer offset.
std::vector<Slot> stream(std::size_t count, uint32_t transfer_start) {
  Slot s;
  s.transfer_start = transfer_start;
  return std::vector<Slot>(count, s);
}

// The forward model's recording of a fingertip held still: the synthesiser's gripper buffers and
// the two channels they carry, in the order the ADC converts them.
struct Recording {
  std::vector<std::vector<uint8_t>> buffers;
  std::vector<uint8_t> sensing, reference, interleaved;
};
Recording synthesise(double resonance_hz, std::size_t buffers, uint64_t seed, uint32_t t0_us) {
  ps::Synthesizer synth(ps::SynthesizerConfig{}, seed);
  Recording rec;
  for (std::size_t b = 0; b < buffers; ++b) {
    rec.buffers.push_back(synth.buffer(resonance_hz, t0_us + static_cast<uint32_t>(b) * kBufferUs));
    const uint8_t* p = rec.buffers.back().data() + SEASHELL_TIMESTAMP_BYTES;
    for (std::size_t i = 0; i < SEASHELL_SAMPLES_PER_BUFFER; ++i) {
      rec.sensing.push_back(p[SEASHELL_CHANNELS * i + SEASHELL_CHANNEL_SENSING]);
      rec.reference.push_back(p[SEASHELL_CHANNELS * i + SEASHELL_CHANNEL_REFERENCE]);
      rec.interleaved.push_back(rec.sensing.back());  // the firmware converts sensing first
      rec.interleaved.push_back(rec.reference.back());
    }
  }
  return rec;
}

// The gripper's side: the stream's slots alternate sensing, reference; every
// SEASHELL_SAMPLES_PER_BUFFER pairs become one buffer stamped with its first sample's time.
std::vector<std::vector<uint8_t>> packBuffers(const std::vector<uint8_t>& miso, uint32_t t0_us) {
  const std::size_t per = SEASHELL_SAMPLES_PER_BUFFER;
  std::vector<std::vector<uint8_t>> buffers;
  std::vector<uint8_t> sensing(per), reference(per);
  for (std::size_t b = 0; (b + 1) * per * SEASHELL_CHANNELS <= miso.size(); ++b) {
    for (std::size_t i = 0; i < per; ++i) {
      sensing[i] = miso[SEASHELL_CHANNELS * (b * per + i)];
      reference[i] = miso[SEASHELL_CHANNELS * (b * per + i) + 1];
    }
    std::vector<uint8_t> buf(SEASHELL_BUFFER_BYTES);
    ps::packBuffer(t0_us + static_cast<uint32_t>(b) * kBufferUs, sensing.data(), reference.data(),
                   buf.data());
    buffers.push_back(std::move(buf));
  }
  return buffers;
}

TEST(SeashellFirmwareSimavr, PrintsTheCycleBudget) {
  std::printf(
      "worst case: INT0 %u + ADC %u cycles (+ entries) = %u of %u per slot; sample ready "
      "%u cycles after the edge; main keeps interrupts off <= %u cycles\n",
      SEASHELL_FW_CYCLES_INT0, SEASHELL_FW_CYCLES_ADC, SEASHELL_FW_CYCLES_PER_SLOT,
      SEASHELL_FW_CYCLES_SLOT, SEASHELL_FW_CYCLES_READY, SEASHELL_FW_CYCLES_MAIN_OFF);
  EXPECT_LE(SEASHELL_FW_CYCLES_READY, SEASHELL_SAMPLE_READY_US * kCyclesPerUs);
  EXPECT_LT(SEASHELL_FW_CYCLES_PER_SLOT, SEASHELL_FW_CYCLES_SLOT);
}

TEST(SeashellFirmwareSimavr, IdentityVersionAndStatusReadBack) {
  Sim sim(SEASHELL_FW_ELF_PATH);
  const std::vector<uint8_t> regs = {SEASHELL_REG_ID0,           SEASHELL_REG_ID1,
                                     SEASHELL_REG_VERSION_MAJOR, SEASHELL_REG_VERSION_MINOR,
                                     SEASHELL_REG_RESET_CAUSE,   0x7E};
  const auto r = replies(sim.play(readSlots(regs)), regs.size());
  EXPECT_EQ(r[0], SEASHELL_ID0);
  EXPECT_EQ(r[1], SEASHELL_ID1);
  EXPECT_EQ(r[2], SEASHELL_VERSION_MAJOR);
  EXPECT_EQ(r[3], SEASHELL_VERSION_MINOR);
  EXPECT_EQ(r[5], SEASHELL_REPLY_NAK);  // no such register
  const Status st = readStatus(sim);
  EXPECT_EQ(st.overrun, 0);
  EXPECT_EQ(st.missed, 0);
  EXPECT_EQ(st.conversions, 2);  // one sample slot in each readSlots() so far
}

// The full-rate stream at both ends of the window the header promises the master.
class StreamAt : public ::testing::TestWithParam<uint32_t> {};

TEST_P(StreamAt, EverySampleArrivesOnceInOrderOnItsChannel) {
  // A fingertip held 2 mm from a surface (inside the detection threshold), long enough for the
  // decoder's filter to settle as it does in the sensor's own accuracy tests.
  const double distance_mm = 2.0;
  const std::size_t updates = 15;
  const std::size_t buffers = updates * SEASHELL_BUFFERS_PER_UPDATE;
  const std::size_t pairs = buffers * SEASHELL_SAMPLES_PER_BUFFER;
  const uint32_t t0_us = 1000;
  ps::Decoder decoder;  // the plugin's signal chain with its default settings
  const double f0 = decoder.calibration().frequencyHz(distance_mm);
  const Recording rec = synthesise(f0, buffers, 7u, t0_us);

  Sim sim(SEASHELL_FW_ELF_PATH);
  sim.feed(SEASHELL_CHANNEL_SENSING, rec.sensing);
  sim.feed(SEASHELL_CHANNEL_REFERENCE, rec.reference);
  const Result res = sim.play(stream(2 * pairs, GetParam()));

  const auto& expected = rec.interleaved;
  ASSERT_EQ(res.injected, expected);  // the ADC saw exactly the signal, in order
  ASSERT_EQ(res.miso.size(), expected.size());
  std::size_t first_bad = expected.size();
  for (std::size_t i = 0; i < expected.size() && first_bad == expected.size(); ++i)
    if (res.miso[i] != expected[i]) first_bad = i;
  EXPECT_EQ(first_bad, expected.size()) << "first differing byte at slot " << first_bad;
  for (std::size_t i = 0; i < res.converted_channel.size(); ++i)
    ASSERT_EQ(res.converted_channel[i], static_cast<int>(i % 2)) << "conversion " << i;
  EXPECT_EQ(res.collisions_seen, 0);

  const Status st = readStatus(sim);
  EXPECT_EQ(st.overrun, 0);
  EXPECT_EQ(st.missed, 0);
  EXPECT_EQ(st.conversions, static_cast<uint16_t>(2 * pairs + 1));  // + the status read's slot
  EXPECT_EQ(st.flags & SEASHELL_FLAG_SAMPLE_PENDING, 0);

  // Firmware in the loop: the captured bytes, packed as the gripper's buffers, are the forward
  // model's buffers, and the sensor's decoder recovers the resonance and the distance from them.
  const auto packed = packBuffers(res.miso, t0_us);
  ASSERT_EQ(packed.size(), buffers);
  for (std::size_t b = 0; b < buffers; ++b) ASSERT_EQ(packed[b], rec.buffers[b]) << "buffer " << b;
  std::vector<ps::DecoderOutput> estimates;
  for (const auto& buf : packed) {
    const ps::DecoderOutput o = decoder.push(buf);
    ASSERT_TRUE(o.status == ps::DecoderOutput::Status::estimate ||
                o.status == ps::DecoderOutput::Status::warming_up)
        << o.detail;
    if (o.status == ps::DecoderOutput::Status::estimate) estimates.push_back(o);
  }
  ASSERT_EQ(estimates.size(), updates);
  const ps::DecoderOutput& last = estimates.back();
  std::printf(
      "transfer at +%u cycles: %zu samples; synthesised %.1f Hz at %.2f mm, decoded %.1f Hz "
      "(last raw peak %.1f Hz, %.1f dB) at %.3f mm, detected %d\n",
      GetParam(), res.miso.size(), f0, distance_mm, last.filtered_hz, last.raw_peak_hz,
      last.peak_prominence_db, last.distance_mm, last.detected);
  EXPECT_NEAR(last.filtered_hz, f0, 50.0);
  EXPECT_NEAR(last.distance_mm, distance_mm, 0.5);
  EXPECT_EQ(last.detected, f0 < decoder.config().threshold_hz);
}

INSTANTIATE_TEST_SUITE_P(
    Window, StreamAt,
    ::testing::Values(SEASHELL_SAMPLE_READY_US* kCyclesPerUs,
                      SEASHELL_TRANSFER_DEADLINE_US* kCyclesPerUs - SEASHELL_FW_CYCLES_TRANSFER),
    [](const auto& info) { return "start_" + std::to_string(info.param) + "_cycles"; });

TEST(SeashellFirmwareSimavr, SkippedTransfersCountAsOverrun) {
  Sim sim(SEASHELL_FW_ELF_PATH);
  auto slots = stream(40, SEASHELL_SAMPLE_READY_US * kCyclesPerUs);
  for (int i : {5, 17, 18}) slots[i].transfer = false;
  const Result res = sim.play(slots);
  EXPECT_EQ(res.miso.size(), 37u);
  EXPECT_EQ(readStatus(sim).overrun, 3);
}

TEST(SeashellFirmwareSimavr, TooEarlyTransferCollidesAndIsCounted) {
  Sim sim(SEASHELL_FW_ELF_PATH);
  // The master clocks while the conversion is still running: each sample lands mid-transfer.
  const Result res = sim.play(stream(10, 60));
  EXPECT_EQ(res.collisions_seen, 10);
  EXPECT_EQ(readStatus(sim).overrun, 10);
}

TEST(SeashellFirmwareSimavr, MissedTriggerKeepsChannelsAligned) {
  Sim sim(SEASHELL_FW_ELF_PATH);
  std::vector<uint8_t> sens, ref;
  for (int i = 0; i < 8; ++i) {
    sens.push_back(static_cast<uint8_t>(20 + i));
    ref.push_back(static_cast<uint8_t>(200 + i));
  }
  sim.feed(0, sens);
  sim.feed(1, ref);
  auto slots = stream(8, SEASHELL_SAMPLE_READY_US * kCyclesPerUs);
  slots[2].extra_edge = 30;  // a glitch: a second edge during slot 2's conversion
  const Result res = sim.play(slots);
  // The firmware takes every edge for one of the master's triggers, so the edge that found the
  // ADC busy still advanced the sequence: slot 3 converts sensing again, and the miss is counted
  // for the host to see.
  ASSERT_EQ(res.converted_channel.size(), 8u);
  EXPECT_EQ(res.converted_channel[2], 0);
  EXPECT_EQ(res.converted_channel[3], 0);  // the glitch advanced the sequence past reference
  const Status st = readStatus(sim);
  EXPECT_EQ(st.missed, 1);
  EXPECT_EQ(st.overrun, 0);
}

TEST(SeashellFirmwareSimavr, ResyncRestartsTheSequenceAtSensing) {
  Sim sim(SEASHELL_FW_ELF_PATH);
  auto slots = stream(5, SEASHELL_SAMPLE_READY_US * kCyclesPerUs);  // S R S R S: next is R
  slots[4].mosi = SEASHELL_CMD_RESYNC;
  auto more = stream(4, SEASHELL_SAMPLE_READY_US * kCyclesPerUs);
  slots.insert(slots.end(), more.begin(), more.end());
  const Result res = sim.play(slots);
  EXPECT_EQ(res.converted_channel, (std::vector<int>{0, 1, 0, 1, 0, 0, 1, 0, 1}));
}

}  // namespace
