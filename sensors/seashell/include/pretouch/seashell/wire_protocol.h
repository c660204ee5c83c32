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

#define SEASHELL_SAMPLE_PERIOD_US 28u          /* per channel: about 35.7 kHz */
#define SEASHELL_CHANNELS 2u                   /* 0 = sensing (cavity), 1 = reference */
#define SEASHELL_CHANNEL_SENSING 0u
#define SEASHELL_CHANNEL_REFERENCE 1u
#define SEASHELL_SAMPLES_PER_BUFFER 254u       /* per channel */
#define SEASHELL_TIMESTAMP_BYTES 4u
#define SEASHELL_BUFFER_BYTES (SEASHELL_TIMESTAMP_BYTES + SEASHELL_SAMPLES_PER_BUFFER * SEASHELL_CHANNELS)
#define SEASHELL_SAMPLE_MIDSCALE 128u
#define SEASHELL_BUFFERS_PER_UPDATE 6u         /* 1524 samples per channel per estimate, about 23 Hz */

#endif /* PRETOUCH_SEASHELL_WIRE_PROTOCOL_H */
