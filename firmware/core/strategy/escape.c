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

const strategy_t strategy_escape = {
    .name = "escape",
    .needs = STRATEGY_PREPARE_PASS,
    .init = NULL,
    .prepare = escape_prepare,
    .cost = escape_cost,
};
