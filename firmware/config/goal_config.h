/*
 * goal_config.h - the one set of limits every Cartesian goal is checked against, whatever sent it (a
 * scenario's [goalN], an ARM_GOAL message, the whole-body sequence), and the checks that need no
 * controller state. Loaded from the [goal] section of the controller file
 * (config/controllers/default.ini); a file without [goal] (or no file) keeps goal_limits_default(),
 * which equals default.ini's values.
 *
 * [goal] keys (every one optional, range-checked here; units in the names):
 *   speed_min_m_s               a line's speed must be at least this (m/s, (0, 1])
 *   speed_max_m_s               ... and at most this (m/s, [speed_min_m_s, GOAL_SPEED_BOUND_M_S])
 *   angular_speed_default_rad_s a 6-D goal's orientation rate when it names none (rad/s, (0, max])
 *   angular_speed_max_rad_s     the largest orientation rate a goal may name (rad/s, (0, GOAL_ANGULAR_SPEED_BOUND_RAD_S])
 *   duration_max_s              a line's planned duration at most this (s, (0, 86400])
 *   start_tolerance_m           a line's stated start within this of where it will start (m, (0, 1])
 *   line_length_max_m           a line at most this long (m, (0, GOAL_LINE_LENGTH_BOUND_M]): bounds the
 *                               admission's reach check (one point every 2 cm, app_ctl.h)
 *   quat_norm_tolerance         | |q| - 1 | of a target quaternion at most this (1, (0, 0.1])
 *
 * The checks of goal_check_request are the state-free part of the controller's intake
 * (app_ctl_post_goal); the controller's state (enabled, homing, where the line starts, reach) is
 * checked there. Host-side (armcfg), plain doubles.
 */
#ifndef ARM_GOAL_CONFIG_H
#define ARM_GOAL_CONFIG_H

#include <stdbool.h>
#include <stddef.h>

/** Loader bounds of the limits (what a typing error is, not a robot's figure). */
#define GOAL_SPEED_BOUND_M_S 10.0
#define GOAL_ANGULAR_SPEED_BOUND_RAD_S 100.0
/** The longest line the controller's admission can check (APP_REACH_MAX_STEPS x APP_REACH_STEP_M, m). */
#define GOAL_LINE_LENGTH_BOUND_M 10.0

typedef struct {
    double speed_min_m_s;
    double speed_max_m_s;
    double angular_speed_default_rad_s;
    double angular_speed_max_rad_s;
    double duration_max_s;
    double start_tolerance_m;
    double line_length_max_m;
    double quat_norm_tolerance;
} goal_limits_t;

/** The defaults (= config/controllers/default.ini [goal]). */
void goal_limits_default(goal_limits_t *l);

/**
 * Loads the [goal] section of controller file path into *l (defaults first; every other section is
 * the controller loader's and skipped here). Returns 0, or -1 with "file:line: [goal] key: message".
 */
int goal_config_load(const char *path, goal_limits_t *l, char *err, size_t errlen);

/** The same from a string (name stands for the file in messages). */
int goal_config_parse_string(const char *text, const char *name, goal_limits_t *l, char *err, size_t errlen);

/** A goal's numbers as the state-free checks see them (the controller's units and indices). */
typedef struct {
    bool hold;                      /* a hold: no speed, no line */
    bool has_start;
    const double *start_m;          /* 3 values when has_start */
    const double *target_m;         /* 3 values */
    const double *target_quat_wxyz; /* 4 values, or NULL: no target orientation */
    double speed_m_s;
    double angular_speed_rad_s;     /* 0 = angular_speed_default_rad_s */
    int fixed_joint;                /* 1-based, 0 = the configured one */
    int n_joints;
    bool sine;                      /* policy sine: needs a period */
    double sine_amplitude_rad;
    double sine_period_s;
} goal_request_t;

/**
 * The state-free checks, in this order: every number finite; the target quaternion a unit one within
 * quat_norm_tolerance; (not a hold) speed in [speed_min_m_s, speed_max_m_s]; angular speed 0 or in
 * (0, angular_speed_max_rad_s]; fixed joint in 0..n_joints; policy sine with a period > 0.
 * Returns 0, or -1 with the reason in why (the text the controller publishes with the refusal).
 */
int goal_check_request(const goal_limits_t *l, const goal_request_t *g, char *why, size_t len);

/** The orientation rate a line runs at: the goal's, or angular_speed_default_rad_s when it names 0 (rad/s). */
double goal_angular_speed_rad_s(const goal_limits_t *l, double requested_rad_s);

#endif
