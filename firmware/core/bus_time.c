#include "bus_time.h"

#define MAX_STUFFED_REGION (34 + 64) /* SOF..CRC bits of an 8-byte frame */

uint16_t bus_time_crc15(const uint8_t *bits, int nbits)
{
    uint16_t crc = 0;
    for (int i = 0; i < nbits; i++) {
        uint16_t nxt = (uint16_t)(((crc >> 14) & 1u) ^ (bits[i] & 1u));
        crc = (uint16_t)((crc << 1) & 0x7FFFu);
        if (nxt) {
            crc ^= 0x4599u;
        }
    }
    return crc;
}

/* Writes SOF..CRC of f into bits[]; returns the bit count or -1. */
static int frame_region_bits(const can_frame_t *f, uint8_t *bits)
{
    if (f->dlc > 8 || f->id > 0x7FFu) {
        return -1;
    }
    int n = 0;
    bits[n++] = 0; /* SOF, dominant */
    for (int i = 10; i >= 0; i--) {
        bits[n++] = (uint8_t)((f->id >> i) & 1u);
    }
    bits[n++] = 0; /* RTR: data frame */
    bits[n++] = 0; /* IDE: standard ID */
    bits[n++] = 0; /* r0 */
    for (int i = 3; i >= 0; i--) {
        bits[n++] = (uint8_t)((f->dlc >> i) & 1u);
    }
    for (int b = 0; b < f->dlc; b++) {
        for (int i = 7; i >= 0; i--) {
            bits[n++] = (uint8_t)((f->data[b] >> i) & 1u);
        }
    }
    uint16_t crc = bus_time_crc15(bits, n);
    for (int i = 14; i >= 0; i--) {
        bits[n++] = (uint8_t)((crc >> i) & 1u);
    }
    return n;
}

int bus_time_stuff_bits(const can_frame_t *f)
{
    uint8_t bits[MAX_STUFFED_REGION];
    int n = frame_region_bits(f, bits);
    if (n < 0) {
        return -1;
    }
    int stuffed = 0;
    int run = 1;
    uint8_t last = bits[0];
    for (int i = 1; i < n; i++) {
        if (run == 5) {
            /* the stuff bit is the complement of last and starts a new run */
            stuffed++;
            last = (uint8_t)(last ^ 1u);
            run = 1;
        }
        if (bits[i] == last) {
            run++;
        } else {
            last = bits[i];
            run = 1;
        }
    }
    if (run == 5) {
        stuffed++; /* five equal bits ending the CRC still get their stuff bit */
    }
    return stuffed;
}

int bus_time_frame_bits(const can_frame_t *f)
{
    int s = bus_time_stuff_bits(f);
    if (s < 0) {
        return -1;
    }
    return bus_time_bits_nominal(f->dlc) + s;
}

int bus_time_bits_nominal(int dlc)
{
    if (dlc < 0 || dlc > 8) {
        return -1;
    }
    return 34 + 8 * dlc + BUS_TIME_FIXED_TAIL_BITS;
}

int bus_time_bits_worst(int dlc)
{
    if (dlc < 0 || dlc > 8) {
        return -1;
    }
    return bus_time_bits_nominal(dlc) + (34 + 8 * dlc - 1) / 4;
}

int64_t bus_time_bits_to_ns(int64_t nbits, int32_t bitrate_bit_s)
{
    if (bitrate_bit_s <= 0) {
        return 0;
    }
    return (nbits * 1000000000LL + bitrate_bit_s - 1) / bitrate_bit_s;
}

void bus_time_cycle_init(bus_time_cycle_t *c, int32_t bitrate_bit_s, int64_t period_ns)
{
    c->bitrate_bit_s = bitrate_bit_s;
    c->period_ns = period_ns;
    c->frames = 0;
    c->bits = 0;
    c->busy_ns = 0;
}

int bus_time_cycle_add(bus_time_cycle_t *c, const can_frame_t *f)
{
    int b = bus_time_frame_bits(f);
    if (b < 0) {
        return -1;
    }
    c->frames++;
    c->bits += b;
    c->busy_ns = bus_time_bits_to_ns(c->bits, c->bitrate_bit_s);
    return b;
}

int64_t bus_time_cycle_load_ppm(const bus_time_cycle_t *c)
{
    if (c->period_ns <= 0) {
        return 0;
    }
    return c->busy_ns * 1000000LL / c->period_ns;
}

bool bus_time_cycle_fits(const bus_time_cycle_t *c)
{
    return c->busy_ns <= c->period_ns;
}
