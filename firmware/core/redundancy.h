/*
 * redundancy.h - one control cycle of the fixed-joint redundancy resolution
 * (Lau & Wai 2002 §3, Figs. 2-3): trajectory sample → hierarchy picks the
 * pseudo-fixed joint's rate (θ_pre = θ_k + θ̇_k·Δt) → square solve of the
 * rest → limits as path scaling → joint position and velocity set-points.
 *
 * Schemes (params->scheme):
 *   open loop (Fig. 2):   V = V_d(τ)
 *   closed loop (Fig. 3): V = V_d(τ) + [K_p·e_p ; K_r·e_r],
 *       e_p = p_d(τ) − p(q_meas), e_r = log(R_d·R(q_meas)ᵀ)   (base frame,
 *       each clamped to error_clamp_*), and the Jacobian is taken at q_meas.
 * In both, q̇ = [J_sq⁻¹(V − J_k·θ̇_k) ; θ̇_k], split by linearity into the
 * task part b (θ̇_k = 0) and the self-motion c (V = 0); the set-points
 * integrate the previous command: q̇_cmd = α·b + c, q(k+1) = q(k) + q̇_cmd·Δt,
 * and the path time advances by α·Δt (so a slowed motion stays on its path).
 *
 * Limits as constraints (Drake's J·v = α·V, α ∈ [0, 1], not per-joint
 * clamping): α is the largest value in [0, 1] with, for every joint i,
 *   −v⁻_i <= c_i + α·b_i <= v⁺_i, v^±_i = min(limit_velocity_frac·q̇max_i,
 *       sqrt(2·a_i·room^±_i), room^±_i/Δt), room^± the distance to the limit
 *       (minus limit_position_margin_rad) in that direction, so a joint can
 *       always brake in time;
 *   then, within that, |c_i + α·b_i − q̇_cmd,i(k−1)| <= a_i·Δt,
 *       a_i = limit_accel_frac·q̈max_i; when no α meets the acceleration
 *       bounds, velocity and position win and accel_violation is set.
 * If the self-motion alone breaks a velocity/position bound, α = 0 and the
 * self-motion is scaled down instead. The self-motion is not slowed with the
 * path: the hierarchy's choice (e.g. leaving a joint limit) stays effective
 * while the path waits.
 *
 * So that these fallbacks stay fallbacks, the hierarchy chooses the fixed
 * joint's rate among the rates for which some α ∈ [0, 1] meets every bound
 * (redundancy_feasible_rates, passed in the strategy context): the
 * self-motion of a strategy is no longer free to push another joint against
 * its velocity bound, where the scaling then had to stop the path within one
 * cycle (a set-point step of up to 1 rad/s, 60× q̈max, at the corners of
 * wam7_default_gains' lines) or to break the acceleration bound.
 *
 * Units: rad, rad/s, m, m/s, s; frames as kinematics.h (base frame).
 */
#ifndef ARM_REDUNDANCY_H
#define ARM_REDUNDANCY_H

#include <stdint.h>

#include "hierarchy.h"
#include "redundancy_params.h"
#include "trajectory.h"

typedef enum {
    RED_OK = 0,
    RED_ERR_BAD_INPUT,   /* NULL pointer, non-finite measurement, or params inconsistent with the model */
    RED_ERR_KINEMATICS,  /* FK/Jacobian failed (non-finite joints) */
    RED_ERR_SINGULAR,    /* the square Jacobian is singular: safe stop (set-points held, q̇ = 0) */
    RED_ERR_NO_CANDIDATE, /* the hierarchy found no solvable candidate: safe stop */
} redundancy_error_t;

/** Which constraint set α this cycle. */
typedef enum {
    RED_LIMIT_NONE = 0,
    RED_LIMIT_VELOCITY,
    RED_LIMIT_POSITION,
    RED_LIMIT_ACCELERATION,
} redundancy_limit_t;

/** Memory between cycles (caller-owned; redundancy_reset() before the first step). */
typedef struct {
    real_t q_cmd[CHAIN_MAX_JOINTS];  /* last position set-points (rad) */
    real_t qd_cmd[CHAIN_MAX_JOINTS]; /* last velocity set-points (rad/s) */
    real_t path_time_s;              /* τ: time along the trajectory */
    real_t t_s;                      /* controller time since reset */
    uint32_t cycle;
    hierarchy_state_t hier;
} redundancy_state_t;

/** This cycle's measurements (all optional except as the scheme needs). */
typedef struct {
    const real_t *q_meas;     /* measured joints (rad); needed by the closed loop (NULL: use the command) */
    /* kinematics_compute(m, q_meas, KIN_REF_TOOL) of this cycle, when the caller already made it (the
     * controller's one pass per cycle), or NULL: then redundancy_step computes it. Must be of q_meas. */
    const kin_state_t *ks_meas;
    const real_t *tau_ext_nm; /* external torque estimate (measured − expected), or NULL */
    const proximity_t *prox;  /* link–obstacle proximities, or NULL */
    int n_prox;
} redundancy_input_t;

/** The joint servo's set-points. */
typedef struct {
    real_t q[CHAIN_MAX_JOINTS];  /* rad */
    real_t qd[CHAIN_MAX_JOINTS]; /* rad/s */
} redundancy_setpoint_t;

/** Per-cycle telemetry (a plain struct the app publishes). */
typedef struct {
    uint32_t cycle;
    real_t t_s;
    real_t path_time_s;
    redundancy_error_t status;
    hierarchy_result_t hier;     /* rule fired, weights, compared values, candidates, window */
    real_t theta_pre_rad;        /* the fixed joint's next set-point */
    real_t theta_pre_rate_rad_s;
    real_t det_square;           /* det J_sq (signed, task units) */
    real_t manipulability;       /* w of the full task Jacobian */
    sing_class_t sing_class;
    real_t path_scale;           /* α */
    int scale_joint;             /* 1-based joint that set α (0 = none) */
    redundancy_limit_t scale_reason;
    bool accel_violation;
    real_t pos_error_m;          /* |p_d − p| at the start of the cycle */
    real_t rot_error_rad;
} redundancy_telemetry_t;

/** The path scaling's result (see the top of this file). */
typedef struct {
    real_t alpha;      /* scale of the task part, [0, 1] */
    real_t self_scale; /* scale of the self-motion (1 unless it alone breaks a limit) */
    int joint;         /* 1-based joint that set alpha (0 = none) */
    redundancy_limit_t reason;
    bool accel_violation;
} redundancy_scale_t;

/**
 * The limits as path scaling (used by redundancy_step; public for the
 * benchmark's breakdown): for q̇ = c + α·b at joint positions q (rad), the
 * self-motion c and the task part b (rad/s) and the last command qd_prev
 * (rad/s), the α and self-motion scale described at the top of this file.
 */
redundancy_scale_t redundancy_path_scale(const chain_model_t *m, const redundancy_params_t *p, const real_t *q,
                                         const real_t *c, const real_t *b, const real_t *qd_prev);

/**
 * The fixed joint's rates θ̇ (rad/s) for which some α ∈ [0, 1] keeps q̇ = α·a + θ̇·s (a: the task
 * part, s: the self-motion per rad/s of the fixed joint, square_jacobian_basis; rad/s) within every
 * joint's velocity/position bounds at q (rad) and, with accel > 0, within ±accel·limit_accel_frac·q̈max·Δt
 * of qd_prev (rad/s; accel 1: the bound, 0: none): the bounds of redundancy_path_scale, tested with its own interval arithmetic, so
 * that for a rate in [*lo, *hi] the scaling finds its α without a fallback. With accel, searched within
 * the fixed joint's own bounds (its reach this cycle); without, within its reach at limit_accel_frac
 * first, then its whole velocity range (where rate 0 is feasible: every joint at rest). The feasible
 * rates of a range are one interval (the projection of a convex polygon in (α, θ̇)); when the range's
 * ends are not feasible: its middle, then a golden-section search on a convex measure of
 * infeasibility until a rate is (at most 20 steps), then 6 bisection steps for each end, on the
 * feasible side (the ends to 1/64 of the range). Cost: 2 tests of n joints when the ends are
 * feasible, about 15 mostly, at most ~35. Returns false (and leaves *lo, *hi) when none is found,
 * e.g. with accel a joint past what braking at q̈max can reach.
 */
bool redundancy_feasible_rates(const chain_model_t *m, const redundancy_params_t *p, const real_t *q,
                               const real_t *a, const real_t *s, const real_t *qd_prev, real_t accel, real_t *lo,
                               real_t *hi);

/** Checks params against the model (joint counts, ranges, positive gains; each strategy's parameters against
 * the ranges its file declares, strategy_params_check). RED_OK or RED_ERR_BAD_INPUT. */
redundancy_error_t redundancy_params_check(const chain_model_t *m, const redundancy_params_t *p);

/** Starts from joint positions q0 (rad) at rest, path time 0. */
void redundancy_reset(redundancy_state_t *st, const chain_model_t *m, const real_t *q0);

/**
 * One control cycle against the Cartesian trajectory traj (TRAJ_LINE or
 * TRAJ_HOLD; a TRAJ_JOINT move is passed through as set-points). Writes the
 * set-points sp and, if tm is not NULL, the telemetry. On RED_ERR_SINGULAR /
 * RED_ERR_NO_CANDIDATE the set-points hold the last position with q̇ = 0.
 */
redundancy_error_t redundancy_step(const chain_model_t *m, const redundancy_params_t *p, const traj_t *traj,
                                   redundancy_state_t *st, const redundancy_input_t *in, redundancy_setpoint_t *sp,
                                   redundancy_telemetry_t *tm);

/**
 * Newton iterations with the fixed joint held at q_seed's value: moves the
 * other joints until the tool reaches target (position, and orientation when
 * task_dim == 6) within tol_m / tol_rad, at most max_iter iterations
 * (bounded). q_out may alias q_seed. Returns RED_OK when converged,
 * RED_ERR_SINGULAR if the square Jacobian is singular on the way, or
 * RED_ERR_NO_CANDIDATE when not converged.
 */
redundancy_error_t redundancy_solve_pose(const chain_model_t *m, int task_dim, int fixed_joint, const frame_t *target,
                                         const real_t *q_seed, int max_iter, real_t tol_m, real_t tol_rad,
                                         real_t *q_out);

/** A constant English text for an error code. */
const char *redundancy_strerror(redundancy_error_t e);

#endif
