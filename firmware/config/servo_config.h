/*
 * servo_config.h - a robot's joint servo (servo.h: PID plus gravity), loaded from the [servo] section of
 * config/robots/<robot>.ini (robot_config.c skips it; this loader skips every other section but reads
 * [robot] n_joints, which must come first). The gains are the robot's: a scenario's [servo]
 * (scenario_config.h) replaces kp, ki, kd for one experiment.
 *
 * [servo] keys, every one required (a robot file without them is refused):
 *   kp_nm_rad            n_joints gains, N*m/rad, each in [0, SCN_SERVO_KP_MAX]
 *   ki_nm_rad_s          n_joints gains, N*m/(rad*s), each in [0, SCN_SERVO_KI_MAX]
 *   kd_nm_s_rad          n_joints gains, N*m*s/rad, each in [0, SCN_SERVO_KD_MAX]
 *   integral_limit_frac  |ki_i * integral| at most this fraction of the joint's tau_max_nm (anti-windup,
 *                        servo.h), one value for every joint, (0, 1]
 * The gain bounds are the scenario loader's (scenario_config.h, where the reason is given). Exactly
 * n_joints values per list; a value that does not parse, is out of range, a list of another length,
 * an unknown key or a section "servo..." other than [servo] are errors "file:line: [servo] key: message",
 * a missing key "file: [servo] key: missing". Host-side (armcfg), plain doubles.
 */
#ifndef ARM_SERVO_CONFIG_H
#define ARM_SERVO_CONFIG_H

#include <stddef.h>

#include "chain.h"

typedef struct {
    int n;                                    /* joints ([robot] n_joints) */
    double kp_nm_rad[CHAIN_MAX_JOINTS];
    double ki_nm_rad_s[CHAIN_MAX_JOINTS];
    double kd_nm_s_rad[CHAIN_MAX_JOINTS];
    double integral_limit_frac;               /* of each joint's tau_max_nm */
} servo_config_t;

/** Loads the [servo] section of robot file path into *c. Returns 0, or -1 with the message in err. */
int servo_config_load(const char *path, servo_config_t *c, char *err, size_t errlen);

/** The same from a string (name stands for the file in messages). */
int servo_config_parse_string(const char *text, const char *name, servo_config_t *c, char *err, size_t errlen);

#endif
