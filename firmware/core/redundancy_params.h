/*
 * redundancy_params.h - every threshold, gain and band of the redundancy
 * resolution (Lau & Wai 2002 §3; Jeong & Lee 2022 escapable singularities),
 * as one plain struct the core takes. Each strategy declares its own
 * parameters (key, unit, default, range, and which field or slot holds the
 * value: strategy/strategy.h strategy_param_t). Filled by
 * firmware/config/controller_config.c from config/controllers/<name>.ini, or
 * by redundancy_params_default() (the values of config/controllers/default.ini).
 *
 * Units are in the field names or, for determinants (m³) and weights
 * (dimensionless), in the comments (_s, _rad, _rad_s, _m, _nm, _frac = a
 * dimensionless fraction of the joint's own limit). Frames: positions are in
 * the base frame of the kinematics (chain.h).
 */
#ifndef ARM_REDUNDANCY_PARAMS_H
#define ARM_REDUNDANCY_PARAMS_H

#include <stdbool.h>

#include "chain.h"

#define REDUNDANCY_MAX_REGIONS 8
#define REDUNDANCY_MAX_CANDIDATES 15
#define STRATEGY_MAX 12 /* strategies the table may hold */
#define STRATEGY_PARAM_SLOTS 6 /* values in a strategy's own parameter block (strategy.h) */

/** The paper's Fig. 2 (open loop) and Fig. 3 (closed loop). */
typedef enum {
    SCHEME_OPEN_LOOP = 0,   /* θ(k+1) = θ(k) + θ̇·Δt from the desired twist only */
    SCHEME_CLOSED_LOOP = 1, /* desired twist + gain · pose error from measured joints */
} redundancy_scheme_t;

/** How the hierarchy chooses strategies. */
typedef enum {
    HIER_MODE_RULE = 0,      /* torques / velocities / determinant thresholds (§3 rule) */
    HIER_MODE_GEOMETRIC = 1, /* workspace regions map to policies (Fig. 5) */
} hierarchy_mode_t;

/** Shape of a workspace region (Fig. 5: quadrants, inner/outer core limits). */
typedef enum {
    REGION_BOX = 0,     /* axis-aligned box min_m..max_m (base frame) */
    REGION_AZIMUTH = 1, /* az_min_rad <= atan2(y, x) <= az_max_rad about the base z axis */
    REGION_SHELL = 2,   /* r_min_m <= |p - shoulder| <= r_max_m (shoulder = frame 0 origin) */
} region_shape_t;

typedef struct {
    region_shape_t shape;
    vec3_t min_m;
    vec3_t max_m;
    real_t az_min_rad;
    real_t az_max_rad;
    real_t r_min_m;
    real_t r_max_m;
    real_t band_m; /* width of the fuzzy border (membership 0 → 1 across it, 0.5 on the border) */
    int policy;    /* index into strategy_table */
} region_t;

typedef struct {
    /* ---- scheme ---- */
    real_t period_s;              /* control period Δt */
    redundancy_scheme_t scheme;
    int fixed_joint;              /* the pseudo-fixed (redundant) joint, 1-based */
    int task_dim;                 /* 6 (pose) or 3 (position only, e.g. the 4-DOF WAM) */
    real_t gain_pos_1_s;          /* closed-loop gain on the position error */
    real_t gain_rot_1_s;          /* closed-loop gain on the orientation error */
    real_t error_clamp_m;         /* position error used by the gain is clamped to this */
    real_t error_clamp_rad;       /* orientation error likewise */
    real_t det_min;               /* |det J_sq| under which the square solve refuses (task units) */

    /* ---- θ_pre selection ---- */
    int candidates;               /* odd, 3..REDUNDANCY_MAX_CANDIDATES: rates tried per cycle */
    real_t lookahead_s;           /* horizon at which candidate configurations are scored */
    real_t fixed_rate_frac;       /* |θ̇_pre| <= this · qd_max of the fixed joint */
    real_t fixed_accel_frac;      /* |θ̈_pre| <= this · qdd_max of the fixed joint */
    real_t theta_pre_step_max_rad; /* |θ_pre(k+1) − θ_pre(k)| <= this (the continuity band) */
    bool feasible_rates;          /* default true (not in config): the hierarchy chooses among the rates the path
                                     scaling can follow (redundancy_feasible_rates); false for the forced
                                     policies, whose joint motion is prescribed (Policy 1 holds it: the
                                     baselines stay the paper's) */
    bool search_reference;        /* tests only (default false, not in config): the search before issue 18,
                                     one square solve and one kinematics pass per candidate (hierarchy.h) */

    /* ---- hierarchy ---- */
    hierarchy_mode_t mode;
    int free_strategy;            /* strategy of the free-motion tier (rule mode), index into the table */
    int default_policy;           /* policy outside every region (geometric mode) */

    /* FCC/OA: incident handler */
    real_t torque_freeing_max_nm[CHAIN_MAX_JOINTS]; /* |τ_ext,i| over this → incident */
    real_t torque_band_nm;        /* fuzzy band around each torque threshold */
    real_t proximity_margin_m;    /* link–obstacle distance under this → incident */
    real_t proximity_band_m;
    real_t fcc_default_theta_rad; /* the redundant joint's default (paper: preset to 0) */
    real_t fcc_torque_hold_s;     /* the torque rule stays on this long (s) after its last crisp firing */
    real_t fcc_accel_frac;        /* while the torque rule is on: |θ̈_pre| <= this · qdd_max of the fixed joint
                                     (the yield's; at least fixed_accel_frac) */

    /* S/JVEM: prevention */
    real_t sjvem_velocity_frac;   /* θ̇_s: trigger when max |q̇_i| / qd_max_i exceeds it */
    real_t sjvem_velocity_band_frac;
    real_t sjvem_det_threshold;   /* trigger when |det J_sq| falls under it (task units) */
    real_t sjvem_det_band;
    real_t sjvem_det_weight;      /* weight of the conditioning term against the velocity term */

    /* MJAC: prevention */
    real_t mjac_margin_rad;       /* trigger when a joint is closer than this to a limit */
    real_t mjac_band_rad;

    /* IEO: free motion */
    real_t ieo_kinetic_weight;    /* cost = U + w·T (both J) */

    /* Explicit policy (Policy 2: sine injection on the redundant joint) */
    real_t explicit_amplitude_rad;
    real_t explicit_frequency_hz;

    /* Escapable-singularity avoidance (Jeong & Lee) */
    bool escape_enable;
    real_t escape_w_threshold;    /* trigger when manipulability w under it (w's units) */
    real_t escape_w_band;
    real_t escape_gain;           /* target rate = gain · dw/dθ_k along the self-motion (rad/s per w/rad) */
    real_t escape_fd_step_rad;    /* one-sided finite-difference step of θ_k */

    /* ---- limits as constraints (path scaling) ---- */
    real_t limit_velocity_frac;   /* |q̇_i| <= this · qd_max_i */
    real_t limit_accel_frac;      /* |q̈_i| <= this · qdd_max_i */
    real_t limit_position_margin_rad; /* stay this far inside [q_min, q_max] */

    /* ---- the own parameter block of each strategy, by table index (strategy.h strategy_param_t: the
     * parameters a strategy declares with slot >= 0; the paper's strategies use the named fields above) */
    real_t strategy_param[STRATEGY_MAX][STRATEGY_PARAM_SLOTS];

    /* ---- workspace regions (geometric mode) ---- */
    int n_regions;
    region_t region[REDUNDANCY_MAX_REGIONS];
} redundancy_params_t;

/** Fills p with the defaults (= config/controllers/default.ini). */
void redundancy_params_default(redundancy_params_t *p);

#endif
