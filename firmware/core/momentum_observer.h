/*
 * momentum_observer.h - external joint torques without a torque sensor: the
 * generalized-momentum residual of De Luca & Mattone (2003/2005),
 *   r(t) = K·( p(t) − ∫₀ᵗ (τ + Cᵀ(q,q̇)·q̇ − g(q) + r) ds − p(0) ),   p = (M(q) + diag(I_r))·q̇
 * which in continuous time obeys ṙ = K·(τ_ext − r): a first-order low-pass
 * (time constant 1/K_i per joint) of the external joint torque τ_ext, from
 * the commanded torques and the measured joint positions and rates only (no
 * acceleration). M, Cᵀq̇ from rigid_body_dynamics.h, g from dynamics.h.
 *
 * Discrete time (one update per control cycle, period dt):
 *   z_k = z_{k−1} + dt·(τ_{k−1} + ½(β_{k−1} + β_k) + r_{k−1}),  β = Cᵀq̇ − g
 *   r_k = K·(p_k − z_k)
 * z is p(0) + the integral, kept instead of the integral itself so that it
 * stays near p (|z − p| = |r|/K): bounded in every scalar build however
 * long the run (a plain running integral of τ grows without bound and
 * would leave Q12.20's ±2048 range after minutes). τ_{k−1} is the torque
 * applied during the last period, i.e. the previous cycle's command. The
 * first update after init/reset only captures z = p(0) and outputs r = 0.
 * Stable for 0 < K_i·dt ≤ 1.
 *
 * What the residual contains besides contacts: every torque the model leaves
 * out — joint friction and damping, torque saturation the caller did not
 * apply to τ, model errors in M and g. Cost per update: one M (CRBA), one
 * Cᵀq̇, one g, an n×n product: O(n²), fixed bounds, no allocation.
 */
#ifndef ARM_MOMENTUM_OBSERVER_H
#define ARM_MOMENTUM_OBSERVER_H

#include <stdbool.h>

#include "chain.h"
#include "kinematics.h"

typedef enum {
    MOBS_OK = 0,
    MOBS_ERR_BAD_INPUT,  /* NULL pointer, joint count, dt ≤ 0, or a gain with K·dt outside (0, 1] */
    MOBS_ERR_NOT_FINITE, /* a rate, torque or computed term is not finite: the state is left as it was */
} mobs_error_t;

/** Observer state, owned by the caller (one per arm). */
typedef struct {
    int n;                            /* joints */
    real_t dt_s;                      /* update period (s) */
    real_t gain_1_s[CHAIN_MAX_JOINTS]; /* K_i (1/s) */
    bool started;                     /* false until the first update captured p(0) */
    real_t z[CHAIN_MAX_JOINTS];       /* p(0) + ∫(τ + Cᵀq̇ − g + r) (N·m·s) */
    real_t beta_prev[CHAIN_MAX_JOINTS]; /* last update's Cᵀq̇ − g (N·m) */
    real_t r[CHAIN_MAX_JOINTS];       /* the residual τ̂_ext (N·m) */
} mobs_t;

/**
 * Sets up an observer for n joints updated every dt_s seconds with gains
 * gain_1_s[0..n-1] (1/s, each with 0 < K·dt ≤ 1). Returns MOBS_OK or
 * MOBS_ERR_BAD_INPUT (o is then unusable: n = 0).
 */
mobs_error_t mobs_init(mobs_t *o, int n, real_t dt_s, const real_t *gain_1_s);

/** Forgets the integral: the next update restarts from p(0) (e.g. after a fault or a brake release). */
void mobs_reset(mobs_t *o);

/**
 * One update with the configuration of ks (kinematics_compute at the
 * measured q), the measured rates qd (rad/s) and tau_applied_nm, the joint
 * torques applied during the last period (N·m; the previous cycle's command
 * after saturation). Writes the residual τ̂_ext (N·m, n values) into
 * tau_ext_nm when it is not NULL (also kept in o->r).
 */
mobs_error_t mobs_update(mobs_t *o, const chain_model_t *m, const kin_state_t *ks, const real_t *qd,
                         const real_t *tau_applied_nm, real_t *tau_ext_nm);

/** A constant English text for an error code. */
const char *mobs_strerror(mobs_error_t e);

#endif
