#include <stddef.h>

#include "dynamics.h"
#include "hierarchy.h"

/* A distance reported when no proximity is given (m). */
#define HIER_FAR_M R(100.0)

const char *hierarchy_strerror(hierarchy_error_t e)
{
    switch (e) {
    case HIER_OK:
        return "ok";
    case HIER_ERR_BAD_INPUT:
        return "bad input";
    case HIER_ERR_NO_CANDIDATE:
        return "no candidate rate has a square solve";
    }
    return "unknown hierarchy error";
}

const char *hierarchy_rule_name(hierarchy_rule_t r)
{
    switch (r) {
    case HIER_RULE_FREE:
        return "free";
    case HIER_RULE_FCC_TORQUE:
        return "fcc_torque";
    case HIER_RULE_FCC_PROXIMITY:
        return "fcc_proximity";
    case HIER_RULE_SJVEM_VELOCITY:
        return "sjvem_velocity";
    case HIER_RULE_SJVEM_DET:
        return "sjvem_det";
    case HIER_RULE_MJAC_LIMIT:
        return "mjac_limit";
    case HIER_RULE_ESCAPE:
        return "escape";
    case HIER_RULE_REGION:
        return "region";
    case HIER_RULE_DEFAULT_POLICY:
        return "default_policy";
    }
    return "unknown";
}

void hierarchy_reset(hierarchy_state_t *st)
{
    for (int i = 0; i < STRATEGY_MAX; i++) {
        st->s[i].theta_ref_rad = R_ZERO;
        st->s[i].t0_s = R_ZERO;
        st->s[i].grad = R_ZERO;
        st->s[i].active = false;
    }
    st->idx_fcc_oa = strategy_find("fcc_oa");
    st->idx_sjvem = strategy_find("sjvem");
    st->idx_mjac = strategy_find("mjac");
    st->idx_escape = strategy_find("escape");
}

real_t hierarchy_membership(real_t x, real_t threshold, real_t band)
{
    if (!r_gt(band, R_ZERO)) {
        return r_gt(x, threshold) ? R_ONE : R_ZERO;
    }
    real_t u = r_clamp(r_add(r_div(r_sub(x, threshold), band), R(0.5)), R_ZERO, R_ONE);
    /* smoothstep 3u² − 2u³: zero slope at both ends, so weights start and stop gently */
    return r_mul(r_sq(u), r_sub(R(3.0), r_add(u, u)));
}

real_t hierarchy_region_distance(const region_t *r, vec3_t p, vec3_t shoulder)
{
    vec3_t d = vec3_sub(p, shoulder);
    switch (r->shape) {
    case REGION_BOX: {
        real_t m = r_sub(p.x[0], r->min_m.x[0]);
        for (int i = 0; i < 3; i++) {
            m = r_min(m, r_sub(p.x[i], r->min_m.x[i]));
            m = r_min(m, r_sub(r->max_m.x[i], p.x[i]));
        }
        return m;
    }
    case REGION_AZIMUTH: {
        real_t rxy = r_hypot(d.x[0], d.x[1]);
        real_t az = r_atan2(d.x[1], d.x[0]);
        real_t lo = r_wrap_pi(r_sub(az, r->az_min_rad));
        real_t hi = r_wrap_pi(r_sub(r->az_max_rad, az));
        return r_mul(rxy, r_min(lo, hi));
    }
    case REGION_SHELL: {
        real_t rr = vec3_norm(d);
        return r_min(r_sub(rr, r->r_min_m), r_sub(r->r_max_m, rr));
    }
    }
    return r_neg(HIER_FAR_M);
}

/* The rate window reachable in one period (see hierarchy.h). */
static void rate_window(const strategy_ctx_t *ctx, real_t *lo, real_t *hi)
{
    const redundancy_params_t *p = ctx->params;
    const chain_joint_t *jt = &ctx->model->joint[ctx->k - 1];
    real_t theta = ctx->q[ctx->k - 1];
    real_t prev = ctx->qd_prev[ctx->k - 1];
    real_t a = r_mul(p->fixed_accel_frac, jt->qdd_max_rad_s2);
    real_t v = r_min(r_mul(p->fixed_rate_frac, jt->qd_max_rad_s), r_div(p->theta_pre_step_max_rad, ctx->dt_s));
    real_t da = r_mul(a, ctx->dt_s);
    real_t room_hi = r_max(R_ZERO, r_sub(r_sub(jt->q_max_rad, p->limit_position_margin_rad), theta));
    real_t room_lo = r_max(R_ZERO, r_sub(theta, r_add(jt->q_min_rad, p->limit_position_margin_rad)));
    real_t vhi = r_min(v, r_sqrt(r_mul(r_add(a, a), room_hi)));
    real_t vlo = r_neg(r_min(v, r_sqrt(r_mul(r_add(a, a), room_lo))));
    real_t alo = r_sub(prev, da);
    real_t ahi = r_add(prev, da);
    *lo = r_max(alo, vlo);
    *hi = r_min(ahi, vhi);
    if (r_gt(*lo, *hi)) {
        /* the previous rate is outside the velocity bounds: brake as hard as allowed */
        real_t x = r_gt(alo, vhi) ? alo : ahi;
        *lo = x;
        *hi = x;
    }
}

static void eval_candidate(const strategy_ctx_t *ctx, real_t rate, bool lookahead, strategy_candidate_t *c)
{
    int n = ctx->n;
    c->rate = rate;
    c->has_lookahead = false;
    c->det_h = R_ZERO;
    c->potential_h = R_ZERO;
    c->ok = square_jacobian_solve_factored(ctx->sq, rate, ctx->v, c->qd) == SQ_OK;
    for (int i = 0; i < n; i++) {
        c->q_h[i] = r_mac(c->qd[i], ctx->lookahead_s, ctx->q[i]);
    }
    if (!c->ok || !lookahead) {
        return;
    }
    kin_state_t ks;
    sq_factor_t f;
    if (kinematics_compute(ctx->model, c->q_h, ctx->ks->ref, &ks) != KIN_OK) {
        return;
    }
    (void)square_jacobian_factor(&ks.J, ctx->params->task_dim, ctx->k, R_ZERO, &f);
    c->det_h = r_abs(f.det);
    c->potential_h = dynamics_potential_energy(ctx->model, &ks);
    c->has_lookahead = true;
}

bool hierarchy_candidates(const strategy_ctx_t *ctx, real_t lo, real_t hi, int nc, bool lookahead,
                          strategy_candidate_t *cand, int *kin_passes)
{
    real_t step = r_div(r_sub(hi, lo), r_from_int(nc - 1));
    bool any_ok = false;
    *kin_passes = 0;
    for (int j = 0; j < nc; j++) {
        eval_candidate(ctx, r_mac(step, r_from_int(j), lo), lookahead, &cand[j]);
        if (lookahead) {
            (*kin_passes)++;
        }
        any_ok = any_ok || cand[j].ok;
    }
    return any_ok;
}

/* A large cost for failed candidates (dimensionless; costs stay far below it). */
#define HIER_COST_FAIL R(1000.0)

static real_t best_rate(const strategy_t *s, const strategy_state_t *ss, const strategy_ctx_t *ctx,
                        const strategy_candidate_t *cand, int nc, real_t step)
{
    real_t cost[REDUNDANCY_MAX_CANDIDATES];
    int best = -1;
    for (int j = 0; j < nc; j++) {
        cost[j] = cand[j].ok ? s->cost(ss, ctx, &cand[j]) : HIER_COST_FAIL;
        if (best < 0 || r_lt(cost[j], cost[best])) {
            best = j;
        }
    }
    real_t rate = cand[best].rate;
    if (best > 0 && best < nc - 1 && cand[best - 1].ok && cand[best + 1].ok) {
        real_t c0 = cost[best - 1];
        real_t c1 = cost[best];
        real_t c2 = cost[best + 1];
        real_t den = r_add(r_sub(c0, r_add(c1, c1)), c2);
        if (r_gt(den, R_ZERO)) {
            real_t off = r_mul(R(0.5), r_div(r_sub(c0, c2), den));
            rate = r_mac(r_clamp(off, R(-0.5), R(0.5)), step, rate);
        }
    }
    return rate;
}

/* Adds w to the weight of strategy idx (ignored when idx is not in the table). */
static void add_weight(real_t *wt, int idx, real_t w)
{
    if (idx >= 0 && idx < strategy_count && idx < STRATEGY_MAX) {
        wt[idx] = r_add(wt[idx], w);
    }
}

static real_t min_limit_margin(const strategy_ctx_t *ctx)
{
    real_t m = R(1000.0);
    for (int i = 0; i < ctx->n; i++) {
        const chain_joint_t *jt = &ctx->model->joint[i];
        m = r_min(m, r_min(r_sub(ctx->q[i], jt->q_min_rad), r_sub(jt->q_max_rad, ctx->q[i])));
    }
    return m;
}

static void weigh_rule(const strategy_ctx_t *ctx, const hierarchy_state_t *st, real_t mu_inc, bool crisp_inc,
                       hierarchy_result_t *out)
{
    const redundancy_params_t *p = ctx->params;
    real_t mu_v = hierarchy_membership(out->velocity_ratio, p->sjvem_velocity_frac, p->sjvem_velocity_band_frac);
    /* the determinant is "bad" when small: compare −|det| with −threshold */
    real_t mu_d = hierarchy_membership(r_neg(out->det_square), r_neg(p->sjvem_det_threshold), p->sjvem_det_band);
    real_t mu_m = hierarchy_membership(r_neg(out->limit_margin_rad), r_neg(p->mjac_margin_rad), p->mjac_band_rad);
    real_t mu_e = R_ZERO;
    if (p->escape_enable && out->sing_class != SING_INESCAPABLE) {
        mu_e = hierarchy_membership(r_neg(out->manipulability), r_neg(p->escape_w_threshold), p->escape_w_band);
    }
    /* Inside the prevention tier, in priority order: S/JVEM on a failing
     * determinant (the square solve stops at det_min: a hard stop), MJAC (a
     * joint at its limit stalls the motion, which only self-motion away from
     * the limit undoes), S/JVEM on joint velocity (soft: the path scaling
     * keeps velocities legal anyway), escape. Each takes its membership of
     * what the tiers above leave. */
    real_t rest = r_sub(R_ONE, mu_inc);
    add_weight(out->weight, st->idx_fcc_oa, mu_inc);
    add_weight(out->weight, st->idx_sjvem, r_mul(rest, mu_d));
    rest = r_mul(rest, r_sub(R_ONE, mu_d));
    add_weight(out->weight, st->idx_mjac, r_mul(rest, mu_m));
    rest = r_mul(rest, r_sub(R_ONE, mu_m));
    add_weight(out->weight, st->idx_sjvem, r_mul(rest, mu_v));
    rest = r_mul(rest, r_sub(R_ONE, mu_v));
    add_weight(out->weight, st->idx_escape, r_mul(rest, mu_e));
    rest = r_mul(rest, r_sub(R_ONE, mu_e));
    real_t mu_prev = r_sub(R_ONE, r_div(rest, r_max(r_sub(R_ONE, mu_inc), R(1e-6))));
    add_weight(out->weight, p->free_strategy, rest);
    out->mu_prevention = mu_prev;
    if (!crisp_inc) {
        if (r_lt(out->det_square, p->sjvem_det_threshold)) {
            out->rule = HIER_RULE_SJVEM_DET;
        } else if (r_lt(out->limit_margin_rad, p->mjac_margin_rad)) {
            out->rule = HIER_RULE_MJAC_LIMIT;
        } else if (r_gt(out->velocity_ratio, p->sjvem_velocity_frac)) {
            out->rule = HIER_RULE_SJVEM_VELOCITY;
        } else if (p->escape_enable && out->sing_class != SING_INESCAPABLE &&
                   r_lt(out->manipulability, p->escape_w_threshold)) {
            out->rule = HIER_RULE_ESCAPE;
        } else {
            out->rule = HIER_RULE_FREE;
        }
    }
}

static void weigh_geometric(const strategy_ctx_t *ctx, const hierarchy_state_t *st, real_t mu_inc, bool crisp_inc,
                            hierarchy_result_t *out)
{
    const redundancy_params_t *p = ctx->params;
    vec3_t tool = ctx->ks->tool.p;
    vec3_t shoulder = ctx->ks->frame[0].p;
    real_t rest = r_sub(R_ONE, mu_inc);
    add_weight(out->weight, st->idx_fcc_oa, mu_inc);
    real_t best_mu = R_ZERO;
    int crisp_region = -1;
    for (int r = 0; r < p->n_regions && r < REDUNDANCY_MAX_REGIONS; r++) {
        real_t d = hierarchy_region_distance(&p->region[r], tool, shoulder);
        real_t mu = hierarchy_membership(d, R_ZERO, p->region[r].band_m);
        add_weight(out->weight, p->region[r].policy, r_mul(rest, mu));
        rest = r_mul(rest, r_sub(R_ONE, mu));
        if (r_gt(mu, best_mu)) {
            best_mu = mu;
            out->region = r;
        }
        if (crisp_region < 0 && r_gt(d, R_ZERO)) {
            crisp_region = r;
        }
    }
    add_weight(out->weight, p->default_policy, rest);
    out->mu_prevention = R_ZERO;
    if (!crisp_inc) {
        out->rule = crisp_region >= 0 ? HIER_RULE_REGION : HIER_RULE_DEFAULT_POLICY;
    }
}

hierarchy_error_t hierarchy_select(const strategy_ctx_t *ctx, hierarchy_state_t *st, hierarchy_result_t *out)
{
    if (ctx == NULL || st == NULL || out == NULL || ctx->model == NULL || ctx->params == NULL || ctx->ks == NULL ||
        ctx->sq == NULL || ctx->sing == NULL || ctx->q == NULL || ctx->qd_prev == NULL || ctx->v == NULL ||
        ctx->k < 1 || ctx->k > ctx->n || ctx->n > CHAIN_MAX_JOINTS) {
        return HIER_ERR_BAD_INPUT;
    }
    const redundancy_params_t *p = ctx->params;
    int k = ctx->k;
    for (int i = 0; i < STRATEGY_MAX; i++) {
        out->weight[i] = R_ZERO;
        out->proposal[i] = R_ZERO;
    }
    out->region = -1;
    out->solves = 0;
    out->kinematics_passes = 0;

    /* ---- the compared values ---- */
    real_t mu_t = R_ZERO;
    out->torque_ratio = R_ZERO;
    if (ctx->tau_ext_nm != NULL) {
        for (int i = 0; i < ctx->n; i++) {
            real_t a = r_abs(ctx->tau_ext_nm[i]);
            out->torque_ratio = r_max(out->torque_ratio, r_div(a, p->torque_freeing_max_nm[i]));
            mu_t = r_max(mu_t, hierarchy_membership(a, p->torque_freeing_max_nm[i], p->torque_band_nm));
        }
    }
    real_t mu_p = R_ZERO;
    out->proximity_min_m = HIER_FAR_M;
    if (ctx->prox != NULL) {
        int np = ctx->n_prox < STRATEGY_MAX_PROXIMITIES ? ctx->n_prox : STRATEGY_MAX_PROXIMITIES;
        for (int j = 0; j < np; j++) {
            real_t d = ctx->prox[j].distance_m;
            out->proximity_min_m = r_min(out->proximity_min_m, d);
            mu_p = r_max(mu_p, hierarchy_membership(r_neg(d), r_neg(p->proximity_margin_m), p->proximity_band_m));
        }
    }
    real_t mu_inc = r_max(mu_t, mu_p);
    out->mu_incident = mu_inc;
    bool crisp_inc = true;
    if (r_gt(out->torque_ratio, R_ONE)) {
        out->rule = HIER_RULE_FCC_TORQUE;
    } else if (r_lt(out->proximity_min_m, p->proximity_margin_m)) {
        out->rule = HIER_RULE_FCC_PROXIMITY;
    } else {
        crisp_inc = false;
    }
    real_t qd_nom[CHAIN_MAX_JOINTS];
    out->solves++;
    if (square_jacobian_solve_factored(ctx->sq, ctx->qd_prev[k - 1], ctx->v, qd_nom) == SQ_OK) {
        out->velocity_ratio = strategy_max_velocity_ratio(ctx->model, qd_nom);
    } else {
        out->velocity_ratio = R(100.0);
    }
    out->det_square = r_abs(ctx->sq->det);
    out->limit_margin_rad = min_limit_margin(ctx);
    out->manipulability = ctx->sing->manipulability;
    /* classified at the top of the escape band, so an inescapable rank loss is known before w enters it */
    sing_thresholds_t th = singularity_default_thresholds();
    th.w_min = r_mac(R(0.5), p->escape_w_band, p->escape_w_threshold);
    out->sing_class = singularity_classify(ctx->sing, &th);

    /* ---- weights ---- */
    if (p->mode == HIER_MODE_GEOMETRIC) {
        weigh_geometric(ctx, st, mu_inc, crisp_inc, out);
    } else {
        weigh_rule(ctx, st, mu_inc, crisp_inc, out);
    }
    int n_s = strategy_count < STRATEGY_MAX ? strategy_count : STRATEGY_MAX;
    bool need_lookahead = false;
    out->active = 0;
    for (int i = 0; i < n_s; i++) {
        bool on = r_gt(out->weight[i], R_ZERO);
        if (on && !st->s[i].active && strategy_table[i]->init != NULL) {
            strategy_table[i]->init(&st->s[i], ctx);
        }
        st->s[i].active = on;
        if (on) {
            if (strategy_table[i]->prepare != NULL) {
                strategy_table[i]->prepare(&st->s[i], ctx);
                out->kinematics_passes++;
            }
            if (strategy_table[i]->needs & STRATEGY_NEEDS_LOOKAHEAD) {
                need_lookahead = true;
            }
        }
        if (r_gt(out->weight[i], out->weight[out->active])) {
            out->active = i;
        }
    }

    /* ---- candidates ---- */
    real_t lo;
    real_t hi;
    rate_window(ctx, &lo, &hi);
    out->window_lo_rad_s = lo;
    out->window_hi_rad_s = hi;
    int nc = p->candidates;
    if (nc < 3) {
        nc = 3;
    }
    if (nc > REDUNDANCY_MAX_CANDIDATES) {
        nc = REDUNDANCY_MAX_CANDIDATES;
    }
    real_t step = r_div(r_sub(hi, lo), r_from_int(nc - 1));
    strategy_candidate_t cand[REDUNDANCY_MAX_CANDIDATES];
    int passes = 0;
    bool any_ok = hierarchy_candidates(ctx, lo, hi, nc, need_lookahead, cand, &passes);
    out->solves += nc;
    out->kinematics_passes += passes;
    if (!any_ok) {
        out->theta_rate_rad_s = r_clamp(R_ZERO, lo, hi);
        return HIER_ERR_NO_CANDIDATE;
    }

    /* ---- each strategy's choice, blended ---- */
    real_t rate = R_ZERO;
    real_t wsum = R_ZERO;
    for (int i = 0; i < n_s; i++) {
        if (!r_gt(out->weight[i], R_ZERO)) {
            continue;
        }
        out->proposal[i] = best_rate(strategy_table[i], &st->s[i], ctx, cand, nc, step);
        rate = r_mac(out->weight[i], out->proposal[i], rate);
        wsum = r_add(wsum, out->weight[i]);
    }
    if (r_gt(wsum, R_ZERO)) {
        rate = r_div(rate, wsum);
    }
    out->theta_rate_rad_s = r_clamp(rate, lo, hi);
    return HIER_OK;
}
