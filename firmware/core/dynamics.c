#include "dynamics.h"

vec3_t dynamics_link_com(const chain_model_t *m, const kin_state_t *ks, int link_1based)
{
    const frame_t *f = &ks->frame[link_1based];
    return frame_apply(f, m->joint[link_1based - 1].com_m);
}

vec3_t dynamics_gravity_base(const chain_model_t *m)
{
    /* kinematics_compute's frames already include the base transform (frame 0 = base), so they and
     * gravity_m_s2 are both in the model's world frame: no rotation (rotating by base.Rᵀ was wrong for
     * any rotated base, e.g. the HUBO arm's: 16 N·m error on joint 1, found in the humanoid HIL) */
    return m->gravity_m_s2;
}

void dynamics_gravity_torques(const chain_model_t *m, const kin_state_t *ks, real_t *tau_nm)
{
    vec3_t g = dynamics_gravity_base(m);
    vec3_t com[CHAIN_MAX_JOINTS];
    for (int i = 1; i <= ks->n; i++) {
        com[i - 1] = dynamics_link_com(m, ks, i);
    }
    for (int j = 1; j <= ks->n; j++) {
        vec3_t z = kinematics_axis(ks, j);
        vec3_t o = kinematics_axis_origin(ks, j);
        real_t tau = R_ZERO;
        for (int i = j; i <= ks->n; i++) {
            vec3_t f = vec3_scale(g, m->joint[i - 1].mass_kg);
            tau = r_sub(tau, vec3_dot(vec3_cross(z, vec3_sub(com[i - 1], o)), f));
        }
        tau_nm[j - 1] = tau;
    }
}

real_t dynamics_potential_energy(const chain_model_t *m, const kin_state_t *ks)
{
    vec3_t g = dynamics_gravity_base(m);
    real_t u = R_ZERO;
    for (int i = 1; i <= ks->n; i++) {
        vec3_t c = dynamics_link_com(m, ks, i);
        u = r_sub(u, r_mul(m->joint[i - 1].mass_kg, vec3_dot(g, c)));
    }
    return u;
}
