/*
 * S/JVEM - singularity / joint velocity effect minimisation (Lau & Wai §3, 2),
 * prevention tier.
 *
 * Near a singularity of the square Jacobian some joints need very high
 * rates to keep the Cartesian velocity; S/JVEM picks the fixed joint's rate
 * that minimises the largest normalised joint velocity, and keeps the square
 * Jacobian at the look-ahead configuration well-conditioned:
 *
 * cost = max_i |q̇_i| / q̇max_i + w_det·(1 − min(1, |det J_sq(q_h)| / det_threshold))²
 * (dimensionless; w_det = sjvem_det_weight).
 */
#include <stddef.h>

#include "strategy.h"

static real_t sjvem_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    (void)s;
    const redundancy_params_t *p = ctx->params;
    real_t cost = strategy_max_velocity_ratio(ctx->model, c->qd);
    if (c->has_lookahead) {
        real_t ratio = r_min(R_ONE, r_div(c->det_h, p->sjvem_det_threshold));
        cost = r_add(cost, r_mul(p->sjvem_det_weight, r_sq(r_sub(R_ONE, ratio))));
    }
    return cost;
}

/* The same cost for all candidates: q̇_i/q̇max_i = a_i/q̇max_i + r·s_i/q̇max_i, two divisions per
 * joint per cycle instead of one per joint per candidate. */
static void sjvem_costs(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c,
                        int nc, real_t *cost_out)
{
    (void)s;
    const redundancy_params_t *p = ctx->params;
    real_t a[CHAIN_MAX_JOINTS];
    real_t b[CHAIN_MAX_JOINTS];
    for (int i = 0; i < ctx->n; i++) {
        a[i] = r_div(ctx->qd_task[i], ctx->model->joint[i].qd_max_rad_s);
        b[i] = r_div(ctx->qd_self[i], ctx->model->joint[i].qd_max_rad_s);
    }
    for (int j = 0; j < nc; j++) {
        real_t cost = R_ZERO;
        for (int i = 0; i < ctx->n; i++) {
            cost = r_max(cost, r_abs(r_mac(c[j].rate, b[i], a[i])));
        }
        if (c[j].has_lookahead) {
            real_t ratio = r_min(R_ONE, r_div(c[j].det_h, p->sjvem_det_threshold));
            cost = r_add(cost, r_mul(p->sjvem_det_weight, r_sq(r_sub(R_ONE, ratio))));
        }
        cost_out[j] = cost;
    }
}

const strategy_t strategy_sjvem = {
    .name = "sjvem",
    .needs = STRATEGY_NEEDS_DET,
    .init = NULL,
    .prepare = NULL,
    .cost = sjvem_cost,
    .costs = sjvem_costs,
};
