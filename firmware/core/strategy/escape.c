/*
 * Escape - low-computing escapable-singularity avoidance (Jeong & Lee 2022).
 *
 * When the full Jacobian nears a singularity that self-motion can leave
 * (singularity_classify: escapable), the fixed joint's rate is driven along
 * the self-motion that increases the manipulability w. No SVD: once per
 * cycle, one extra kinematics pass gives the one-sided finite difference
 *     g = (w(q + h·s) − w(q)) / h,   s = ∂q/∂θ_k of the self-motion
 * (s from the square solve with V = 0 and θ̇_k = 1, i.e. the null direction
 * of J through the fixed joint), and the target rate is gain·g:
 *     cost = (θ̇_k − gain·g)² / q̇max_k²   (dimensionless).
 */
#include <stddef.h>

#include "strategy.h"

static void escape_prepare(strategy_state_t *s, const strategy_ctx_t *ctx)
{
    const redundancy_params_t *p = ctx->params;
    real_t zero[6] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    real_t dir[CHAIN_MAX_JOINTS];
    real_t qp[CHAIN_MAX_JOINTS];
    s->grad = R_ZERO;
    if (ctx->qd_self != NULL) {
        for (int i = 0; i < ctx->n; i++) {
            dir[i] = ctx->qd_self[i]; /* the same solve, done once for the cycle */
        }
    } else if (square_jacobian_solve_factored(ctx->sq, R_ONE, zero, dir) != SQ_OK) {
        return;
    }
    for (int i = 0; i < ctx->n; i++) {
        qp[i] = r_mac(dir[i], p->escape_fd_step_rad, ctx->q[i]);
    }
    kin_state_t ks;
    sing_measures_t ms;
    if (kinematics_compute(ctx->model, qp, ctx->ks->ref, &ks) != KIN_OK ||
        singularity_measure(ctx->model, &ks, ctx->k, &ms) != SING_OK) {
        return;
    }
    s->grad = r_div(r_sub(ms.manipulability, ctx->sing->manipulability), p->escape_fd_step_rad);
}

static real_t escape_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    real_t target = r_mul(ctx->params->escape_gain, s->grad);
    return r_sq(r_div(r_sub(c->rate, target), ctx->model->joint[ctx->k - 1].qd_max_rad_s));
}

/* The last line of the prevention tier: w under its threshold, when the singularity is escapable
 * (classified by the hierarchy at the top of the band, so an inescapable rank loss is known before w
 * enters it). */
static real_t escape_trigger(const strategy_ctx_t *ctx, const strategy_measures_t *m, const real_t *own,
                             const strategy_state_t *s, int *fired)
{
    (void)s;
    (void)own;
    const redundancy_params_t *p = ctx->params;
    *fired = -1;
    if (!p->escape_enable || m->sing_class == SING_INESCAPABLE) {
        return R_ZERO;
    }
    if (r_lt(m->manipulability, p->escape_w_threshold)) {
        *fired = 0;
    }
    return strategy_membership(r_neg(m->manipulability), r_neg(p->escape_w_threshold), p->escape_w_band);
}

/* Defaults = config/controllers/default.ini (docs/redundancy.md). */
static const strategy_param_t escape_params[] = {
    STRATEGY_PARAM_FIELD("enable", "bool", STRATEGY_PARAM_BOOL, 1.0, STRATEGY_ANY, escape_enable),
    STRATEGY_PARAM_FIELD("w_threshold", "m^3", STRATEGY_PARAM_REAL, 0.005, STRATEGY_NONNEG, escape_w_threshold),
    STRATEGY_PARAM_FIELD("w_band", "m^3", STRATEGY_PARAM_REAL, 0.004, STRATEGY_NONNEG, escape_w_band),
    STRATEGY_PARAM_FIELD("gain", "rad^2/(s m^3)", STRATEGY_PARAM_REAL, 50.0, STRATEGY_NONNEG, escape_gain),
    STRATEGY_PARAM_FIELD("fd_step_rad", "rad", STRATEGY_PARAM_REAL, 0.01, STRATEGY_POSITIVE, escape_fd_step_rad),
};

static const strategy_trigger_t escape_triggers[] = {
    {40, {{HIER_RULE_ESCAPE, "escape", 4}, {HIER_RULE_FREE, NULL, 0}}, escape_trigger},
};

const strategy_t strategy_escape = {
    .name = "escape",
    .needs = STRATEGY_PREPARE_PASS,
    .init = NULL,
    .prepare = escape_prepare,
    .cost = escape_cost,
    .param = escape_params,
    .n_param = (int)(sizeof escape_params / sizeof escape_params[0]),
    .tier = STRATEGY_TIER_PREVENTION,
    .trigger = escape_triggers,
    .n_trigger = 1,
    .telemetry_id = 6, /* strategy_telemetry_t STRATEGY_ESCAPE */
    .policy_id = -1,   /* not a goal policy */
    .policy_name = NULL,
};
