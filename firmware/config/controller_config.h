/*
 * controller_config.h - load config/controllers/<name>.ini into the
 * redundancy_params_t the core takes (redundancy_params.h).
 *
 * Every key is optional: a missing key keeps its default
 * (redundancy_params_default(), = config/controllers/default.ini). Unknown
 * sections or keys, keys given twice, values that do not parse or are out of
 * range are errors naming file, line, section and key. After loading, the
 * caller checks the parameters against the robot with
 * redundancy_params_check(model, params) (joint count vs task_dim, ...).
 *
 * The strategies' sections [<strategy name>] and their keys, units, defaults
 * and ranges are those each strategy file declares (strategy/strategy.h
 * strategy_param_t; the list below is the shipped table's).
 *
 * Sections and keys (units in the names; _frac = fraction of the joint's own
 * limit; det_* and w_* are determinants / manipulability of a Jacobian with
 * three linear rows (m): m³ (named without the unit because scenario files
 * already patch sjvem.det_threshold); weights without a unit are
 * dimensionless; escape gain in rad²/(s·m³); strategy names are those of strategy_table: fcc_oa sjvem mjac ieo
 * explicit hold escape):
 *   [controller]  period_s, scheme = open_loop|closed_loop, fixed_joint, task_dim = 3|6
 *   [closed_loop] gain_pos_1_s, gain_rot_1_s, error_clamp_m, error_clamp_rad
 *   [square_solve] det_min
 *   [selection]   candidates, lookahead_s, fixed_rate_frac, fixed_accel_frac, theta_pre_step_max_rad
 *   [hierarchy]   mode = rule|geometric, free_strategy, default_policy
 *   [fcc_oa]      torque_freeing_max_nm (one value, or one per joint), torque_band_nm,
 *                 proximity_margin_m, proximity_band_m, default_theta_rad, torque_hold_s
 *   [sjvem]       velocity_frac, velocity_band_frac, det_threshold, det_band, det_weight
 *   [mjac]        margin_rad, band_rad
 *   [ieo]         kinetic_weight
 *   [explicit]    amplitude_rad, frequency_hz
 *   [escape]      enable, w_threshold, w_band, gain, fd_step_rad
 *   [limits]      velocity_frac, accel_frac, position_margin_rad
 *   [regionN]     (N = 1..8, in priority order) shape = box|azimuth|shell, policy, band_m,
 *                 box: min_m, max_m; azimuth: az_min_rad, az_max_rad; shell: r_min_m, r_max_m
 *   [goal]        skipped here: the goal limits, loaded from the same file by goal_config.h
 *   [estimation] [trajectory] [admission] [faults] [enable]
 *                 skipped here: the control loop's parameters, loaded from the same file by
 *                 loop_config.h
 *   [observer]    skipped here: the momentum observer's, loaded from the same file by observer_config.h
 *
 * Bound of the closed-loop gains (gain_pos_1_s, gain_rot_1_s): 0..1000 1/s
 * (CONTROLLER_GAIN_MAX_1_S). Why: the closed loop corrects the task error
 * once per period, e[k+1] = (1 - K*T) e[k]; it overshoots for K*T > 1 and
 * diverges for K*T > 2. At the fastest rate the controller runs (2 kHz,
 * T = 0.5 ms) K = 1000 1/s gives K*T = 0.5; anything larger is a typing error
 * (the shipped files use 10..50 1/s). Lengths, angles and masses are bounded
 * by the INI reader (cfg_parse.h).
 */
#ifndef ARM_CONTROLLER_CONFIG_H
#define ARM_CONTROLLER_CONFIG_H

#include <stddef.h>

#include "redundancy_params.h"

/** Largest closed-loop gain the loader takes (1/s), see above. */
#define CONTROLLER_GAIN_MAX_1_S 1000.0

/** Loads path into *p (defaults first). Returns 0, or -1 with "file:line: [section] key: message" in err. */
int controller_config_load(const char *path, redundancy_params_t *p, char *err, size_t errlen);

/** The same from a string (name stands for the file in messages). */
int controller_config_parse_string(const char *text, const char *name, redundancy_params_t *p, char *err,
                                   size_t errlen);

#endif
