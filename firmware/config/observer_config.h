/*
 * observer_config.h - the momentum observer's parameters (momentum_observer.h: the residual τ̂_ext that
 * FCC/OA's torque rule reads), from the [observer] section of the controller file
 * (config/controllers/default.ini). A file without [observer] (or no file) keeps
 * observer_params_default(), which equals default.ini's values.
 *
 * [observer] keys (every one optional, range-checked here; units in the names):
 *   gain_1_s               K, the residual's first-order bandwidth (1/s, (0, OBS_GAIN_BOUND_1_S]; the
 *                          controller also needs K·period ≤ 1, checked at its start with the period)
 *   velocity_omega_rad_s   the corner of the observer's own rate low-pass, through which the applied
 *                          torques go too (rad/s, (0, OBS_OMEGA_BOUND_RAD_S]; the controller also needs
 *                          ω·period ≤ 2, checked at its start)
 *   difference_lag_periods λ, where in the period the backward difference of the positions reads the
 *                          rate, as a lag from the period's end (periods, [0, 1]): ½ for a plant with
 *                          the torque held over the period and a continuous rate, ¼ for the
 *                          simulator's world (momentum_observer.h, mobs_input_t)
 *
 * Host-side (armcfg), plain doubles.
 */
#ifndef ARM_OBSERVER_CONFIG_H
#define ARM_OBSERVER_CONFIG_H

#include <stddef.h>

/** Loader bounds (what a typing error is; the stability bounds need the period: app_ctl_init). */
#define OBS_GAIN_BOUND_1_S 5000.0
#define OBS_OMEGA_BOUND_RAD_S 10000.0

typedef struct {
    double gain_1_s;             /* K (1/s) */
    double velocity_omega_rad_s; /* the observer's rate low-pass corner ω (rad/s) */
    double difference_lag_periods; /* λ (periods) */
} observer_params_t;

/** The defaults (= config/controllers/default.ini [observer]). */
void observer_params_default(observer_params_t *o);

/**
 * Loads the [observer] section of controller file path into *o (defaults first; every other section
 * is another loader's and skipped here). Returns 0, or -1 with "file:line: [observer] key: message".
 */
int observer_config_load(const char *path, observer_params_t *o, char *err, size_t errlen);

/** The same from a string (name stands for the file in messages). */
int observer_config_parse_string(const char *text, const char *name, observer_params_t *o, char *err, size_t errlen);

#endif
