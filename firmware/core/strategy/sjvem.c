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

/* Two lines of the prevention tier: the square Jacobian's determinant under its threshold (first: the
 * square solve stops at det_min, a hard stop) and a joint rate over θ̇_s (third, after MJAC: the path
 * scaling keeps velocities legal anyway). The determinant is "bad" when small: −|det| against −threshold. */
static real_t sjvem_det_trigger(const strategy_ctx_t *ctx, const strategy_measures_t *m, const real_t *own,
                                const strategy_state_t *s, int *fired)
{
    (void)s;
    (void)own;
    const redundancy_params_t *p = ctx->params;
    *fired = r_lt(m->det_square, p->sjvem_det_threshold) ? 0 : -1;
    return strategy_membership(r_neg(m->det_square), r_neg(p->sjvem_det_threshold), p->sjvem_det_band);
}

static real_t sjvem_velocity_trigger(const strategy_ctx_t *ctx, const strategy_measures_t *m, const real_t *own,
                                     const strategy_state_t *s, int *fired)
{
    (void)s;
    (void)own;
    const redundancy_params_t *p = ctx->params;
    *fired = r_gt(m->velocity_ratio, p->sjvem_velocity_frac) ? 0 : -1;
    return strategy_membership(m->velocity_ratio, p->sjvem_velocity_frac, p->sjvem_velocity_band_frac);
}

/* Defaults = config/controllers/default.ini (docs/redundancy.md). */
static const strategy_param_t sjvem_params[] = {
    STRATEGY_PARAM_FIELD("velocity_frac", "1", STRATEGY_PARAM_REAL, 0.7, STRATEGY_POSITIVE, sjvem_velocity_frac),
    STRATEGY_PARAM_FIELD("velocity_band_frac", "1", STRATEGY_PARAM_REAL, 0.2, STRATEGY_NONNEG,
                         sjvem_velocity_band_frac),
    STRATEGY_PARAM_FIELD("det_threshold", "m^3", STRATEGY_PARAM_REAL, 0.02, STRATEGY_POSITIVE, sjvem_det_threshold),
    STRATEGY_PARAM_FIELD("det_band", "m^3", STRATEGY_PARAM_REAL, 0.01, STRATEGY_NONNEG, sjvem_det_band),
    STRATEGY_PARAM_FIELD("det_weight", "1", STRATEGY_PARAM_REAL, 10.0, STRATEGY_NONNEG, sjvem_det_weight),
};

static const strategy_trigger_t sjvem_triggers[] = {
    {10, {{HIER_RULE_SJVEM_DET, "sjvem_det", 4}, {HIER_RULE_FREE, NULL, 0}}, sjvem_det_trigger},
    {30, {{HIER_RULE_SJVEM_VELOCITY, "sjvem_velocity", 3}, {HIER_RULE_FREE, NULL, 0}}, sjvem_velocity_trigger},
};

const strategy_t strategy_sjvem = {
    .name = "sjvem",
    .needs = STRATEGY_NEEDS_DET,
    .init = NULL,
    .prepare = NULL,
    .cost = sjvem_cost,
    .costs = sjvem_costs,
    .param = sjvem_params,
    .n_param = (int)(sizeof sjvem_params / sizeof sjvem_params[0]),
    .tier = STRATEGY_TIER_PREVENTION,
    .trigger = sjvem_triggers,
    .n_trigger = 2,
    .telemetry_id = 1, /* strategy_telemetry_t STRATEGY_SJVEM */
    .policy_id = 5,    /* cartesian_goal_t POLICY_SJVEM */
    .policy_name = NULL,
};
