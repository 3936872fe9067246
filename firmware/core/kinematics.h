/*
 * kinematics.h - forward kinematics and the geometric Jacobian of a serial
 * chain (chain.h), in one pass per control cycle.
 *
 * Frames. "Base frame" below is the frame the model's base transform is
 * expressed in (the world/base frame of the robot; for the WAM configs the
 * shoulder point, for the HUBO arm the shoulder centre). DH frame i (i = 0..n)
 * is the frame after joint i: frame 0 = base·I, frame i = frame (i-1) ·
 * Rz(q_i + θoff_i)·Tz(d_i)·Tx(a_i)·Rx(α_i). Joint i turns about the z axis of
 * frame i-1, through its origin (standard DH). The tool point is
 * frame n · tool. Units: m, rad, m/s, rad/s.
 *
 * Jacobian. The 6×n geometric Jacobian at a reference point P (tool point or
 * wrist centre), in the base frame, rows (vx vy vz wx wy wz):
 *   column i = [ z_{i-1} × (P − o_{i-1}) ; z_{i-1} ]
 * so that [v_P; ω] = J·q̇ with v_P the velocity of the point P and ω the
 * angular velocity of the last link (Jeong & Lee appendix, Lau & Wai eq. 2).
 *
 * Usage per cycle:  kin_state_t ks; kinematics_compute(m, q, KIN_REF_TOOL, &ks);
 * then read ks.tool, ks.J, or hand &ks to jacobian_decoupled / singularity /
 * square_solve. Nothing here allocates or keeps state between calls.
 */
#ifndef ARM_KINEMATICS_H
#define ARM_KINEMATICS_H

#include <stdbool.h>

#include "chain.h"
#include "linalg.h"

/** The reference point of the Jacobian. */
typedef enum {
    KIN_REF_TOOL = 0,  /* the tool point (frame n · tool) */
    KIN_REF_WRIST = 1, /* the wrist centre (origin of frame wrist_center_frame); needs a wrist */
} kin_ref_t;

typedef enum {
    KIN_OK = 0,
    KIN_ERR_BAD_INPUT, /* NULL pointer, bad joint count, or an unknown reference */
    KIN_ERR_NOT_FINITE, /* a joint angle is NaN/inf (or saturated in fixed point) */
    KIN_ERR_NO_WRIST,   /* KIN_REF_WRIST on a model with wrist_center_frame == 0 */
} kin_error_t;

/** Everything one FK + Jacobian pass yields, all in the base frame. */
typedef struct {
    int n;                               /* joints (copied from the model) */
    kin_ref_t ref;                       /* the Jacobian's reference point */
    frame_t frame[CHAIN_MAX_JOINTS + 1]; /* base -> DH frame i, i = 0..n */
    frame_t tool;                        /* base -> tool frame (tool point = tool.p, m) */
    bool has_wrist;                      /* model->wrist_center_frame > 0 */
    vec3_t wrist_center;                 /* origin of frame wrist_center_frame (m); tool.p if no wrist */
    vec3_t ref_point;                    /* P, where the Jacobian's linear rows are taken (m) */
    mat_t J;                             /* 6 x n geometric Jacobian at P, rows vx vy vz wx wy wz */
} kin_state_t;

/**
 * Joint i's axis (i = 1..n, 1-based as in the papers): z of frame i-1 in the
 * base frame (unit), and a point on it, the origin of frame i-1 (m).
 */
vec3_t kinematics_axis(const kin_state_t *ks, int joint_1based);
vec3_t kinematics_axis_origin(const kin_state_t *ks, int joint_1based);

/**
 * FK of every frame and the tool, the wrist centre, and the Jacobian at the
 * chosen reference point, for joint angles q[0..n-1] (rad). The model must
 * have passed chain_validate(). ks is fully written on KIN_OK (and left
 * unspecified otherwise).
 */
kin_error_t kinematics_compute(const chain_model_t *m, const real_t *q, kin_ref_t ref, kin_state_t *ks);

/**
 * kinematics_compute without the Jacobian: every frame, the tool, the wrist
 * centre and the reference point; ks->J is all zeros (6 x n). For passes
 * that need the frames alone (the look-ahead's potential energy).
 */
kin_error_t kinematics_compute_frames(const chain_model_t *m, const real_t *q, kin_ref_t ref, kin_state_t *ks);

/** Tool pose only (base frame), cheaper than kinematics_compute (no Jacobian). */
kin_error_t kinematics_fk(const chain_model_t *m, const real_t *q, frame_t *tool);

/**
 * The same Jacobian moved to another reference point P' (m, base frame):
 * the angular rows are unchanged, the linear rows gain ω × (P' − P), i.e.
 * J' = [[I, −[(P' − P)×]],[0, I]]·J. Writes J_out (6 x n).
 */
void kinematics_jacobian_at(const kin_state_t *ks, vec3_t point, mat_t *j_out);

/**
 * First and second derivatives along a joint-space direction (the J-dot
 * pass, issue 18): for the curve q(ε) = q + ε·d through the configuration of
 * ks (d in rad per unit of ε, i.e. a joint velocity with zero acceleration),
 * the angular velocity ω_i and acceleration α_i of every link i = 0..n
 * (link 0 = base), the velocity and acceleration of every frame origin
 * o_i (frame i, carried by link i), those of the Jacobian's reference point,
 * and dJ/dε, d²J/dε² of the 6 x n Jacobian at that point (so
 * J(q + ε·d) = J + ε·Jd + ½ε²·Jdd + O(ε³)). One O(n) pass of cross
 * products; every output in the base frame (velocities per unit ε).
 */
typedef struct {
    int n;
    vec3_t omega[CHAIN_MAX_JOINTS + 1]; /* ω of link i (rad per unit ε) */
    vec3_t alpha[CHAIN_MAX_JOINTS + 1]; /* its derivative */
    vec3_t v_o[CHAIN_MAX_JOINTS + 1];   /* velocity of frame i's origin (m per unit ε) */
    vec3_t a_o[CHAIN_MAX_JOINTS + 1];   /* its acceleration */
    vec3_t v_ref;                       /* velocity of the reference point P */
    vec3_t a_ref;                       /* its acceleration */
    mat_t Jd;                           /* dJ/dε (6 x n) */
    mat_t Jdd;                          /* d²J/dε² (6 x n) */
} kin_motion_t;

/** Fills km for the direction d[0..n-1] at the configuration of ks (see kin_motion_t). */
void kinematics_motion(const kin_state_t *ks, const real_t *d, kin_motion_t *km);

/**
 * The velocities alone (one O(n) pass): for joint velocities qd (rad/s) at
 * the configuration of ks, the angular velocity omega[i] (rad/s) and the
 * velocity v_o[i] (m/s) of frame i's origin, i = 0..n (base frame), so the
 * velocity of a point x on link i is v_o[i] + omega[i] × (x − o_i)
 * (the same as strategy_point_velocity's sum over the joints, in O(n)).
 */
void kinematics_link_velocities(const kin_state_t *ks, const real_t *qd, vec3_t *omega, vec3_t *v_o);

/** Only the links' part of kinematics_motion (omega, alpha, v_o, a_o; for kinematics_point_motion). */
void kinematics_motion_links(const kin_state_t *ks, const real_t *d, kin_motion_t *km);

/**
 * Velocity *v and acceleration *a (per unit ε, base frame) of the point x
 * (m, base frame) carried by link `link` (0..n) along the motion of km.
 */
void kinematics_point_motion(const kin_state_t *ks, const kin_motion_t *km, int link, vec3_t x, vec3_t *v,
                             vec3_t *a);

/** True when every q[i] lies within [q_min_rad, q_max_rad] of its joint. */
bool kinematics_within_limits(const chain_model_t *m, const real_t *q);

/** A constant English text for an error code. */
const char *kinematics_strerror(kin_error_t e);

#endif
