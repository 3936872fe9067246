/*
 * FCC/OA - force constraint control / obstacle avoidance (Lau & Wai §3, 1),
 * the incident handler.
 *
 * The redundant joint rests at a default value (the paper presets it to 0);
 * when the external torque (measured − expected, passed in) exceeds the
 * freeing threshold, or a link comes closer to an obstacle than the margin
 * (proximities passed in, computed with libccd outside the core), the
 * self-motion is chosen to yield to the contact and to open the distance.
 *
 * cost = −Σ_i (τ_ext,i / T_i)·(q̇_i / q̇max_i)              yield: the contact's normalised power
 *        + 4·Σ_p max(0, (margin − d_p,h)/margin)²            barrier on the look-ahead distances
 *        + 0.01·((θ_k,h − θ_default)/π)²                     weak pull to the default
 * with d_p,h = d_p + n_p·v_p·T_h, v_p the velocity of the link point for
 * the candidate's q̇ (dimensionless).
 */
#include <stddef.h>

#include "strategy.h"

static real_t fcc_oa_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    (void)s;
    const redundancy_params_t *p = ctx->params;
    const chain_model_t *m = ctx->model;
    real_t cost = R_ZERO;
    if (ctx->tau_ext_nm != NULL) {
        for (int i = 0; i < ctx->n; i++) {
            real_t t = r_div(ctx->tau_ext_nm[i], p->torque_freeing_max_nm[i]);
            real_t v = r_div(c->qd[i], m->joint[i].qd_max_rad_s);
            cost = r_sub(cost, r_mul(t, v));
        }
    }
    if (ctx->prox != NULL) {
        int np = ctx->n_prox < STRATEGY_MAX_PROXIMITIES ? ctx->n_prox : STRATEGY_MAX_PROXIMITIES;
        for (int j = 0; j < np; j++) {
            const proximity_t *pr = &ctx->prox[j];
            vec3_t v = strategy_point_velocity(ctx->ks, pr->link, pr->point_m, c->qd);
            real_t d_h = r_mac(vec3_dot(pr->normal, v), ctx->lookahead_s, pr->distance_m);
            real_t u = r_div(r_sub(p->proximity_margin_m, d_h), p->proximity_margin_m);
            if (r_gt(u, R_ZERO)) {
                cost = r_add(cost, r_mul(R(4.0), r_sq(r_min(u, R(8.0)))));
            }
        }
    }
    real_t e = r_div(r_sub(c->q_h[ctx->k - 1], p->fcc_default_theta_rad), R_PI);
    return r_add(cost, r_mul(R(0.01), r_sq(e)));
}

const strategy_t strategy_fcc_oa = {
    .name = "fcc_oa",
    .needs = 0,
    .init = NULL,
    .prepare = NULL,
    .cost = fcc_oa_cost,
};
