/*
 * whole_body.h - the humanoid's simple kinematic model: the arm's base (the
 * right shoulder) as a function of four pelvis variables (Jeong & Lee 2022:
 * inescapable singularities are left by moving the pelvis, which moves the
 * shoulder, the base frame of the arm).
 *
 * World frame: origin on the ground midway between the two feet, x forward,
 * y to the robot's left, z up (m). The feet stay flat where they are.
 *
 * Pelvis variables u (wb_pelvis_t), all relative to the nominal stance:
 *   u[WB_X]   forward shift of the pelvis centre (m)
 *   u[WB_Y]   lateral shift (m, + = left)
 *   u[WB_Z]   height change of the pelvis centre by knee bend (m, + = up)
 *   u[WB_YAW] waist yaw, the WST joint about the torso's z axis (rad)
 * The pelvis itself stays upright (no pitch or roll): both legs reach from a
 * flat foot to the hip with one knee angle. The waist joint sits at the pelvis
 * centre (PODO L_PC2WST = 0), the torso turns on it by the waist yaw and the
 * shoulder centre is fixed in the torso frame. The arm's base frame (chain.h
 * "base frame", DH frame 0's parent) has its origin at the shoulder centre and
 * the torso's axes.
 *
 *   pelvis(u)   = (u_x, u_y, h0 + u_z),   h0 = ankle_height + d(knee_nominal)
 *   shoulder(u) = pelvis(u) + Rz(u_yaw) · waist_to_shoulder
 *   world <- arm base:  R = Rz(u_yaw), p = shoulder(u)
 * with d(κ) = sqrt(L1² + L2² + 2·L1·L2·cos κ) the hip–ankle distance at knee
 * bend κ (κ = 0 stretched).
 *
 * The limits are a box on u; whole_body_validate() checks that every point of
 * the box has a leg solution with the knee inside [knee_min, knee_max], so the
 * optimiser (pelvis_opt.h) only has to keep u in the box. Numbers, sources and
 * the choices behind them: config/robots/hubo_body.ini, docs/humanoid.md.
 */
#ifndef ARM_WHOLE_BODY_H
#define ARM_WHOLE_BODY_H

#include <stdbool.h>

#include "linalg.h"

/** Indices of the pelvis variables. */
enum { WB_X = 0, WB_Y = 1, WB_Z = 2, WB_YAW = 3, WB_N_VARS = 4 };

/** One set of pelvis variables (see above): m, m, m, rad. */
typedef struct {
    real_t u[WB_N_VARS];
} wb_pelvis_t;

/** The body model, plain data filled by firmware/config/body_config.c. */
typedef struct {
    vec3_t waist_to_shoulder_m; /* waist joint -> shoulder centre, torso frame (m) */
    real_t upper_leg_m;         /* hip pitch -> knee (m) */
    real_t lower_leg_m;         /* knee -> ankle pitch (m) */
    real_t hip_half_width_m;    /* lateral distance of each hip (and foot) from the pelvis centre (m) */
    real_t ankle_height_m;      /* ankle pitch axis above the sole (m) */
    real_t knee_min_rad;        /* least knee bend allowed (0 = stretched, a leg singularity) */
    real_t knee_max_rad;        /* most knee bend allowed */
    real_t knee_nominal_rad;    /* the knee bend of the nominal stance u = 0 */
    wb_pelvis_t lo;             /* box limits of u (m, m, m, rad) */
    wb_pelvis_t hi;
    /* cost weights: cost(Δu) = Σ weight_i·Δu_i², in m²: dimensionless for x, y, z, m²/rad² for yaw */
    wb_pelvis_t weight;
} wb_body_t;

typedef enum {
    WB_OK = 0,
    WB_ERR_BAD_INPUT,    /* NULL pointer or a non-finite number */
    WB_ERR_LEG_LENGTHS,  /* a leg length, the hip width or the ankle height is not > 0 (>= 0 for the width) */
    WB_ERR_KNEE_RANGE,   /* knee limits not 0 <= min < nominal < max <= π */
    WB_ERR_LIMIT_ORDER,  /* a pelvis limit lo > hi, or the box does not contain u = 0 */
    WB_ERR_WEIGHT,       /* a cost weight is not > 0 */
    WB_ERR_LEG_REACH,    /* some point of the pelvis box has no leg solution within the knee limits */
    WB_ERR_OUT_OF_LIMITS, /* a pelvis set-point lies outside the box (whole_body_within_limits) */
} wb_error_t;

/**
 * Checks every number of the body (finite, ordered, positive) and that the
 * whole pelvis box is inside the legs' reach: the hip–ankle distance over the
 * box, |(u_x, u_y, h0 + u_z − ankle_height)|, stays within [d(knee_max),
 * d(knee_min)]. Returns WB_OK or the first problem.
 */
wb_error_t whole_body_validate(const wb_body_t *b);

/** Nominal pelvis height h0 above the ground (m): ankle_height + d(knee_nominal). */
real_t whole_body_nominal_height(const wb_body_t *b);

/** The pelvis centre (waist joint) in the world frame for u (m). */
vec3_t whole_body_pelvis_world(const wb_body_t *b, const wb_pelvis_t *u);

/** The shoulder centre (arm base origin) in the world frame for u (m). */
vec3_t whole_body_shoulder_world(const wb_body_t *b, const wb_pelvis_t *u);

/** The arm's base frame in the world frame: R = Rz(u_yaw), p = shoulder(u). */
frame_t whole_body_arm_base(const wb_body_t *b, const wb_pelvis_t *u);

/** A world-frame pose expressed in the arm's base frame for u (what the arm controller is given). */
frame_t whole_body_world_to_arm(const wb_body_t *b, const wb_pelvis_t *u, const frame_t *world_pose);

/** A world-frame point expressed in the arm's base frame for u (m). */
vec3_t whole_body_point_to_arm(const wb_body_t *b, const wb_pelvis_t *u, vec3_t world_point);

/**
 * Leg joint angles (rad), PODO's signs: rotations about +y (pitch) and +x
 * (roll) of the child link; the thigh leaning forward is a negative hip
 * pitch, the knee bend is positive (PODO's initial posture HP −60°, KN
 * +120°, AP −60°). Both legs have the same angles (the pelvis stays upright
 * over flat feet).
 */
typedef struct {
    real_t knee_rad;
    real_t hip_pitch_rad;
    real_t hip_roll_rad;
    real_t ankle_pitch_rad;
    real_t ankle_roll_rad;
} wb_leg_t;

/**
 * The legs' joint angles for u: with v = hip − ankle (world, m) and d = |v|,
 * knee κ from d (law of cosines), hip roll = atan2(−v_y, v_z), the hip pitch
 * tilts the thigh forward of the hip–ankle line, the ankle keeps the sole
 * flat (HP + KN + AP = 0, AR = −HR). Returns WB_ERR_OUT_OF_LIMITS when d has
 * no solution with κ inside [knee_min, knee_max] (the angles are then those
 * of the nearest reachable distance), WB_ERR_BAD_INPUT for NULL pointers.
 */
wb_error_t whole_body_leg_ik(const wb_body_t *b, const wb_pelvis_t *u, wb_leg_t *leg);

/**
 * The pelvis as the simulator's mount joints (sim/sim_config.h SIM_PELVIS_X,
 * _Y, _Z, _YAW): forward and lateral position of the waist joint (m), its
 * absolute height above the ground h0 + u_z (m), and the waist yaw (rad).
 */
void whole_body_mount_joints(const wb_body_t *b, const wb_pelvis_t *u, real_t out[WB_N_VARS]);

/** True when every variable of u is finite and inside [lo, hi]. */
bool whole_body_within_limits(const wb_body_t *b, const wb_pelvis_t *u);

/** The weighted size Σ weight_i·(a_i − from_i)² of a pelvis motion from → a (m²). */
real_t whole_body_motion_cost(const wb_body_t *b, const wb_pelvis_t *a, const wb_pelvis_t *from);

/** A constant English text for an error code. */
const char *whole_body_strerror(wb_error_t e);

#endif
