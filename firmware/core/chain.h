/*
 * chain.h - the serial-chain robot model the whole controller shares.
 *
 * Standard (distal) Denavit-Hartenberg as libbarrett uses it:
 *   T_{i-1,i} = Rz(θ_i + θoff_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)
 * Chain: base (a fixed frame_t from the world/base frame to frame 0) ·
 * T_01 · … · T_{n-1,n} · tool (a fixed frame_t from frame n to the tool point).
 * Link i is the body moved by joint i, with its centre of mass and inertia
 * given in DH frame i (the distal frame of link i), as libbarrett's config.
 *
 * The model is plain data, filled by a loader at the edge (firmware/config)
 * and checked by chain_validate() (chain_model.c). Units are in the names.
 */
#ifndef ARM_CHAIN_H
#define ARM_CHAIN_H

#include "linalg.h"

#define CHAIN_MAX_JOINTS 7
#define CHAIN_NAME_LEN 32

typedef struct {
    /* DH row (standard convention) */
    real_t a_m;
    real_t alpha_rad;
    real_t d_m;
    real_t theta_offset_rad;
    /* limits */
    real_t q_min_rad;
    real_t q_max_rad;
    real_t qd_max_rad_s;   /* |q̇| limit */
    real_t qdd_max_rad_s2; /* |q̈| limit */
    real_t tau_max_nm;     /* |τ| limit at the joint */
    /* link i dynamics, in DH frame i */
    real_t mass_kg;
    vec3_t com_m;
    real_t inertia_kgm2[6]; /* about the COM: Ixx Iyy Izz Ixy Ixz Iyz */
    real_t rotor_inertia_kgm2; /* reflected motor inertia about the joint axis */
    real_t home_rad;           /* the arm's rest/home position */
} chain_joint_t;

typedef struct {
    char name[CHAIN_NAME_LEN];
    int n_joints;                 /* 1..CHAIN_MAX_JOINTS */
    frame_t base;                 /* world -> frame 0 */
    frame_t tool;                 /* frame n -> tool point */
    vec3_t gravity_m_s2;          /* gravity in the world frame, e.g. (0, 0, -9.805) */
    int wrist_center_frame;       /* DH frame whose origin is the spherical wrist centre (0 = none) */
    chain_joint_t joint[CHAIN_MAX_JOINTS];
} chain_model_t;

#endif /* ARM_CHAIN_H */
