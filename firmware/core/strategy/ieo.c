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
 * With the hierarchy's rate basis, prepare() takes T's coefficients in the
 * rate once per cycle (T is quadratic in it; the link-COM velocities of the
 * two basis vectors from kinematics_link_velocities, O(n) each); without
 * it (the reference search) every candidate's T is computed from its q̇.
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

/* T is a quadratic form in q̇ and q̇ = a + r·s is affine in the rate r, so T(r) = T0 + T1·r + T2·r²:
 * with the hierarchy's basis (ctx->qd_task, qd_self) the link-COM velocities are taken once for a and
 * once for s, not once per candidate (the same value up to rounding). */
static void ieo_prepare(strategy_state_t *s, const strategy_ctx_t *ctx)
{
    s->has_coef = false;
    if (ctx->qd_task == NULL || ctx->qd_self == NULL) {
        return;
    }
    const chain_model_t *m = ctx->model;
    real_t t0 = R_ZERO;
    real_t t1 = R_ZERO;
    real_t t2 = R_ZERO;
    /* the link velocities of a and of s, one O(n) pass each */
    vec3_t wa[CHAIN_MAX_JOINTS + 1];
    vec3_t oa[CHAIN_MAX_JOINTS + 1];
    vec3_t ws[CHAIN_MAX_JOINTS + 1];
    vec3_t os[CHAIN_MAX_JOINTS + 1];
    kinematics_link_velocities(ctx->ks, ctx->qd_task, wa, oa);
    kinematics_link_velocities(ctx->ks, ctx->qd_self, ws, os);
    for (int i = 1; i <= ctx->n; i++) {
        vec3_t r = vec3_sub(dynamics_link_com(m, ctx->ks, i), ctx->ks->frame[i].p);
        vec3_t va = vec3_add(oa[i], vec3_cross(wa[i], r));
        vec3_t vs = vec3_add(os[i], vec3_cross(ws[i], r));
        real_t mi = m->joint[i - 1].mass_kg;
        real_t ii = m->joint[i - 1].rotor_inertia_kgm2;
        real_t a = ctx->qd_task[i - 1];
        real_t b = ctx->qd_self[i - 1];
        t0 = r_add(t0, r_add(r_mul(mi, vec3_dot(va, va)), r_mul(ii, r_sq(a))));
        t1 = r_add(t1, r_add(r_mul(mi, vec3_dot(va, vs)), r_mul(ii, r_mul(a, b))));
        t2 = r_add(t2, r_add(r_mul(mi, vec3_dot(vs, vs)), r_mul(ii, r_sq(b))));
    }
    /* T = ½(t0 + 2·t1·r + t2·r²) */
    s->coef[0] = r_mul(R(0.5), t0);
    s->coef[1] = t1;
    s->coef[2] = r_mul(R(0.5), t2);
    s->has_coef = true;
}

static real_t ieo_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    real_t u = c->has_lookahead ? c->potential_h : R_ZERO;
    real_t t;
    if (s->has_coef) {
        t = r_mac(r_mac(s->coef[2], c->rate, s->coef[1]), c->rate, s->coef[0]);
    } else {
        t = ieo_kinetic(ctx, c->qd);
    }
    return r_add(u, r_mul(ctx->params->ieo_kinetic_weight, t));
}

/* Default = config/controllers/default.ini (docs/redundancy.md). */
static const strategy_param_t ieo_params[] = {
    STRATEGY_PARAM_FIELD("kinetic_weight", "1", STRATEGY_PARAM_REAL, 20.0, STRATEGY_NONNEG, ieo_kinetic_weight),
};

const strategy_t strategy_ieo = {
    .name = "ieo",
    .needs = STRATEGY_NEEDS_POTENTIAL,
    .init = NULL,
    .prepare = ieo_prepare,
    .cost = ieo_cost,
    .param = ieo_params,
    .n_param = 1,
    .tier = STRATEGY_TIER_POLICY, /* the free-motion tier: params->free_strategy */
    .trigger = NULL,
    .n_trigger = 0,
    .telemetry_id = 3, /* strategy_telemetry_t STRATEGY_IEO */
    .policy_id = 7,    /* cartesian_goal_t POLICY_IEO */
    .policy_name = NULL,
};
