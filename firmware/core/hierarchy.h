/*
 * hierarchy.h - which strategy chooses θ_pre, and the real-time search that
 * turns the chosen strategies into the pseudo-fixed joint's rate
 * (Lau & Wai 2002 §3, Figs. 4-5; Jeong & Lee 2022 for the escape term).
 *
 * Rule mode (the paper's if-then-else, with MJAC and the escapable-singularity
 * avoidance in the prevention tier; the order inside that tier is ours, see
 * docs/redundancy.md). Each line is a trigger declared by its strategy
 * (strategy.h: tier and order); the paper's strategies make:
 *     if   |τ_ext,i| > T_freeing,i (any i)  or  d_obstacle < margin  → FCC/OA
 *     elif |det J_sq| < det_threshold                               → S/JVEM
 *     elif a joint is closer than mjac_margin to a limit            → MJAC
 *     elif max |q̇_i|/q̇max_i > θ̇_s (fixed joint's rate held)       → S/JVEM
 *     elif w < escape_threshold and the singularity is escapable    → escape
 *     else                                                          → free strategy (IEO)
 * Geometric mode (Fig. 5): the tool point's workspace region picks the policy
 * (regions in config, in priority order; default policy outside them); the
 * incident handler still overrides.
 *
 * Fuzzy transitions: every comparison above is replaced by a membership
 *     μ(x) = smoothstep(clamp((x − threshold)/band + 1/2, 0, 1))
 * (0 a half band before the threshold, 1/2 on it, 1 a half band past it;
 * band 0 gives the crisp rule). Each line of the rule takes its membership
 * of the weight the lines above leave: w_FCC = μ_inc, w_SJ = (1 − μ_inc)·μ_det,
 * w_MJAC = (1 − μ_inc)(1 − μ_det)·μ_limit, ..., the free strategy the rest;
 * region weights likewise, in priority order. The weights sum to 1. The crisp
 * rule that fires is reported too.
 *
 * Search: the fixed joint's rate is confined to the window reachable in one
 * period, [θ̇_prev − a·Δt, θ̇_prev + a·Δt] ∩ [−v, v] ∩ braking-to-limit bounds
 * (a, v: fixed_accel_frac·qdd_max, fixed_rate_frac·qd_max, v also
 * <= theta_pre_step_max_rad/Δt; while FCC/OA's torque rule fires or holds, a
 * is fcc_accel_frac·qdd_max when larger: a link pressed on an obstacle
 * yields as fast as the joint can change its rate, since the contact force
 * grows with every millimetre the elbow goes on pressing). When the caller
 * passes the rates its path scaling can follow (ctx->rate_bounded,
 * redundancy_feasible_rates) the window is confined to them, or, out of its
 * reach, moves toward them at limit_accel_frac·qdd_max. `candidates` evenly spaced rates of it are
 * evaluated. The square solve is linear in the rate, q̇ = a + θ̇_k·s
 * (square_jacobian_basis), so two solves serve every candidate (and the
 * nominal rate, and redundancy_step's final split); the look-ahead values
 * (|det J_sq| and the potential energy at q_h = q + q̇·T_h, when an active
 * strategy needs them) come from one kinematics pass at the middle
 * candidate and a second-order expansion along the self-motion through the
 * J-dot pass (kinematics_motion; see hierarchy.c lookahead_expand), exact
 * to second order in the window's joint motion. The reference search
 * (params->search_reference, hierarchy_candidates_reference: one square
 * solve and one kinematics pass per candidate, as before issue 18) is kept
 * for the equivalence tests (tests/core/test_hierarchy.c). Each active strategy takes
 * its argmin refined by a parabola through its best three; the result is the
 * weight-blended rate, so θ_pre = θ_k + θ̇·Δt moves by at most v·Δt per cycle
 * and its rate by at most a·Δt, whatever the weights do.
 */
#ifndef ARM_HIERARCHY_H
#define ARM_HIERARCHY_H

#include "singularity.h"
#include "strategy/strategy.h"

typedef enum {
    HIER_OK = 0,
    HIER_ERR_BAD_INPUT,  /* NULL pointer or inconsistent context */
    HIER_ERR_NO_CANDIDATE, /* every candidate's square solve failed */
} hierarchy_error_t;

/* hierarchy_rule_t, the crisp rule that fired (for telemetry), is in strategy/strategy.h: each
 * strategy's triggers name the rules they fire. */

#define HIER_MAX_TRIGGERS (STRATEGY_MAX * STRATEGY_MAX_TRIGGERS)

/** One line of the rule: trigger `trigger` of the strategy of table index `strategy`. */
typedef struct {
    signed char strategy;
    signed char trigger;
} hierarchy_line_t;

/** Memory kept between cycles (caller-owned). */
typedef struct {
    strategy_state_t s[STRATEGY_MAX];
    /* the triggers of the table in the order the rule takes them (hierarchy_reset): by tier, then order */
    int n_lines;
    hierarchy_line_t line[HIER_MAX_TRIGGERS];
} hierarchy_state_t;

/** One cycle's decision, and the values it compared. */
typedef struct {
    hierarchy_rule_t rule;
    const strategy_rule_t *rule_def; /* the declaration of the trigger's rule that fired (name, telemetry id),
                                        NULL for free / region / default_policy */
    int rule_strategy;            /* table index of the strategy whose trigger fired, -1 none */
    int active;                   /* strategy with the largest weight */
    int region;                   /* geometric: region of largest membership, -1 none */
    real_t weight[STRATEGY_MAX];  /* blend weights, Σ = 1 */
    real_t proposal[STRATEGY_MAX]; /* each weighted strategy's rate (rad/s) */
    real_t mu_incident;
    real_t mu_prevention;
    /* compared values (and what they were compared with: see params) */
    real_t torque_ratio;          /* max_i |τ_ext,i| / T_freeing,i (compared with 1) */
    real_t proximity_min_m;       /* smallest distance (compared with proximity_margin_m); large if none */
    real_t velocity_ratio;        /* max_i |q̇_i|/q̇max_i with the rate unchanged (vs sjvem_velocity_frac) */
    real_t det_square;            /* |det J_sq| (vs sjvem_det_threshold) */
    real_t limit_margin_rad;      /* smallest distance of a joint to its limit (vs mjac_margin_rad) */
    real_t manipulability;        /* w (vs escape_w_threshold) */
    sing_class_t sing_class;
    /* search */
    real_t window_lo_rad_s;
    real_t window_hi_rad_s;
    int solves;                   /* rates whose q̇ was evaluated this cycle (candidates + the nominal one,
                                     + the final split in redundancy_step); each one square solve in the
                                     reference search, a combination of the cycle's two solves otherwise */
    int back_substitutions;       /* triangular solve pairs actually run (2 per cycle in the fast search) */
    int kinematics_passes;        /* look-ahead / finite-difference kinematics passes */
    bool lookahead_det;           /* an active strategy needed the look-ahead |det J_sq| (S/JVEM) */
    real_t theta_rate_rad_s;      /* the chosen rate of the fixed joint */
} hierarchy_result_t;

/** Resets the memory and orders the table's triggers: incident tier, then prevention, each by order. */
void hierarchy_reset(hierarchy_state_t *st);

/** Fuzzy membership of x against threshold with a band (see above), in [0, 1]. */
real_t hierarchy_membership(real_t x, real_t threshold, real_t band);

/**
 * Signed distance (m) of point p (base frame) to region r's border, > 0
 * inside; shoulder = origin used by the azimuth and shell shapes.
 */
real_t hierarchy_region_distance(const region_t *r, vec3_t p, vec3_t shoulder);

/**
 * One cycle: weights, the candidate search and the blended rate of the
 * fixed joint (out->theta_rate_rad_s). ctx must be complete (strategy.h).
 */
hierarchy_error_t hierarchy_select(const strategy_ctx_t *ctx, hierarchy_state_t *st, hierarchy_result_t *out);

/**
 * The candidate search's evaluations (used by hierarchy_select, public for
 * the benchmark's breakdown): nc (3..REDUNDANCY_MAX_CANDIDATES) evenly spaced
 * rates lo..hi (rad/s) of the fixed joint, each with its joint velocity
 * (ctx->qd_task + rate·ctx->qd_self), its look-ahead configuration
 * q + q̇·T_h and, as the flags in lookahead ask (STRATEGY_NEEDS_POTENTIAL,
 * STRATEGY_NEEDS_DET; 0 = none), the potential energy and |det J_sq| there
 * (one kinematics pass, second-order expansion: see above; the reference
 * fills both for any nonzero flags).
 * *kin_passes = the kinematics passes spent.
 * Returns true when at least one candidate's square solve succeeded.
 */
bool hierarchy_candidates(const strategy_ctx_t *ctx, real_t lo, real_t hi, int nc, unsigned lookahead,
                          strategy_candidate_t *cand, int *kin_passes);

/**
 * The same evaluations the reference way (the search before issue 18): one
 * square solve and, with lookahead, one full kinematics pass and LU per
 * candidate. hierarchy_candidates falls back to it when ctx has no rate
 * basis (ctx->qd_task / qd_self NULL).
 */
bool hierarchy_candidates_reference(const strategy_ctx_t *ctx, real_t lo, real_t hi, int nc, unsigned lookahead,
                                    strategy_candidate_t *cand, int *kin_passes);

/** A short name of a rule ("free", "fcc_torque", ...: the trigger's declared name; "plugin" for
 * HIER_RULE_PLUGIN, whose name is out->rule_def->name). */
const char *hierarchy_rule_name(hierarchy_rule_t r);

/** A constant English text for an error code. */
const char *hierarchy_strerror(hierarchy_error_t e);

#endif
