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
#include "filter.h"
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

/*
 * The observer's own rate (mobs_input_*, mobs_update_aligned): p = M·q̇_o is only as recent as q̇_o,
 * and a low-pass of the differenced positions delays it. The known torques the momentum is
 * integrated against, u = τ + Cᵀq̇_o − g, must be delayed alike, or every acceleration and every
 * change of the gravity torque reads as an external torque: they go through the same low-pass (same
 * coefficients, same period) before the integral, and through the backward difference's own lag λ
 * (periods) too, as u_k − λ·(u_k − u_{k−1}): without it the residual is off by K·λ·T·M·q̈ (e.g.
 * 0.025·M·q̈ at K = 50 1/s, 2 ms, λ = ¼). λ is where in the period the difference (q_k − q_{k−1})/T
 * reads the rate: a plant whose torque is held over each period and whose rate is continuous has
 * λ = ½ (the middle); the simulator's world (ODE's semi-implicit Euler in two 1 ms steps per 2 ms
 * period: q moves with the step's new rate) has x_k = q̇_{k−1} + ¾·T·q̈, λ = ¼. The residual is then τ_ext through the low-pass
 * and 1/(1 + s/K) in series: its delay ≈ 1/ω + 1/K + half a period (the difference), its
 * encoder-quantisation noise grows with ω·K (the rate's own RMS noise: √2·b·δ/(T·√12) for a
 * quantisation step δ, b = ωT/(2 + ωT)). Apart from the servo's rate filter, so that the observer
 * picks its own trade-off (the servo's damping is tuned on its filter).
 */
typedef struct {
    velocity_filter_t vf;                 /* backward difference + Tustin low-pass at ω (filter.h) */
    real_t u_f[CHAIN_MAX_JOINTS];         /* the known torques u, half a period late, through the same low-pass (N·m) */
    real_t u_prev[CHAIN_MAX_JOINTS];      /* last u (N·m) */
    real_t uh_prev[CHAIN_MAX_JOINTS];     /* last u_k − λ·(u_k − u_{k−1}) (N·m) */
    real_t lag_periods;                   /* λ, the difference's lag (periods, [0, 1]) */
    bool u_primed;                        /* an update has run since mobs_input_init: a restart is mid-run */
} mobs_input_t;

/**
 * Sets up the observer's rate for n joints, period dt_s (s), low-pass corner omega_rad_s (rad/s,
 * 0 < ω·dt ≤ 2: beyond 2 the Tustin pole is negative and the estimate rings) and the difference's
 * lag lag_periods (λ, periods, [0, 1]). Returns false on bad input.
 */
bool mobs_input_init(mobs_input_t *in, int n, real_t dt_s, real_t omega_rad_s, real_t lag_periods);

/**
 * Feeds one cycle's measured positions q (rad), taken dt_s (s) after the previous ones (≤ 0: the
 * nominal period); call every cycle, observer running or not. Returns q̇_o (rad/s, n values).
 */
const real_t *mobs_input_rate(mobs_input_t *in, const real_t *q, real_t dt_s);

/**
 * mobs_update on the rate of in (the last mobs_input_rate) with the known torques
 * u = τ_{k−1} + ½(β_{k−1} + β_k), λ periods late as the rate (u_k − λ·(u_k − u_{k−1})), and
 * through in's low-pass (the coefficients of the last
 * mobs_input_rate period). tau_applied_nm: the joint torques applied during the last period (N·m).
 * The first update after init/reset captures p(0). The first one after mobs_input_init starts the
 * low-pass on a zero history of u: the momentum was constant (dp/dt = u + τ_ext = 0) with no external
 * torque, the assumption of r = 0 at the start and of the rate low-pass's own start at rest. A restart
 * later (after mobs_reset: a host stall, the torque off) starts it settled on the current u, as if u had
 * been constant: the arm may be moving and accelerating, and a zero history would read about u·K/ω of
 * it as an external torque while the low-pass caught up (a false contact after every stall). Same
 * errors as mobs_update (then neither o nor in's torque low-pass changes).
 */
mobs_error_t mobs_update_aligned(mobs_t *o, mobs_input_t *in, const chain_model_t *m, const kin_state_t *ks,
                                 const real_t *tau_applied_nm, real_t *tau_ext_nm);

/** A constant English text for an error code. */
const char *mobs_strerror(mobs_error_t e);

#endif
