/*
 * scenario_config.h - load config/scenarios/<name>.ini: one HIL experiment
 * (which robot and controller, how it is mounted, where the arm starts, the
 * goals it is sent, how fast the loop runs and what is published).
 *
 * File format (units in the key names; every file names the paper section
 * it reproduces):
 *   [scenario]  name, paper (text), robot (path), controller (path, optional),
 *               scene (path, optional), mode = lockstep | realtime,
 *               rate_hz (control rate, 1..2000), settle_s (hold before the
 *               first goal), tail_s (hold after the last), timeout_s (hard end)
 *   [mount]     base_xyz_m, base_rpy_rad: the robot's base frame (frame 0 of
 *               the model) in the frame the goals are written in, e.g. the
 *               mounting plate with the WAM shoulder 0.346 m above it
 *               (replaces the robot file's [base])
 *   [start]     q_rad (the start configuration), or q_seed_rad + fixed_joint_rad:
 *               the start configuration is then solved from goal1's start_m
 *               with the goal's fixed joint held at fixed_joint_rad
 *   [goalN]     N = 1..SCN_MAX_GOALS, run in order, each when the previous is done:
 *               kind = line, start_m (optional; default: the tool point
 *               reached by the previous goal), target_m, speed_m_s,
 *               loop = open | closed, policy = hierarchy | regions | a
 *               strategy's policy (fixed, sine, fcc_oa, sjvem, mjac, ieo:
 *               strategy_policy_find), fixed_joint (1-based,
 *               0 = the controller's), sine_amplitude_rad, sine_period_s
 *   [telemetry] status_rate_hz, joint_state_decimation, ground_truth_decimation
 *   [sim]       auto_activate (press "activate" on the simulated pendant at
 *               start), operator_reactivate (after the safety module idled the
 *               arm, the simulated operator clears its faults and presses
 *               "activate" again, 1 s later), pendant_delay_s
 *   [servo]     kp_nm_rad, ki_nm_rad_s, kd_nm_s_rad (one value per joint): the joint
 *               PID in place of the controller's defaults (libbarrett wam7w).
 *               Bounds: 0 <= kp <= 1e5 N*m/rad, ki <= 1e5 N*m/(rad*s), kd <= 1e4
 *               N*m*s/rad (SCN_SERVO_*_MAX). Why: the largest published WAM gain is
 *               kp = 2500 N*m/rad, kd = 20 N*m*s/rad (libbarrett wam7w, joint 2); at kp = 1e5 a
 *               1 mrad error already asks 100 N*m, beyond every joint's torque limit
 *               here, so a larger gain can only be a typing error
 *   [controller_set] "section.key = value" lines applied to the controller
 *               file before it is parsed (e.g. closed_loop.gain_pos_1_s = 10):
 *               what this experiment changes in the controller, in one place
 *   [body]      (humanoid, issue 9) body (path: config/robots/hubo_body.ini), constraint
 *               (path: the Monte Carlo shell), controller (path: the whole-body
 *               controller file, config/controllers/hubo_whole_body.ini), pelvis =
 *               optimise | fixed (fixed = the baseline: the arm reaches alone)
 *   [reachN]    N = 1..SCN_MAX_REACHES, run in order (needs [body]): target_m (tool
 *               point, world frame = the ground between the feet, m), target_quat_wxyz
 *               (tool orientation, world), box (index of the grasped debris box,
 *               information only); between reaches the arm returns to [start] and the
 *               pelvis to its nominal stance
 *   [variant.X] overrides "section.key = value" applied by tools/hil
 *               (--variant X); skipped here.
 * Unknown sections or keys, missing required keys, values that do not
 * parse, a key or section given twice (the INI reader, cfg_parse.h) and
 * values outside their physical range are errors "file:line: [section] key: message".
 */
#ifndef ARM_SCENARIO_CONFIG_H
#define ARM_SCENARIO_CONFIG_H

#include <stdbool.h>
#include <stddef.h>

#include "chain.h"

#define SCN_MAX_GOALS 8
#define SCN_PATH_LEN 256
#define SCN_TEXT_LEN 160
#define SCN_MAX_CONTROLLER_SET 16
#define SCN_MAX_REACHES 32

/* Servo gain bounds (see [servo] above). */
#define SCN_SERVO_KP_MAX 1e5 /* N*m/rad */
#define SCN_SERVO_KI_MAX 1e5 /* N*m/(rad*s) */
#define SCN_SERVO_KD_MAX 1e4 /* N*m*s/rad */

typedef enum {
    SCN_MODE_LOCKSTEP = 0, /* the CAN traffic is the clock */
    SCN_MODE_REALTIME = 1, /* both sides pace on the wall clock */
} scn_mode_t;

/* A goal's policy is an id of the one policy enumeration (strategy/strategy.h: strategy_policy_find and
 * strategy_policy_name; "hierarchy", "regions" and each strategy's declared policy), equal to
 * armlcm.cartesian_goal_t POLICY_*. Values equal armlcm.cartesian_goal_t LOOP_*. */
typedef int scn_policy_t;

typedef enum {
    SCN_LOOP_OPEN = 0,
    SCN_LOOP_CLOSED = 1,
} scn_loop_t;

typedef struct {
    bool has_start;
    double start_m[3];  /* line start, goal frame (m) */
    double target_m[3]; /* line end, goal frame (m) */
    double speed_m_s;   /* tool speed along the line (m/s) */
    scn_loop_t loop;
    scn_policy_t policy;
    int fixed_joint;            /* 1-based; 0 = the controller's configured joint */
    double sine_amplitude_rad;  /* POLICY_SINE */
    double sine_period_s;       /* POLICY_SINE */
} scn_goal_t;

/** One whole-body reach (the humanoid's debris experiment): a tool pose in the world frame. */
typedef struct {
    double target_m[3];        /* tool point, world (m) */
    double target_quat_wxyz[4]; /* tool orientation, world (unit quaternion) */
    int box;                   /* the debris box it grasps (information; -1 = none) */
} scn_reach_t;

typedef struct {
    char name[64];
    char paper[SCN_TEXT_LEN];
    char robot_path[SCN_PATH_LEN];
    char controller_path[SCN_PATH_LEN]; /* "" = the controller's default */
    char scene_path[SCN_PATH_LEN];      /* "" = no scene */
    bool obstacles_known;               /* the controller is given the scene's static objects (FCC/OA); else only the world has them */
    scn_mode_t mode;
    double rate_hz;
    double settle_s;
    double tail_s;
    double timeout_s;

    bool has_mount;
    double base_xyz_m[3];
    double base_rpy_rad[3];

    bool has_q_start;
    double q_start_rad[CHAIN_MAX_JOINTS];
    bool has_q_seed;
    double q_seed_rad[CHAIN_MAX_JOINTS];
    double fixed_joint_rad;
    int n_q; /* entries given in q_rad / q_seed_rad */

    int n_goals;
    scn_goal_t goal[SCN_MAX_GOALS];

    double status_rate_hz;
    int joint_state_decimation;
    int ground_truth_decimation;

    bool auto_activate;
    bool operator_reactivate;
    double pendant_delay_s;

    int n_servo_kp, n_servo_ki, n_servo_kd; /* values given (0 = default) */
    double servo_kp[CHAIN_MAX_JOINTS], servo_ki[CHAIN_MAX_JOINTS], servo_kd[CHAIN_MAX_JOINTS];

    bool has_body;
    char body_path[SCN_PATH_LEN];
    char constraint_path[SCN_PATH_LEN];
    char body_controller_path[SCN_PATH_LEN];
    bool pelvis_optimise;      /* [body] pelvis = optimise (true) | fixed */
    int n_reaches;
    scn_reach_t reach[SCN_MAX_REACHES];

    int n_controller_set;
    char ctl_section[SCN_MAX_CONTROLLER_SET][32];
    char ctl_key[SCN_MAX_CONTROLLER_SET][48];
    char ctl_value[SCN_MAX_CONTROLLER_SET][64];
} scenario_t;

/** Loads path into *s. Returns 0, or -1 with "file:line: [section] key: message" in err. */
int scenario_config_load(const char *path, scenario_t *s, char *err, size_t errlen);

/** The same from a string (name used in messages). */
int scenario_config_parse_string(const char *text, const char *name, scenario_t *s, char *err, size_t errlen);

/**
 * Loads the scenario's robot and applies its [mount] (the model's base
 * frame). Also checks the start configuration's length against the model.
 * Returns 0 or -1 with a message.
 */
int scenario_load_robot(const scenario_t *s, chain_model_t *m, char *err, size_t errlen);

/**
 * The start configuration q (rad, n values): [start] q_rad, or the position
 * solution for goal1's start_m with the goal's fixed joint at
 * fixed_joint_rad (damped least squares from q_seed_rad, within the joint
 * limits). default_fixed_joint is the controller's joint for fixed_joint = 0.
 * Returns 0, or -1 with a message when no solution within 0.1 mm exists.
 */
int scenario_start_configuration(const scenario_t *s, const chain_model_t *m, int default_fixed_joint, double *q,
                                 char *err, size_t errlen);

/** "lockstep" / "realtime". */
const char *scenario_mode_name(scn_mode_t m);
/** "hierarchy", "fixed", ... (strategy_policy_name; "?" for an id no policy has). */
const char *scenario_policy_name(scn_policy_t p);

#endif
