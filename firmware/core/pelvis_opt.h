/*
 * pelvis_opt.h - the pelvis motion that removes an inescapable singularity
 * (Jeong & Lee 2022): when the target's wrist point violates the geometric
 * constraint for the current pelvis, find the pelvis set-point of least
 * weighted motion that satisfies it within the pelvis limits.
 *
 * The geometric constraint (Monte Carlo over the four upper joints,
 * tools/montecarlo, config/robots/hubo_constraint.ini) is a shell of
 * shoulder–wrist distances r = |W − S(u)| ∈ [r_min, r_max] inside which the
 * upper-arm block J_C of J_W stays at least ε from singular. The distance
 * depends on the elbow (REB) alone, and self-motion keeps it fixed, so a
 * target outside the shell cannot be reached without (or at all outside
 * [r_stretch_min, r_stretch_max]) an inescapable singularity; inside the
 * shell every wrist direction is reachable (the Monte Carlo found no
 * direction bound, docs/humanoid.md), so the distance is the whole constraint.
 *
 * The problem, with u the pelvis variables (whole_body.h), u_c the current
 * ones, w the weights and r* the violated side of the shell moved inwards by
 * margin_m:
 *     minimise   Σ w_i·(u_i − u_c,i)²
 *     subject to r(u) = r*,  lo ≤ u ≤ hi
 * (the optimum of a convex cost outside the feasible set lies on its
 * boundary). Method: SQP on the one active constraint, each step exact:
 * linearise r at u_k, r(u_k) + a·(u − u_k) = r*, and solve the weighted
 * least-distance problem from u_c, with the Lagrangian's curvature μ·∂²r/∂u²
 * kept on its diagonal, inside the pelvis box intersected with a trust
 * region around u_k. Everything stays diagonal and box-shaped, so the step
 * has a closed form: u_i(λ) = clamp(c_i + λ·a_i/w'_i, lo'_i, hi'_i), and
 * a·u(λ) is piecewise linear and monotone in λ, so λ is found exactly among
 * at most 8 breakpoints. A step that does not reduce |r − r*| is rejected
 * and the trust region shrinks; when it collapses the target is infeasible
 * from here (a local minimum of the error inside the box). At most max_iter
 * (≤ PELVIS_OPT_MAX_ITER) steps, each a few hundred multiplications; no
 * allocation, no state. A converged point satisfies the KKT conditions
 * (u − u_c ∥ W⁻¹·∇r on the free variables). Details: docs/humanoid.md.
 *
 * Units: m and rad; the wrist point is in the world frame (whole_body.h).
 */
#ifndef ARM_PELVIS_OPT_H
#define ARM_PELVIS_OPT_H

#include <stdbool.h>

#include "whole_body.h"

#define PELVIS_OPT_MAX_ITER 32

/** The geometric constraint from the Monte Carlo study (m). */
typedef struct {
    real_t r_min_m; /* inner radius of the shell of shoulder–wrist distances */
    real_t r_max_m; /* outer radius */
} pelvis_constraint_t;

/** Solver parameters (defaults: pelvis_opt_default_params()). */
typedef struct {
    real_t margin_m; /* land this far inside the violated side of the shell (default 0.01 m) */
    real_t tol_m;    /* convergence on |r − r*| (default 1e-4 m) */
    int max_iter;    /* outer steps, 1..PELVIS_OPT_MAX_ITER (default 30) */
} pelvis_opt_params_t;

typedef enum {
    PELVIS_OPT_OK = 0,            /* the set-point satisfies the constraint (moved or not) and the limits; when the
                                     box does not allow the full margin, r_after lies between r_goal and the shell's
                                     edge (the closest the limits allow) */
    PELVIS_OPT_INFEASIBLE_LIMITS, /* no pelvis inside the limits brings the wrist into the shell: the set-point
                                     is the box point of least violation found */
    PELVIS_OPT_NO_CONVERGENCE,    /* max_iter steps without satisfying the constraint (box not the reason) */
    PELVIS_OPT_BAD_INPUT,         /* NULL pointer, non-finite input, current pelvis outside its limits, bad params */
    PELVIS_OPT_BAD_CONSTRAINT,    /* not 0 < r_min + 2·margin < r_max */
} pelvis_opt_status_t;

/** What a solve did. */
typedef struct {
    pelvis_opt_status_t status;
    bool moved;         /* false when the target already satisfied the constraint */
    int iterations;     /* outer steps taken */
    real_t r_before_m;  /* shoulder–wrist distance at the current pelvis */
    real_t r_after_m;   /* at the returned set-point */
    real_t r_goal_m;    /* r* (the distance aimed at; = r_before when not moved) */
    real_t violation_m; /* distance outside [r_min, r_max] left at the set-point (0 when ok) */
    real_t cost;        /* weighted motion size Σ w_i·Δu_i² (m²) */
    unsigned at_bound;  /* bit i set: variable i ended on a limit */
} pelvis_opt_result_t;

/** margin 0.01 m, tol 1e-4 m, 30 iterations. */
pelvis_opt_params_t pelvis_opt_default_params(void);

/**
 * How far the distance r (m) lies outside [r_min, r_max]: r_min − r, r − r_max,
 * or 0 inside (m).
 */
real_t pelvis_constraint_violation(const pelvis_constraint_t *c, real_t r_m);

/** Shoulder–wrist distance |W − S(u)| for a world wrist point W (m). */
real_t pelvis_opt_distance(const wb_body_t *b, const wb_pelvis_t *u, vec3_t wrist_world);

/**
 * The pelvis set-point for a target whose wrist point (world frame, m) is
 * wrist_world, starting from the current pelvis. The body must have passed
 * whole_body_validate(). *out always receives a set-point inside the limits
 * (the current one on BAD_INPUT/BAD_CONSTRAINT); *res (may be NULL) the
 * details. Returns res->status.
 */
pelvis_opt_status_t pelvis_opt_solve(const wb_body_t *b, const pelvis_constraint_t *c, const pelvis_opt_params_t *p,
                                     const wb_pelvis_t *current, vec3_t wrist_world, wb_pelvis_t *out,
                                     pelvis_opt_result_t *res);

/** A constant English text for a status. */
const char *pelvis_opt_strerror(pelvis_opt_status_t s);

#endif
