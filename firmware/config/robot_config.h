/*
 * robot_config.h - load config/robots/<robot>.ini into a chain_model_t.
 *
 * File format (every key carries its unit; every file names its sources):
 *   [robot]  name, n_joints, gravity_m_s2 = x, y, z, wrist_center_frame
 *   [base]   xyz_m = x, y, z ; rpy_rad = roll, pitch, yaw   (R = Rz·Ry·Rx)
 *   [tool]   a_m, alpha_rad, d_m, theta_rad   (a fixed DH link after frame n)
 *   [jointN] a_m, alpha_rad, d_m, theta_offset_rad (optional, 0), q_min_rad,
 *            q_max_rad, qd_max_rad_s, qdd_max_rad_s2, tau_max_nm, mass_kg,
 *            com_m = x, y, z, inertia_kgm2 = Ixx, Iyy, Izz, Ixy, Ixz, Iyz,
 *            rotor_inertia_kgm2, home_rad
 * Sections owned by other loaders in the same file (bus, puck*, transmission:
 * bus_config.h; servo: servo_config.h; sim*, pelvis*, torso*) are skipped here; any other section, an unknown key,
 * a missing key, or a value that does not parse is an error naming file,
 * line, section and key. The loaded model is then checked with
 * chain_validate().
 */
#ifndef ARM_ROBOT_CONFIG_H
#define ARM_ROBOT_CONFIG_H

#include <stddef.h>

#include "chain.h"

/** Loads path into *m. Returns 0, or -1 with a message in err. */
int robot_config_load(const char *path, chain_model_t *m, char *err, size_t errlen);

/** Same, from the text of a file (name is used in error messages). */
int robot_config_parse_string(const char *text, const char *name, chain_model_t *m, char *err, size_t errlen);

/** The pose of a frame from xyz (m) and roll-pitch-yaw (rad), R = Rz(yaw)·Ry(pitch)·Rx(roll). */
frame_t robot_config_frame_xyz_rpy(const double xyz[3], const double rpy[3]);

#endif
