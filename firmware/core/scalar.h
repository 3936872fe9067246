/*
 * scalar.h - the one place that decides what a real number is in the core.
 *
 * Build switch (exactly one, default REAL_DOUBLE):
 *   -DREAL_DOUBLE  real_t = double                 (host default)
 *   -DREAL_FLOAT   real_t = float                  (Cortex-M4F, single-precision FPU)
 *   -DREAL_FIXED   real_t = Q12.20 in an int32_t   (Cortex-M3, no FPU)
 *
 * Q12.20: 1 sign bit, 11 integer bits, 20 fraction bits. Range [-2048, 2048),
 * resolution 2^-20 = 9.54e-7. Chosen so that every quantity the core handles
 * fits one format: angles (|q| < 2π), lengths (< 2 m), Jacobian entries,
 * determinants down to ~1e-5, gravity torques and potential energies of a
 * 7-DOF arm (< 2000 N·m, J). Products use 64-bit intermediates; every
 * operation saturates at the range ends instead of wrapping; sin, cos, atan2
 * and sqrt are integer-only (CORDIC and bitwise square root), deterministic
 * across hosts and targets. The fixed build contains no floating-point
 * operation (checked by `make cortex-m`, which greps the objects for
 * __aeabi_f* / __aeabi_d* references).
 *
 * In the fixed build real_t is a struct, so arithmetic written with C
 * operators on real_t does not compile: every operation must go through the
 * r_* functions below. That is what keeps one source valid for all three.
 *
 * Literal constants: R(0.5) in expressions, R_INIT(0.5) in static
 * initialisers. Both are folded at compile time for literal arguments; never
 * pass a variable to R() in core code (in the fixed build that would be a
 * floating-point conversion at run time).
 *
 * Conversions to and from double (r_from_double, r_to_double) live in
 * scalar_conv.h, for code at the edge (loaders, tests, tools), never the core.
 */
#ifndef ARM_SCALAR_H
#define ARM_SCALAR_H

#include <stdint.h>
#include <stdbool.h>

#if !defined(REAL_DOUBLE) && !defined(REAL_FLOAT) && !defined(REAL_FIXED)
#define REAL_DOUBLE 1
#endif

#if (defined(REAL_DOUBLE) + defined(REAL_FLOAT) + defined(REAL_FIXED)) != 1
#error "define exactly one of REAL_DOUBLE, REAL_FLOAT, REAL_FIXED"
#endif

/* ------------------------------------------------------------------------ */
#if defined(REAL_DOUBLE) || defined(REAL_FLOAT)

#include <math.h>

#if defined(REAL_DOUBLE)
typedef double real_t;
#define REAL_NAME "double"
#define REAL_EPSILON 2.220446049250313e-16 /* machine epsilon, dimensionless */
#define R_SIN sin
#define R_COS cos
#define R_SQRT sqrt
#define R_ATAN2 atan2
#define R_FABS fabs
#define R_FLOOR floor
#define R_ACOS acos
#else
typedef float real_t;
#define REAL_NAME "float"
#define REAL_EPSILON 1.1920929e-7
#define R_SIN sinf
#define R_COS cosf
#define R_SQRT sqrtf
#define R_ATAN2 atan2f
#define R_FABS fabsf
#define R_FLOOR floorf
#define R_ACOS acosf
#endif

#define R(x) ((real_t)(x))
#define R_INIT(x) ((real_t)(x))

static inline real_t r_add(real_t a, real_t b) { return a + b; }
static inline real_t r_sub(real_t a, real_t b) { return a - b; }
static inline real_t r_mul(real_t a, real_t b) { return a * b; }
/** a / b; b == 0 gives ±inf (callers check denominators first). */
static inline real_t r_div(real_t a, real_t b) { return a / b; }
static inline real_t r_neg(real_t a) { return -a; }
static inline real_t r_abs(real_t a) { return R_FABS(a); }
/** sqrt(a) for a >= 0; a < 0 returns 0 (never NaN inside the core). */
static inline real_t r_sqrt(real_t a)
{
    if (!(a > R(0))) {
        return R(0);
    }
    return R_SQRT(a); /* cppcheck-suppress invalidFunctionArg ; a > 0 here */
}
static inline real_t r_sin(real_t a) { return R_SIN(a); }
/** sin and cos of a (rad) at once (one CORDIC run in the fixed build). */
static inline void r_sincos(real_t a, real_t *s, real_t *c)
{
    *s = R_SIN(a);
    *c = R_COS(a);
}
static inline real_t r_cos(real_t a) { return R_COS(a); }
/** atan2(y, x) in rad, in (-π, π]; atan2(0, 0) = 0. */
static inline real_t r_atan2(real_t y, real_t x) { return R_ATAN2(y, x); }
static inline bool r_lt(real_t a, real_t b) { return a < b; }
static inline bool r_le(real_t a, real_t b) { return a <= b; }
static inline bool r_gt(real_t a, real_t b) { return a > b; }
static inline bool r_ge(real_t a, real_t b) { return a >= b; }
static inline bool r_eq(real_t a, real_t b) { return a == b; }
static inline bool r_is_zero(real_t a) { return a == R(0); }
/** True when a is a finite number (not NaN, not ±inf). */
static inline bool r_isfinite(real_t a) { return isfinite(a) != 0; }
static inline real_t r_from_int(int32_t i) { return (real_t)i; }
/** Largest integer <= a (a within int32 range). */
static inline int32_t r_floor_int(real_t a) { return (int32_t)R_FLOOR(a); }

#endif /* REAL_DOUBLE || REAL_FLOAT */

/* ------------------------------------------------------------------------ */
#if defined(REAL_FIXED)

typedef struct {
    int32_t q; /* value · 2^20 */
} real_t;

#define REAL_NAME "fixed-q12.20"
#define REAL_FRAC_BITS 20
#define REAL_ONE_RAW (1 << REAL_FRAC_BITS)
#define REAL_EPSILON 9.5367431640625e-07 /* 2^-20 */

#define R_RAW_(x) ((int32_t)((x) * 1048576.0 + ((x) >= 0 ? 0.5 : -0.5)))
#define R(x) ((real_t){R_RAW_(x)})
#define R_INIT(x) {R_RAW_(x)}

static inline real_t r_from_raw(int32_t raw)
{
    real_t r;
    r.q = raw;
    return r;
}

static inline real_t r_sat64_(int64_t v)
{
    if (v > INT32_MAX) {
        return r_from_raw(INT32_MAX);
    }
    if (v < -INT32_MAX) {
        return r_from_raw(-INT32_MAX); /* symmetric range keeps -x defined */
    }
    return r_from_raw((int32_t)v);
}

static inline real_t r_add(real_t a, real_t b) { return r_sat64_((int64_t)a.q + b.q); }
static inline real_t r_sub(real_t a, real_t b) { return r_sat64_((int64_t)a.q - b.q); }

/** a·b, rounded to nearest (ties away from zero), saturating. */
static inline real_t r_mul(real_t a, real_t b)
{
    int64_t p = (int64_t)a.q * (int64_t)b.q;
    int64_t half = (int64_t)1 << (REAL_FRAC_BITS - 1);
    int64_t r = p >= 0 ? (p + half) / REAL_ONE_RAW : -((-p + half) / REAL_ONE_RAW);
    return r_sat64_(r);
}

/** a / b rounded to nearest, saturating; b == 0 saturates with the sign of a. */
static inline real_t r_div(real_t a, real_t b)
{
    int64_t n = (int64_t)a.q * REAL_ONE_RAW;
    int64_t d = b.q;
    uint64_t ud = (uint64_t)(d < 0 ? -d : d);
    if (ud == 0u) {
        return r_from_raw(a.q >= 0 ? INT32_MAX : -INT32_MAX);
    }
    bool neg = (n < 0) != (d < 0);
    uint64_t un = (uint64_t)(n < 0 ? -n : n);
    uint64_t uq = (un + ud / 2u) / ud;
    if (uq > (uint64_t)INT32_MAX) {
        uq = (uint64_t)INT32_MAX;
    }
    return r_from_raw(neg ? -(int32_t)uq : (int32_t)uq);
}

static inline real_t r_neg(real_t a) { return r_from_raw(-a.q); }
static inline real_t r_abs(real_t a) { return r_from_raw(a.q < 0 ? -a.q : a.q); }
static inline bool r_lt(real_t a, real_t b) { return a.q < b.q; }
static inline bool r_le(real_t a, real_t b) { return a.q <= b.q; }
static inline bool r_gt(real_t a, real_t b) { return a.q > b.q; }
static inline bool r_ge(real_t a, real_t b) { return a.q >= b.q; }
static inline bool r_eq(real_t a, real_t b) { return a.q == b.q; }
static inline bool r_is_zero(real_t a) { return a.q == 0; }
/** Fixed point has no NaN/inf: a saturated value counts as not finite. */
static inline bool r_isfinite(real_t a) { return a.q != INT32_MAX && a.q != -INT32_MAX && a.q != INT32_MIN; }
static inline real_t r_from_int(int32_t i) { return r_sat64_((int64_t)i * REAL_ONE_RAW); }
static inline int32_t r_floor_int(real_t a) { return a.q >= 0 ? a.q / REAL_ONE_RAW : -((-(int64_t)a.q + REAL_ONE_RAW - 1) / REAL_ONE_RAW); }
static inline int32_t r_to_raw(real_t a) { return a.q; }

/** sqrt(a) for a >= 0 (a < 0 gives 0): bitwise integer square root of a·2^20, 32 steps. */
static inline real_t r_sqrt(real_t a)
{
    if (a.q <= 0) {
        return r_from_raw(0);
    }
    uint64_t x = (uint64_t)a.q << REAL_FRAC_BITS;
    uint64_t res = 0;
    uint64_t bit = (uint64_t)1 << 62;
    while (bit > x) {
        bit >>= 2;
    }
    while (bit != 0) {
        if (x >= res + bit) {
            x -= res + bit;
            res = (res >> 1) + bit;
        } else {
            res >>= 1;
        }
        bit >>= 2;
    }
    if (x > res) {
        res++; /* round to nearest */
    }
    return r_from_raw((int32_t)res);
}

/* CORDIC, 30 iterations in Q2.30: atan(2^-i) · 2^30. */
#define R_CORDIC_N_ 30
static const int32_t r_cordic_atan_q30_[R_CORDIC_N_] = {
    843314857, 497837829, 263043837, 133525159, 67021687, 33543516, 16775851, 8388437,
    4194283,   2097149,   1048576,   524288,    262144,   131072,   65536,    32768,
    16384,     8192,      4096,      2048,      1024,     512,      256,      128,
    64,        32,        16,        8,         4,        2};
#define R_CORDIC_K_Q30_ 652032874   /* Π cos(atan 2^-i) · 2^30 */
#define R_PI_Q20_ 3294199           /* π · 2^20 */
#define R_TWO_PI_Q20_ 6588397       /* 2π · 2^20 */
#define R_HALF_PI_Q30_ 1686629713   /* π/2 · 2^30 */

/** sin and cos of a (rad) at once: one CORDIC run in the fixed build. */
static inline void r_sincos(real_t a, real_t *s, real_t *c)
{
    int32_t t = a.q % R_TWO_PI_Q20_; /* |t| < 2π */
    if (t > R_PI_Q20_) {
        t -= R_TWO_PI_Q20_;
    } else if (t < -R_PI_Q20_) {
        t += R_TWO_PI_Q20_;
    }
    int32_t sign = 1;
    /* fold into [-π/2, π/2]: sin(π - t) = sin t, cos(π - t) = -cos t */
    if (t > R_PI_Q20_ / 2) {
        t = R_PI_Q20_ - t;
        sign = -1;
    } else if (t < -(R_PI_Q20_ / 2)) {
        t = -R_PI_Q20_ - t;
        sign = -1;
    }
    int64_t z = (int64_t)t * 1024; /* Q20 -> Q30 */
    int64_t x = R_CORDIC_K_Q30_;
    int64_t y = 0;
    for (int i = 0; i < R_CORDIC_N_; i++) {
        int64_t xs = x >> i; /* arithmetic shift (gcc/clang): no 64-bit division on the M3 */
        int64_t ys = y >> i;
        if (z >= 0) {
            x -= ys;
            y += xs;
            z -= r_cordic_atan_q30_[i];
        } else {
            x += ys;
            y -= xs;
            z += r_cordic_atan_q30_[i];
        }
    }
    /* Q30 -> Q20 with rounding */
    int64_t xr = x >= 0 ? (x + 512) / 1024 : -((-x + 512) / 1024);
    int64_t yr = y >= 0 ? (y + 512) / 1024 : -((-y + 512) / 1024);
    *s = r_sat64_(yr);
    *c = r_sat64_(sign * xr);
}

static inline real_t r_sin(real_t a)
{
    real_t s, c;
    r_sincos(a, &s, &c);
    return s;
}

static inline real_t r_cos(real_t a)
{
    real_t s, c;
    r_sincos(a, &s, &c);
    return c;
}

/** atan2(y, x) in rad (Q20), in (-π, π]; atan2(0, 0) = 0. CORDIC vectoring. */
static inline real_t r_atan2(real_t y, real_t x)
{
    if (x.q == 0 && y.q == 0) {
        return r_from_raw(0);
    }
    int64_t xx = x.q;
    int64_t yy = y.q;
    int64_t z = 0; /* Q30 */
    /* rotate into the right half plane first */
    if (xx < 0) {
        int64_t tmp = xx;
        if (yy >= 0) {
            xx = yy;
            yy = -tmp;
            z = R_HALF_PI_Q30_;
        } else {
            xx = -yy;
            yy = tmp;
            z = -(int64_t)R_HALF_PI_Q30_;
        }
    }
    /* scale up small vectors for resolution (bounded: at most 40 doublings) */
    for (int i = 0; i < 40 && xx < ((int64_t)1 << 40) && yy < ((int64_t)1 << 40) && yy > -((int64_t)1 << 40); i++) {
        xx *= 2;
        yy *= 2;
    }
    for (int i = 0; i < R_CORDIC_N_; i++) {
        int64_t xs = xx >> i;
        int64_t ys = yy >> i;
        if (yy > 0) {
            xx += ys;
            yy -= xs;
            z += r_cordic_atan_q30_[i];
        } else {
            xx -= ys;
            yy += xs;
            z -= r_cordic_atan_q30_[i];
        }
    }
    int64_t zr = z >= 0 ? (z + 512) / 1024 : -((-z + 512) / 1024);
    if (zr <= -R_PI_Q20_) {
        zr = R_PI_Q20_;
    }
    return r_sat64_(zr);
}

#endif /* REAL_FIXED */

/* ------------------------------------------------------------------------ */
/* Common helpers, written once on top of the primitives above. */

#define R_ZERO R(0.0)
#define R_ONE R(1.0)
#define R_PI R(3.14159265358979323846)
#define R_TWO_PI R(6.28318530717958647692)
#define R_HALF_PI R(1.57079632679489661923)

static inline real_t r_min(real_t a, real_t b) { return r_lt(a, b) ? a : b; }
static inline real_t r_max(real_t a, real_t b) { return r_gt(a, b) ? a : b; }
/** a clamped into [lo, hi] (lo <= hi). */
static inline real_t r_clamp(real_t a, real_t lo, real_t hi) { return r_lt(a, lo) ? lo : (r_gt(a, hi) ? hi : a); }
static inline real_t r_sq(real_t a) { return r_mul(a, a); }
/** a·b + c. */
static inline real_t r_mac(real_t a, real_t b, real_t c) { return r_add(r_mul(a, b), c); }
/** sqrt(a² + b²) without intermediate overflow in the fixed build. */
static inline real_t r_hypot(real_t a, real_t b)
{
    real_t x = r_abs(a);
    real_t y = r_abs(b);
    real_t m = r_max(x, y);
    if (r_is_zero(m)) {
        return R_ZERO;
    }
    real_t n = r_min(x, y);
    real_t t = r_div(n, m);
    return r_mul(m, r_sqrt(r_add(R_ONE, r_mul(t, t))));
}
/** Sign of a: -1, 0 or +1 as real_t. */
static inline real_t r_sign(real_t a) { return r_gt(a, R_ZERO) ? R_ONE : (r_lt(a, R_ZERO) ? r_neg(R_ONE) : R_ZERO); }
/** acos(c) in rad for c clamped into [-1, 1], via atan2(sqrt(1-c²), c). */
static inline real_t r_acos(real_t c)
{
    real_t cc = r_clamp(c, r_neg(R_ONE), R_ONE);
    return r_atan2(r_sqrt(r_sub(R_ONE, r_mul(cc, cc))), cc);
}
/** Angle a (rad) wrapped into (-π, π]. */
static inline real_t r_wrap_pi(real_t a)
{
    real_t t = r_sub(a, r_mul(R_TWO_PI, r_from_int(r_floor_int(r_div(r_add(a, R_PI), R_TWO_PI)))));
    return r_le(t, r_neg(R_PI)) ? r_add(t, R_TWO_PI) : t;
}

#endif /* ARM_SCALAR_H */
