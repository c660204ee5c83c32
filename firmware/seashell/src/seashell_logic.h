/*
 * The fingertip firmware's logic, free of register access so the host compiler can test it.
 *
 * Who touches what:
 *   - the INT0 and ADC interrupts call seashell_isr_*; they never nest (no handler re-enables
 *     interrupts), so each sees the state whole.
 *   - main polls the SPI flag and calls seashell_transfer_done and seashell_command_reply; every
 *     access of main to a field an interrupt also writes is either one byte (a single load or
 *     store) or inside SEASHELL_ATOMIC, and each such block is a few loads/stores long because
 *     its length adds to the interrupt latency (the build's cycle report counts it).
 * The state is volatile (SEASHELL_SHARED) so neither side caches a field in a register.
 *
 * Before including this header, the firmware defines
 *   SEASHELL_ATOMIC                   a statement prefix that runs the block with interrupts off
 *   SEASHELL_SELECT_CHANNEL(channel)  point the ADC mux at `channel` if no conversion is in flight
 * The host tests define them to plain code that records what happened.
 */
#ifndef PRETOUCH_FIRMWARE_SEASHELL_LOGIC_H
#define PRETOUCH_FIRMWARE_SEASHELL_LOGIC_H

#include <stdint.h>

#include "pretouch/seashell/wire_protocol.h"

#ifndef SEASHELL_ATOMIC
#error "define SEASHELL_ATOMIC before including seashell_logic.h"
#endif
#ifndef SEASHELL_SELECT_CHANNEL
#error "define SEASHELL_SELECT_CHANNEL(channel) before including seashell_logic.h"
#endif

#define SEASHELL_SHARED volatile

typedef struct seashell_state {
  uint8_t channel_next; /* channel the next trigger converts (ISR-owned; RESYNC via atomic) */
  uint8_t converting;   /* a triggered conversion has not completed yet */
  uint8_t pending;      /* a sample sits in SPDR and has not been clocked out yet */
  uint16_t overrun;     /* saturating */
  uint16_t conversions; /* wrapping */
  uint8_t missed;       /* saturating */
  uint8_t bad_command;  /* saturating (main only) */
  uint8_t latch;        /* high byte latched by a *_LO read (main only) */
  uint8_t reset_cause;  /* written once before interrupts are enabled */
} seashell_state_t;

static inline void seashell_init(SEASHELL_SHARED seashell_state_t* s, uint8_t reset_cause) {
  s->channel_next = SEASHELL_CHANNEL_SENSING;
  s->converting = 0;
  s->pending = 0;
  s->overrun = 0;
  s->conversions = 0;
  s->missed = 0;
  s->bad_command = 0;
  s->latch = 0;
  s->reset_cause = reset_cause;
}

static inline uint8_t seashell_saturating_inc8(uint8_t v) {
  return v == 0xFFu ? v : (uint8_t)(v + 1u);
}

/*
 * INT0 (falling edge). The edge itself started a conversion unless one was still running (the
 * ADC ignores a trigger during a conversion); that case is counted as missed. The channel
 * advances either way: the master counts triggers, and a missed trigger must not swap the
 * channels of every later sample.
 */
static inline void seashell_isr_trigger(SEASHELL_SHARED seashell_state_t* s) {
  if (s->converting)
    s->missed = seashell_saturating_inc8(s->missed);
  else
    s->converting = 1u;
  s->channel_next = (uint8_t)(s->channel_next ^ 1u);
}

/*
 * ADC complete, after the sample was written to SPDR. `collided`: SPSR.WCOL was set, i.e. the
 * master was clocking a byte while the sample was written, so this sample is lost; `pending`
 * still set means the previous one never left. Both count as overrun. Returns the channel the
 * mux must select for the next conversion.
 */
static inline uint8_t seashell_isr_sample(SEASHELL_SHARED seashell_state_t* s, uint8_t collided) {
  const uint8_t lost = (uint8_t)(s->pending | collided);
  s->converting = 0;
  s->pending = 1u;
  if (lost) {
    const uint16_t overrun = s->overrun;
    if (overrun != 0xFFFFu) s->overrun = (uint16_t)(overrun + 1u);
  }
  s->conversions = (uint16_t)(s->conversions + 1u);
  return s->channel_next;
}

/* main, when an SPI transfer has completed: whatever SPDR held has left. */
static inline void seashell_transfer_done(SEASHELL_SHARED seashell_state_t* s) {
  s->pending = 0; /* one byte: a single store */
}

/* main: may the reply be loaded into SPDR? Not over a sample that waits to be clocked out. Call
 * it and load SPDR inside one SEASHELL_ATOMIC block. */
static inline uint8_t seashell_reply_may_load(SEASHELL_SHARED seashell_state_t* s) {
  return (uint8_t)!s->pending;
}

static inline uint8_t seashell_read_register(SEASHELL_SHARED seashell_state_t* s, uint8_t reg) {
  uint16_t wide = 0;
  uint8_t v = 0;
  switch (reg) {
    case SEASHELL_REG_ID0:
      return SEASHELL_ID0;
    case SEASHELL_REG_ID1:
      return SEASHELL_ID1;
    case SEASHELL_REG_VERSION_MAJOR:
      return SEASHELL_VERSION_MAJOR;
    case SEASHELL_REG_VERSION_MINOR:
      return SEASHELL_VERSION_MINOR;
    case SEASHELL_REG_FLAGS:
      SEASHELL_ATOMIC {
        v = (uint8_t)((s->channel_next ? SEASHELL_FLAG_NEXT_REFERENCE : 0u) |
                      (s->pending ? SEASHELL_FLAG_SAMPLE_PENDING : 0u));
      }
      return v;
    case SEASHELL_REG_OVERRUN_LO:
      SEASHELL_ATOMIC {
        wide = s->overrun;
      }
      s->latch = (uint8_t)(wide >> 8);
      return (uint8_t)wide;
    case SEASHELL_REG_CONVERSIONS_LO:
      SEASHELL_ATOMIC {
        wide = s->conversions;
      }
      s->latch = (uint8_t)(wide >> 8);
      return (uint8_t)wide;
    case SEASHELL_REG_OVERRUN_HI:
    case SEASHELL_REG_CONVERSIONS_HI:
      return s->latch;
    case SEASHELL_REG_MISSED:
      return s->missed; /* single byte: a load is atomic */
    case SEASHELL_REG_BAD_COMMAND:
      return s->bad_command;
    case SEASHELL_REG_RESET_CAUSE:
      return s->reset_cause;
    default:
      s->bad_command = seashell_saturating_inc8(s->bad_command);
      return SEASHELL_REPLY_NAK;
  }
}

/* main: carry out one command and return the byte a following status slot clocks out. */
static inline uint8_t seashell_command_reply(SEASHELL_SHARED seashell_state_t* s, uint8_t command) {
  if (command == SEASHELL_CMD_NOP || command == SEASHELL_CMD_NOP_IDLE) return SEASHELL_REPLY_ACK;
  if (command & SEASHELL_CMD_READ)
    return seashell_read_register(s, command & SEASHELL_CMD_READ_MASK);
  if (command == SEASHELL_CMD_RESYNC) {
    SEASHELL_ATOMIC {
      s->channel_next = SEASHELL_CHANNEL_SENSING;
      SEASHELL_SELECT_CHANNEL(SEASHELL_CHANNEL_SENSING);
    }
    return SEASHELL_REPLY_ACK;
  }
  if (command == SEASHELL_CMD_CLEAR) {
    SEASHELL_ATOMIC {
      s->overrun = 0;
      s->missed = 0;
    }
    s->bad_command = 0;
    return SEASHELL_REPLY_ACK;
  }
  s->bad_command = seashell_saturating_inc8(s->bad_command);
  return SEASHELL_REPLY_NAK;
}

#endif /* PRETOUCH_FIRMWARE_SEASHELL_LOGIC_H */
