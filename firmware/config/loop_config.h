/*
 * loop_config.h - the arm controller's loop parameters (app_ctl.h: velocity estimate, line and home
 * profiles, goal admission, fault thresholds, enable), loaded from the controller file
 * (config/controllers/default.ini) into app_params_t.loop. Every key is optional: a missing key keeps
 * loop_params_default(), which equals default.ini's values (tests/config/test_loop_config.c checks
 * that they agree), so a controller file that tunes only the redundancy resolution (lau_wai.ini), or
 * no controller file, runs with default.ini's loop.
 *
 * Sections and keys (units in the names; _frac = fraction of each joint's own limit), with the range
 * the loader takes (what a typing error is, not a robot's figure):
 *   [estimation]  velocity_filter_omega_rad_s  the joint-velocity low-pass (filter.h) (rad/s, [1, 1e4])
 *   [trajectory]  line_accel_m_s2              |p''| of the line profiles (m/s^2, (0, 100])
 *                 line_angular_accel_rad_s2    the orientation's angular acceleration (rad/s^2, (0, 1000])
 *                 home_vel_frac                the move home at this fraction of each joint's velocity
 *                                              and acceleration limits (1, (0, 1])
 *   [admission]   workspace_z_min_m            targets below this z (base frame) are refused
 *                                              (m, [-CFG_MAX_LENGTH_M, CFG_MAX_LENGTH_M])
 *                 admission_work_per_cycle     IK iterations a cycle spends admitting a goal
 *                                              (goal_admission.h) (integer, [1, 100000])
 *   [faults]      tracking_fault_m             |p_d - p| beyond this while a line runs is a fault, 0 = off
 *                                              (m, [0, 1])
 *                 velocity_fault_frac          |qd_i| over this x qd_max_i ... (1, (0, 10])
 *                 velocity_fault_cycles        ... for this many consecutive cycles is a fault
 *                                              (integer, [1, 10000])
 *                 limit_fault_margin_rad       q outside [q_min - this, q_max + this] is a fault (rad, [0, 1])
 *                 stall_fault_s                a cycle spanning more than this (measured) is a fault
 *                                              (s, (0, 1])
 *   [enable]      torque_ramp_s                each joint's torque limit ramps from 0 to tau_max over this
 *                                              (s, (0, 5])
 *                 torque_confirm_timeout_s     every puck must confirm MODE = torque within this (s, (0, 5])
 * Other sections are the controller loader's (controller_config.h) and the goal loader's (goal_config.h)
 * and are skipped here; an unknown key in one of these sections, a value that does not parse or is out
 * of range is an error "file:line: [section] key: message". Host-side (armcfg), plain doubles.
 */
#ifndef ARM_LOOP_CONFIG_H
#define ARM_LOOP_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
    double velocity_filter_omega_rad_s; /* [estimation] */
    double line_accel_m_s2;             /* [trajectory] */
    double line_angular_accel_rad_s2;
    double home_vel_frac;
    double workspace_z_min_m;           /* [admission] */
    uint32_t admission_work_per_cycle;
    double tracking_fault_m;            /* [faults] */
    double velocity_fault_frac;
    int velocity_fault_cycles;
    double limit_fault_margin_rad;
    double stall_fault_s;
    double torque_ramp_s;               /* [enable] */
    double torque_confirm_timeout_s;
} loop_params_t;

/** The defaults (= config/controllers/default.ini [estimation] [trajectory] [admission] [faults] [enable]). */
void loop_params_default(loop_params_t *l);

/** True when section is one of this loader's (the controller loader skips them). */
bool loop_config_owns_section(const char *section);

/**
 * Loads this loader's sections of controller file path into *l (defaults first). Returns 0, or -1 with
 * "file:line: [section] key: message" in err.
 */
int loop_config_load(const char *path, loop_params_t *l, char *err, size_t errlen);

/** The same from a string (name stands for the file in messages). */
int loop_config_parse_string(const char *text, const char *name, loop_params_t *l, char *err, size_t errlen);

#endif
