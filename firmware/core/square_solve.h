/*
 * square_solve.h - the fixed-joint square Jacobian solve (Lau & Wai 2002 §2-3).
 *
 * A redundant arm with n joints and an m-dimensional task (m = 6: twist,
 * m = 3: point velocity) is closed momentarily by fixing n − m joints; here
 * n − m = 1: joint k (1-based, as in the papers) moves at a rate q̇_k chosen
 * a priori (0 when "momentarily stationary", or a strategy's value). With
 * J_k the k-th column of the task rows of J and J_sq the m × m matrix of the
 * other columns,
 *     J_sq · q̇_rest = V − J_k · q̇_k
 * and q̇ is q̇_rest with q̇_k put back at index k. For the 4-DOF WAM, position
 * task, k = 3: J_sq = columns 1, 2, 4 of the 3×4 position Jacobian (the
 * paper's experiment). k = 0 means "no fixed joint" and needs n == m.
 *
 * Units: V in m/s (and rad/s for the angular rows), q̇ in rad/s, J as in
 * kinematics.h (rows vx vy vz wx wy wz, base frame, at the reference point).
 *
 * Cost: one LU of an m×m matrix (≤ 6×6) and two triangular solves. For many
 * candidate rates q̇_k or twists V on one configuration, factor once with
 * square_jacobian_factor() and call square_jacobian_solve_factored().
 */
#ifndef ARM_SQUARE_SOLVE_H
#define ARM_SQUARE_SOLVE_H

#include "linalg.h"

typedef enum {
    SQ_OK = 0,
    SQ_SINGULAR,  /* |det J_sq| < det_min (or an exact zero pivot): q̇ is zeroed */
    SQ_BAD_INPUT, /* NULL pointer, sizes (task_dim not 3 or 6, n − task_dim not 0 or 1, k outside
                     range), or a non-finite V / q̇_k / J entry: q̇ is zeroed */
} sq_status_t;

/** Default singularity threshold on |det J_sq| (see docs/singularity.md): 1e-5. */
#define SQ_DET_MIN_DEFAULT R(1e-5)

/** A factored square Jacobian for repeated solves on one configuration. */
typedef struct {
    int n;        /* joints */
    int task_dim; /* m: 3 or 6 */
    int k;        /* fixed joint, 1-based (0 = none) */
    real_t jk[6]; /* the task rows of column k (zero when k == 0) */
    lu_t lu;      /* LU of J_sq */
    real_t det;   /* det(J_sq) */
    sq_status_t status;
} sq_factor_t;

/**
 * Builds J_sq from the task rows (the first task_dim rows) of the 6 x n
 * Jacobian j and factors it. Returns SQ_OK, SQ_SINGULAR when |det| < det_min
 * (f->det holds the value), or SQ_BAD_INPUT.
 */
sq_status_t square_jacobian_factor(const mat_t *j, int task_dim, int k, real_t det_min, sq_factor_t *f);

/**
 * Solves for q̇ (n entries, rad/s) with a factor: q̇_k = qdot_k and the
 * others from J_sq·q̇_rest = V − J_k·q̇_k (v: task_dim entries). Returns the
 * factor's status (q̇ zeroed unless SQ_OK), or SQ_BAD_INPUT for non-finite input.
 */
sq_status_t square_jacobian_solve_factored(const sq_factor_t *f, real_t qdot_k, const real_t *v, real_t *qdot);

/**
 * One-shot: factor + solve. det_out (may be NULL) receives det(J_sq) (0 on
 * bad input).
 */
sq_status_t square_jacobian_solve(const mat_t *j, int task_dim, int k, real_t qdot_k, const real_t *v, real_t det_min,
                                  real_t *qdot, real_t *det_out);

/**
 * The solve is linear in the fixed joint's rate: q̇(θ̇_k) = a + θ̇_k·s with
 * a = the solve for (V, θ̇_k = 0) (qd_task) and s = the solve for (0, 1)
 * (qd_self: the self-motion per rad/s of joint k, s_k = 1, a_k = 0). Two
 * triangular solves give every rate's q̇ (rad/s; s in rad/s per rad/s).
 * Returns the factor's status (both zeroed unless SQ_OK), or SQ_BAD_INPUT.
 */
sq_status_t square_jacobian_basis(const sq_factor_t *f, const real_t *v, real_t *qd_task, real_t *qd_self);

/**
 * det J_sq(ε) of the square Jacobian (task rows, column k removed, as
 * square_jacobian_factor) of J(ε) = j + ε·jd + ½ε²·jdd; jd and jdd may be
 * NULL (then det J_sq of j, equal to square_jacobian_factor's f.det). For
 * the look-ahead's second-order J along a self-motion (kinematics_motion).
 * 0 on bad sizes.
 */
real_t square_jacobian_det(const mat_t *j, const mat_t *jd, const mat_t *jdd, real_t eps, int task_dim, int k);

/** "ok", "singular", "bad input". */
const char *square_solve_strerror(sq_status_t s);

#endif
