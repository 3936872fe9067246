/*
 * reach_lib.h - the kinematic debris-reaching experiment of Jeong & Lee 2022
 * on the DRC-HUBO+-like humanoid: seeded debris piles, grasp targets on them,
 * and one reach with a fixed pelvis (the baseline) or with the pelvis
 * optimisation (firmware/core/pelvis_opt.h) moving the pelvis first.
 *
 * Host tool code (double build). The arm is driven by the project's
 * redundancy resolution (firmware/core/redundancy.h: Cartesian line,
 * fixed-joint square solve, hierarchy with the escapable-singularity
 * avoidance) on a kinematic plant (the measured joints are the set-points).
 * Every cycle the configuration is classified (singularity_classify, default
 * thresholds) and its manipulability and upper-arm measure recorded; a cycle
 * counts as singular when the class is not regular or the upper-arm measure
 * is below sing_upper_frac·ε (the Monte Carlo's ε).
 *
 * World frame as whole_body.h (ground between the feet, x forward, z up).
 * HUBO_REACH_DEBUG=1 in the environment traces every 100th cycle to stderr.
 */
#ifndef HUBO_REACH_LIB_H
#define HUBO_REACH_LIB_H

#include <stdbool.h>
#include <stdint.h>

#include "chain.h"
#include "collision_config.h"
#include "pelvis_opt.h"
#include "redundancy.h"
#include "scene.h"
#include "whole_body.h"

/** Everything the experiment needs, loaded once. */
typedef struct {
    chain_model_t arm;             /* config/robots/hubo_arm.ini */
    wb_body_t body;                /* config/robots/hubo_body.ini */
    pelvis_constraint_t constraint; /* config/robots/hubo_constraint.ini */
    double epsilon_m3;             /* its Monte Carlo ε */
    pelvis_opt_params_t opt;       /* pelvis_opt_default_params() */
    redundancy_params_t red;       /* redundancy_params_default(), period 5 ms (PODO's 200 Hz) */
    sim_debris_params_t debris;    /* the pile of every trial (seed replaced per trial) */
    double q_ready[7];             /* the arm's start configuration (rad) */
    double line_speed_m_s;         /* Cartesian line: tool speed, acceleration, angular speed, acceleration */
    double line_accel_m_s2;
    double line_w_rad_s;
    double line_alpha_rad_s2;
    double pelvis_move_s;          /* the pelvis moves first, in this time (kinematic: the arm rides along) */
    double settle_s;               /* hold after the line, for the closed loop to converge */
    double sing_upper_frac;        /* a cycle is singular when classified so, or when the upper-arm measure
                                      sqrt(det J_C·J_Cᵀ) < sing_upper_frac·ε (default 0.25) */
    double tol_pos_m;              /* reached: final tool position error below this */
    double tol_rot_rad;            /*          and orientation error below this */
    double approach_tilt_min_rad;  /* grasp approach: tilt from straight down, drawn in [min, max] */
    double approach_tilt_max_rad;
    bool self_check;               /* record the links' least distance to the torso along the reach (self, libccd) */
    coll_model_t self;             /* the arm's collision model with its base-fixed torso (hubo_arm_collision.ini) */
} reach_setup_t;

/** One grasp target. */
typedef struct {
    int trial;
    uint64_t seed;   /* the pile's seed */
    int box;         /* index of the grasped box in the pile */
    int n_boxes;
    frame_t pose;    /* grasp pose in the world: tool point on the box top, tool z = approach */
    vec3_t wrist;    /* the wrist centre that pose needs (world, m) */
} reach_target_t;

typedef enum {
    REACH_OK = 0,          /* reached, every cycle regular */
    REACH_SINGULAR = 1,    /* reached, through a singularity (some cycle classified escapable/inescapable) */
    REACH_FAILED = 2,      /* not reached (timeout, safe stop, or the pelvis optimisation infeasible) */
} reach_outcome_t;

/** What one reach did. */
typedef struct {
    reach_outcome_t outcome;
    bool pelvis_used;
    pelvis_opt_status_t opt_status;
    wb_pelvis_t pelvis;         /* the pelvis set-point the arm reached from */
    double pelvis_cost_m2;      /* weighted motion size */
    double shoulder_shift_m;    /* |shoulder(u) − shoulder(u0)| */
    double opt_time_us;         /* time of one pelvis_opt_solve (µs): best of 5 batches of 40 */
    int opt_iterations;
    double r_target_m;          /* shoulder–wrist distance of the target at the nominal pelvis */
    double r_final_target_m;    /* ... at the pelvis the arm reached from */
    double min_manipulability;  /* min over the reach of w = sqrt(det J·Jᵀ) */
    double min_upper_arm_m3;    /* min of sqrt(det J_C·J_Cᵀ) */
    int singular_cycles;        /* cycles classified escapable or inescapable */
    int inescapable_cycles;
    double pos_err_m;           /* final errors */
    double rot_err_rad;
    double duration_s;
    double final_elbow_rad;     /* REB at the end (rad) */
    bool stalled_at_stretch;    /* REB ended within 0.05 rad of its -11.59° limit: the stretch singularity */
    int cycles;
    redundancy_error_t last_error;
    double final_q[7];          /* the arm's joints at the end (rad) */
    double min_margin_rad[7];   /* each joint's least distance to its limits along the reach (rad) */
    double min_self_distance_m; /* self_check: the least link–torso distance along the reach, as the controller
                                   computes it (prox_compute on the same model; 1e9 beyond its influence radius) */
} reach_result_t;

/**
 * Loads the configs (robot, body, constraint; paths may be NULL for the
 * defaults in config/robots/) and fills the experiment's defaults
 * (docs/humanoid.md). Returns 0, or -1 with a message in err.
 */
int reach_setup_init(reach_setup_t *s, const char *arm_ini, const char *body_ini, const char *constraint_ini,
                     char *err, size_t errlen);

/**
 * The target of trial i: a debris pile with seed base_seed + i (sim_debris_generate,
 * the boxes as stacked before settling), a box with a free top picked by the
 * trial's own RNG, the grasp at its top-face centre approached from above,
 * tilted towards the robot, the hand across the box. Returns 0, or -1 when the
 * pile is empty.
 */
int reach_make_target(const reach_setup_t *s, uint64_t base_seed, int i, reach_target_t *t);

/** The Monte Carlo's ε (m³) as read with the constraint: a reach whose min_upper_arm_m3 is below it came near-singular. */
double reach_epsilon_m3(const reach_setup_t *s);

/**
 * Loads the arm's collision model (path) for self_check: from then on reach_run records
 * min_self_distance_m. Returns 0, or -1 with a message in err.
 */
int reach_setup_self_check(reach_setup_t *s, const char *path, char *err, size_t errlen);

/** The least link–torso distance (m) of the model loaded by reach_setup_self_check at q (rad); 1e9 beyond its influence radius. */
double reach_self_distance(const reach_setup_t *s, const real_t *q);

/** One reach from q_ready at the nominal pelvis; with use_pelvis the optimisation runs first. */
void reach_run(const reach_setup_t *s, const reach_target_t *t, bool use_pelvis, reach_result_t *res);

/** "ok", "singular", "failed". */
const char *reach_outcome_name(reach_outcome_t o);

#endif
