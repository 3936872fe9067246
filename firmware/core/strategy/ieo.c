/*
 * IEO - internal energy optimisation (Lau & Wai §3, 4), the free-motion tier.
 *
 * cost = U(q_h) + w·T(q, q̇)   (J)
 *   U = −Σ m_i gᵀ c_i, the potential energy at the look-ahead configuration
 *       (dynamics.h, from the link masses and centres of mass);
 *   T = ½ Σ_i m_i |v_ci|² + ½ Σ_i I_rotor,i q̇_i², the translational kinetic
 *       energy of the link COMs plus the reflected rotor inertias for the
 *       candidate's q̇ (the links' own rotational inertia is left out: it is
 *       small on the WAM next to the rotors', and leaving it out keeps the
 *       cost one pass of cross products).
 * w = ieo_kinetic_weight (dimensionless).
 */
#include <stddef.h>

#include "dynamics.h"
#include "strategy.h"

static real_t ieo_kinetic(const strategy_ctx_t *ctx, const real_t *qd)
{
    const chain_model_t *m = ctx->model;
    real_t t = R_ZERO;
    for (int i = 1; i <= ctx->n; i++) {
        vec3_t c = dynamics_link_com(m, ctx->ks, i);
        vec3_t v = strategy_point_velocity(ctx->ks, i, c, qd);
        t = r_add(t, r_mul(m->joint[i - 1].mass_kg, vec3_dot(v, v)));
        t = r_add(t, r_mul(m->joint[i - 1].rotor_inertia_kgm2, r_sq(qd[i - 1])));
    }
    return r_mul(R(0.5), t);
}

static real_t ieo_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    (void)s;
    real_t u = c->has_lookahead ? c->potential_h : R_ZERO;
    return r_add(u, r_mul(ctx->params->ieo_kinetic_weight, ieo_kinetic(ctx, c->qd)));
}

const strategy_t strategy_ieo = {
    .name = "ieo",
    .needs = STRATEGY_NEEDS_LOOKAHEAD,
    .init = NULL,
    .prepare = NULL,
    .cost = ieo_cost,
};
