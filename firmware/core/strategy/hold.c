/*
 * Hold - Lau & Wai §4 Policy 1, "no explicit optimisation": the redundant
 * joint is held, i.e. its rate is brought to zero (within the acceleration
 * limit, so entering the policy never jumps).
 * cost = (θ̇_k / q̇max_k)²  (dimensionless).
 */
#include <stddef.h>

#include "strategy.h"

static real_t hold_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    (void)s;
    return r_sq(r_div(c->rate, ctx->model->joint[ctx->k - 1].qd_max_rad_s));
}

const strategy_t strategy_hold = {
    .name = "hold",
    .needs = 0,
    .init = NULL,
    .prepare = NULL,
    .cost = hold_cost,
    .param = NULL,
    .n_param = 0,
    .tier = STRATEGY_TIER_POLICY,
    .trigger = NULL,
    .n_trigger = 0,
    .telemetry_id = 5,      /* strategy_telemetry_t STRATEGY_FIXED */
    .policy_id = 1,         /* cartesian_goal_t POLICY_FIXED */
    .policy_name = "fixed", /* the paper's Policy 1 */
};
