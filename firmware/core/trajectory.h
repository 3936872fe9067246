/*
 * trajectory.h - reference motions the redundancy resolution follows:
 * a Cartesian straight line between two poses at a commanded speed, a hold,
 * and a joint-space move (homing).
 *
 * Time scaling. Every motion is a path x(σ), σ ∈ [0, 1], timed by one
 * trapezoidal profile σ(t): constant acceleration σ̈ from rest, cruise at σ̇,
 * constant deceleration to rest (triangular when the path is too short to
 * reach the cruise rate). σ̇ and σ̈ are the largest that keep every limit:
 *   line:  |ṗ| <= v (m/s), |p̈| <= a (m/s²), |ω| <= w (rad/s), |ω̇| <= α (rad/s²)
 *   joint: |q̇_i| <= vel_frac·qd_max_i, |q̈_i| <= acc_frac·qdd_max_i
 * The acceleration is bounded (piecewise constant), the velocity continuous.
 *
 * Line path (base frame, tool point):
 *   p(σ) = p0 + σ·(p1 − p0)
 *   R(σ) = R0 · exp(σ·w),  w = log(R0ᵀ·R1)  (the SO(3) geodesic, = slerp)
 *   twist: v = σ̇·(p1 − p0), ω = σ̇·R0·w (base frame; R0·exp(σw)·w = R0·w)
 * Position-only lines (position_only, e.g. the 4-DOF WAM) ignore the
 * orientation and report ω = 0.
 *
 * Sampling is a pure function of the time since the start (s), so any
 * control period works (2 ms default, 1 ms, …); a caller that slows the
 * motion down (path scaling, redundancy.h) samples at its own path time.
 */
#ifndef ARM_TRAJECTORY_H
#define ARM_TRAJECTORY_H

#include <stdbool.h>

#include "chain.h"
#include "linalg.h"

typedef enum {
    TRAJ_OK = 0,
    TRAJ_ERR_BAD_INPUT, /* NULL pointer, non-finite number, or a speed/acceleration <= 0 */
    TRAJ_ERR_RANGE,     /* a joint target outside the model's position limits */
} traj_error_t;

typedef enum {
    TRAJ_HOLD = 0,  /* stay at one pose */
    TRAJ_LINE = 1,  /* Cartesian straight line */
    TRAJ_JOINT = 2, /* joint-space move */
} traj_kind_t;

/** The trapezoidal σ(t) profile: σ from 0 to 1. */
typedef struct {
    real_t sd_1_s;     /* cruise rate σ̇ (1/s) */
    real_t sdd_1_s2;   /* acceleration σ̈ (1/s²) */
    real_t t_acc_s;    /* duration of the acceleration (= deceleration) phase */
    real_t t_cruise_s; /* duration of the cruise */
    real_t t_total_s;
} traj_profile_t;

typedef struct {
    traj_kind_t kind;
    bool position_only;
    frame_t start;     /* line start / hold pose (base frame) */
    frame_t end;       /* line end */
    vec3_t dp_m;       /* p1 − p0 */
    vec3_t w_rad;      /* log(R0ᵀ·R1), start frame */
    vec3_t w_base_rad; /* R0·w, base frame */
    int n;                        /* joint move: joints */
    real_t q0[CHAIN_MAX_JOINTS];  /* joint move start (rad) */
    real_t dq[CHAIN_MAX_JOINTS];  /* joint move q1 − q0 (rad) */
    traj_profile_t prof;
} traj_t;

typedef struct {
    real_t sigma;          /* path parameter in [0, 1] */
    real_t sigma_dot_1_s;
    bool done;             /* t >= duration */
    frame_t pose;          /* line / hold: desired tool pose, base frame */
    vec3_t v_m_s;          /* desired tool-point velocity, base frame */
    vec3_t w_rad_s;        /* desired angular velocity, base frame */
    vec3_t a_m_s2;         /* desired tool-point acceleration, base frame */
    real_t q[CHAIN_MAX_JOINTS];    /* joint move: position (rad) */
    real_t qd[CHAIN_MAX_JOINTS];   /* joint move: velocity (rad/s) */
    real_t qdd[CHAIN_MAX_JOINTS];  /* joint move: acceleration (rad/s²) */
} traj_sample_t;

/**
 * A straight line from `from` to `to` (tool poses, base frame) at speed
 * v_m_s with acceleration a_m_s2, and angular limits w_rad_s, alpha_rad_s2
 * on the orientation (ignored when position_only).
 */
traj_error_t traj_line(traj_t *t, const frame_t *from, const frame_t *to, real_t v_m_s, real_t a_m_s2, real_t w_rad_s,
                       real_t alpha_rad_s2, bool position_only);

/** Hold `pose` for duration_s (>= 0). */
traj_error_t traj_hold(traj_t *t, const frame_t *pose, real_t duration_s);

/**
 * A joint-space move q0 → q1 (rad) of the model's joints, every joint
 * arriving together, within vel_frac, acc_frac (0, 1] of each joint's limits.
 */
traj_error_t traj_joint_move(traj_t *t, const chain_model_t *m, const real_t *q0, const real_t *q1, real_t vel_frac,
                             real_t acc_frac);

/** The motion's duration (s). */
real_t traj_duration(const traj_t *t);

/** The sample at time t_s (s since start; clamped into [0, duration]). */
traj_error_t traj_sample(const traj_t *t, real_t t_s, traj_sample_t *out);

/** σ, σ̇, σ̈ of a profile at time t_s (clamped). */
void traj_profile_eval(const traj_profile_t *p, real_t t_s, real_t *s, real_t *sd, real_t *sdd);

/** A constant English text for an error code. */
const char *traj_strerror(traj_error_t e);

#endif
