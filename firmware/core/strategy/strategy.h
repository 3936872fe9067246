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
 * A strategy is a whole plug-in: its file declares, beside its cost, its
 * parameters (config key in the section [<name>], unit, default, range, and
 * where the value lives), its tier and the triggers that weigh it in the
 * hierarchy, its telemetry id and the goal policy that forces it. The
 * defaults (redundancy_params_default), the range check
 * (redundancy_params_check), the controller config loader and the
 * telemetry read those declarations; nothing else names the strategy.
 * Adding a strategy: one file strategy/<name>.c defining
 * `const strategy_t strategy_<name>` and one line X(<name>) in
 * strategy_table.c's STRATEGY_LIST (which declares and registers it); the
 * checklist is in docs/redundancy.md, "Adding a strategy".
 */
#ifndef ARM_STRATEGY_H
#define ARM_STRATEGY_H

#include <stdbool.h>
#include <stddef.h>

#include "chain.h"
#include "kinematics.h"
#include "redundancy_params.h"
#include "singularity.h"
#include "square_solve.h"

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
    /* The fixed joint's rates the path scaling can follow (redundancy_feasible_rates: some α ∈ [0, 1]
     * keeps every joint within its bounds); the hierarchy's window is confined to them when
     * rate_bounded (redundancy_step sets it; false: the fixed joint's own window alone). */
    bool rate_bounded;
    real_t rate_lo_rad_s;
    real_t rate_hi_rad_s;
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
    /* Kept across cycles by observe() (called every cycle, active or not), cleared by hierarchy_reset:
     * FCC/OA's memory of a contact (the joint torques of the incident's cycle of largest torque ratio,
     * N m, and the controller time of the last cycle its torque rule fired, s). */
    real_t memory[CHAIN_MAX_JOINTS];
    real_t t_mark_s;
    real_t mark_value;    /* the compared value memory was taken at (FCC/OA: that cycle's torque ratio) */
    real_t mark_mu;       /* a membership kept while held (FCC/OA: its torque line's, at the last firing) */
    bool marked;          /* an incident is on this cycle: memory, t_mark_s, mark_value are its own */
    bool held;            /* this cycle the strategy keeps an incident it no longer measures (observe()) */
    int self;             /* the strategy's table index (hierarchy_reset): its own parameter block is
                             ctx->params->strategy_param[self] */
} strategy_state_t;

/** Needs flags. */
#define STRATEGY_NEEDS_POTENTIAL 1u /* potential_h of every candidate */
#define STRATEGY_NEEDS_DET 4u       /* det_h of every candidate */
#define STRATEGY_NEEDS_LOOKAHEAD (STRATEGY_NEEDS_POTENTIAL | STRATEGY_NEEDS_DET)
#define STRATEGY_PREPARE_PASS 2u    /* prepare() spends one kinematics pass (counted in the telemetry) */

/* ---- what a strategy declares besides its cost ---- */

/** How many values a parameter holds. */
typedef enum {
    STRATEGY_PARAM_REAL = 0,  /* one real_t */
    STRATEGY_PARAM_PER_JOINT, /* real_t[CHAIN_MAX_JOINTS]; the config gives one value for all joints, or one per
                                 joint (the last repeated) */
    STRATEGY_PARAM_BOOL,      /* one bool (default: def > 0) */
} strategy_param_kind_t;

/** Range flags of a parameter (none: any finite value). */
#define STRATEGY_RANGE_MIN 1u      /* x >= min */
#define STRATEGY_RANGE_MIN_OPEN 2u /* x > min */
#define STRATEGY_RANGE_MAX 4u      /* x <= max */

/** Parameters one strategy may declare. */
#define STRATEGY_MAX_PARAMS 12

/**
 * One parameter: the config key `key` of the section [<strategy name>], its
 * unit, default and range, and where the value lives: slot >= 0 is the index
 * in the strategy's own block (params->strategy_param[table index][slot],
 * a new strategy's place); slot < 0 means the byte offset `offset` of a
 * named field of redundancy_params_t (the paper's strategies, whose fields
 * other modules read by name).
 */
typedef struct {
    const char *key;
    const char *unit;
    strategy_param_kind_t kind;
    real_t def;
    real_t min;
    real_t max;
    unsigned range; /* STRATEGY_RANGE_* */
    int slot;
    size_t offset;
} strategy_param_t;

/* Ranges, for the declarations below: min, max and flags. */
#define STRATEGY_ANY R_INIT(0.0), R_INIT(0.0), 0u                        /* any finite value */
#define STRATEGY_NONNEG R_INIT(0.0), R_INIT(0.0), STRATEGY_RANGE_MIN     /* >= 0 */
#define STRATEGY_POSITIVE R_INIT(0.0), R_INIT(0.0), STRATEGY_RANGE_MIN_OPEN /* > 0 */
#define STRATEGY_BETWEEN(lo, hi) R_INIT(lo), R_INIT(hi), (STRATEGY_RANGE_MIN | STRATEGY_RANGE_MAX) /* [lo, hi] */

/** A parameter kept in the named field `field` of redundancy_params_t (def: a number; range: above). */
#define STRATEGY_PARAM_FIELD(key, unit, kind, def, range, field) \
    {key, unit, kind, R_INIT(def), range, -1, offsetof(redundancy_params_t, field)}
/** A real parameter kept in slot `slot` of the strategy's own block. */
#define STRATEGY_PARAM_SLOT(key, unit, def, range, slot) {key, unit, STRATEGY_PARAM_REAL, R_INIT(def), range, slot, 0}

/** Where a strategy is weighed (hierarchy.h). */
typedef enum {
    STRATEGY_TIER_INCIDENT = 0,   /* incident handler: its triggers take their weight first, in both modes */
    STRATEGY_TIER_PREVENTION = 1, /* prevention: its triggers take what the incident tier leaves (rule mode) */
    STRATEGY_TIER_POLICY = 2,     /* no trigger: chosen as the free strategy, a region's or the default policy,
                                     or forced by a goal */
} strategy_tier_t;

/** The crisp rules of the hierarchy (telemetry); each trigger names the ones it fires. */
typedef enum {
    HIER_RULE_FREE = 0,
    HIER_RULE_FCC_TORQUE,
    HIER_RULE_FCC_PROXIMITY,
    HIER_RULE_SJVEM_VELOCITY,
    HIER_RULE_SJVEM_DET,
    HIER_RULE_MJAC_LIMIT,
    HIER_RULE_ESCAPE,
    HIER_RULE_REGION,
    HIER_RULE_DEFAULT_POLICY,
    HIER_RULE_PLUGIN, /* a rule of a strategy added later: its name and ids are in the trigger's strategy_rule_t */
} hierarchy_rule_t;

/** The values the hierarchy compares each cycle (hierarchy_result_t has the same, for telemetry). */
typedef struct {
    real_t torque_ratio;     /* max_i |τ_ext,i| / T_freeing,i */
    real_t proximity_min_m;  /* smallest link–obstacle distance (m); large if none */
    real_t velocity_ratio;   /* max_i |q̇_i|/q̇max_i with the fixed joint's rate unchanged */
    real_t det_square;       /* |det J_sq| */
    real_t limit_margin_rad; /* smallest distance of a joint to a limit (rad) */
    real_t manipulability;   /* w */
    sing_class_t sing_class;
} strategy_measures_t;

/** One crisp rule a trigger fires. */
typedef struct {
    hierarchy_rule_t rule; /* HIER_RULE_PLUGIN for a rule not in the enum */
    const char *name;      /* telemetry / log name ("sjvem_det") */
    int telemetry_rule;    /* strategy_telemetry_t RULE_* id */
} strategy_rule_t;

#define STRATEGY_MAX_TRIGGERS 2 /* per strategy */
#define STRATEGY_TRIGGER_RULES 2

/**
 * One line of the hierarchy's rule: the strategy's membership this cycle in
 * [0, 1] (hierarchy_membership of a compared value against a threshold with
 * a band), and in *fired the index in rules[] of the crisp rule that fires,
 * or -1. own is the strategy's own parameter block, s its state (after this cycle's observe()). Triggers of a tier are
 * taken in increasing order (the paper's strategies use 10, 20, 30, 40).
 */
typedef struct {
    int order;
    strategy_rule_t rules[STRATEGY_TRIGGER_RULES];
    real_t (*membership)(const strategy_ctx_t *ctx, const strategy_measures_t *m, const real_t *own,
                         const strategy_state_t *s, int *fired);
} strategy_trigger_t;

typedef struct {
    const char *name;
    unsigned needs;
    /** Called when the strategy's weight becomes > 0 (and at reset). May be NULL. */
    void (*init)(strategy_state_t *s, const strategy_ctx_t *ctx);
    /**
     * Called every cycle, active or not, with the compared values, before the triggers weigh: what the
     * strategy remembers of earlier cycles (s->memory, t_mark_s, marked, held). May be NULL.
     */
    void (*observe)(strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_measures_t *m);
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
    /** Its parameters (n_param <= STRATEGY_MAX_PARAMS; config section [name]). */
    const strategy_param_t *param;
    int n_param;
    strategy_tier_t tier;
    /** Its lines in the hierarchy's rule (n_trigger <= STRATEGY_MAX_TRIGGERS; none in STRATEGY_TIER_POLICY). */
    const strategy_trigger_t *trigger;
    int n_trigger;
    /** Its id in strategy_telemetry_t (STRATEGY_*, 0..MAX_STRATEGIES-1, each strategy its own). */
    int telemetry_id;
    /** The goal policy forcing it (cartesian_goal_t POLICY_*), or -1; and the policy's name (NULL: name). */
    int policy_id;
    const char *policy_name;
} strategy_t;

/** The table (strategy_table.c) and its length. */
extern const strategy_t *const strategy_table[];
extern const int strategy_count;

/** Index of the strategy called name in the table, or -1. */
int strategy_find(const char *name);

/**
 * The rule line some strategy's trigger declares for hierarchy rule r (its name and telemetry id),
 * or NULL when none does; NULL for HIER_RULE_PLUGIN, which many later strategies' lines share (a
 * result carries its own line then, hierarchy_result_t.rule_def).
 */
const strategy_rule_t *strategy_rule_find(hierarchy_rule_t r);

/* ---- goal policies: the two hierarchy modes, then one per strategy that declares a policy_id ---- */
#define STRATEGY_POLICY_HIERARCHY 0 /* the rule-mode hierarchy (cartesian_goal_t POLICY_HIERARCHY) */
#define STRATEGY_POLICY_REGIONS 3   /* the geometric hierarchy over config's regions (POLICY_REGIONS) */
#define STRATEGY_POLICY_MAX 16      /* policy ids are 0..STRATEGY_POLICY_MAX-1 */

/** The policy id called name ("hierarchy", "regions", or a strategy's policy name), or -1. */
int strategy_policy_find(const char *name);

/** The name of policy id, or NULL when no policy has it. */
const char *strategy_policy_name(int id);

/** The table index of the strategy policy id forces, or -1 (a hierarchy mode, or no such policy). */
int strategy_policy_strategy(int id);

/* ---- a strategy's parameters, for the defaults, the check and the loaders ---- */

/** The value of parameter d of strategy idx in p (element j of a per-joint one; 0 otherwise). */
real_t strategy_param_get(const redundancy_params_t *p, int idx, const strategy_param_t *d, int j);

/** Sets it (a bool parameter is set to r_gt(v, 0)). */
void strategy_param_set(redundancy_params_t *p, int idx, const strategy_param_t *d, int j, real_t v);

/** Whether v lies in d's range (and is finite). */
bool strategy_param_in_range(const strategy_param_t *d, real_t v);

/** Sets every strategy's parameters of p to their declared defaults (and clears the unused slots). */
void strategy_params_default(redundancy_params_t *p);

/**
 * Whether every strategy's parameters in p are in their declared ranges (per-joint ones on
 * n_joints joints; a parameter whose declared place is outside p reads 0); the table index of the
 * first strategy that is not in *bad (-1 when all are). Cheap: redundancy_params_check runs it
 * every cycle.
 */
bool strategy_params_check(const redundancy_params_t *p, int n_joints, int *bad);

/**
 * Whether every declaration of the table is well-formed (a name and a cost, parameter counts,
 * places, defaults in their ranges, tiers and triggers) and names, telemetry ids and policy ids are
 * unique; the table index of the first strategy that is not in *bad (-1). The controller config
 * loader runs it once (a table is const: it holds or fails for the whole run).
 */
bool strategy_table_check(int *bad);

/**
 * Fuzzy membership of x against threshold with a band, in [0, 1] (hierarchy.h):
 * smoothstep(clamp((x − threshold)/band + 1/2, 0, 1)); band 0 gives the crisp x > threshold.
 */
real_t strategy_membership(real_t x, real_t threshold, real_t band);

/* ---- helpers shared by the strategy files ---- */

/** Velocity (m/s, base frame) of a point p (base frame) fixed to link `link` (1-based) for joint velocities qd. */
vec3_t strategy_point_velocity(const kin_state_t *ks, int link, vec3_t p, const real_t *qd);

/** max_i |qd_i| / qd_max_i (dimensionless). */
real_t strategy_max_velocity_ratio(const chain_model_t *m, const real_t *qd);

#endif
