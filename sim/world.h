/*
 * world.h - the ODE world that stands in for the robot: rigid links built
 * from the controller's own chain_model_t, hinge joints from its DH rows,
 * joint stops at its limits, the reflected rotor inertias, viscous damping
 * and Coulomb friction, collision capsules on the links, obstacles and
 * debris from a scene, and the sensing a real arm offers (joint positions,
 * velocities, joint torques from dJointFeedback) plus ground truth the real
 * arm does not (link poses, contacts, external joint torques).
 *
 * Frames and units: the world frame is the chain model's world (for the WAM
 * the shoulder point, z up; for the humanoid the ground under the waist
 * joint at pelvis home x = y = 0). SI units throughout: m, rad, s, kg, N,
 * N·m. Joint index j = 0..n_arm-1 are the arm joints 1..n in DH order; with
 * the pelvis enabled, j = n_arm + SIM_PELVIS_X/Y/Z/YAW follow (m, m, m, rad;
 * forces in N for the three sliders). See docs/sim.md for the model.
 *
 * Everything is deterministic: the same calls in the same order give
 * bit-identical states (lockstep mode). One world per thread.
 */
#ifndef SIM_WORLD_H
#define SIM_WORLD_H

#include <stddef.h>
#include <stdio.h>

#include "chain.h"
#include "scene.h"
#include "sim_config.h"

#define SIM_MAX_BODIES (SIM_MAX_JOINTS)
#define SIM_MAX_CONTACTS 256
/* ODE's contact surface layer (m): a rigid contact (the sim config's ERP/CFM) lets this much overlap go
 * uncorrected, against jitter; a compliant object's contacts (contact_stiffness_n_m) are corrected from the
 * first overlap, their spring's (world.c) */
#define SIM_CONTACT_SURFACE_LAYER_M 0.0005

typedef struct sim_world sim_world_t;

/** What a contact touches. */
typedef enum { SIM_TOUCH_GROUND = 0, SIM_TOUCH_LINK, SIM_TOUCH_OBJECT } sim_touch_t;

typedef struct {
    double pos_m[3];    /* contact point, world */
    double normal[3];   /* unit, from b towards a (ODE's convention: pushes a out of b) */
    double depth_m;     /* penetration */
    double force_n[3];  /* contact force on a, world (from the contact joint's dJointFeedback) */
    sim_touch_t a_kind; /* a_kind/a_index: link (joint index j whose child body it is), object (scene index) */
    int a_index;
    sim_touch_t b_kind;
    int b_index;
} sim_contact_t;

/** Ground truth of one instant (what the glue publishes on LCM). */
typedef struct {
    double t_s;
    int n_joints;
    double q[SIM_MAX_JOINTS];
    double qd[SIM_MAX_JOINTS];
    double tau_applied[SIM_MAX_JOINTS];  /* the command after saturation (N·m or N) */
    double tau_measured[SIM_MAX_JOINTS]; /* joint torque sensing (see sim_world_tau_measured) */
    double tau_ext[SIM_MAX_JOINTS];      /* external joint torques from the contacts */
    int n_links;                         /* = n_joints: body j is the one joint j moves */
    double link_p_m[SIM_MAX_BODIES][3];  /* origin of the body's frame (DH frame j+1 for arm links) */
    double link_R[SIM_MAX_BODIES][9];    /* its rotation, row-major */
    double tool_p_m[3];
    double tool_R[9];
    int n_contacts;
    sim_contact_t contact[SIM_MAX_CONTACTS];
    int n_objects;
    double object_p_m[SIM_MAX_OBJECTS][3];
    double object_R[SIM_MAX_OBJECTS][9];
} sim_snapshot_t;

/**
 * Builds the robot at its home configuration (pelvis at its home) at rest.
 * m must pass chain_validate; cfg from sim_config_load or sim_config_defaults
 * with cfg->n_joints == m->n_joints. Returns NULL with a message in err.
 */
sim_world_t *sim_world_create(const chain_model_t *m, const sim_config_t *cfg, char *err, size_t errlen);

/** Frees the world (NULL is fine). */
void sim_world_destroy(sim_world_t *w);

/** Number of joints (arm + pelvis). */
int sim_world_n_joints(const sim_world_t *w);

/** Adds a floor plane at height z (world). Returns 0 or -1 (already added). */
int sim_world_add_ground(sim_world_t *w, double z_m);

/** Adds an obstacle or a free body. Returns its object index, or -1 (full or bad size). */
int sim_world_add_object(sim_world_t *w, const sim_object_t *o);

/** Number of objects added so far. */
int sim_world_n_objects(const sim_world_t *w);

/**
 * Adds the scene's ground and objects, and its debris (debris.h: generated,
 * then settled with the robot braked; fails if it does not come to rest).
 * Returns 0, or -1 with a message in err.
 */
int sim_world_load_scene(sim_world_t *w, const sim_scene_t *s, char *err, size_t errlen);

/**
 * Puts the robot at q (rad / m, all joints) at rest, placing every link by
 * forward kinematics. Objects stay where they are. Returns 0 or -1 if q is
 * outside the joint limits (+1e-9).
 */
int sim_world_set_q(sim_world_t *w, const double *q);

/**
 * Commands joint torques (N·m; N for sliders), held until the next call. Arm
 * torques are applied as given (the emulated Pucks saturate them, as the
 * real ones do); pelvis efforts saturate at the sim config's force_max_n /
 * yaw_torque_max_nm. A non-finite entry counts as 0.
 */
void sim_world_set_torque(sim_world_t *w, const double *tau);

/**
 * A brake on joint j: holds its velocity at zero with at most fmax (N·m or
 * N); 0 releases it (back to the configured Coulomb friction).
 */
void sim_world_set_brake(sim_world_t *w, int j, double fmax);

/**
 * Advances by period_s (a whole number of internal steps dt_s): the lockstep
 * unit. Returns 0, or -1 if period_s is not a multiple of dt_s or the state
 * became non-finite.
 */
int sim_world_step(sim_world_t *w, double period_s);

/** Simulated time since creation (s). */
double sim_world_time(const sim_world_t *w);

/** Joint positions (rad, m) and velocities (rad/s, m/s) into q/qd (either may be NULL). */
void sim_world_get_state(const sim_world_t *w, double *q, double *qd);

/**
 * Joint torque sensing after the last step: the torque about joint j's axis
 * that the joint (actuator, friction, brake, stop) exerts on the link it
 * moves, from dJointFeedback re-projected about the joint anchor, plus the
 * part applied as a body torque (the actuator net of its rotor's inertia).
 * At rest this is the applied torque; in motion it is less the rotor's
 * share I_r·q̈ (as a link-side torque sensor sees).
 */
void sim_world_tau_measured(const sim_world_t *w, double *tau);

/**
 * External joint torques after the last step: every contact force on a
 * robot link mapped through the contact Jacobian, τ_j = a_j·((p − o_j) × F)
 * (hinges) or a_j·F (sliders), summed. The torque the environment applies.
 */
void sim_world_tau_ext(const sim_world_t *w, double *tau);

/**
 * The contacts of the last internal step, without copying them (a snapshot copies every pose too):
 * *out points into the world, valid until the next step. Returns their count.
 */
int sim_world_contacts(const sim_world_t *w, const sim_contact_t **out);

/** Fills the ground-truth snapshot of the current instant. */
void sim_world_snapshot(const sim_world_t *w, sim_snapshot_t *s);

/**
 * The joint-space mass matrix at the current state, without (rotor = 0) or
 * with (rotor = 1) the reflected rotor inertias on the diagonal; n×n
 * row-major into M (n = sim_world_n_joints). The simulator's own model.
 */
void sim_world_mass_matrix(const sim_world_t *w, int rotor, double *M);

/** The gravity torques G(q) (what holding the current pose at rest takes), into g. */
void sim_world_gravity(const sim_world_t *w, double *g);

/** Largest linear speed of any free object (m/s); 0 if none. */
double sim_world_max_object_speed(const sim_world_t *w);

/** How many ODE messages (not errors: degenerate-LCP notices, see world.c) the process has had. */
long sim_ode_message_count(void);

/** Writes the snapshot exactly (C99 hex floats) as text, one field a line. Returns 0 or -1. */
int sim_world_dump(const sim_world_t *w, FILE *f);

#endif
