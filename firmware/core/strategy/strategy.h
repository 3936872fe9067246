/*
 * strategy.h - the redundancy strategies of Lau & Wai 2002 §3 behind one
 * interface, registered in one table (in the spirit of the Crazyflie
 * firmware's controller table).
 *
 * Each cycle the hierarchy (hierarchy.h) tries a fixed number of candidate
 * rates θ̇_k of the pseudo-fixed joint k inside what its velocity and
 * acceleration limits allow in one period. Each candidate's q̇ comes from
 * the square solve (square_solve.h; two solves serve every candidate, by
 * linearity in θ̇_k) and, when an active strategy needs it, its look-ahead
 * values at q_h = q + q̇·T_h (hierarchy.h: one kinematics pass at the
 * middle candidate and a second-order expansion along the self-motion, or
 * one full pass per candidate in the reference search). Every active strategy scores every candidate with its
 * cost (lower is better); its θ_pre is the argmin (refined by a parabola
 * through the best three), and the hierarchy blends the strategies' rates by
 * their fuzzy weights. θ_pre = θ_k + θ̇_k·Δt.
 *
 * Adding a strategy: one file strategy/<name>.c defining
 * `const strategy_t strategy_<name>` and one line X(<name>) in
 * strategy_table.c's STRATEGY_LIST (which declares and registers it).
 */
#ifndef ARM_STRATEGY_H
#define ARM_STRATEGY_H

#include <stdbool.h>

#include "chain.h"
#include "kinematics.h"
#include "redundancy_params.h"
#include "singularity.h"
#include "square_solve.h"

#define STRATEGY_MAX 12
#define STRATEGY_MAX_PROXIMITIES 8

/** One link–obstacle proximity, computed outside the core (libccd in the Linux app). */
typedef struct {
    int link;          /* 1-based link (moved by joint `link`) */
    vec3_t point_m;    /* closest point on the link, base frame (m) */
    vec3_t normal;     /* unit vector from the obstacle towards the link point, base frame */
    real_t distance_m; /* current distance (m), < 0 when penetrating */
} proximity_t;

/** What strategies see of one cycle; computed once per cycle by the hierarchy. */
typedef struct {
    const chain_model_t *model;
    const redundancy_params_t *params;
    int n;                     /* joints */
    int k;                     /* fixed joint, 1-based */
    const kin_state_t *ks;     /* FK + Jacobian at q */
    const sq_factor_t *sq;     /* square Jacobian of ks, factored */
    const sing_measures_t *sing; /* singularity measures of ks */
    const real_t *v;           /* the twist being solved for (task_dim entries) */
    const real_t *q;           /* joint positions (rad) */
    const real_t *qd_prev;     /* last commanded joint velocities (rad/s) */
    const real_t *tau_ext_nm;  /* external torque estimate per joint (measured − expected), or NULL */
    const proximity_t *prox;   /* proximities (n_prox entries), or NULL */
    int n_prox;
    real_t t_s;                /* controller time (s) */
    real_t dt_s;               /* control period (s) */
    real_t lookahead_s;        /* T_h (s) */
    /* The square solve's linearity in the fixed joint's rate (square_jacobian_basis): a candidate's
     * q̇ = qd_task + rate·qd_self. A caller of hierarchy_select passes both (redundancy_step does) or
     * NULL (the hierarchy then takes them itself); the hierarchy hands them on to the strategies for the
     * fast search (issue 18), and NULL in the reference search (params->search_reference), where every
     * candidate has its own solve and strategies use c->qd alone. */
    const real_t *qd_task;     /* rad/s */
    const real_t *qd_self;     /* rad/s per rad/s of the fixed joint */
} strategy_ctx_t;

/** One evaluated candidate rate of the fixed joint. */
typedef struct {
    real_t rate;                       /* θ̇_k (rad/s) */
    bool ok;                           /* the square solve succeeded */
    real_t qd[CHAIN_MAX_JOINTS];       /* the full joint velocity (rad/s) */
    real_t q_h[CHAIN_MAX_JOINTS];      /* look-ahead configuration (rad) */
    bool has_lookahead;                /* the fields below are filled (those an active strategy needs) */
    real_t det_h;                      /* |det J_sq| at q_h */
    real_t potential_h;                /* potential energy at q_h (J) */
} strategy_candidate_t;

/** Per-strategy memory, owned by the caller (hierarchy state). */
typedef struct {
    real_t theta_ref_rad; /* reference captured at activation */
    real_t t0_s;          /* activation time */
    real_t grad;          /* a per-cycle quantity computed by prepare() */
    real_t coef[3];       /* per-cycle coefficients of a cost quadratic in the rate (prepare()) */
    bool has_coef;        /* coef is valid this cycle */
    bool active;
} strategy_state_t;

/** Needs flags. */
#define STRATEGY_NEEDS_POTENTIAL 1u /* potential_h of every candidate */
#define STRATEGY_NEEDS_DET 4u       /* det_h of every candidate */
#define STRATEGY_NEEDS_LOOKAHEAD (STRATEGY_NEEDS_POTENTIAL | STRATEGY_NEEDS_DET)
#define STRATEGY_PREPARE_PASS 2u    /* prepare() spends one kinematics pass (counted in the telemetry) */

typedef struct {
    const char *name;
    unsigned needs;
    /** Called when the strategy's weight becomes > 0 (and at reset). May be NULL. */
    void (*init)(strategy_state_t *s, const strategy_ctx_t *ctx);
    /** Called once per cycle while active, before the candidates are scored. May be NULL. */
    void (*prepare)(strategy_state_t *s, const strategy_ctx_t *ctx);
    /** The cost of one candidate (lower is better, dimensionless unless the file says otherwise). */
    real_t (*cost)(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c);
    /**
     * May be NULL. The costs of all nc candidates at once (the same values as cost(), up to rounding),
     * for strategies whose per-joint terms are affine in the rate: called only when ctx has the rate
     * basis (ctx->qd_task / qd_self), so each joint's term is set up once per cycle, not per candidate.
     */
    void (*costs)(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c, int nc,
                  real_t *cost_out);
} strategy_t;

/** The table (strategy_table.c) and its length. */
extern const strategy_t *const strategy_table[];
extern const int strategy_count;

/** Index of the strategy called name in the table, or -1. */
int strategy_find(const char *name);

/* ---- helpers shared by the strategy files ---- */

/** Velocity (m/s, base frame) of a point p (base frame) fixed to link `link` (1-based) for joint velocities qd. */
vec3_t strategy_point_velocity(const kin_state_t *ks, int link, vec3_t p, const real_t *qd);

/** max_i |qd_i| / qd_max_i (dimensionless). */
real_t strategy_max_velocity_ratio(const chain_model_t *m, const real_t *qd);

#endif
