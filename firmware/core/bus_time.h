/*
 * bus_time.h - time on the wire of classical CAN frames (11-bit IDs, data
 * frames), and the bus load of a control cycle.
 *
 * A frame is SOF, 11-bit ID, RTR, IDE, r0, 4-bit DLC, 8·DLC data bits,
 * CRC-15 (polynomial 0x4599 over SOF..data), then CRC delimiter, ACK slot,
 * ACK delimiter, 7-bit EOF and the 3-bit inter-frame space. Bit stuffing
 * (a complement bit after 5 equal bits) applies from SOF to the end of the
 * CRC and is computed from the frame's actual bits. 8 data bytes take 111
 * bits without stuffing and at most 135 with it (Linux can/length.h).
 * Pure integer code, no real_t.
 */
#ifndef ARM_BUS_TIME_H
#define ARM_BUS_TIME_H

#include <stdbool.h>
#include <stdint.h>

#include "puck.h" /* can_frame_t */

#define BUS_TIME_FIXED_TAIL_BITS 13 /* CRC delim + ACK slot + ACK delim + EOF 7 + IFS 3 */

/** CRC-15/CAN of the first nbits bits of bits[] (one bit per byte, 0 or 1). */
uint16_t bus_time_crc15(const uint8_t *bits, int nbits);

/** Bits on the wire of frame f, stuffing included, IFS included. -1 for a bad frame. */
int bus_time_frame_bits(const can_frame_t *f);
/** Stuff bits the frame's own bit pattern needs. -1 for a bad frame. */
int bus_time_stuff_bits(const can_frame_t *f);
/** Bits of a frame with dlc data bytes without any stuffing (47 + 8·dlc + ... = 111 for 8). */
int bus_time_bits_nominal(int dlc);
/** Upper bound with worst-case stuffing: nominal + floor((34 + 8·dlc - 1)/4). */
int bus_time_bits_worst(int dlc);

/** Wire time in ns of nbits at bitrate_bit_s (rounded up). */
int64_t bus_time_bits_to_ns(int64_t nbits, int32_t bitrate_bit_s);

/** Traffic of one control cycle. */
typedef struct {
    int32_t bitrate_bit_s;  /* e.g. 1000000 */
    int64_t period_ns;      /* control period, e.g. 2000000 for 500 Hz */
    int frames;             /* frames charged this cycle */
    int64_t bits;           /* their bits on the wire */
    int64_t busy_ns;        /* = bits at bitrate */
} bus_time_cycle_t;

/** Starts an empty cycle at bitrate and period. */
void bus_time_cycle_init(bus_time_cycle_t *c, int32_t bitrate_bit_s, int64_t period_ns);
/** Charges frame f to the cycle; returns its bits (or -1, nothing charged). */
int bus_time_cycle_add(bus_time_cycle_t *c, const can_frame_t *f);
/** Bus load of the cycle in parts per million of the period. */
int64_t bus_time_cycle_load_ppm(const bus_time_cycle_t *c);
/** True when the cycle's traffic fits the period (busy time <= period). */
bool bus_time_cycle_fits(const bus_time_cycle_t *c);

#endif
