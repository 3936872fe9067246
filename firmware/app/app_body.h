/*
 * app_body.h - the humanoid's whole-body layer above the arm controller
 * (app_ctl.h): the pelvis drives (servo on their own pucks), the pelvis
 * optimisation of Jeong & Lee 2022 (firmware/core/pelvis_opt.h) and the
 * reach sequence of the debris experiment (issue 9, docs/humanoid.md §8).
 *
 * The pelvis is commanded like the arm joints: its four drives are motors
 * 8-11 of the bus (x, y, z, yaw = the simulator's mount joints, docs/can.md).
 * Each cycle app_body_cycle takes their measured positions, returns their
 * efforts (N, N, N, N·m) and, between reaches, drives the arm controller
 * through its public calls (goals, joint moves), never around it.
 *
 * One reach, as the kinematic experiment (tools/hubo_reach) but on the
 * simulated hardware:
 *   1. optimise (pelvis = optimise): pelvis_opt_solve from the measured pelvis
 *      for the target's wrist centre; the pelvis moves first along a quintic
 *      (at least move_min_s, within v_max) while the arm holds its joints;
 *   2. the arm reaches: Cartesian lines (closed loop, hierarchy) to an approach
 *      point approach_m back along the tool's approach axis, then down that axis
 *      to the target, expressed in the arm's base frame at the measured pelvis;
 *   3. outcome: reached when the final tool pose (forward kinematics of the
 *      measured joints and pelvis, world frame) is within tol_pos_m/tol_rot_rad;
 *      "ok" when no cycle of the reach was singular (class not regular, or the
 *      upper-arm measure below sing_upper_frac·ε), "singular" otherwise,
 *      "failed" when not reached (refused, solver stop, timeout, fault);
 *      A line the joint limits stop (stalled at a limit margin, or refused for one)
 *      gets one second attempt with the hand turned half a turn about its approach
 *      axis (a parallel grasp across the box holds either way); "attempts" says so.
 *   4. the hand retracts along its approach axis (a line back approach_m), then
 *      the arm returns to its start configuration (joint move) while the pelvis
 *      returns to its nominal stance; then the next reach.
 * During the arm's reach (pelvis = optimise), when the upper-arm measure of
 * the measured arm falls under react_upper_frac·ε, the arm stops (hold), the
 * pelvis optimisation is re-solved from the current set-point for the
 * target's wrist with the margin doubled, the pelvis moves, and the arm's
 * lines are re-planned from where it stands (at most APP_BODY_MAX_REACT
 * times a reach; react_moves says how often).
 * A controller fault inside the sequence is recovered as an operator would:
 * the reach it hit fails with the fault's text, then reset, enable once the
 * braked arm has been at rest for 0.3 s and the safety module is active
 * again (app_ctl.safety_now OK; the pucks back in torque mode: armctl's
 * part), the arm home to its start and
 * the pelvis to its nominal stance, and the next reach runs. A recovery
 * that does not get back to HOLD within APP_BODY_RECOVER_TIMEOUT_S, or more
 * than APP_BODY_MAX_RECOVERIES of them, ends the sequence: the reaches left
 * are reported not run, with the reason.
 *
 * Units: m, rad, s, N, N·m. Host-side application code (double build).
 */
#ifndef ARM_APP_BODY_H
#define ARM_APP_BODY_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "app_ctl.h"
#include "app_obstacles.h"
#include "pelvis_opt.h"
#include "scenario_config.h"
#include "whole_body.h"

/** The whole-body controller file (config/controllers/hubo_whole_body.ini). */
typedef struct {
    /* [pelvis_servo]: PID per drive (x, y, z, yaw) on the set-point, plus a constant feed-forward */
    double kp[WB_N_VARS];          /* N/m (x, y, z), N·m/rad (yaw) */
    double ki[WB_N_VARS];          /* N/(m·s), N·m/(rad·s) */
    double kd[WB_N_VARS];          /* N·s/m, N·m·s/rad */
    double i_max[WB_N_VARS];       /* clamp of the integral term (N, N·m) */
    double feedforward[WB_N_VARS]; /* N, N·m: the weight the legs carry on z */
    double velocity_filter_omega_rad_s; /* first-order filter of the differenced positions */
    /* [pelvis_motion] */
    double v_max[WB_N_VARS];       /* m/s, rad/s: peak rate of a pelvis move */
    double move_min_s;             /* a pelvis move takes at least this (s) */
    double settle_tol[WB_N_VARS];  /* a move is done when every |u − u_set| is below this (m, rad) */
    double settle_timeout_s;       /* ... or this long after its trajectory ended */
    double margin_m;               /* pelvis_opt margin inside the shell (m) */
    double plan_before_reach;      /* 1: optimise before each reach (default); 0: only react during it (optional key) */
    /* [reach] */
    double speed_m_s;              /* tool speed of the reach line (to the approach point) */
    double approach_m;             /* the approach point: this far back along the tool z from the target (m; 0 = none) */
    double approach_speed_m_s;     /* tool speed of the final approach line */
    double tol_pos_m;              /* reached: final position error below this (m) */
    double tol_rot_rad;            /* and orientation error below this (rad) */
    double sing_upper_frac;        /* singular cycle: upper-arm measure < this·ε */
    double react_upper_frac;       /* pelvis = optimise: re-solve the pelvis mid-reach when the measure < this·ε
                                      (optional key, default 0.5: before a cycle counts as singular) */
    double timeout_s;              /* a reach's arm phase ends (failed) after this (s) */
    double stall_s;                /* ... or once its line has stood at a joint's limit margin this long (s) */
    double settle_s;               /* hold after the arm's line before the outcome is taken (s) */
    /* the torso as the arm's obstacle is not here: it is the robot's collision model's base-fixed box
     * (config/robots/hubo_arm_collision.ini), app_body_set_self_collision */
} app_body_params_t;

/** Loads path; every key is required. Returns 0, or -1 with "file:line: [section] key: message". */
int app_body_params_load(const char *path, app_body_params_t *p, char *err, size_t errlen);

typedef enum { BODY_REACH_OK = 0, BODY_REACH_SINGULAR = 1, BODY_REACH_FAILED = 2 } app_reach_outcome_t;

/** "ok", "singular", "failed". */
const char *app_reach_outcome_name(app_reach_outcome_t o);

/** What one reach did. */
typedef struct {
    bool run;
    app_reach_outcome_t outcome;
    char reason[APP_REASON_LEN];  /* why it failed ("" otherwise) */
    int attempts;                 /* 1, or 2 when the first stalled at a joint limit (see below) */
    char first_reason[APP_REASON_LEN]; /* why the first attempt failed, when there were two */
    bool pelvis_moved;
    pelvis_opt_status_t opt_status;
    int opt_iterations;
    double opt_time_us;           /* one pelvis_opt_solve, wall time (µs) */
    double u_set[WB_N_VARS];      /* the pelvis set-point of the reach (m, m, m, rad; z from nominal) */
    double pelvis_cost_m2;
    double shoulder_shift_m;
    double r_target_m;            /* shoulder–wrist distance at the nominal pelvis */
    double r_final_m;             /* at the measured pelvis the arm reached from */
    double pelvis_track_max_m;    /* max |u − u_sp| (x, y, z) during the reach */
    double min_torso_distance_m;  /* closest a link came to the torso during the reach (m) */
    double min_manipulability;
    double min_upper_arm_m3;
    int singular_cycles, inescapable_cycles, cycles;
    double pos_err_m, rot_err_rad;
    double t_start_s, duration_s;
    bool fault_recovered;         /* a controller fault during this reach was recovered (reset, enable, home) */
    int react_moves;              /* pelvis re-solves during the arm's reach (the measure fell under its threshold) */
    int first_inescapable_cycles; /* inescapable_cycles of the first attempt, when there were two */
    int near_cycles[3];           /* cycles near each class: [0] escapable (J singular, escapable), [1] inescapable
                                     (classified so, or the upper-arm measure under sing_upper_frac·ε), [2] any */
} app_reach_result_t;

/* BODY_PH_ADMIT: a reach's line posted (app_ctl_post_goal), its admission verdict awaited over the
 * following cycles (app_ctl_goal_verdict) before the next line is posted or the arm phase starts. */
typedef enum { BODY_PH_WAIT = 0, BODY_PH_PELVIS, BODY_PH_ARM, BODY_PH_ARM_SETTLE, BODY_PH_RETRACT,
               BODY_PH_RETURN, BODY_PH_RECOVER, BODY_PH_REACT, BODY_PH_DONE, BODY_PH_ADMIT } app_body_phase_t;

/** Most fault recoveries in one sequence (beyond: the rest is not run, with the reason). */
#define APP_BODY_MAX_RECOVERIES 8
/** Most pelvis re-solves during one reach's arm phase. */
#define APP_BODY_MAX_REACT 2
/** A recovery (reset, enable, home) that has not reached HOLD after this long gives up (s). */
#define APP_BODY_RECOVER_TIMEOUT_S 10.0

/** ARM_PELVIS_CMD's modes (lcmtypes/pelvis_command_t.lcm MODE_*). */
typedef enum { BODY_PCMD_HOLD = 0, BODY_PCMD_TARGET = 1, BODY_PCMD_AUTO = 2 } app_pelvis_mode_t;

/** An operator's or planner's pelvis command (ARM_PELVIS_CMD, decoded by armctl). */
typedef struct {
    int32_t command_id;
    int mode;                      /* app_pelvis_mode_t */
    double target_u[WB_N_VARS];    /* MODE_TARGET: x, y (m, world, from the nominal stance), z (m from the
                                      nominal waist height), yaw (rad) */
    double wrist_world_m[3];       /* MODE_AUTO: the wrist centre to bring into the shell (world, m) */
    double max_speed_m_s;          /* translation rate limit (0, 2] (m/s); the lower of it and v_max applies */
    double max_angular_speed_rad_s; /* yaw rate limit (0, 10] (rad/s) */
} app_pelvis_cmd_t;

/** The whole-body status (ARM_WHOLE_BODY_STATUS, lcmtypes/whole_body_status_t.lcm) as plain numbers. */
typedef struct {
    int32_t command_id;            /* the pelvis command served (0: the scenario's sequence) */
    int mode;                      /* app_pelvis_mode_t */
    int optimiser_state;           /* 0 idle, 1 searching, 2 moving, 3 done, 4 failed (OPT_*) */
    double u_actual[WB_N_VARS];    /* measured pelvis variables (m, m, m from nominal, rad) */
    double u_target[WB_N_VARS];    /* the set-point's goal (m, m, m from nominal, rad) */
    int class_before, class_after; /* sing_class_t of the arm target before / after (−1 unknown) */
    double manipulability_before, manipulability_after; /* m³ (0 unknown) */
    int32_t iterations;
    double cost;                   /* optimiser cost (m²) */
} app_body_status_t;

typedef struct {
    app_body_params_t p;
    wb_body_t body;
    pelvis_constraint_t cons;
    pelvis_opt_params_t opt;
    double epsilon_m3;
    bool optimise;
    int n_reaches;
    scn_reach_t reach[SCN_MAX_REACHES];
    app_reach_result_t res[SCN_MAX_REACHES];
    real_t q_ready[CHAIN_MAX_JOINTS];
    double start_after_s;

    int idx;
    int attempt;                  /* 0: the target as given; 1: the hand turned π about its approach axis */
    bool retry;                   /* the reach failed at a joint limit: run it once more (attempt 1) */
    double stall_s;               /* how long the line has stood at a joint's limit margin (s) */
    app_body_phase_t phase;
    double t_phase_s;
    bool arm_done;
    int leg;                      /* BODY_PH_ADMIT: the reach's line awaiting its verdict (0: the approach point, 1: the target) */
    frame_t leg_target[2];        /* the two lines' targets (arm base frame) */

    /* pelvis servo */
    double h0_m;                  /* nominal waist height above the ground (mount z at u_z = 0) */
    bool have_u;
    double u[WB_N_VARS];          /* measured pelvis variables (m, m, m from nominal, rad) */
    double u_prev[WB_N_VARS];
    double ud[WB_N_VARS];         /* filtered rate */
    double integ[WB_N_VARS];
    double u_sp[WB_N_VARS], ud_sp[WB_N_VARS];
    double mv_a[WB_N_VARS], mv_b[WB_N_VARS], mv_T, mv_t;
    bool mv_active;
    double effort[WB_N_VARS];
    double track_max_m;
    double min_torso_distance_m;  /* closest any link came to the torso (m; 1e9: none within the influence radius) */
    app_obstacles_t *self;        /* the arm's collision model with the torso (app_body_set_self_collision), or NULL */
    frame_t target_arm;

    /* fault recovery (reset, enable, home) and reaches that could not run */
    int recoveries;
    int rec_step;                 /* 0 reset sent?, 1 enable sent?, 2 holding: home */
    bool rec_advance;             /* after the recovery's return: go on to the next reach */
    double rec_rest_s;            /* how long the braked arm has been at rest before the enable (s) */
    char not_run_reason[APP_REASON_LEN];
    /* the pelvis during the reach: re-solved when the upper-arm measure falls under its threshold */
    bool react_pending;
    bool react_armed;             /* re-armed once the measure is back above 1.25·react_upper_frac·ε */
    /* ARM_PELVIS_CMD and the whole-body status */
    app_body_status_t st;
    double cmd_v_scale;           /* rate limit of a commanded move relative to v_max (<= 1) */
} app_body_t;

/**
 * Sets up the layer: the body, its constraint (with the Monte Carlo's ε),
 * the controller file, the scenario's reaches and pelvis mode; q_ready = the
 * arm's start configuration (rad), start_after_s = when the first reach may
 * start (controller time). Returns 0 or -1 with a message.
 */
int app_body_init(app_body_t *b, const app_body_params_t *p, const wb_body_t *body, const pelvis_constraint_t *c,
                  double epsilon_m3, const scenario_t *scn, const real_t *q_ready, double start_after_s, char *err,
                  size_t errlen);

/**
 * The arm's own body as its obstacle: o holds the robot's collision model (app_obstacles_init with
 * config/robots/hubo_arm_collision.ini), whose base-fixed (link-0) box is the torso. The arm's base
 * frame is the shoulder on that torso, so the torso rides with the pelvis and stays where it is in
 * that frame: no per-cycle transform. From then on every app_body_cycle computes the link–torso
 * proximities of the measured arm with libccd (app_obstacles_proximities, hal/proximity_ccd.h),
 * records their minimum per reach and passes them to a with app_ctl_set_proximities, the set FCC/OA
 * sees in the next cycle. o stays the caller's; NULL: no torso proximities.
 */
void app_body_set_self_collision(app_body_t *b, app_obstacles_t *o);

/** The pelvis drives' positions at the nominal stance (mount joints: m, m, absolute height m, rad): the zeroing home. */
void app_body_home_mount(const app_body_t *b, real_t out[WB_N_VARS]);

/**
 * One control cycle after app_ctl_cycle: mount = the pelvis drives' measured
 * positions (m, m, m, rad), dt_s = the period; sequences the reaches through
 * a; writes the drives' efforts (N, N, N, N·m; zeros unless a's torque is on).
 */
void app_body_cycle(app_body_t *b, app_ctl_t *a, const real_t *mount, double dt_s, real_t effort[WB_N_VARS]);

/**
 * ARM_PELVIS_CMD: validated (finite values, a known mode, speeds in (0, 2] m/s and (0, 10] rad/s,
 * a MODE_TARGET set-point inside the pelvis limits), limited (the move's rates: the lower of the
 * command's and v_max), then acted on: HOLD stops a move at the current set-point; TARGET moves
 * there along a quintic; AUTO runs pelvis_opt_solve from the current set-point for the wrist
 * centre given and moves to its answer. Refused (returns -1, why filled, nothing moves) as well
 * while the scenario's reach sequence runs, without torque, or with a fault. The result is in
 * the whole-body status (app_body_status). Returns 0 if taken.
 */
int app_body_pelvis_command(app_body_t *b, const app_ctl_t *a, const app_pelvis_cmd_t *c, char *why, size_t len);

/** The whole-body status now (for ARM_WHOLE_BODY_STATUS at the status rate). */
void app_body_status(const app_body_t *b, app_body_status_t *out);

/** True once every reach has run (or the sequence was abandoned in a fault). */
bool app_body_done(const app_body_t *b);

/** Writes "body": {...} (one member, no trailing comma) with every reach's result into f. */
void app_body_write_json(const app_body_t *b, FILE *f);

#endif
