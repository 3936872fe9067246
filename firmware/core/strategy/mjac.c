/*
 * MJAC - mid-range joint angle control (Lau & Wai §3, 3), prevention tier.
 *
 * Liégeois' cost on the look-ahead configuration, normalised so that a
 * joint at a limit contributes 1:
 *     cost = Σ_i ((q_h,i − q̄_i) / ((q_max,i − q_min,i)/2))²,  q̄_i the mid-range
 * (dimensionless; Liégeois' (1/2n)Σ((q − q̄)/(q_max − q_min))² times 8n, the
 * same minimiser with better fixed-point resolution), plus a steep term for
 * the joints already inside the MJAC margin of a limit,
 *     + 20·Σ_i max(0, |x_i| − x_on,i)²,  x_on,i = 1 − mjac_margin_rad / half-range_i,
 * so that one joint at its limit is not traded against the quadratic pull of
 * all the others (which otherwise balances at a standstill on the limit).
 */
#include <stddef.h>

#include "strategy.h"

static real_t mjac_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    (void)s;
    const chain_model_t *m = ctx->model;
    real_t cost = R_ZERO;
    for (int i = 0; i < ctx->n; i++) {
        real_t mid = r_mul(R(0.5), r_add(m->joint[i].q_max_rad, m->joint[i].q_min_rad));
        real_t half = r_mul(R(0.5), r_sub(m->joint[i].q_max_rad, m->joint[i].q_min_rad));
        real_t x = r_div(r_sub(c->q_h[i], mid), half);
        real_t x_on = r_sub(R_ONE, r_div(ctx->params->mjac_margin_rad, half));
        real_t over = r_max(R_ZERO, r_sub(r_abs(x), x_on));
        cost = r_add(cost, r_add(r_sq(x), r_mul(R(20.0), r_sq(over))));
    }
    return cost;
}

/* The same cost for all candidates: q_h,i = q_i + T_h·(a_i + r·s_i) is affine in the rate r, so
 * x_i = x0_i + r·x1_i with one division per joint per cycle (not per candidate). */
static void mjac_costs(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c, int nc,
                       real_t *cost_out)
{
    (void)s;
    const chain_model_t *m = ctx->model;
    real_t x0[CHAIN_MAX_JOINTS];
    real_t x1[CHAIN_MAX_JOINTS];
    real_t x_on[CHAIN_MAX_JOINTS];
    for (int i = 0; i < ctx->n; i++) {
        real_t mid = r_mul(R(0.5), r_add(m->joint[i].q_max_rad, m->joint[i].q_min_rad));
        real_t half = r_mul(R(0.5), r_sub(m->joint[i].q_max_rad, m->joint[i].q_min_rad));
        real_t qh0 = r_mac(ctx->qd_task[i], ctx->lookahead_s, ctx->q[i]);
        x0[i] = r_div(r_sub(qh0, mid), half);
        x1[i] = r_div(r_mul(ctx->qd_self[i], ctx->lookahead_s), half);
        x_on[i] = r_sub(R_ONE, r_div(ctx->params->mjac_margin_rad, half));
    }
    for (int j = 0; j < nc; j++) {
        real_t cost = R_ZERO;
        for (int i = 0; i < ctx->n; i++) {
            real_t x = r_mac(c[j].rate, x1[i], x0[i]);
            real_t over = r_max(R_ZERO, r_sub(r_abs(x), x_on[i]));
            cost = r_add(cost, r_add(r_sq(x), r_mul(R(20.0), r_sq(over))));
        }
        cost_out[j] = cost;
    }
}

/* The second line of the prevention tier: a joint closer than mjac_margin_rad to a limit (a joint at its
 * limit stalls the motion, which only self-motion away from the limit undoes). */
static real_t mjac_trigger(const strategy_ctx_t *ctx, const strategy_measures_t *m, const real_t *own,
                           const strategy_state_t *s, int *fired)
{
    (void)s;
    (void)own;
    const redundancy_params_t *p = ctx->params;
    *fired = r_lt(m->limit_margin_rad, p->mjac_margin_rad) ? 0 : -1;
    return strategy_membership(r_neg(m->limit_margin_rad), r_neg(p->mjac_margin_rad), p->mjac_band_rad);
}

/* Defaults = config/controllers/default.ini (docs/redundancy.md). */
static const strategy_param_t mjac_params[] = {
    STRATEGY_PARAM_FIELD("margin_rad", "rad", STRATEGY_PARAM_REAL, 0.3, STRATEGY_NONNEG, mjac_margin_rad),
    STRATEGY_PARAM_FIELD("band_rad", "rad", STRATEGY_PARAM_REAL, 0.2, STRATEGY_NONNEG, mjac_band_rad),
};

static const strategy_trigger_t mjac_triggers[] = {
    {20, {{HIER_RULE_MJAC_LIMIT, "mjac_limit", 5}, {HIER_RULE_FREE, NULL, 0}}, mjac_trigger},
};

const strategy_t strategy_mjac = {
    .name = "mjac",
    .needs = 0,
    .init = NULL,
    .prepare = NULL,
    .cost = mjac_cost,
    .costs = mjac_costs,
    .param = mjac_params,
    .n_param = (int)(sizeof mjac_params / sizeof mjac_params[0]),
    .tier = STRATEGY_TIER_PREVENTION,
    .trigger = mjac_triggers,
    .n_trigger = 1,
    .telemetry_id = 2, /* strategy_telemetry_t STRATEGY_MJAC */
    .policy_id = 6,    /* cartesian_goal_t POLICY_MJAC */
    .policy_name = NULL,
};
