/*
 * Explicit policy - the redundant joint follows a function of time (Lau &
 * Wai §4, Policy 2 and Fig. 9: a sine injected into the redundant joint):
 *     θ*(t) = θ_ref + A·sin(2π f (t − t0))
 * with θ_ref and t0 captured when the policy becomes active (so it starts
 * from where the joint is, without a jump).
 * cost = ((θ_k,h − θ*(t + T_h)) / A)²  (dimensionless; A = 1 rad if A = 0).
 */
#include <stddef.h>

#include "strategy.h"

static void explicit_init(strategy_state_t *s, const strategy_ctx_t *ctx)
{
    s->theta_ref_rad = ctx->q[ctx->k - 1];
    s->t0_s = ctx->t_s;
}

static real_t explicit_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    const redundancy_params_t *p = ctx->params;
    real_t cycles = r_mul(p->explicit_frequency_hz, r_sub(r_add(ctx->t_s, ctx->lookahead_s), s->t0_s));
    real_t frac = r_sub(cycles, r_from_int(r_floor_int(cycles))); /* keeps the angle small in fixed point */
    real_t target = r_mac(p->explicit_amplitude_rad, r_sin(r_mul(R_TWO_PI, frac)), s->theta_ref_rad);
    real_t scale = r_gt(p->explicit_amplitude_rad, R_ZERO) ? p->explicit_amplitude_rad : R_ONE;
    return r_sq(r_div(r_sub(c->q_h[ctx->k - 1], target), scale));
}

/* Defaults = config/controllers/default.ini; a goal of policy sine sets both (app_ctl.c). */
static const strategy_param_t explicit_params[] = {
    STRATEGY_PARAM_FIELD("amplitude_rad", "rad", STRATEGY_PARAM_REAL, 0.3, STRATEGY_NONNEG, explicit_amplitude_rad),
    STRATEGY_PARAM_FIELD("frequency_hz", "Hz", STRATEGY_PARAM_REAL, 0.25, STRATEGY_NONNEG, explicit_frequency_hz),
};

const strategy_t strategy_explicit = {
    .name = "explicit",
    .needs = 0,
    .init = explicit_init,
    .prepare = NULL,
    .cost = explicit_cost,
    .param = explicit_params,
    .n_param = (int)(sizeof explicit_params / sizeof explicit_params[0]),
    .tier = STRATEGY_TIER_POLICY,
    .trigger = NULL,
    .n_trigger = 0,
    .telemetry_id = 4,     /* strategy_telemetry_t STRATEGY_EXPLICIT */
    .policy_id = 2,        /* cartesian_goal_t POLICY_SINE */
    .policy_name = "sine", /* the paper's Policy 2 */
};
