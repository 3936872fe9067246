/*
 * rigid_body_dynamics.h - the joint-space dynamics of a serial chain
 * (chain.h): inertia matrix M(q), the Coriolis term C(q,q̇)ᵀq̇ the momentum
 * observer needs, kinetic energy and the full inverse dynamics (RNEA), on the
 * frames of one kinematics pass (kinematics_compute).
 *
 * Model (the one sim/world.c simulates): rigid links with the masses, COMs
 * and inertias of chain_joint_t (COM and inertia in DH frame i, inertia about
 * the COM), plus each joint's reflected rotor inertia I_r,i as an armature on
 * M's diagonal (a rotor spinning about the joint axis with the joint's rate
 * times the gear ratio: it adds I_r,i·q̈_i and ½·I_r,i·q̇_i² and no gyroscopic
 * or Coriolis term). Equations of motion, every quantity in joint space:
 *   (M(q) + diag(I_r))·q̈ + C(q,q̇)·q̇ + g(q) = τ + τ_ext              (N·m)
 * with C from the Christoffel symbols of M, so that Ṁ − 2C is skew and
 * Cᵀq̇ = ∂T/∂q (T the kinetic energy). g is dynamics_gravity_torques().
 *
 * Method: spatial (6-D) vectors in the base/world frame, taken about its
 * origin: a joint's motion axis S_i = (z_{i−1}, o_{i−1} × z_{i−1}), a link's
 * spatial velocity V_i = Σ_{j≤i} S_j·q̇_j. M by the composite-rigid-body
 * algorithm (M_ij = S_iᵀ·I^c_j·S_j, i ≤ j, I^c_j the inertia of links j..n);
 * (Cᵀq̇)_i = (V_i × S_i)·H_i with H_i the spatial momentum of links i..n
 * (O(n), derived from ∂T/∂q_i, see docs/obstacles.md §1); inverse dynamics by
 * the recursive Newton-Euler algorithm. Fixed loop bounds (n ≤ 7), no
 * allocation, every scalar build. In Q12.20 the quantities stay small for
 * arms the size of the WAM (|M_ij| < 10 kg·m², moments about the origin of
 * links within 2 m), at a resolution of 1e-6 of the unit.
 */
#ifndef ARM_RIGID_BODY_DYNAMICS_H
#define ARM_RIGID_BODY_DYNAMICS_H

#include <stdbool.h>

#include "chain.h"
#include "kinematics.h"

/** An n×n joint-space matrix (n ≤ CHAIN_MAX_JOINTS), row-major a[row][col]. */
typedef struct {
    int n;
    real_t a[CHAIN_MAX_JOINTS][CHAIN_MAX_JOINTS];
} rbd_mat_t;

/**
 * The joint-space inertia matrix M(q) + diag(I_r) (kg·m², symmetric positive
 * definite for a valid model) for the configuration of ks; with_rotor = false
 * leaves the rotor inertias out (the links alone, ODE's own mass matrix).
 */
void rbd_mass_matrix(const chain_model_t *m, const kin_state_t *ks, bool with_rotor, rbd_mat_t *M);

/**
 * C(q,q̇)ᵀ·q̇ (N·m, n values into out) for the configuration of ks and joint
 * rates qd (rad/s): the term of the momentum's rate ṗ = τ + τ_ext + Cᵀq̇ − g.
 * Equals ∂T/∂q at fixed q̇. The rotors contribute nothing (constant inertia).
 */
void rbd_coriolis_transpose_qd(const chain_model_t *m, const kin_state_t *ks, const real_t *qd, real_t *out);

/**
 * Both of the above (M with the rotors, and Cᵀq̇) from one pass over the links' inertias: what
 * the momentum observer needs each cycle, cheaper than the two calls.
 */
void rbd_mass_matrix_and_ctq(const chain_model_t *m, const kin_state_t *ks, const real_t *qd, rbd_mat_t *M,
                             real_t *ctq_out);

/** Kinetic energy T = ½·q̇ᵀ(M + diag(I_r))q̇ (J), summed link by link (not through M). */
real_t rbd_kinetic_energy(const chain_model_t *m, const kin_state_t *ks, const real_t *qd);

/**
 * Inverse dynamics by RNEA: τ = (M + diag(I_r))·q̈ + C·q̇ (+ g(q) when
 * with_gravity) (N·m, n values into tau) for rates qd (rad/s) and
 * accelerations qdd (rad/s²). With qdd = 0 and no gravity it is the
 * Coriolis/centrifugal vector C·q̇.
 */
void rbd_inverse_dynamics(const chain_model_t *m, const kin_state_t *ks, const real_t *qd, const real_t *qdd,
                          bool with_gravity, real_t *tau);

/** y = A·x for an rbd_mat_t (x, y of length A.n; y must not alias x). */
void rbd_mat_mul_vec(const rbd_mat_t *a, const real_t *x, real_t *y);

#endif
