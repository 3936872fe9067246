/*
 * scalar_conv.h - real_t <-> double at the edge of the core.
 *
 * For loaders, tests, tools and the app: never include this from core .c
 * files (in the fixed build these are floating-point operations, which the
 * Cortex-M3 image must not contain).
 */
#ifndef ARM_SCALAR_CONV_H
#define ARM_SCALAR_CONV_H

#include "scalar.h"

#if defined(REAL_FIXED)
/** Nearest Q12.20 value of d, saturated to the range; NaN maps to the saturated (not-finite) value. */
static inline real_t r_from_double(double d)
{
    if (!(d == d)) {
        return r_from_raw(INT32_MAX);
    }
    double s = d * 1048576.0;
    if (s >= 2147483647.0) {
        return r_from_raw(INT32_MAX);
    }
    if (s <= -2147483647.0) {
        return r_from_raw(-INT32_MAX);
    }
    return r_from_raw((int32_t)(s >= 0 ? s + 0.5 : s - 0.5));
}
static inline double r_to_double(real_t r) { return (double)r.q / 1048576.0; }
#else
static inline real_t r_from_double(double d) { return (real_t)d; }
static inline double r_to_double(real_t r) { return (double)r; }
#endif

#endif /* ARM_SCALAR_CONV_H */
