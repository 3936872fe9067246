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
 *
 * The contact's memory (not in the paper, whose rule is stateless): with an
 * unknown obstacle only τ_ext tells of it, and a stateless rule lets go as
 * soon as |τ_ext| falls to T_freeing, i.e. while the link still rests on the
 * obstacle at about that force (the better the estimate, the sooner:
 * docs/obstacles.md §5). So once the torque rule fired, the incident stays on
 * for torque_hold_s after the last cycle it fired, and the yield term uses the
 * joint torques of the incident's peak (τ_ext remembered per joint) instead of
 * the current estimate: the self-motion goes on moving the link off the
 * contact. Every cycle over the threshold restarts the hold; a firing after
 * the hold ran out is a fresh incident with its own torques.
 */
#include <stddef.h>

#include "strategy.h"

/* The torque line's membership this cycle: the largest of the joints' over their freeing thresholds. */
static real_t fcc_oa_torque_membership(const strategy_ctx_t *ctx)
{
    const redundancy_params_t *p = ctx->params;
    real_t mu_t = R_ZERO;
    for (int i = 0; i < ctx->n; i++) {
        real_t a = r_abs(ctx->tau_ext_nm[i]);
        mu_t = r_max(mu_t, strategy_membership(a, p->torque_freeing_max_nm[i], p->torque_band_nm));
    }
    return mu_t;
}

/* The torque rule's memory. An incident starts at a crisp firing (max_i |τ_ext,i|/T_i > 1) with no hold
 * running and lasts while the rule fires and for torque_hold_s after its last firing (held: only while there
 * is an estimate to watch). It remembers the torques of its cycle of largest ratio: at the peak the estimate
 * is the contact's (signal over noise and lag), while the torque of the last firing cycle is mostly the
 * observer's lag as the contact ends (its direction there can ask the self-motion back into the obstacle). */
static void fcc_oa_observe(strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_measures_t *m)
{
    const redundancy_params_t *p = ctx->params;
    bool was_on = s->marked;
    s->held = false;
    s->marked = false;
    if (ctx->tau_ext_nm == NULL) {
        return;
    }
    if (r_gt(m->torque_ratio, R_ONE)) {
        if (!was_on || r_gt(m->torque_ratio, s->mark_value)) {
            for (int i = 0; i < ctx->n; i++) {
                s->memory[i] = ctx->tau_ext_nm[i];
            }
            s->mark_value = m->torque_ratio;
        }
        s->mark_mu = fcc_oa_torque_membership(ctx);
        s->t_mark_s = ctx->t_s;
        s->marked = true;
        return;
    }
    real_t since = r_sub(ctx->t_s, s->t_mark_s);
    s->held = was_on && r_ge(since, R_ZERO) && r_lt(since, p->fcc_torque_hold_s);
    s->marked = s->held;
}

static real_t fcc_oa_cost(const strategy_state_t *s, const strategy_ctx_t *ctx, const strategy_candidate_t *c)
{
    const redundancy_params_t *p = ctx->params;
    const chain_model_t *m = ctx->model;
    real_t cost = R_ZERO;
    if (ctx->tau_ext_nm != NULL) {
        const real_t *tau = s->held ? s->memory : ctx->tau_ext_nm; /* held: yield to the remembered contact */
        for (int i = 0; i < ctx->n; i++) {
            real_t t = r_div(tau[i], p->torque_freeing_max_nm[i]);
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

/* The incident: the largest membership of an external torque over its freeing threshold or of a link
 * closer to an obstacle than the margin; the torque's crisp rule before the proximity's. During the
 * torque rule's hold (fcc_oa_observe) its rule fires and its membership is the one of the incident's last
 * firing cycle (1 in the crisp rule; in the fuzzy one about half, so the weight does not step up as the
 * torque falls through the threshold: the hold's end, out of the band, is the release's one step). */
static real_t fcc_oa_trigger(const strategy_ctx_t *ctx, const strategy_measures_t *m, const real_t *own,
                             const strategy_state_t *s, int *fired)
{
    (void)own;
    const redundancy_params_t *p = ctx->params;
    real_t mu_t = R_ZERO;
    if (s->held) {
        mu_t = s->mark_mu; /* the membership of the incident's last firing cycle */
    } else if (ctx->tau_ext_nm != NULL) {
        mu_t = fcc_oa_torque_membership(ctx);
    }
    real_t mu_p = R_ZERO;
    if (ctx->prox != NULL) {
        int np = ctx->n_prox < STRATEGY_MAX_PROXIMITIES ? ctx->n_prox : STRATEGY_MAX_PROXIMITIES;
        for (int j = 0; j < np; j++) {
            real_t d = ctx->prox[j].distance_m;
            mu_p = r_max(mu_p, strategy_membership(r_neg(d), r_neg(p->proximity_margin_m), p->proximity_band_m));
        }
    }
    bool torque = s->held || r_gt(m->torque_ratio, R_ONE);
    *fired = torque ? 0 : (r_lt(m->proximity_min_m, p->proximity_margin_m) ? 1 : -1);
    return r_max(mu_t, mu_p);
}

/* Defaults = config/controllers/default.ini; the paper gives no numbers (docs/redundancy.md). */
static const strategy_param_t fcc_oa_params[] = {
    STRATEGY_PARAM_FIELD("torque_freeing_max_nm", "N m", STRATEGY_PARAM_PER_JOINT, 3.0, STRATEGY_POSITIVE,
                         torque_freeing_max_nm),
    STRATEGY_PARAM_FIELD("torque_band_nm", "N m", STRATEGY_PARAM_REAL, 1.0, STRATEGY_NONNEG, torque_band_nm),
    STRATEGY_PARAM_FIELD("proximity_margin_m", "m", STRATEGY_PARAM_REAL, 0.05, STRATEGY_POSITIVE, proximity_margin_m),
    STRATEGY_PARAM_FIELD("proximity_band_m", "m", STRATEGY_PARAM_REAL, 0.02, STRATEGY_NONNEG, proximity_band_m),
    STRATEGY_PARAM_FIELD("default_theta_rad", "rad", STRATEGY_PARAM_REAL, 0.0, STRATEGY_ANY, fcc_default_theta_rad),
    STRATEGY_PARAM_FIELD("torque_hold_s", "s", STRATEGY_PARAM_REAL, 0.15, STRATEGY_BETWEEN(0.0, 10.0),
                         fcc_torque_hold_s),
    STRATEGY_PARAM_FIELD("accel_frac", "1", STRATEGY_PARAM_REAL, 1.0, STRATEGY_BETWEEN(0.0, 1.0), fcc_accel_frac),
};

static const strategy_trigger_t fcc_oa_triggers[] = {
    {10, {{HIER_RULE_FCC_TORQUE, "fcc_torque", 1}, {HIER_RULE_FCC_PROXIMITY, "fcc_proximity", 2}}, fcc_oa_trigger},
};

const strategy_t strategy_fcc_oa = {
    .name = "fcc_oa",
    .needs = 0,
    .init = NULL,
    .observe = fcc_oa_observe,
    .prepare = NULL,
    .cost = fcc_oa_cost,
    .param = fcc_oa_params,
    .n_param = (int)(sizeof fcc_oa_params / sizeof fcc_oa_params[0]),
    .tier = STRATEGY_TIER_INCIDENT,
    .trigger = fcc_oa_triggers,
    .n_trigger = 1,
    .telemetry_id = 0, /* strategy_telemetry_t STRATEGY_FCC_OA */
    .policy_id = 4,    /* cartesian_goal_t POLICY_FCC_OA */
    .policy_name = NULL,
};
