/*
 * The seashell fingertip's data path, shared by the fingertip firmware (C, avr-gcc) and the host
 * signal processing (C++). Plain C99 so both compilers read the same definitions.
 *
 * Path: microphone -> MAX9814 amplifier -> ATmega168 ADC (8 bits, left-adjusted) -> SPI slave ->
 * PR2 gripper FPGA, which triggers one conversion per channel every sample period and packs the
 * bytes into buffers that the EtherCAT driver republishes unchanged.
 *
 * Buffer layout (SEASHELL_BUFFER_BYTES bytes):
 *   bytes 0..3   timestamp of the first sample, microseconds, little-endian uint32 (wraps)
 *   bytes 4..    SEASHELL_SAMPLES_PER_BUFFER pairs, interleaved: sensing channel, reference channel
 * Samples are unsigned 8-bit, mid-scale (silence) at SEASHELL_SAMPLE_MIDSCALE.
 */
#ifndef PRETOUCH_SEASHELL_WIRE_PROTOCOL_H
#define PRETOUCH_SEASHELL_WIRE_PROTOCOL_H

/* The definitions below are aligned by hand as a table. */
/* clang-format off */

#define SEASHELL_SAMPLE_PERIOD_US 28u          /* per channel: about 35.7 kHz */
#define SEASHELL_CHANNELS 2u                   /* 0 = sensing (cavity), 1 = reference */
#define SEASHELL_CHANNEL_SENSING 0u
#define SEASHELL_CHANNEL_REFERENCE 1u
#define SEASHELL_SAMPLES_PER_BUFFER 254u       /* per channel */
#define SEASHELL_TIMESTAMP_BYTES 4u
#define SEASHELL_BUFFER_BYTES (SEASHELL_TIMESTAMP_BYTES + SEASHELL_SAMPLES_PER_BUFFER * SEASHELL_CHANNELS)
#define SEASHELL_SAMPLE_MIDSCALE 128u
#define SEASHELL_BUFFERS_PER_UPDATE 6u         /* 1524 samples per channel per estimate, about 23 Hz */

/*
 * ---------------------------------------------------------------------------------------------
 * Fingertip side of the link (ATmega168 firmware, firmware/seashell/). The host reads the same
 * definitions to talk to the firmware; nothing here changes the buffer layout above.
 *
 * Slots. The gripper (SPI master) runs the link in slots of SEASHELL_SLOT_PERIOD_US: two slots per
 * sample period, one per channel. Every slot has exactly one 8-bit SPI transfer.
 *   - Sample slot: a falling edge on INT0 starts one conversion; the master clocks one byte at
 *     least SEASHELL_SAMPLE_READY_US after the edge and finishes it at most
 *     SEASHELL_TRANSFER_DEADLINE_US after the edge. MISO carries that conversion's sample. The
 *     channel alternates per trigger: sensing, reference, sensing, ... from reset or a RESYNC.
 *   - Status slot: the master clocks one byte without an INT0 edge. MISO carries the reply to the
 *     command the master sent on MOSI in the previous transfer. A status slot moves neither the
 *     channel sequence nor any sample, so the sample stream keeps its order; the master places
 *     status slots between buffers (each buffer's own timestamp then accounts for the pause).
 * Commands. Every MOSI byte is a command to the firmware. During sampling the master sends NOP;
 * a command's reply is clocked out only if the next transfer is a status slot, otherwise the next
 * sample replaces it.
 * 16-bit counters are read low byte first: reading *_LO latches the high byte, and the following
 * read of *_HI returns the latched value, so a count never tears between the two reads.
 */
#define SEASHELL_SLOT_PERIOD_US 14u            /* SEASHELL_SAMPLE_PERIOD_US / SEASHELL_CHANNELS */
#define SEASHELL_SPI_CLOCK_HZ 3125000u         /* gripper's SCK; SPI mode 0, MSB first */
#define SEASHELL_SAMPLE_READY_US 8u            /* earliest transfer start after the INT0 edge */
#define SEASHELL_TRANSFER_DEADLINE_US 13u      /* latest transfer end after the INT0 edge */

#define SEASHELL_CMD_NOP 0x00u                 /* also 0xFF (an idle MOSI line) */
#define SEASHELL_CMD_NOP_IDLE 0xFFu
#define SEASHELL_CMD_RESYNC 0x40u              /* next trigger converts the sensing channel */
#define SEASHELL_CMD_CLEAR 0x41u               /* zero the overrun, missed and bad-command counts */
#define SEASHELL_CMD_READ 0x80u                /* 0x80 | register: reply is that register */
#define SEASHELL_CMD_READ_MASK 0x7Fu

#define SEASHELL_REPLY_ACK 0xACu               /* reply to NOP, RESYNC, CLEAR */
#define SEASHELL_REPLY_NAK 0x15u               /* reply to an unknown command or register */

/* Register file (read with SEASHELL_CMD_READ | register). */
#define SEASHELL_REG_ID0 0u                    /* SEASHELL_ID0 */
#define SEASHELL_REG_ID1 1u                    /* SEASHELL_ID1 */
#define SEASHELL_REG_VERSION_MAJOR 2u
#define SEASHELL_REG_VERSION_MINOR 3u
#define SEASHELL_REG_FLAGS 4u                  /* SEASHELL_FLAG_* */
#define SEASHELL_REG_OVERRUN_LO 5u             /* samples lost: replaced before the master clocked */
#define SEASHELL_REG_OVERRUN_HI 6u             /* them, or written during a transfer (saturates) */
#define SEASHELL_REG_MISSED 7u                 /* triggers during a conversion (saturates at 255) */
#define SEASHELL_REG_BAD_COMMAND 8u            /* unknown commands or registers (saturates) */
#define SEASHELL_REG_CONVERSIONS_LO 9u         /* conversions since reset, wraps at 0x10000 */
#define SEASHELL_REG_CONVERSIONS_HI 10u
#define SEASHELL_REG_RESET_CAUSE 11u           /* MCUSR at start: 1 power-on, 2 external, 4 brown-out, 8 watchdog */
#define SEASHELL_REG_COUNT 12u

#define SEASHELL_ID0 0x53u                     /* 'S' */
#define SEASHELL_ID1 0x48u                     /* 'H' */
#define SEASHELL_VERSION_MAJOR 2u              /* 1 = the stream-only original; 2 adds commands */
#define SEASHELL_VERSION_MINOR 0u

#define SEASHELL_FLAG_NEXT_REFERENCE 0x01u     /* the next trigger converts the reference channel */
#define SEASHELL_FLAG_SAMPLE_PENDING 0x02u     /* a sample waits in the SPI register */

/* clang-format on */

#endif /* PRETOUCH_SEASHELL_WIRE_PROTOCOL_H */
