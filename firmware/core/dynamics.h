/*
 * dynamics.h - gravity terms of a serial chain from its link masses and
 * centres of mass (chain.h), on the frames of one kinematics pass.
 *
 * Link i (moved by joint i) has mass m_i and COM c_i = R_i·com_i + o_i in the
 * base frame (com_i given in DH frame i). With gravity g (m/s², base frame):
 *   potential energy  U = −Σ_i m_i·gᵀ·c_i                          (J)
 *   gravity torque    τ_g,j = −Σ_{i≥j} (z_{j−1} × (c_i − o_{j−1}))·(m_i·g)   (N·m)
 * τ_g is the torque the joints must apply to hold the arm still (gravity
 * compensation): it equals ∂U/∂q_j. The base frame's gravity is the model's
 * gravity_m_s2 rotated into the base frame (model->base.R ᵀ·g_world).
 */
#ifndef ARM_DYNAMICS_H
#define ARM_DYNAMICS_H

#include "kinematics.h"

/** Centre of mass of link i (1-based) in the base frame, m. */
vec3_t dynamics_link_com(const chain_model_t *m, const kin_state_t *ks, int link_1based);

/** Gravity (m/s²) in the frame kinematics_compute expresses its frames in (the model's world, base included). */
vec3_t dynamics_gravity_base(const chain_model_t *m);

/** Holding torques τ_g (N·m, n values) for the configuration of ks. */
void dynamics_gravity_torques(const chain_model_t *m, const kin_state_t *ks, real_t *tau_nm);

/** Potential energy U (J) of the configuration of ks, zero at the base frame origin height. */
real_t dynamics_potential_energy(const chain_model_t *m, const kin_state_t *ks);

#endif
