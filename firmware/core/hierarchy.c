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
    case HIER_RULE_REGION:
        return "region";
    case HIER_RULE_DEFAULT_POLICY:
        return "default_policy";
    case HIER_RULE_PLUGIN:
        return "plugin";
    default:
        break;
    }
    /* the rules of the strategies' triggers: their declared names */
    const strategy_rule_t *d = strategy_rule_find(r);
    return d != NULL ? d->name : "unknown";
}

/* Line a is taken before line b: lower tier, then lower order, then table order. */
static bool line_before(hierarchy_line_t a, hierarchy_line_t b)
{
    const strategy_t *sa = strategy_table[a.strategy];
    const strategy_t *sb = strategy_table[b.strategy];
    if (sa->tier != sb->tier) {
        return sa->tier < sb->tier;
    }
    int oa = sa->trigger[a.trigger].order;
    int ob = sb->trigger[b.trigger].order;
    if (oa != ob) {
        return oa < ob;
    }
    return a.strategy != b.strategy ? a.strategy < b.strategy : a.trigger < b.trigger;
}

void hierarchy_reset(hierarchy_state_t *st)
{
    for (int i = 0; i < STRATEGY_MAX; i++) {
        st->s[i].theta_ref_rad = R_ZERO;
        st->s[i].t0_s = R_ZERO;
        st->s[i].grad = R_ZERO;
        for (int c = 0; c < 3; c++) {
            st->s[i].coef[c] = R_ZERO;
        }
        st->s[i].has_coef = false;
        st->s[i].active = false;
        for (int j = 0; j < CHAIN_MAX_JOINTS; j++) {
            st->s[i].memory[j] = R_ZERO;
        }
        st->s[i].t_mark_s = R_ZERO;
        st->s[i].mark_value = R_ZERO;
        st->s[i].mark_mu = R_ZERO;
        st->s[i].marked = false;
        st->s[i].held = false;
        st->s[i].self = i;
    }
    /* every trigger of the incident and prevention tiers, insertion-sorted (at most HIER_MAX_TRIGGERS) */
    st->n_lines = 0;
    for (int i = 0; i < strategy_count && i < STRATEGY_MAX; i++) {
        const strategy_t *s = strategy_table[i];
        if (s->tier == STRATEGY_TIER_POLICY) {
            continue;
        }
        for (int t = 0; t < s->n_trigger && t < STRATEGY_MAX_TRIGGERS; t++) {
            hierarchy_line_t l = {(signed char)i, (signed char)t};
            int j = st->n_lines;
            while (j > 0 && line_before(l, st->line[j - 1])) {
                st->line[j] = st->line[j - 1];
                j--;
            }
            st->line[j] = l;
            st->n_lines++;
        }
    }
}

real_t hierarchy_membership(real_t x, real_t threshold, real_t band) { return strategy_membership(x, threshold, band); }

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

/* The rate window reachable in one period (see hierarchy.h); yield: the torque rule is on. */
static void rate_window(const strategy_ctx_t *ctx, bool yield, real_t *lo, real_t *hi)
{
    const redundancy_params_t *p = ctx->params;
    const chain_joint_t *jt = &ctx->model->joint[ctx->k - 1];
    real_t theta = ctx->q[ctx->k - 1];
    real_t prev = ctx->qd_prev[ctx->k - 1];
    real_t a_frac = yield ? r_max(p->fixed_accel_frac, p->fcc_accel_frac) : p->fixed_accel_frac;
    real_t a = r_mul(a_frac, jt->qdd_max_rad_s2);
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
    if (ctx->rate_bounded) {
        /* the rates whose self-motion leaves the path scaling an α (every joint within its velocity and
         * acceleration bounds); out of reach this cycle: the window's end nearest to them */
        real_t flo = r_max(*lo, ctx->rate_lo_rad_s);
        real_t fhi = r_min(*hi, ctx->rate_hi_rad_s);
        if (r_le(flo, fhi)) {
            *lo = flo;
            *hi = fhi;
        } else {
            /* out of the strategies' reach (fixed_accel_frac): their nearest rate, as fast as the joint's
             * own acceleration bound (limit_accel_frac, which those rates already meet) allows */
            real_t x = r_lt(ctx->rate_hi_rad_s, *lo) ? ctx->rate_hi_rad_s : ctx->rate_lo_rad_s;
            real_t dl = r_mul(r_mul(p->limit_accel_frac, jt->qdd_max_rad_s2), ctx->dt_s);
            x = r_clamp(x, r_sub(prev, dl), r_add(prev, dl));
            *lo = x;
            *hi = x;
        }
    }
}

/* The exact look-ahead of one candidate: a full kinematics pass and LU at its q_h. */
static void lookahead_exact(const strategy_ctx_t *ctx, strategy_candidate_t *c)
{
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
    lookahead_exact(ctx, c);
}

bool hierarchy_candidates_reference(const strategy_ctx_t *ctx, real_t lo, real_t hi, int nc, unsigned lookahead,
                                    strategy_candidate_t *cand, int *kin_passes)
{
    real_t step = r_div(r_sub(hi, lo), r_from_int(nc - 1));
    bool any_ok = false;
    *kin_passes = 0;
    for (int j = 0; j < nc; j++) {
        eval_candidate(ctx, r_mac(step, r_from_int(j), lo), lookahead != 0, &cand[j]);
        if (lookahead) {
            (*kin_passes)++;
        }
        any_ok = any_ok || cand[j].ok;
    }
    return any_ok;
}

/*
 * The look-ahead values of every candidate from one kinematics pass at the
 * middle candidate's q_h,c: the candidates lie on the segment
 * q_h = q_h,c + e·d, e = rate − rate_c ∈ [−h, h] (h = half the window),
 * d = T_h·s (s = ctx->qd_self: the joints' motion per rad/s of the fixed
 * joint), so with the J-dot pass of the motion d (kinematics_motion)
 *   U(e) = U0 + U1·e + ½U2·e²   (U1, U2 from the link-COM velocities and
 *          accelerations: U = −Σ m_i g·c_i)
 *   det J_sq(e): the parabola through e = −h, 0, h of det(J + e·Jd + ½e²·Jdd).
 * Both are exact to second order in h·|d|. The window spans
 * 2·fixed_accel_frac·qdd_max·Δt of rate (0.016 rad/s on the WAM), so
 * h·|d| = 1.6 mrad·|s| at T_h = 0.2 s. When h·|d|_∞ exceeds
 * HIER_EXPAND_MAX_RAD or |d|_∞ exceeds HIER_EXPAND_MAX_DIR (a fast
 * self-motion next to a singularity of J_sq, where the expansion would not
 * hold, or the second derivatives leave the fixed-point range) every
 * candidate gets its own full pass instead, as in the reference. d is kept
 * per rad/s (not per half window) so that Q12.20 resolves U1 and U2.
 * Returns the kinematics passes spent.
 */
#define HIER_EXPAND_MAX_RAD R(0.02)
#define HIER_EXPAND_MAX_DIR R(8.0)

static int lookahead_expand(const strategy_ctx_t *ctx, strategy_candidate_t *cand, int nc, bool with_det)
{
    const chain_model_t *m = ctx->model;
    const redundancy_params_t *p = ctx->params;
    int jc = (nc - 1) / 2;
    real_t h = r_mul(R(0.5), r_sub(cand[nc - 1].rate, cand[0].rate));
    real_t d[CHAIN_MAX_JOINTS];
    bool small = true;
    for (int i = 0; i < ctx->n; i++) {
        d[i] = r_mul(ctx->lookahead_s, ctx->qd_self[i]);
        real_t ad = r_abs(d[i]);
        small = small && r_le(ad, HIER_EXPAND_MAX_DIR) && r_le(r_mul(h, ad), HIER_EXPAND_MAX_RAD);
    }
    if (!small) {
        for (int j = 0; j < nc; j++) {
            lookahead_exact(ctx, &cand[j]);
        }
        return nc;
    }
    kin_state_t ks;
    kin_error_t ke = with_det ? kinematics_compute(m, cand[jc].q_h, ctx->ks->ref, &ks)
                              : kinematics_compute_frames(m, cand[jc].q_h, ctx->ks->ref, &ks);
    if (ke != KIN_OK) {
        return 1;
    }
    kin_motion_t km;
    if (with_det) {
        kinematics_motion(&ks, d, &km);
    } else {
        kinematics_motion_links(&ks, d, &km); /* no J derivatives: the potential alone */
    }
    vec3_t g = dynamics_gravity_base(m);
    real_t u0 = R_ZERO; /* dynamics_potential_energy's sum, with the COMs the derivatives need anyway */
    real_t u1 = R_ZERO;
    real_t u2 = R_ZERO;
    for (int i = 1; i <= ctx->n; i++) {
        vec3_t v;
        vec3_t a;
        vec3_t com = dynamics_link_com(m, &ks, i);
        kinematics_point_motion(&ks, &km, i, com, &v, &a);
        real_t mi = m->joint[i - 1].mass_kg;
        u0 = r_sub(u0, r_mul(mi, vec3_dot(g, com)));
        u1 = r_sub(u1, r_mul(mi, vec3_dot(g, v)));
        u2 = r_sub(u2, r_mul(mi, vec3_dot(g, a)));
    }
    real_t d0 = with_det ? square_jacobian_det(&ks.J, NULL, NULL, R_ZERO, p->task_dim, ctx->k) : R_ZERO;
    real_t d1 = R_ZERO;
    real_t d2 = R_ZERO;
    if (with_det && r_gt(h, R_ZERO)) {
        real_t dp = square_jacobian_det(&ks.J, &km.Jd, &km.Jdd, h, p->task_dim, ctx->k);
        real_t dm = square_jacobian_det(&ks.J, &km.Jd, &km.Jdd, r_neg(h), p->task_dim, ctx->k);
        /* D(x) = d0 + d1·x + d2·x²: the parabola through (−1, dm), (0, d0), (1, dp) */
        d1 = r_mul(R(0.5), r_sub(dp, dm));
        d2 = r_sub(r_mul(R(0.5), r_add(dp, dm)), d0);
    }
    real_t half_u2 = r_mul(R(0.5), u2);
    real_t inv_jc = jc > 0 ? r_div(R_ONE, r_from_int(jc)) : R_ZERO;
    for (int j = 0; j < nc; j++) {
        real_t e = r_sub(cand[j].rate, cand[jc].rate);
        real_t x = r_mul(r_from_int(j - jc), inv_jc); /* e/h */
        cand[j].potential_h = r_mac(r_mac(half_u2, e, u1), e, u0);
        cand[j].det_h = r_abs(r_mac(r_mac(d2, x, d1), x, d0));
        cand[j].has_lookahead = cand[j].ok;
    }
    return 1;
}

bool hierarchy_candidates(const strategy_ctx_t *ctx, real_t lo, real_t hi, int nc, unsigned lookahead,
                          strategy_candidate_t *cand, int *kin_passes)
{
    if (ctx->qd_task == NULL || ctx->qd_self == NULL) {
        return hierarchy_candidates_reference(ctx, lo, hi, nc, lookahead, cand, kin_passes);
    }
    int n = ctx->n;
    real_t step = r_div(r_sub(hi, lo), r_from_int(nc - 1));
    *kin_passes = 0;
    bool ok = ctx->sq->status == SQ_OK;
    for (int j = 0; j < nc; j++) {
        strategy_candidate_t *c = &cand[j];
        c->rate = r_mac(step, r_from_int(j), lo);
        c->ok = ok && r_isfinite(c->rate);
        c->has_lookahead = false;
        c->det_h = R_ZERO;
        c->potential_h = R_ZERO;
        for (int i = 0; i < n; i++) {
            c->qd[i] = c->ok ? r_mac(c->rate, ctx->qd_self[i], ctx->qd_task[i]) : R_ZERO;
            c->q_h[i] = r_mac(c->qd[i], ctx->lookahead_s, ctx->q[i]);
        }
        c->qd[ctx->k - 1] = c->ok ? c->rate : R_ZERO; /* exactly the rate, as the one-solve path puts it */
        c->q_h[ctx->k - 1] = r_mac(c->qd[ctx->k - 1], ctx->lookahead_s, ctx->q[ctx->k - 1]);
        ok = ok && c->ok;
    }
    if (ok && lookahead != 0) {
        *kin_passes = lookahead_expand(ctx, cand, nc, (lookahead & STRATEGY_NEEDS_DET) != 0);
    }
    return ok;
}

/* A large cost for failed candidates (dimensionless; costs stay far below it). */
#define HIER_COST_FAIL R(1000.0)

static real_t best_rate(const strategy_t *s, const strategy_state_t *ss, const strategy_ctx_t *ctx,
                        const strategy_candidate_t *cand, int nc, real_t step)
{
    real_t cost[REDUNDANCY_MAX_CANDIDATES];
    int best = -1;
    bool all = s->costs != NULL && ctx->qd_task != NULL && ctx->qd_self != NULL;
    if (all) {
        s->costs(ss, ctx, cand, nc, cost);
    }
    for (int j = 0; j < nc; j++) {
        if (!cand[j].ok) {
            cost[j] = HIER_COST_FAIL;
        } else if (!all) {
            cost[j] = s->cost(ss, ctx, &cand[j]);
        }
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

/*
 * The lines of one tier in the rule's order: each takes its membership of the weight the lines above
 * leave (*rest, in/out); the first crisp rule that fires is reported, unless *crisp already holds one.
 * *first: no line has taken weight yet (the first takes its membership itself, so that one incident
 * line gives w = μ and rest = 1 − μ exactly). Returns the weight the tier took.
 */
static real_t weigh_tier(const strategy_ctx_t *ctx, const hierarchy_state_t *st, strategy_tier_t tier,
                         const strategy_measures_t *ms, real_t *rest, bool *first, bool *crisp,
                         hierarchy_result_t *out)
{
    real_t taken = R_ZERO;
    for (int l = 0; l < st->n_lines && l < HIER_MAX_TRIGGERS; l++) {
        int i = st->line[l].strategy;
        const strategy_t *s = strategy_table[i];
        if (s->tier != tier) {
            continue;
        }
        const strategy_trigger_t *tr = &s->trigger[st->line[l].trigger];
        int fired = -1;
        real_t mu = tr->membership(ctx, ms, ctx->params->strategy_param[i], &st->s[i], &fired);
        real_t w = *first ? mu : r_mul(*rest, mu);
        add_weight(out->weight, i, w);
        taken = *first ? w : r_add(taken, w);
        *rest = *first ? r_sub(R_ONE, mu) : r_mul(*rest, r_sub(R_ONE, mu));
        *first = false;
        if (!*crisp && fired >= 0 && fired < STRATEGY_TRIGGER_RULES && tr->rules[fired].name != NULL) {
            *crisp = true;
            out->rule = tr->rules[fired].rule;
            out->rule_def = &tr->rules[fired];
            out->rule_strategy = i;
        }
    }
    return taken;
}

/* Rule mode below the incident tier: the prevention tier's lines, then the free strategy takes the rest. */
static void weigh_rule(const strategy_ctx_t *ctx, const hierarchy_state_t *st, const strategy_measures_t *ms,
                       real_t rest_inc, bool crisp_inc, hierarchy_result_t *out)
{
    const redundancy_params_t *p = ctx->params;
    real_t rest = rest_inc;
    bool first = false;
    bool crisp = crisp_inc;
    (void)weigh_tier(ctx, st, STRATEGY_TIER_PREVENTION, ms, &rest, &first, &crisp, out);
    real_t mu_prev = r_sub(R_ONE, r_div(rest, r_max(rest_inc, R(1e-6))));
    add_weight(out->weight, p->free_strategy, rest);
    out->mu_prevention = mu_prev;
    if (!crisp) {
        out->rule = HIER_RULE_FREE;
    }
}

static void weigh_geometric(const strategy_ctx_t *ctx, real_t rest_inc, bool crisp_inc, hierarchy_result_t *out)
{
    const redundancy_params_t *p = ctx->params;
    vec3_t tool = ctx->ks->tool.p;
    vec3_t shoulder = ctx->ks->frame[0].p;
    real_t rest = rest_inc;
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

    out->rule = HIER_RULE_FREE;
    out->rule_def = NULL;
    out->rule_strategy = -1;

    /* ---- the compared values ---- */
    out->torque_ratio = R_ZERO;
    if (ctx->tau_ext_nm != NULL) {
        for (int i = 0; i < ctx->n; i++) {
            real_t a = r_abs(ctx->tau_ext_nm[i]);
            out->torque_ratio = r_max(out->torque_ratio, r_div(a, p->torque_freeing_max_nm[i]));
        }
    }
    out->proximity_min_m = HIER_FAR_M;
    if (ctx->prox != NULL) {
        int np = ctx->n_prox < STRATEGY_MAX_PROXIMITIES ? ctx->n_prox : STRATEGY_MAX_PROXIMITIES;
        for (int j = 0; j < np; j++) {
            out->proximity_min_m = r_min(out->proximity_min_m, ctx->prox[j].distance_m);
        }
    }
    /* the rate basis q̇ = a + rate·s (two solves for every rate of the cycle), unless the reference
     * search is asked for; the caller may hand it in (redundancy_step does) */
    strategy_ctx_t cx = *ctx;
    real_t qd_task[CHAIN_MAX_JOINTS];
    real_t qd_self[CHAIN_MAX_JOINTS];
    out->back_substitutions = 0;
    if (p->search_reference) {
        cx.qd_task = NULL;
        cx.qd_self = NULL;
    } else if (cx.qd_task == NULL || cx.qd_self == NULL) {
        out->back_substitutions += 2;
        if (square_jacobian_basis(ctx->sq, ctx->v, qd_task, qd_self) == SQ_OK) {
            cx.qd_task = qd_task;
            cx.qd_self = qd_self;
        } else {
            cx.qd_task = NULL; /* the reference path then reports the failing solves */
            cx.qd_self = NULL;
        }
    }
    ctx = &cx;
    real_t qd_nom[CHAIN_MAX_JOINTS];
    out->solves++;
    bool nom_ok;
    if (ctx->qd_self != NULL) {
        for (int i = 0; i < ctx->n; i++) {
            qd_nom[i] = r_mac(ctx->qd_prev[k - 1], ctx->qd_self[i], ctx->qd_task[i]);
        }
        qd_nom[k - 1] = ctx->qd_prev[k - 1];
        nom_ok = true;
    } else {
        out->back_substitutions++;
        nom_ok = square_jacobian_solve_factored(ctx->sq, ctx->qd_prev[k - 1], ctx->v, qd_nom) == SQ_OK;
    }
    if (nom_ok) {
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

    /* ---- weights: the incident tier's lines (both modes), then the prevention tier or the regions ---- */
    strategy_measures_t ms = {out->torque_ratio,   out->proximity_min_m, out->velocity_ratio, out->det_square,
                              out->limit_margin_rad, out->manipulability,  out->sing_class};
    int n_s = strategy_count < STRATEGY_MAX ? strategy_count : STRATEGY_MAX;
    for (int i = 0; i < n_s; i++) {
        if (strategy_table[i]->observe != NULL) {
            strategy_table[i]->observe(&st->s[i], ctx, &ms);
        }
    }
    real_t rest_inc = R_ONE;
    bool first = true;
    bool crisp_inc = false;
    out->mu_incident = weigh_tier(ctx, st, STRATEGY_TIER_INCIDENT, &ms, &rest_inc, &first, &crisp_inc, out);
    if (p->mode == HIER_MODE_GEOMETRIC) {
        weigh_geometric(ctx, rest_inc, crisp_inc, out);
    } else {
        weigh_rule(ctx, st, &ms, rest_inc, crisp_inc, out);
    }
    unsigned need_lookahead = 0;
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
                if (strategy_table[i]->needs & STRATEGY_PREPARE_PASS) {
                    out->kinematics_passes++;
                }
            }
            need_lookahead |= strategy_table[i]->needs & STRATEGY_NEEDS_LOOKAHEAD;
        }
        if (r_gt(out->weight[i], out->weight[out->active])) {
            out->active = i;
        }
    }

    /* ---- candidates ---- */
    real_t lo;
    real_t hi;
    rate_window(ctx, out->rule == HIER_RULE_FCC_TORQUE, &lo, &hi);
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
    out->lookahead_det = (need_lookahead & STRATEGY_NEEDS_DET) != 0;
    bool any_ok = hierarchy_candidates(ctx, lo, hi, nc, need_lookahead, cand, &passes);
    out->solves += nc;
    out->kinematics_passes += passes;
    if (ctx->qd_self == NULL) {
        out->back_substitutions += nc;
    }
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
