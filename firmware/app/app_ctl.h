/*
 * app_ctl.h - the controller's per-cycle logic between the two HAL calls
 * (positions in, torques out), with no I/O: velocity estimate → state
 * machine → trajectory + strategy hierarchy + square solve (redundancy.h) →
 * joint servo (PID + gravity) → joint torques, plus the goal checks and the
 * run metrics the HIL report is built from.
 *
 * Frames and units: positions in the model's base frame (chain.h; with a
 * scenario's [mount] that is the frame the goals are written in), m, rad,
 * m/s, rad/s, N·m, s. Threads: one (the control thread) calls everything
 * here; the LCM side hands goals and commands in through the app's queue.
 */
#ifndef ARM_APP_CTL_H
#define ARM_APP_CTL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "chain.h"
#include "filter.h"
#include "goal_admission.h"
#include "goal_config.h"
#include "observer_config.h"
#include "kinematics.h"
#include "loop_config.h"
#include "momentum_observer.h"
#include "redundancy.h"
#include "servo.h"
#include "servo_config.h"
#include "strategy/strategy.h"
#include "supervisor.h"
#include "trajectory.h"

/* Fault codes the app raises (published in fault_t.code and the status). */
typedef enum {
    APP_FAULT_NONE = 0,
    APP_FAULT_STARTUP = 1,        /* the CAN start-up sequence failed */
    APP_FAULT_CAN_LINK = 2,       /* pucks stopped answering (wam_bus FAULT) */
    APP_FAULT_JOINT_LIMIT = 3,    /* a measured joint passed its position limit */
    APP_FAULT_VELOCITY = 4,       /* a measured joint velocity passed its limit × velocity_fault_frac */
    APP_FAULT_SOLVER = 5,         /* the redundancy resolution stopped (singular / no candidate) */
    APP_FAULT_GOAL_REFUSED = 6,   /* a goal was refused (warning: nothing moved) */
    APP_FAULT_SAFETY_ESTOP = 7,   /* the safety module reported E-stop */
    APP_FAULT_TRACKING = 8,       /* |p_d − p| beyond tracking_fault_m */
    APP_FAULT_COMMAND_REFUSED = 9, /* an operator command not accepted in this state (info) */
    APP_FAULT_SAFETY_IDLE = 10,   /* the safety module idled the pucks while torque was on (its torque/velocity/heartbeat fault) */
    APP_FAULT_TORQUE_MODE = 11,   /* enable: a puck did not confirm MODE = torque in time */
    APP_FAULT_STALL = 12,         /* one cycle spanned more than stall_fault_s (the host stalled the loop) */
} app_fault_t;

/** The pucks' torque mode as the bus reports it (same values as wam_torque_state_t). */
typedef enum { APP_TORQUE_OFF = 0, APP_TORQUE_PENDING = 1, APP_TORQUE_CONFIRMED = 2, APP_TORQUE_TIMEOUT = 3 } app_torque_t;

/** The safety module's verdict as wam_bus reports it (same values as wam_safety_event_t). */
typedef enum { APP_SAFETY_OK = 0, APP_SAFETY_IDLED = 1, APP_SAFETY_ESTOP = 2 } app_safety_t;

/** "startup", "can_link", ... */
const char *app_fault_name(app_fault_t f);

/** What the configuration fixes (loaded at start). */
typedef struct {
    double rate_hz;               /* control rate (500 default, 1000 supported) */
    loop_params_t loop;           /* velocity filter, profiles, admission, fault thresholds, enable: the
                                   * controller file's [estimation] [trajectory] [admission] [faults]
                                   * [enable] (loop_config.h) */
    goal_limits_t goal;           /* every goal's limits: the controller file's [goal] (goal_config.h) */
    observer_params_t observer;   /* the momentum observer's K and rate filter (tau_ext for FCC/OA's torque rule):
                                   * the controller file's [observer] (observer_config.h) */
    servo_gains_t gains;          /* the robot file's [servo] (servo_config.h, app_params_set_servo) */
    redundancy_params_t rp;       /* the controller config (redundancy resolution) */
} app_params_t;

/**
 * Fills the defaults for model m: 500 Hz, the loop's and the goals' defaults (loop_params_default,
 * goal_limits_default: = config/controllers/default.ini), the redundancy resolution's. No servo
 * gains (gains.n = 0: app_ctl_init refuses them): they are the robot's, app_params_set_servo.
 */
void app_params_default(app_params_t *p, const chain_model_t *m);

/**
 * The joint servo's gains from the robot file's [servo] (c, loaded by servo_config_load for model m):
 * kp, ki, kd per joint, integral_limit_nm_i = integral_limit_frac x tau_max_nm_i, tau_max_nm_i the
 * model's. Returns 0, or -1 when c is not for m's joint count (nothing changed).
 */
int app_params_set_servo(app_params_t *p, const chain_model_t *m, const servo_config_t *c);

/* Values equal armlcm.cartesian_goal_t's constants. */
enum { APP_LOOP_OPEN = 0, APP_LOOP_CLOSED = 1 };
/* A goal's policy is an id of the one policy enumeration, whose names and forced strategies come from
 * the strategy table (strategy/strategy.h: strategy_policy_find / _name / _strategy; = cartesian_goal_t
 * POLICY_*). The ids app code and its tests pick by name: the two hierarchy modes, and the policy ids
 * hold.c and explicit.c declare (tests/app/test_ctl_fault.c checks that they agree). */
enum {
    APP_POLICY_HIERARCHY = STRATEGY_POLICY_HIERARCHY,
    APP_POLICY_FIXED = 1, /* strategy hold */
    APP_POLICY_SINE = 2,  /* strategy explicit */
    APP_POLICY_REGIONS = STRATEGY_POLICY_REGIONS,
};

/**
 * A source of link–obstacle proximities: fills out (at most cap, nearest first) for the
 * configuration of ks, returns their count. Called by app_ctl_cycle with the cycle's own
 * kinematics pass while a line runs (app_obstacles_proximities is one).
 */
typedef int (*app_proximity_fn)(void *ctx, const kin_state_t *ks, proximity_t *out, int cap);

/** A goal, in the base frame. */
typedef struct {
    int32_t goal_id;
    bool hold;                 /* hold the current pose */
    bool has_start;            /* a line from start (checked against the current set-point) */
    double start_m[3];
    double target_m[3];
    bool has_orientation;      /* target orientation (6-D task); else the start orientation is kept */
    double target_quat_wxyz[4];
    double speed_m_s;
    double angular_speed_rad_s; /* the orientation's rate (6-D task), 0 = goal.angular_speed_default_rad_s */
    int loop;                  /* APP_LOOP_* */
    int policy;                /* a policy id (strategy_policy_find; APP_POLICY_* name some) */
    int fixed_joint;           /* 1-based; 0 = configured */
    double sine_amplitude_rad;
    double sine_period_s;
} app_goal_t;

typedef enum { APP_CMD_ENABLE = 1, APP_CMD_IDLE = 2, APP_CMD_HOME = 3, APP_CMD_ESTOP = 4, APP_CMD_RESET = 5 } app_cmd_t;

#define APP_MAX_TRANSITIONS 16
#define APP_REASON_LEN 160
#define APP_GOAL_QUEUE 8
/* Goal admission checks a line's reach every APP_REACH_STEP_M (m), at most APP_REACH_MAX_STEPS
 * steps: a longer line (over 10 m) is refused before any IK is run. */
#define APP_REACH_STEP_M 0.02
#define APP_REACH_MAX_STEPS 500
/* Samples in time of a policy-fixed line's joint path checked against the limits. */
#define APP_LIMIT_SAMPLES 200

/** One supervisor transition with its reason (drained by the app to publish). */
typedef struct {
    sup_transition_t t;
    char reason[APP_REASON_LEN];
} app_transition_t;

/** One raised fault or refusal (drained by the app to publish). */
typedef struct {
    uint32_t cycle;
    app_fault_t code;
    int severity; /* fault_t SEVERITY_* */
    int32_t goal_id;
    char text[APP_REASON_LEN];
} app_fault_event_t;

/** Run metrics for the HIL report (app_metrics_json). */
typedef struct {
    uint64_t cycles;
    uint64_t active_cycles;
    uint64_t line_cycles;            /* cycles with a line running (path metrics) */
    double path_sq_sum_m2;
    double path_max_m;
    double track_max_m;              /* |p_d − p| */
    double orientation_max_rad;
    double max_joint_velocity_ratio; /* max_i |q̇_i|/q̇max_i (measured) */
    int max_velocity_joint;          /* 1-based */
    double min_joint_limit_margin_rad;
    int min_margin_joint;
    double min_manipulability;
    double min_det_square;
    uint64_t class_cycles[3];        /* cycles per singularity class (while active) */
    uint64_t class_events[3];        /* entries into each class */
    uint64_t strategy_cycles[STRATEGY_MAX];
    uint64_t scaled_cycles;          /* α < 1 */
    double min_path_scale;
    double max_theta_pre_rate_rad_s;
    double max_qd_cmd_ratio;         /* max_i |q̇_cmd,i|/q̇max_i */
    double max_unscaled_velocity_ratio; /* the same before the path scaling α (capped at 1e3) */
    double velocity_jump_max_rad_s;  /* max over cycles and joints of |q̇_cmd(k) − q̇_cmd(k−1)| */
    double velocity_jump_border_rad_s; /* the same, only cycles inside a fuzzy band (blended weights) */
    uint64_t border_cycles;
    /* the arm's internal energies while a line runs (Lau & Wai §3 IEO's terms, from the measured q, q̇):
     * U = −Σ m_i gᵀc_i and T = ½Σ m_i|v_ci|² + ½Σ I_rotor,i q̇_i² (J), summed over the line cycles */
    double potential_energy_sum_j;
    double kinetic_energy_sum_j;
    double kinetic_energy_max_j;
    uint64_t energy_cycles;
    /* the hierarchy's work per line cycle (hierarchy_result_t): rates evaluated, kinematics passes */
    uint64_t hier_solves_sum;
    uint64_t hier_kin_passes_sum;
    uint64_t goals_done, goals_refused, goals_aborted;
    uint64_t goals_cancelled;        /* queued goals dropped by a hold or a joint move */
    uint32_t admission_ik_iterations_last; /* work of the last admission (IK iterations, goal_admission.h) */
    uint32_t admission_cycles_max;   /* the most cycles one admission took */
    uint64_t stalls;                 /* cycles that spanned more than 1.5 periods (app_ctl_set_cycle_time) */
    double ext_torque_max_nm;        /* the largest |τ̂_ext,i| of the momentum observer while torque was on */
    int ext_torque_max_joint;        /* 1-based */
    double ext_torque_line_max_nm;   /* the same, only while a line runs (what FCC/OA's torque rule saw) */
    double fcc_torque_first_t_s;     /* the first cycle FCC/OA's torque rule fired (controller time, s; -1: never) */
    double fcc_proximity_first_t_s;  /* the same for its proximity rule */
    double stall_max_s;              /* the longest span of one cycle (s) */
    uint64_t faults;
    uint64_t solver_stops;
    double torque_max_ratio;         /* max_i |τ_i|/τmax_i */
    uint64_t saturated_cycles;
} app_metrics_t;

/** The controller's state. */
typedef struct {
    app_params_t p;
    const chain_model_t *m;
    int n;
    double dt_s;      /* the nominal period (s) */
    double dt_meas_s; /* the next cycle's measured span (app_ctl_set_cycle_time), 0 = nominal */
    uint32_t cycle;
    double t_s;

    supervisor_t sup;
    velocity_filter_t vf;
    servo_t servo;

    /* set-points */
    real_t q_hold[CHAIN_MAX_JOINTS];
    real_t q_sp[CHAIN_MAX_JOINTS];
    real_t qd_sp[CHAIN_MAX_JOINTS];
    real_t qd_sp_prev[CHAIN_MAX_JOINTS];
    bool have_q;

    /* motion */
    bool moving;
    bool settling;  /* the line is done, the joints are brought to rest (see app_ctl.c) */
    double settle_s;
    bool homing;
    app_goal_t goal;
    redundancy_params_t gp; /* rp adapted to the goal */
    traj_t traj;
    redundancy_state_t rst;
    redundancy_telemetry_t tm;
    bool tm_valid;
    double line_p0[3], line_p1[3];
    double home_t_s;
    app_goal_t queue[APP_GOAL_QUEUE];
    int queue_n;

    /* the goal being admitted (reach, limits), a few work units a cycle */
    bool admitting;
    app_goal_t adm_goal;
    goal_admission_t adm;
    int adm_stage;
    uint32_t adm_cycles;
    redundancy_params_t adm_gp;
    frame_t adm_from;
    /* the last verdict (app_ctl_goal_verdict) */
    int32_t verdict_id;
    bool verdict_accepted;
    char verdict_reason[APP_REASON_LEN];

    /* the external joint torques (momentum observer), what FCC/OA's torque rule sees */
    mobs_t obs;
    mobs_input_t obs_in; /* its own rate estimate and the torques aligned with it (p.observer's ω) */
    real_t tau_ext[CHAIN_MAX_JOINTS]; /* N·m, 0 while not valid */
    bool tau_ext_valid;
    bool torque_was_on; /* the last cycle commanded torques (the observer's input) */
    app_proximity_fn prox_fn; /* app_ctl_set_proximity_source */
    void *prox_ctx;
    uint32_t obs_updates;

    /* last cycle */
    real_t q[CHAIN_MAX_JOINTS];
    real_t qd[CHAIN_MAX_JOINTS];
    real_t tau[CHAIN_MAX_JOINTS];
    real_t tau_g[CHAIN_MAX_JOINTS];
    int vel_over[CHAIN_MAX_JOINTS]; /* consecutive cycles over the velocity fault level */
    /* the cycle's one kinematics pass of the measured arm (FK + Jacobian at q, tool reference): gravity,
     * the observer, the proximities, redundancy_step and the whole-body layer all read it */
    kin_state_t ks;
    bool ks_ok;
    double tool_p[3];
    double desired_p[3];
    double path_err_m;
    double track_err_m;
    int last_class;

    /* link–obstacle proximities for FCC/OA (app_ctl_set_proximities), base frame */
    proximity_t prox[STRATEGY_MAX_PROXIMITIES];
    int n_prox;

    /* outbound events */
    app_transition_t trans[APP_MAX_TRANSITIONS];
    int trans_n;
    uint64_t trans_dropped;
    app_fault_event_t faults[APP_MAX_TRANSITIONS];
    int faults_n;
    char state_reason[APP_REASON_LEN];
    int prev_state;
    /* enable: HOLD only once every puck confirmed MODE = torque (app_ctl_set_pucks_torque) */
    bool enable_pending;                   /* enable asked in IDLE, waiting for the confirmation */
    bool pucks_torque_ok;                  /* confirmed since torque was last off */
    app_torque_t pucks_torque;             /* the bus's last report */
    char pucks_torque_text[APP_REASON_LEN];
    char enable_reason[APP_REASON_LEN];
    double ramp_t_s;                       /* time since torque came on (the ease-in) */
    app_safety_t safety_in;                /* a new safety-module report for the next cycle (app_ctl_set_safety) */
    app_safety_t safety_now;               /* the safety module's last report, kept (OK: none or active again) */
    char safety_text[APP_REASON_LEN];

    app_metrics_t met;
} app_ctl_t;

/** Output of one cycle. */
typedef struct {
    real_t tau_nm[CHAIN_MAX_JOINTS]; /* joint torques to send (zeros unless torque is enabled) */
    bool torque_enabled;
    bool pucks_idle;   /* the pucks must be in MODE IDLE; false: in MODE TORQUE (torque on, or enable pending) */
} app_cycle_out_t;

/**
 * Sets up the controller for model m (kept by pointer) with parameters p;
 * q0 = the joint positions the arm rests at (rad). Starts in INIT.
 * Returns 0, or -1 with a message (bad gains, parameters inconsistent with the model).
 */
int app_ctl_init(app_ctl_t *a, const chain_model_t *m, const app_params_t *p, const real_t *q0, char *err,
                 size_t errlen);

/** Applies a supervisor event with a reason (recorded for publishing). Returns 0 if accepted. */
int app_ctl_event(app_ctl_t *a, sup_event_t ev, app_fault_t fault, const char *reason);

/**
 * Asks for torque (the operator's enable, or start-up once the safety module is active): in IDLE
 * the arm stays IDLE with zero torque and the cycle output asks the pucks for MODE = torque
 * (pucks_idle false); HOLD is entered (with reason) only once app_ctl_set_pucks_torque reports
 * every puck confirmed; a timeout faults (code torque_mode). After HOLD the torques ease in from
 * zero: |τ_i| ≤ tau_max_i·t/torque_ramp_s for t = k·dt on the k-th torque cycle, and while that lasts
 * the hold point follows the measured joints (no spring force from the sag). Refused (returns -1)
 * where the supervisor refuses enable.
 */
int app_ctl_request_enable(app_ctl_t *a, const char *reason);

/**
 * The bus's torque-mode handshake (wam_bus_torque) with its text, taken each cycle before
 * app_ctl_cycle. Only APP_TORQUE_CONFIRMED lets an enable reach HOLD; HOLD/ACTIVE are never
 * entered by SUP_EV_ENABLE without it (app_ctl_event refuses).
 */
void app_ctl_set_pucks_torque(app_ctl_t *a, app_torque_t st, const char *text);

/** An operator command; refused ones are recorded as an info fault with the reason. Returns 0 if accepted. */
int app_ctl_command(app_ctl_t *a, app_cmd_t cmd, const char *source);

/**
 * A joint-space move (traj_joint_move at home_vel_frac of the velocity and
 * acceleration limits) from the current set-point to q (rad, n values); it
 * replaces any motion running or queued (the operator's home, the
 * whole-body sequence's return). what/src name it in the recorded reason.
 * Refused (recorded as a command refusal) when torque is off or no move
 * exists. Returns 0 if started.
 */
int app_ctl_move_joints(app_ctl_t *a, const real_t *q, const char *what, const char *src);

/**
 * Takes a goal without blocking the cycle: every goal's one intake (scenario, ARM_GOAL, the
 * whole-body sequence), against the limits p.goal (the controller file's [goal], goal_config.h).
 * Refused at once (recorded with its reason, nothing moves): goal_check_request's checks (NaN/inf,
 * a non-unit quaternion, a speed outside [speed_min_m_s, speed_max_m_s], an angular speed over
 * angular_speed_max_rad_s, a fixed joint outside 1..n, a sine without a period), an unknown policy,
 * a state that takes no goals, homing, a target under the workspace floor or beyond
 * app_reach_radius_m(), a line start over start_tolerance_m off where the line will start, a line
 * over line_length_max_m (at most APP_REACH_MAX_STEPS · APP_REACH_STEP_M). A hold acts at once (the motion
 * stops in this cycle's set-point, queued goals and a running admission are cancelled). Otherwise
 * the goal is queued behind what runs or is admitted (admission_ik_iterations_last, the reach of
 * every point of the line and, under policy fixed, its joint path against the limits, see
 * goal_admission.h), which the next cycles run admission_work_per_cycle at a time; the verdict is
 * recorded when ready (accepted: a transition to ACTIVE; refused: a goal_refused fault with the
 * reason). Returns 0 if taken (admitting or queued), -1 if refused now.
 */
int app_ctl_post_goal(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len);

/** Where a posted goal is: admitted over the next cycles, started, or refused (app_ctl_goal_verdict). */
typedef enum { APP_VERDICT_PENDING = 0, APP_VERDICT_ACCEPTED = 1, APP_VERDICT_REFUSED = 2, APP_VERDICT_UNKNOWN = 3 } app_verdict_t;

/**
 * The verdict on goal goal_id after app_ctl_post_goal took it: PENDING while it is being admitted or
 * waits in the queue; ACCEPTED once its line started, REFUSED once refused (the reason, as recorded
 * in the goal_refused fault, in reason), both until the next goal's verdict; UNKNOWN for an id with
 * no verdict since (never posted, or a later goal's verdict replaced it). A caller inside the cycle
 * (the whole-body sequence) posts and asks this in the following cycles.
 */
app_verdict_t app_ctl_goal_verdict(const app_ctl_t *a, int32_t goal_id, char *reason, size_t len);

/**
 * app_ctl_post_goal, then the admission run to its end at once (unbounded work in this call: for
 * tests and for callers outside the control cycle). Returns 0 if accepted (started or queued),
 * -1 if refused, with the reason.
 */
int app_ctl_submit_goal(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len);

/**
 * A new report of the safety module (its verdict and cause text, e.g. "safety module: E-stop
 * (pendant)"), acted on at the start of the next app_ctl_cycle, once: ESTOP → state ESTOP (code
 * safety_estop) from any state but INIT and ESTOP; IDLED while torque is on (HOLD, ACTIVE) → FAULT
 * (code safety_idle); OK → nothing. Call it only when the report changed (wam_bus safety.seq).
 * The last report stays in a->safety_now (the whole-body recovery enables only once it is OK again).
 */
void app_ctl_set_safety(app_ctl_t *a, app_safety_t s, const char *text);

/** Records an inbound message or request the controller does not act on, with the reason (an info fault). */
void app_ctl_refuse(app_ctl_t *a, const char *text);

/**
 * The link–obstacle proximities (base frame) the next cycles' redundancy resolution sees (FCC/OA):
 * obstacles or the robot's own body, computed outside the controller. n is capped at
 * STRATEGY_MAX_PROXIMITIES; n = 0 clears them.
 */
void app_ctl_set_proximities(app_ctl_t *a, const proximity_t *p, int n);

/**
 * The time (s) the next cycle's measurement spans since the previous one's, measured by the loop (a
 * stalled host: several periods). The next app_ctl_cycle uses it, at least a quarter period, for the
 * velocity estimate, the set-point's advance and its clocks, instead of the nominal period; over
 * stall_fault_s it is a fault (overrun). Not called (lockstep): the nominal period.
 */
void app_ctl_set_cycle_time(app_ctl_t *a, double dt_s);

/** Sets the proximity source (NULL: none; app_ctl_set_proximities' fixed set is used as before). */
void app_ctl_set_proximity_source(app_ctl_t *a, app_proximity_fn fn, void *ctx);

/** One control cycle from the measured positions q_meas (rad). link_ok false → fault. */
void app_ctl_cycle(app_ctl_t *a, const real_t *q_meas, bool link_ok, app_cycle_out_t *out);

/** True when no goal runs or waits. */
bool app_ctl_idle_motion(const app_ctl_t *a);

/**
 * The last cycle's kinematics of the measured joints a->q (frames, tool pose, Jacobian at the tool),
 * or NULL when that pass failed or no cycle ran yet. Valid until the next app_ctl_cycle.
 */
const kin_state_t *app_ctl_measured_kinematics(const app_ctl_t *a);

/**
 * An upper bound of the distance (m) from the base origin any tool position of chain m can have:
 * Σ sqrt(a_i² + d_i²) over the DH rows plus the tool offset's length. Targets beyond it are refused
 * before any IK runs.
 */
double app_reach_radius_m(const chain_model_t *m);

/** The frame at point p (m) with the orientation of quaternion q (w, x, y, z; normalised here). */
frame_t app_frame_from_quat(const double p[3], const double q[4]);

/** Distance (m) of point p to the segment a-b. */
double app_segment_distance(const double p[3], const double a[3], const double b[3]);

/** Writes the metrics as JSON members ("key": value, one a line, no braces) into f. */
void app_metrics_write_json(const app_ctl_t *a, FILE *f);

#endif
