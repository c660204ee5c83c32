// Host tests of the firmware's logic (src/seashell_logic.h) compiled with the host compiler: the
// same inline functions the interrupts and main call on the ATmega168, driven through the
// sequences a gripper produces, with the register accesses replaced by recorders.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace {
int g_atomic_blocks = 0;
std::vector<int> g_selected;  // channels main pointed the mux at
}  // namespace

#define SEASHELL_ATOMIC if (++g_atomic_blocks, true)
#define SEASHELL_SELECT_CHANNEL(channel) g_selected.push_back(channel)
#include "seashell_logic.h"

namespace {

struct Fixture : ::testing::Test {
  seashell_state_t s{};
  void SetUp() override {
    seashell_init(&s, 0x01);
    g_atomic_blocks = 0;
    g_selected.clear();
  }
  // One legal sample slot: edge, conversion complete, master clocks the byte with `command`.
  // Returns the channel converted.
  int sampleSlot(uint8_t command = SEASHELL_CMD_NOP, uint8_t* reply = nullptr) {
    const int converted = s.channel_next;
    seashell_isr_trigger(&s);
    const uint8_t mux = seashell_isr_sample(&s, 0);
    EXPECT_EQ(mux, s.channel_next);
    seashell_transfer_done(&s);
    const uint8_t r = seashell_command_reply(&s, command);
    if (reply) *reply = r;
    return converted;
  }
  // A status slot after `command` was sent: returns what the master clocks out, or -1 when the
  // firmware would not have loaded the reply (a sample was pending).
  uint8_t read(uint8_t reg) {
    uint8_t reply = 0;
    sampleSlot(static_cast<uint8_t>(SEASHELL_CMD_READ | reg), &reply);
    EXPECT_TRUE(seashell_reply_may_load(&s));
    return reply;
  }
  uint16_t read16(uint8_t lo) { return static_cast<uint16_t>(read(lo) | (read(lo + 1) << 8)); }
};

TEST_F(Fixture, ChannelsAlternateFromSensingPerTrigger) {
  std::vector<int> order;
  for (int i = 0; i < 6; ++i) order.push_back(sampleSlot());
  EXPECT_EQ(order, (std::vector<int>{0, 1, 0, 1, 0, 1}));
}

TEST_F(Fixture, MissedTriggerKeepsTheSequenceAligned) {
  seashell_isr_trigger(&s);  // edge: converts sensing
  seashell_isr_trigger(&s);  // second edge while converting: ignored by the ADC
  EXPECT_EQ(s.missed, 1);
  const uint8_t mux = seashell_isr_sample(&s, 0);  // sensing result arrives
  // The master counted two triggers (sensing, reference): the next conversion is sensing again.
  EXPECT_EQ(mux, SEASHELL_CHANNEL_SENSING);
  EXPECT_EQ(s.converting, 0);
}

TEST_F(Fixture, OverrunCountsSamplesNeverClocked) {
  seashell_isr_trigger(&s);
  seashell_isr_sample(&s, 0);
  EXPECT_EQ(s.overrun, 0);
  seashell_isr_trigger(&s);  // the master skipped the transfer
  seashell_isr_sample(&s, 0);
  EXPECT_EQ(s.overrun, 1);
  seashell_transfer_done(&s);
  seashell_isr_trigger(&s);
  seashell_isr_sample(&s, 1);  // written during a transfer: lost as well
  EXPECT_EQ(s.overrun, 2);
  EXPECT_EQ(s.conversions, 3);
}

TEST_F(Fixture, OverrunSaturatesConversionsWrap) {
  s.overrun = 0xFFFE;
  s.conversions = 0xFFFF;
  s.pending = 1;
  seashell_isr_trigger(&s);
  seashell_isr_sample(&s, 0);
  seashell_isr_trigger(&s);
  seashell_isr_sample(&s, 0);
  EXPECT_EQ(s.overrun, 0xFFFF);
  EXPECT_EQ(s.conversions, 1);
  s.missed = 0xFF;
  seashell_isr_trigger(&s);
  seashell_isr_trigger(&s);
  EXPECT_EQ(s.missed, 0xFF);
}

TEST_F(Fixture, IdentityAndVersionRegisters) {
  EXPECT_EQ(read(SEASHELL_REG_ID0), SEASHELL_ID0);
  EXPECT_EQ(read(SEASHELL_REG_ID1), SEASHELL_ID1);
  EXPECT_EQ(read(SEASHELL_REG_VERSION_MAJOR), SEASHELL_VERSION_MAJOR);
  EXPECT_EQ(read(SEASHELL_REG_VERSION_MINOR), SEASHELL_VERSION_MINOR);
  EXPECT_EQ(read(SEASHELL_REG_RESET_CAUSE), 0x01);
}

TEST_F(Fixture, SixteenBitCountersDoNotTearBetweenReads) {
  s.conversions = 0x12FF;
  const uint8_t lo = read(SEASHELL_REG_CONVERSIONS_LO);  // this slot converts once more
  // Conversions carry into the high byte before the high byte is read...
  seashell_isr_trigger(&s);
  seashell_isr_sample(&s, 0);
  seashell_transfer_done(&s);
  // ...yet the high byte is the one latched with the low byte.
  const uint8_t hi = read(SEASHELL_REG_CONVERSIONS_HI);
  EXPECT_EQ(lo, 0x00);  // 0x12FF + 1 conversion in the read slot
  EXPECT_EQ(hi, 0x13);
  EXPECT_EQ(s.conversions, 0x1302);  // and it kept counting
  EXPECT_GT(g_atomic_blocks, 0);
}

TEST_F(Fixture, FlagsShowNextChannel) {
  const uint8_t flags = read(SEASHELL_REG_FLAGS);  // that slot converted sensing
  EXPECT_EQ(flags & SEASHELL_FLAG_NEXT_REFERENCE, SEASHELL_FLAG_NEXT_REFERENCE);
  EXPECT_EQ(flags & SEASHELL_FLAG_SAMPLE_PENDING, 0);
}

TEST_F(Fixture, ResyncRestartsAtSensing) {
  EXPECT_EQ(sampleSlot(), 0);
  uint8_t reply = 0;
  EXPECT_EQ(sampleSlot(SEASHELL_CMD_NOP), 1);
  EXPECT_EQ(sampleSlot(SEASHELL_CMD_RESYNC, &reply), 0);  // the next would be reference...
  EXPECT_EQ(reply, SEASHELL_REPLY_ACK);
  EXPECT_EQ(g_selected, (std::vector<int>{SEASHELL_CHANNEL_SENSING}));
  EXPECT_EQ(sampleSlot(), 0);  // ...but RESYNC made it sensing
  EXPECT_EQ(sampleSlot(), 1);
}

TEST_F(Fixture, ClearZeroesErrorCountsOnly) {
  s.overrun = 7;
  s.missed = 3;
  s.bad_command = 2;
  s.conversions = 40;
  uint8_t reply = 0;
  sampleSlot(SEASHELL_CMD_CLEAR, &reply);
  EXPECT_EQ(reply, SEASHELL_REPLY_ACK);
  EXPECT_EQ(s.overrun, 0);
  EXPECT_EQ(s.missed, 0);
  EXPECT_EQ(s.bad_command, 0);
  EXPECT_EQ(s.conversions, 41);
}

TEST_F(Fixture, UnknownCommandsAndRegistersAreRefused) {
  uint8_t reply = 0;
  sampleSlot(0x42, &reply);
  EXPECT_EQ(reply, SEASHELL_REPLY_NAK);
  EXPECT_EQ(read(SEASHELL_REG_COUNT), SEASHELL_REPLY_NAK);
  EXPECT_EQ(read(0x7E), SEASHELL_REPLY_NAK);  // (READ | 0x7F is 0xFF, an idle line: a NOP)
  EXPECT_EQ(read(SEASHELL_REG_BAD_COMMAND), 3);
  sampleSlot(SEASHELL_CMD_NOP_IDLE, &reply);
  EXPECT_EQ(reply, SEASHELL_REPLY_ACK);
  EXPECT_EQ(s.bad_command, 3);
}

TEST_F(Fixture, ReplyNeverReplacesAPendingSample) {
  seashell_isr_trigger(&s);
  seashell_isr_sample(&s, 0);
  EXPECT_FALSE(seashell_reply_may_load(&s));  // main was late: the next sample is already there
  seashell_transfer_done(&s);
  EXPECT_TRUE(seashell_reply_may_load(&s));
}

}  // namespace
