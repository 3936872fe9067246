/*
 * body_config.h - load the humanoid's body model (config/robots/hubo_body.ini)
 * into a wb_body_t, and the Monte Carlo geometric constraint
 * (config/robots/hubo_constraint.ini) into a pelvis_constraint_t.
 *
 * hubo_body.ini:
 *   [torso]  waist_to_shoulder_m = x, y, z
 *   [legs]   upper_leg_m, lower_leg_m, hip_half_width_m, ankle_height_m,
 *            knee_min_rad, knee_max_rad, knee_nominal_rad
 *   [pelvis] x_min_m, x_max_m, y_min_m, y_max_m, z_min_m, z_max_m,
 *            yaw_min_rad, yaw_max_rad, weight_x, weight_y, weight_z,
 *            weight_yaw_m2_rad2
 * hubo_constraint.ini (written by tools/montecarlo/hubo_montecarlo):
 *   [constraint] r_min_m, r_max_m
 *   [montecarlo] samples, seed, epsilon_m3, percentile_pct, bin_width_m,
 *            min_bin_count, r_stretch_min_m, r_stretch_max_m, measure_peak_m3,
 *            shell_samples, direction_cells_covered, direction_cells_total
 * Every key is required; an unknown section or key, a value that does not
 * parse, or a model whole_body_validate() refuses is an error naming file,
 * line, section and key.
 */
#ifndef ARM_BODY_CONFIG_H
#define ARM_BODY_CONFIG_H

#include <stddef.h>

#include "pelvis_opt.h"
#include "whole_body.h"

/** Provenance of a constraint file (the [montecarlo] section). */
typedef struct {
    long samples;
    long seed;
    double epsilon_m3;
    double percentile_pct;
    double bin_width_m;
    double r_stretch_min_m;
    double r_stretch_max_m;
    long direction_cells_covered;
    long direction_cells_total;
} body_constraint_info_t;

/** Loads path into *b and validates it. Returns 0, or -1 with a message in err. */
int body_config_load(const char *path, wb_body_t *b, char *err, size_t errlen);

/**
 * Loads the constraint (and, if info is not NULL, its provenance). Checks
 * 0 < r_min < r_max <= r_stretch_max. Returns 0, or -1 with a message in err.
 */
int body_constraint_load(const char *path, pelvis_constraint_t *c, body_constraint_info_t *info, char *err,
                         size_t errlen);

#endif
