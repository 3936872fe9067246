/*
 * servo.h - the joint servo: PID on the joint set-points plus gravity
 * compensation and an optional feed-forward torque, saturated at each
 * joint's torque limit, as libbarrett's joint-position controller + gravity
 * compensator sum into the joint torques (wam.md §5).
 *
 *   τ_i = kp_i·(q_d,i − q_i) + ki_i·∫(q_d,i − q_i)dt + kd_i·(q̇_d,i − q̇_i) + τ_g,i + τ_ff,i
 *   |τ_i| ≤ tau_max_nm of joint i; the integral is clamped so that
 *   |ki_i·∫| ≤ integral_limit_nm_i (anti-windup) and frozen while saturated.
 * Units: rad, rad/s, N·m; kp in N·m/rad, ki in N·m/(rad·s), kd in N·m·s/rad.
 */
#ifndef ARM_SERVO_H
#define ARM_SERVO_H

#include <stdbool.h>

#include "chain.h"

typedef struct {
    int n;
    real_t kp[CHAIN_MAX_JOINTS];
    real_t ki[CHAIN_MAX_JOINTS];
    real_t kd[CHAIN_MAX_JOINTS];
    real_t integral_limit_nm[CHAIN_MAX_JOINTS];
    real_t tau_max_nm[CHAIN_MAX_JOINTS];
} servo_gains_t;

typedef struct {
    servo_gains_t g;
    real_t dt_s;
    real_t integral[CHAIN_MAX_JOINTS]; /* ∫ error dt, rad·s */
    bool saturated[CHAIN_MAX_JOINTS];  /* last output was clamped */
} servo_t;

/** Sets up the servo for period dt_s. Returns false on bad gains (negative, non-finite) or dt <= 0. */
bool servo_init(servo_t *s, const servo_gains_t *g, real_t dt_s);

/** Clears the integrators (call when torque is (re-)enabled). */
void servo_reset(servo_t *s);

/**
 * Joint torques (N·m) for set-points q_d, qd_d and measured q, qd, with
 * gravity torques tau_g and feed-forward tau_ff (either may be NULL = zero).
 * Returns the number of joints whose output was saturated this cycle.
 */
int servo_update(servo_t *s, const real_t *q_d, const real_t *qd_d, const real_t *q, const real_t *qd,
                 const real_t *tau_g, const real_t *tau_ff, real_t *tau_out);

#endif
