/*
 * Seashell fingertip firmware for the ATmega168 at 16 MHz (see README.md for pins and timing).
 *
 * Per 14 us slot:
 *   INT0 falling edge (from the gripper)  INTF0 starts one conversion of the channel on the mux
 *   INT0 interrupt                        count the trigger, advance the channel sequence
 *   ADC interrupt                         ADCH -> SPDR, then point the mux at the next channel
 *   main (polling SPIF)                   the byte left: take the master's command and load its
 *                                         reply into SPDR unless a sample already sits there
 * The SPI transfer is polled rather than interrupt-driven: an SPI handler's entry and exit alone
 * would cost about 40 cycles a slot. Worst-case cycles, counted from the disassembly by
 * tools/avr_cycles.cpp at every build (seashell_cycles.txt): INT0 46 + ADC 74, with their
 * entries 134 of the 224 cycles of a slot (60 %); the sample is in SPDR at most 104 cycles
 * (6.5 us) after the edge, 24 cycles inside the 8 us wire_protocol.h promises; main keeps
 * interrupts off for at most 13 cycles at a time.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#ifdef SEASHELL_EMBED_MCU_SECTION
#include <avr/avr_mcu_section.h>
AVR_MCU(F_CPU, "atmega168");
#endif

/* AVCC reference, left-adjusted result (8 bits in ADCH), channel in MUX0 (ADC0 sensing, ADC1
 * reference). */
#define ADMUX_BASE (_BV(REFS0) | _BV(ADLAR))
/* ADC on, interrupt on, prescaler 4 (4 MHz ADC clock), started in hardware by INT0's flag (auto
 * trigger, ADTS = 010 in ADCSRB): the conversion begins at the edge, not after an interrupt's
 * latency, which is what keeps the sample ready early enough in the 14 us slot. */
#define ADCSRA_RUN (_BV(ADEN) | _BV(ADATE) | _BV(ADIE) | _BV(ADPS1))

#define SEASHELL_ATOMIC ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
/* Only while the ADC is idle and its result has been read: the mux is latched at the start of a
 * conversion, but a change before ADCH is read would be harmless on silicon and wrong in
 * simulators that sample the mux at the read. The ADC interrupt applies channel_next anyway. */
#define SEASHELL_SELECT_CHANNEL(channel)                                     \
  do {                                                                       \
    if (!(ADCSRA & (_BV(ADSC) | _BV(ADIF)))) ADMUX = ADMUX_BASE | (channel); \
  } while (0)

#include "seashell_logic.h"

static SEASHELL_SHARED seashell_state_t g_state;

/* The conversion is already running (auto trigger); this only keeps the books. Executing this
 * vector also clears INTF0, which re-arms the trigger for the next edge. */
ISR(INT0_vect) {
  seashell_isr_trigger(&g_state);
}

ISR(ADC_vect) {
  SPDR = ADCH;                               /* first: this store is what the master waits for */
  const uint8_t collided = SPSR & _BV(WCOL); /* cleared by the next SPDR read */
  ADMUX = ADMUX_BASE | seashell_isr_sample(&g_state, collided);
}

static void hardware_init(void) {
  DDRB = _BV(DDB4);                /* MISO out; SS (PB2), MOSI, SCK in */
  PORTD = _BV(PORTD2);             /* pull-up on the trigger line: no false edges when open */
  DIDR0 = _BV(ADC0D) | _BV(ADC1D); /* analogue inputs: digital buffers off */
  ADMUX = ADMUX_BASE | SEASHELL_CHANNEL_SENSING;
  /* The first conversion after enabling takes 25 ADC clocks; do it now, so every triggered one
   * takes 13. */
  ADCSRA = _BV(ADEN) | _BV(ADPS1) | _BV(ADSC);
  while (ADCSRA & _BV(ADSC)) {
  }
  ADCSRB = _BV(ADTS1);             /* auto trigger source: external interrupt request 0 */
  ADCSRA = ADCSRA_RUN | _BV(ADIF); /* writing 1 clears the stale flag */
  SPCR = _BV(SPE);                 /* slave, mode 0, MSB first; completion polled */
  SPDR = SEASHELL_REPLY_ACK;
  EICRA = _BV(ISC01); /* INT0 on the falling edge */
  EIFR = _BV(INTF0);
  EIMSK = _BV(INT0);
}

int main(void) {
  const uint8_t reset_cause = MCUSR;
  MCUSR = 0;
  /* Interrupts are off from reset until here. */
  seashell_init(&g_state, reset_cause);
  hardware_init();
  sei();
  for (;;) {
    if (!(SPSR & _BV(SPIF))) continue;
    const uint8_t command = SPDR; /* SPSR then SPDR: clears SPIF (and WCOL) */
    seashell_transfer_done(&g_state);
    const uint8_t reply = seashell_command_reply(&g_state, command);
    SEASHELL_ATOMIC {
      if (seashell_reply_may_load(&g_state)) SPDR = reply;
    }
  }
}
