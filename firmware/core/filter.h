/*
 * filter.h - joint velocity estimate as libbarrett computes it: a backward
 * difference of the measured positions, then a first-order low-pass per joint
 * with corner ω (rad/s), discretised by the bilinear (Tustin) transform:
 *   y[k] = b·(x[k] + x[k-1]) + a·y[k-1],  b = ωT/(2+ωT),  a = (2-ωT)/(2+ωT).
 * libbarrett's default is ω = 180 rad/s on every joint (wam.md §4.5).
 */
#ifndef ARM_FILTER_H
#define ARM_FILTER_H

#include "chain.h"

typedef struct {
    int n;
    real_t b, a;                   /* coefficients, dimensionless */
    real_t inv_dt_s;               /* 1/T, 1/s */
    real_t dt_s;                   /* T the coefficients are for, s */
    real_t dt_nominal_s;           /* the period given to velocity_filter_init, s */
    real_t omega_rad_s;            /* the corner, rad/s */
    real_t q_prev[CHAIN_MAX_JOINTS];  /* rad */
    real_t x_prev[CHAIN_MAX_JOINTS];  /* raw difference, rad/s */
    real_t qd[CHAIN_MAX_JOINTS];      /* filtered, rad/s */
    bool primed;
} velocity_filter_t;

/** Sets up n joints for period dt_s (s) and corner omega_rad_s (rad/s). Returns false on bad input (n, dt <= 0, ω <= 0). */
bool velocity_filter_init(velocity_filter_t *f, int n, real_t dt_s, real_t omega_rad_s);

/**
 * Feeds the positions q (rad) of one cycle taken dt_s (s) after the previous ones (a late cycle:
 * more than the nominal period); the difference is divided by dt_s and the low-pass coefficients are
 * those of period dt_s. dt_s <= 0 or not finite: the nominal period. Returns the filtered velocities
 * (rad/s, n values).
 */
const real_t *velocity_filter_update_dt(velocity_filter_t *f, const real_t *q, real_t dt_s);

/** Feeds the positions q (rad) of one cycle; returns the filtered velocities (rad/s, n values). The first call primes and returns zeros. */
const real_t *velocity_filter_update(velocity_filter_t *f, const real_t *q);

#endif
