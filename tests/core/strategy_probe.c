/*
 * Probe - a test-only strategy (tests/core/test_strategy_plugin.c), added to
 * the strategy table the way a new strategy is (docs/redundancy.md, "Adding a
 * strategy"): this one file, and one table line (here in
 * strategy_table_probe.c, the test build of the table).
 *
 * Prevention tier, between MJAC (order 20) and S/JVEM's velocity line (30):
 * it triggers when the fixed joint's angle θ_k exceeds [probe] trigger_rad
 * (membership with [probe] band_rad) and asks for the rate [probe]
 * rate_rad_s of the fixed joint:
 *     cost = ((θ̇_k − rate) / q̇max_k)²   (dimensionless).
 * Its parameters live in its own block (slots), not in named fields.
 */
#include <stddef.h>

#include "strategy/strategy.h"

enum { PROBE_RATE = 0, PROBE_TRIGGER = 1, PROBE_BAND = 2 };

static real_t probe_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    real_t rate = ctx->params->strategy_param[s->self][PROBE_RATE];
    return r_sq(r_div(r_sub(c->rate, rate), ctx->model->joint[ctx->k - 1].qd_max_rad_s));
}

static real_t probe_trigger(const strategy_ctx_t *ctx, const strategy_measures_t *m, const real_t *own,
                            const strategy_state_t *s, int *fired)
{
    (void)s;
    (void)m;
    real_t theta = ctx->q[ctx->k - 1];
    *fired = r_gt(theta, own[PROBE_TRIGGER]) ? 0 : -1;
    return strategy_membership(theta, own[PROBE_TRIGGER], own[PROBE_BAND]);
}

static const strategy_param_t probe_params[] = {
    STRATEGY_PARAM_SLOT("rate_rad_s", "rad/s", 0.01, STRATEGY_BETWEEN(-0.5, 0.5), PROBE_RATE),
    STRATEGY_PARAM_SLOT("trigger_rad", "rad", 3.0, STRATEGY_BETWEEN(-3.2, 3.2), PROBE_TRIGGER),
    STRATEGY_PARAM_SLOT("band_rad", "rad", 0.0, STRATEGY_NONNEG, PROBE_BAND),
};

static const strategy_trigger_t probe_triggers[] = {
    {25, {{HIER_RULE_PLUGIN, "probe_angle", 5 /* strategy_telemetry_t RULE_JOINT_LIMIT */}, {HIER_RULE_FREE, NULL, 0}},
     probe_trigger},
};

const strategy_t strategy_probe = {
    .name = "probe",
    .needs = 0,
    .init = NULL,
    .prepare = NULL,
    .cost = probe_cost,
    .param = probe_params,
    .n_param = (int)(sizeof probe_params / sizeof probe_params[0]),
    .tier = STRATEGY_TIER_PREVENTION,
    .trigger = probe_triggers,
    .n_trigger = 1,
    .telemetry_id = 7, /* the next free strategy_telemetry_t id */
    .policy_id = 8,    /* the next free cartesian_goal_t policy id */
    .policy_name = NULL,
};
