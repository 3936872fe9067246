/*
 * sim_config.h - simulator-only parameters of a robot (config/sim/<robot>.ini):
 * the integrator step, world and contact softness, per-joint viscous damping
 * and Coulomb friction, collision radii of the links, and the optional pelvis
 * (the humanoid's mount: forward, lateral and height sliders plus waist yaw).
 *
 * The controller never reads these: they describe the "hardware" the
 * simulator stands in for. Units are in the key names; every key is optional
 * (defaults below), but an unknown section or key, a joint section beyond the
 * robot's joint count, or a value that does not parse is an error naming
 * file, line, section and key.
 *
 *   [sim]    dt_s, world_erp, world_cfm, contact_mu, contact_erp, contact_cfm,
 *            contact_max_per_pair, tool_radius_m
 *   [simN]   damping_nms_rad, coulomb_nm, link_radius_m          (N = 1..n_joints)
 *   [pelvis] enabled, x_min_m, x_max_m, y_min_m, y_max_m, z_min_m, z_max_m,
 *            yaw_min_rad, yaw_max_rad, home_m = x, y, z, home_yaw_rad,
 *            carriage_mass_kg, pelvis_mass_kg, pelvis_box_m = sx, sy, sz,
 *            torso_mass_kg, torso_com_m = x, y, z, torso_inertia_kgm2 = Ixx, Iyy, Izz,
 *            torso_box_m = sx, sy, sz, torso_box_center_m = x, y, z,
 *            slider_damping_ns_m, yaw_damping_nms_rad, force_max_n, yaw_torque_max_nm,
 *            yaw_rotor_inertia_kgm2, slider_rotor_mass_kg,
 *            arm_mount_m = x, y, z (the robot model's world origin, e.g. the shoulder, in the waist frame)
 */
#ifndef SIM_CONFIG_H
#define SIM_CONFIG_H

#include <stddef.h>

#include "chain.h"

/** Pelvis degrees of freedom, in the order the API exposes them after the arm joints. */
enum { SIM_PELVIS_X = 0, SIM_PELVIS_Y, SIM_PELVIS_Z, SIM_PELVIS_YAW, SIM_PELVIS_DOF };

/** The most joints a simulated robot has: the arm plus the pelvis. */
#define SIM_MAX_JOINTS (CHAIN_MAX_JOINTS + SIM_PELVIS_DOF)

typedef struct {
    int enabled;
    double q_min[SIM_PELVIS_DOF]; /* m, m, m, rad */
    double q_max[SIM_PELVIS_DOF];
    double home[SIM_PELVIS_DOF];  /* m, m, m, rad; z is the waist height above the ground */
    double carriage_mass_kg;      /* each of the two virtual carriages between the sliders */
    double pelvis_mass_kg;
    double pelvis_box_m[3];
    double torso_mass_kg;
    double torso_com_m[3];        /* in the waist frame */
    double torso_inertia_kgm2[3]; /* principal, about the COM, waist-frame axes */
    double torso_box_m[3];
    double torso_box_center_m[3]; /* in the waist frame */
    double damping[SIM_PELVIS_DOF]; /* N·s/m (sliders), N·m·s/rad (yaw) */
    double effort_max[SIM_PELVIS_DOF]; /* N, N, N, N·m: the actuator saturates here */
    double rotor[SIM_PELVIS_DOF];   /* reflected actuator inertia: kg (sliders), kg·m² (yaw) */
    double arm_mount_m[3];          /* the chain model's world origin in the waist (torso) frame */
} sim_pelvis_config_t;

typedef struct {
    double dt_s;          /* internal step of dWorldStep, <= 1 ms */
    double world_erp;     /* joint error reduction */
    double world_cfm;     /* joint constraint force mixing */
    double contact_mu;    /* Coulomb friction coefficient of every contact */
    double contact_erp;
    double contact_cfm;
    int contact_max_per_pair;
    double tool_radius_m; /* collision sphere at the tool point (0 = none) */
    int n_joints;         /* the arm's joint count this config was loaded for */
    double damping_nms_rad[CHAIN_MAX_JOINTS];
    double coulomb_nm[CHAIN_MAX_JOINTS];
    double link_radius_m[CHAIN_MAX_JOINTS]; /* capsule radius of link i (0 = no collision shape) */
    sim_pelvis_config_t pelvis;
} sim_config_t;

/** Fills *c with the defaults for an arm of n_joints (1 ms step, no damping or friction, no pelvis). */
void sim_config_defaults(sim_config_t *c, int n_joints);

/** Loads path over the defaults for n_joints. Returns 0, or -1 with "file:line: [section] key: message" in err. */
int sim_config_load(const char *path, int n_joints, sim_config_t *c, char *err, size_t errlen);

#endif
