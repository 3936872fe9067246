#include <stddef.h>

#include "redundancy.h"

/* Joint rates under this (rad/s) do not constrain the path scaling. */
#define RED_TINY_RATE R(1e-6)
/* With |det J_sq| in S/JVEM's det line the hierarchy's rates may break the acceleration bounds by this
 * factor: at 1, the strategies could not steer off det → 0 and the solver stopped (wam7_default_gains_diagonal,
 * the admission property's random lines); without any, 11x q̈max set-point steps remained on
 * wam7_default_gains. */
#define RED_SINGULAR_ACCEL_SCALE R(3.0)

const char *redundancy_strerror(redundancy_error_t e)
{
    switch (e) {
    case RED_OK:
        return "ok";
    case RED_ERR_BAD_INPUT:
        return "bad input or parameters inconsistent with the model";
    case RED_ERR_KINEMATICS:
        return "kinematics failed";
    case RED_ERR_SINGULAR:
        return "square Jacobian singular (safe stop)";
    case RED_ERR_NO_CANDIDATE:
        return "no solvable candidate for the fixed joint (safe stop)";
    }
    return "unknown redundancy error";
}

void redundancy_params_default(redundancy_params_t *p)
{
    p->period_s = R(0.002);
    p->scheme = SCHEME_CLOSED_LOOP;
    p->fixed_joint = 3;
    p->task_dim = 6;
    p->gain_pos_1_s = R(10.0);
    p->gain_rot_1_s = R(10.0);
    p->error_clamp_m = R(0.01);
    p->error_clamp_rad = R(0.05);
    p->det_min = R(1e-5);
    p->candidates = 7;
    p->lookahead_s = R(0.2);
    p->fixed_rate_frac = R(0.5);
    p->fixed_accel_frac = R(0.5);
    p->feasible_rates = true;
    p->theta_pre_step_max_rad = R(0.004);
    p->search_reference = false;
    p->mode = HIER_MODE_RULE;
    p->free_strategy = strategy_find("ieo");
    p->default_policy = strategy_find("hold");
    /* each strategy's parameters: the defaults its file declares (strategy.h strategy_param_t) */
    strategy_params_default(p);
    p->limit_velocity_frac = R(0.8);
    p->limit_accel_frac = R(1.0);
    p->limit_position_margin_rad = R(0.02);
    p->n_regions = 0;
}

static bool pos(real_t x) { return r_isfinite(x) && r_gt(x, R_ZERO); }
static bool nonneg(real_t x) { return r_isfinite(x) && r_ge(x, R_ZERO); }
static bool frac(real_t x) { return pos(x) && r_le(x, R_ONE); }
static bool strat_ok(int i) { return i >= 0 && i < strategy_count && i < STRATEGY_MAX; }

redundancy_error_t redundancy_params_check(const chain_model_t *m, const redundancy_params_t *p)
{
    if (m == NULL || p == NULL || m->n_joints < 2 || m->n_joints > CHAIN_MAX_JOINTS) {
        return RED_ERR_BAD_INPUT;
    }
    bool ok = (p->task_dim == 3 || p->task_dim == 6) && m->n_joints == p->task_dim + 1 && p->fixed_joint >= 1 &&
              p->fixed_joint <= m->n_joints && pos(p->period_s) && nonneg(p->gain_pos_1_s) &&
              nonneg(p->gain_rot_1_s) && pos(p->error_clamp_m) && pos(p->error_clamp_rad) && nonneg(p->det_min) &&
              p->candidates >= 3 && p->candidates <= REDUNDANCY_MAX_CANDIDATES && (p->candidates % 2) == 1 &&
              nonneg(p->lookahead_s) && frac(p->fixed_rate_frac) && frac(p->fixed_accel_frac) &&
              pos(p->theta_pre_step_max_rad) && strat_ok(p->free_strategy) && strat_ok(p->default_policy) &&
              frac(p->limit_velocity_frac) &&
              frac(p->limit_accel_frac) && nonneg(p->limit_position_margin_rad) && p->n_regions >= 0 &&
              p->n_regions <= REDUNDANCY_MAX_REGIONS && (p->mode == HIER_MODE_RULE || p->mode == HIER_MODE_GEOMETRIC) &&
              (p->scheme == SCHEME_OPEN_LOOP || p->scheme == SCHEME_CLOSED_LOOP);
    int bad;
    /* every strategy's parameters against the ranges its file declares */
    ok = ok && strategy_params_check(p, m->n_joints, &bad);
    for (int r = 0; ok && r < p->n_regions; r++) {
        ok = strat_ok(p->region[r].policy) && nonneg(p->region[r].band_m);
    }
    return ok ? RED_OK : RED_ERR_BAD_INPUT;
}

void redundancy_reset(redundancy_state_t *st, const chain_model_t *m, const real_t *q0)
{
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        st->q_cmd[i] = (m != NULL && q0 != NULL && i < m->n_joints) ? q0[i] : R_ZERO;
        st->qd_cmd[i] = R_ZERO;
    }
    st->path_time_s = R_ZERO;
    st->t_s = R_ZERO;
    st->cycle = 0;
    hierarchy_reset(&st->hier);
}

/* v clamped to the norm max, n = |v| (known by the caller). */
static vec3_t clamp_norm_n(vec3_t v, real_t n, real_t max) { return r_gt(n, max) ? vec3_scale(v, r_div(max, n)) : v; }

static vec3_t clamp_norm(vec3_t v, real_t max) { return clamp_norm_n(v, vec3_norm(v), max); }

/* The fallback when singularity_measure refuses: w = sqrt(det(J_t·J_tᵀ)) over the task rows. */
static void measure_fallback(const kin_state_t *ks, int task_dim, int k, sing_measures_t *ms)
{
    mat_t jt;
    (void)mat_init(&jt, task_dim, ks->n);
    for (int r = 0; r < task_dim; r++) {
        for (int c = 0; c < ks->n; c++) {
            jt.a[r][c] = ks->J.a[r][c];
        }
    }
    ms->task_dim = task_dim;
    ms->manipulability = r_sqrt(mat_det_aat(&jt));
    ms->has_decoupled = false;
    ms->det_jw = R_ZERO;
    ms->has_upper = false;
    ms->upper_arm = R_ZERO;
    ms->wrist = R_ONE;
    ms->shoulder = R_ONE;
    ms->sw_distance = R_ZERO;
    ms->sw_distance_min = R_ZERO;
    ms->sw_distance_max = R_ZERO;
    ms->sw_margin = R_ZERO;
    ms->sw_rate_q4 = R_ONE;
    ms->fixed_joint = k;
    ms->det_square = R_ZERO;
}


/* Intersects [*lo, *hi] with the α-interval where c + α·b lies in [xlo, xhi];
 * returns false when no α can satisfy it (|b| tiny and c outside). */
static bool alpha_interval(real_t c, real_t b, real_t xlo, real_t xhi, real_t *lo, real_t *hi)
{
    if (r_lt(r_abs(b), RED_TINY_RATE)) {
        return r_ge(c, xlo) && r_le(c, xhi);
    }
    /* α ∈ [(xlo − c)/b, (xhi − c)/b] (ends swapped for b < 0); each division only when its bound can
     * tighten the interval (compared as (x − c) against lo·b, hi·b: no division far from a limit) */
    bool neg = r_lt(b, R_ZERO);
    real_t num_lo = r_sub(neg ? xhi : xlo, c); /* the lower bound's numerator */
    real_t num_hi = r_sub(neg ? xlo : xhi, c);
    real_t blo = r_mul(*lo, b);
    real_t bhi = r_mul(*hi, b);
    if (neg ? r_lt(num_lo, blo) : r_gt(num_lo, blo)) {
        *lo = r_max(*lo, r_div(num_lo, b));
    }
    if (neg ? r_gt(num_hi, bhi) : r_lt(num_hi, bhi)) {
        *hi = r_min(*hi, r_div(num_hi, b));
    }
    return true;
}

/* min(vmax, room/Δt, sqrt(brake2)), the division and the square root taken only when they can be
 * the smallest (room < vmax·Δt, brake2 < the bound so far squared; far from a limit neither is). */
static real_t braking_bound(real_t vmax, real_t room, real_t dt, real_t brake2)
{
    real_t v = r_lt(room, r_mul(vmax, dt)) ? r_min(vmax, r_div(room, dt)) : vmax;
    return r_lt(brake2, r_mul(v, v)) ? r_min(v, r_sqrt(brake2)) : v;
}

/* The velocity bounds of joint i: [−vneg, vpos] (rad/s), from the velocity
 * limit and the braking distance to each position limit. */
static void velocity_bounds(const chain_joint_t *jt, const redundancy_params_t *p, real_t q, real_t *vneg,
                            real_t *vpos)
{
    real_t acc = r_mul(p->limit_accel_frac, jt->qdd_max_rad_s2);
    real_t vmax = r_mul(p->limit_velocity_frac, jt->qd_max_rad_s);
    real_t room_hi = r_max(R_ZERO, r_sub(r_sub(jt->q_max_rad, p->limit_position_margin_rad), q));
    real_t room_lo = r_max(R_ZERO, r_sub(q, r_add(jt->q_min_rad, p->limit_position_margin_rad)));
    *vpos = braking_bound(vmax, room_hi, p->period_s, r_mul(r_add(acc, acc), room_hi));
    *vneg = braking_bound(vmax, room_lo, p->period_s, r_mul(r_add(acc, acc), room_lo));
}

/*
 * q̇ = c + α·b with c the self-motion (fixed joint's rate) and b the task
 * part: α is the largest value in [0, 1] keeping every joint inside its
 * velocity/position bounds and, if possible, its acceleration bounds. When
 * the self-motion alone breaks a velocity/position bound, α = 0 and the
 * self-motion is scaled down instead.
 */
redundancy_scale_t redundancy_path_scale(const chain_model_t *m, const redundancy_params_t *p, const real_t *q, const real_t *c,
                          const real_t *b, const real_t *qd_prev)
{
    redundancy_scale_t s = {R_ONE, R_ONE, 0, RED_LIMIT_NONE, false};
    real_t lo = R_ZERO;
    real_t hi = R_ONE;
    bool feasible = true;
    int n = m->n_joints;
    /* velocity and position first (they are safety limits) */
    for (int i = 0; i < n; i++) {
        real_t vneg;
        real_t vpos;
        velocity_bounds(&m->joint[i], p, q[i], &vneg, &vpos);
        real_t before = hi;
        feasible = alpha_interval(c[i], b[i], r_neg(vneg), vpos, &lo, &hi) && feasible;
        if (r_lt(hi, before)) {
            s.joint = i + 1;
            real_t vmax = r_mul(p->limit_velocity_frac, m->joint[i].qd_max_rad_s);
            s.reason = (r_lt(vpos, vmax) || r_lt(vneg, vmax)) ? RED_LIMIT_POSITION : RED_LIMIT_VELOCITY;
        }
    }
    if (!feasible || r_gt(lo, hi)) {
        /* the self-motion alone is too fast: no task motion, self-motion scaled */
        s.alpha = R_ZERO;
        real_t g_lo = R_ZERO;
        real_t g_hi = R_ONE;
        real_t zero = R_ZERO;
        for (int i = 0; i < n; i++) {
            real_t vneg;
            real_t vpos;
            velocity_bounds(&m->joint[i], p, q[i], &vneg, &vpos);
            (void)alpha_interval(zero, c[i], r_neg(vneg), vpos, &g_lo, &g_hi);
        }
        s.self_scale = r_clamp(g_hi, R_ZERO, R_ONE);
        s.reason = RED_LIMIT_POSITION;
        s.accel_violation = true;
        return s;
    }
    /* then acceleration, within what velocity/position allow */
    real_t alo = lo;
    real_t ahi = hi;
    int j_acc = 0;
    bool acc_ok = true;
    for (int i = 0; i < n; i++) {
        real_t da = r_mul(r_mul(p->limit_accel_frac, m->joint[i].qdd_max_rad_s2), p->period_s);
        real_t before = ahi;
        acc_ok = alpha_interval(c[i], b[i], r_sub(qd_prev[i], da), r_add(qd_prev[i], da), &alo, &ahi) && acc_ok;
        if (r_lt(ahi, before)) {
            j_acc = i + 1;
        }
    }
    if (acc_ok && r_le(alo, ahi)) {
        s.alpha = ahi;
        if (r_lt(ahi, hi)) {
            s.joint = j_acc;
            s.reason = RED_LIMIT_ACCELERATION;
        }
    } else {
        /* braking demanded beyond the acceleration limit: velocity/position win */
        s.accel_violation = true;
        s.alpha = r_clamp(alo, lo, hi);
        s.joint = j_acc;
        s.reason = RED_LIMIT_ACCELERATION;
    }
    s.alpha = r_clamp(s.alpha, R_ZERO, R_ONE);
    if (s.reason == RED_LIMIT_NONE || r_ge(s.alpha, R_ONE)) {
        s.joint = r_ge(s.alpha, R_ONE) ? 0 : s.joint;
        s.reason = r_ge(s.alpha, R_ONE) ? RED_LIMIT_NONE : s.reason;
    }
    return s;
}

/* Whether some α ∈ [0, 1] keeps q̇ = α·a + rate·s within [l_i, u_i] for every joint (the fixed joint k:
 * q̇_k = rate), with redundancy_path_scale's own interval arithmetic (alpha_interval), so the two agree. */
static bool rate_feasible(int n, int k, real_t rate, const real_t *a, const real_t *s, const real_t *l,
                          const real_t *u)
{
    real_t lo = R_ZERO;
    real_t hi = R_ONE;
    for (int i = 0; i < n; i++) {
        real_t c = i == k - 1 ? rate : r_mul(rate, s[i]);
        if (!alpha_interval(c, a[i], l[i], u[i], &lo, &hi)) {
            return false;
        }
    }
    return r_le(lo, hi);
}

/* Bisection steps for each end of the feasible rates: the window over 2^6, 0.5 mrad/s on the WAM. */
#define RED_FEASIBLE_BISECT 6
/* Golden-section steps at most for a feasible rate (it stops at the first): the window times 0.618^20. */
#define RED_FEASIBLE_GOLDEN 20
/* |α| bounds beyond this are as good as none (and stay inside Q12.20's range). */
#define RED_ALPHA_FAR R(1000.0)

/* num/den, clamped to ±RED_ALPHA_FAR without dividing when it would be beyond (den != 0). */
static real_t far_div(real_t num, real_t den)
{
    if (r_ge(r_abs(num), r_mul(r_abs(den), RED_ALPHA_FAR))) {
        bool neg = r_lt(num, R_ZERO) != r_lt(den, R_ZERO);
        return neg ? r_neg(RED_ALPHA_FAR) : RED_ALPHA_FAR;
    }
    return r_div(num, den);
}

/* How far a rate is from feasible: max(lo − hi, the worst miss of a joint without a task part) of the
 * α-interval of rate_feasible, <= 0 when feasible. Convex in the rate (a max of linear functions minus a
 * min of linear ones), so its minimum is found by golden section; task parts under 1e-3 rad/s count as
 * none here, with their α·a_i taken at its worst (a finder of a rate to start from: rate_feasible decides). */
static real_t rate_margin(int n, int k, real_t rate, const real_t *a, const real_t *s, const real_t *l,
                          const real_t *u)
{
    real_t lo = R_ZERO;
    real_t hi = R_ONE;
    real_t miss = r_neg(RED_ALPHA_FAR);
    for (int i = 0; i < n; i++) {
        real_t c = i == k - 1 ? rate : r_mul(rate, s[i]);
        if (r_lt(r_abs(a[i]), R(1e-3))) {
            real_t up = r_add(c, r_max(a[i], R_ZERO));
            real_t dn = r_add(c, r_min(a[i], R_ZERO));
            miss = r_max(miss, r_max(r_sub(l[i], dn), r_sub(up, u[i])));
            continue;
        }
        real_t x1 = far_div(r_sub(l[i], c), a[i]);
        real_t x2 = far_div(r_sub(u[i], c), a[i]);
        if (r_lt(a[i], R_ZERO)) {
            real_t t = x1;
            x1 = x2;
            x2 = t;
        }
        lo = r_max(lo, x1);
        hi = r_min(hi, x2);
    }
    return r_max(r_sub(lo, hi), miss);
}

/* The feasible rates within [w_lo, w_hi] (rate_feasible; an interval): its ends when feasible, else a
 * feasible rate (the middle, or the least infeasible one by golden section on rate_margin, with seed_ok:
 * the rate seed, known feasible, when the others are not), then each end by bisection. */
static bool feasible_within(int n, int k, const real_t *a, const real_t *s, const real_t *l, const real_t *u,
                            real_t w_lo, real_t w_hi, bool seed_ok, real_t seed, real_t *lo, real_t *hi)
{
    bool f_lo = rate_feasible(n, k, w_lo, a, s, l, u);
    bool f_hi = rate_feasible(n, k, w_hi, a, s, l, u);
    if (f_lo && f_hi) {
        *lo = w_lo;
        *hi = w_hi;
        return true;
    }
    real_t in = f_hi ? w_hi : w_lo;
    bool found = f_lo || f_hi;
    if (!found) {
        in = r_mul(R(0.5), r_add(w_lo, w_hi)); /* the last rate, in steady motion mostly feasible */
        found = rate_feasible(n, k, in, a, s, l, u);
    }
    if (!found && seed_ok) {
        in = seed;
        found = true;
    }
    if (!found) {
        /* the least infeasible rate (golden section on the convex rate_margin), feasible or none is */
        const real_t g = R(0.381966);
        real_t x0 = w_lo;
        real_t x3 = w_hi;
        real_t x1 = r_mac(g, r_sub(x3, x0), x0);
        real_t x2 = r_sub(x3, r_mul(g, r_sub(x3, x0)));
        real_t m1 = rate_margin(n, k, x1, a, s, l, u);
        real_t m2 = rate_margin(n, k, x2, a, s, l, u);
        for (int it = 0; it < RED_FEASIBLE_GOLDEN && r_gt(m1, R_ZERO) && r_gt(m2, R_ZERO); it++) {
            if (r_lt(m1, m2)) {
                x3 = x2;
                x2 = x1;
                m2 = m1;
                x1 = r_mac(g, r_sub(x3, x0), x0);
                m1 = rate_margin(n, k, x1, a, s, l, u);
            } else {
                x0 = x1;
                x1 = x2;
                m1 = m2;
                x2 = r_sub(x3, r_mul(g, r_sub(x3, x0)));
                m2 = rate_margin(n, k, x2, a, s, l, u);
            }
        }
        in = r_lt(m1, m2) ? x1 : x2;
        found = rate_feasible(n, k, in, a, s, l, u);
    }
    if (!found) {
        return false;
    }
    /* each end: bisection between the feasible rate and the range's end, keeping the feasible side */
    for (int side = 0; side < 2; side++) {
        bool f_end = side == 0 ? f_lo : f_hi;
        real_t f = in;
        real_t x = side == 0 ? w_lo : w_hi;
        for (int it = 0; it < RED_FEASIBLE_BISECT && !f_end; it++) {
            real_t mid = r_mul(R(0.5), r_add(x, f));
            if (rate_feasible(n, k, mid, a, s, l, u)) {
                f = mid;
            } else {
                x = mid;
            }
        }
        if (side == 0) {
            *lo = f_end ? w_lo : f;
        } else {
            *hi = f_end ? w_hi : f;
        }
    }
    return true;
}

/* redundancy_feasible_rates on the joints' velocity bounds [−vneg_i, vpos_i] (velocity_bounds, computed once
 * for the cycle's calls). */
static bool feasible_rates_vb(const chain_model_t *m, const redundancy_params_t *p, const real_t *vneg,
                              const real_t *vpos, const real_t *a, const real_t *s, const real_t *qd_prev,
                              real_t accel, real_t *lo, real_t *hi)
{
    const int n = m->n_joints;
    const int k = p->fixed_joint;
    real_t l[CHAIN_MAX_JOINTS];
    real_t u[CHAIN_MAX_JOINTS];
    for (int i = 0; i < n; i++) {
        l[i] = r_neg(vneg[i]);
        u[i] = vpos[i];
        if (r_gt(accel, R_ZERO)) {
            real_t da = r_mul(r_mul(r_mul(accel, p->limit_accel_frac), m->joint[i].qdd_max_rad_s2), p->period_s);
            l[i] = r_max(l[i], r_sub(qd_prev[i], da));
            u[i] = r_min(u[i], r_add(qd_prev[i], da));
        }
        if (r_gt(l[i], u[i])) {
            return false;
        }
    }
    if (r_gt(accel, R_ZERO)) {
        /* the fixed joint's own bounds (its reach this cycle) are the range searched */
        return feasible_within(n, k, a, s, l, u, l[k - 1], u[k - 1], false, R_ZERO, lo, hi);
    }
    /* the velocity bounds alone: the fixed joint's reach at its acceleration bound first (all the
     * hierarchy can use this cycle), then, when nothing there is feasible, its whole velocity range,
     * where rate 0 is (α = 0: every joint at rest is within its bounds) */
    real_t dl = r_mul(r_mul(p->limit_accel_frac, m->joint[k - 1].qdd_max_rad_s2), p->period_s);
    real_t r_lo = r_max(l[k - 1], r_sub(qd_prev[k - 1], dl));
    real_t r_hi = r_min(u[k - 1], r_add(qd_prev[k - 1], dl));
    if (r_le(r_lo, r_hi) && feasible_within(n, k, a, s, l, u, r_lo, r_hi, false, R_ZERO, lo, hi)) {
        return true;
    }
    return feasible_within(n, k, a, s, l, u, l[k - 1], u[k - 1], rate_feasible(n, k, R_ZERO, a, s, l, u), R_ZERO,
                           lo, hi);
}

/* The joints' velocity bounds at q (velocity_bounds), n values each. */
static void velocity_bounds_all(const chain_model_t *m, const redundancy_params_t *p, const real_t *q, real_t *vneg,
                                real_t *vpos)
{
    for (int i = 0; i < m->n_joints; i++) {
        velocity_bounds(&m->joint[i], p, q[i], &vneg[i], &vpos[i]);
    }
}

bool redundancy_feasible_rates(const chain_model_t *m, const redundancy_params_t *p, const real_t *q,
                               const real_t *a, const real_t *s, const real_t *qd_prev, real_t accel, real_t *lo,
                               real_t *hi)
{
    real_t vneg[CHAIN_MAX_JOINTS];
    real_t vpos[CHAIN_MAX_JOINTS];
    velocity_bounds_all(m, p, q, vneg, vpos);
    return feasible_rates_vb(m, p, vneg, vpos, a, s, qd_prev, accel, lo, hi);
}

static void hold_setpoints(const chain_model_t *m, redundancy_state_t *st, redundancy_setpoint_t *sp)
{
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        st->qd_cmd[i] = R_ZERO;
        sp->q[i] = i < m->n_joints ? st->q_cmd[i] : R_ZERO;
        sp->qd[i] = R_ZERO;
    }
}

static redundancy_error_t finish(redundancy_error_t e, redundancy_state_t *st, const redundancy_params_t *p,
                                 redundancy_telemetry_t *tm)
{
    if (tm != NULL) {
        tm->status = e;
        tm->cycle = st->cycle;
        tm->t_s = st->t_s;
        tm->path_time_s = st->path_time_s;
    }
    st->cycle++;
    st->t_s = r_add(st->t_s, p->period_s);
    return e;
}

redundancy_error_t redundancy_step(const chain_model_t *m, const redundancy_params_t *p, const traj_t *traj,
                                   redundancy_state_t *st, const redundancy_input_t *in, redundancy_setpoint_t *sp,
                                   redundancy_telemetry_t *tm)
{
    if (m == NULL || p == NULL || traj == NULL || st == NULL || sp == NULL ||
        redundancy_params_check(m, p) != RED_OK) {
        return RED_ERR_BAD_INPUT;
    }
    redundancy_telemetry_t tm_local;
    if (tm == NULL) {
        tm = &tm_local;
    }
    int n = m->n_joints;
    int k = p->fixed_joint;
    real_t dt = p->period_s;
    tm->path_scale = R_ONE;
    tm->scale_joint = 0;
    tm->scale_reason = RED_LIMIT_NONE;
    tm->accel_violation = false;
    tm->pos_error_m = R_ZERO;
    tm->rot_error_rad = R_ZERO;

    traj_sample_t ref;
    if (traj_sample(traj, st->path_time_s, &ref) != TRAJ_OK) {
        hold_setpoints(m, st, sp);
        return finish(RED_ERR_BAD_INPUT, st, p, tm);
    }
    if (traj->kind == TRAJ_JOINT) {
        for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
            st->q_cmd[i] = i < n ? ref.q[i] : R_ZERO;
            st->qd_cmd[i] = i < n ? ref.qd[i] : R_ZERO;
            sp->q[i] = st->q_cmd[i];
            sp->qd[i] = st->qd_cmd[i];
        }
        st->path_time_s = r_add(st->path_time_s, dt);
        return finish(RED_OK, st, p, tm);
    }

    bool closed = p->scheme == SCHEME_CLOSED_LOOP && in != NULL && in->q_meas != NULL;
    const real_t *q_base = closed ? in->q_meas : st->q_cmd;
    /* the caller's pass of q_meas when it made one (app_ctl's one kinematics pass per cycle) */
    kin_state_t ks_own;
    const kin_state_t *ksp = &ks_own;
    if (closed && in->ks_meas != NULL) {
        ksp = in->ks_meas;
    } else if (kinematics_compute(m, q_base, KIN_REF_TOOL, &ks_own) != KIN_OK) {
        hold_setpoints(m, st, sp);
        return finish(closed ? RED_ERR_BAD_INPUT : RED_ERR_KINEMATICS, st, p, tm);
    }

    /* ---- the twist to follow ---- */
    real_t v[6];
    vec3_t ep = vec3_sub(ref.pose.p, ksp->tool.p);
    vec3_t er = p->task_dim == 6 ? rot_error(&ref.pose.R, &ksp->tool.R) : vec3_zero();
    tm->pos_error_m = vec3_norm(ep);
    tm->rot_error_rad = vec3_norm(er);
    vec3_t lin = ref.v_m_s;
    vec3_t ang = ref.w_rad_s;
    if (p->scheme == SCHEME_CLOSED_LOOP) {
        lin = vec3_mac(clamp_norm_n(ep, tm->pos_error_m, p->error_clamp_m), p->gain_pos_1_s, lin);
        ang = vec3_mac(clamp_norm_n(er, tm->rot_error_rad, p->error_clamp_rad), p->gain_rot_1_s, ang);
    }
    for (int r = 0; r < 3; r++) {
        v[r] = lin.x[r];
        v[r + 3] = ang.x[r];
    }

    sq_factor_t f;
    sq_status_t sqs = square_jacobian_factor(&ksp->J, p->task_dim, k, p->det_min, &f);
    tm->det_square = f.det;
    sing_measures_t ms;
    if (singularity_measure(m, ksp, k, &ms) != SING_OK) {
        measure_fallback(ksp, p->task_dim, k, &ms);
    }
    tm->manipulability = ms.manipulability;
    if (sqs != SQ_OK) {
        hold_setpoints(m, st, sp);
        tm->theta_pre_rad = st->q_cmd[k - 1];
        tm->theta_pre_rate_rad_s = R_ZERO;
        return finish(sqs == SQ_SINGULAR ? RED_ERR_SINGULAR : RED_ERR_BAD_INPUT, st, p, tm);
    }

    /* ---- the square solve's rate basis: q̇(θ̇_k) = a + θ̇_k·s, two solves for the whole cycle ---- */
    real_t qd_task[CHAIN_MAX_JOINTS];
    real_t qd_self[CHAIN_MAX_JOINTS];
    bool basis = !p->search_reference && square_jacobian_basis(&f, v, qd_task, qd_self) == SQ_OK;

    /* ---- θ_pre: the hierarchy's rate for the fixed joint ---- */
    strategy_ctx_t ctx;
    ctx.qd_task = basis ? qd_task : NULL;
    ctx.qd_self = basis ? qd_self : NULL;
    ctx.model = m;
    ctx.params = p;
    ctx.n = n;
    ctx.k = k;
    ctx.ks = ksp;
    ctx.sq = &f;
    ctx.sing = &ms;
    ctx.v = v;
    ctx.q = q_base;
    ctx.qd_prev = st->qd_cmd;
    ctx.tau_ext_nm = in != NULL ? in->tau_ext_nm : NULL;
    ctx.prox = in != NULL ? in->prox : NULL;
    ctx.n_prox = in != NULL ? in->n_prox : 0;
    ctx.t_s = st->t_s;
    ctx.dt_s = dt;
    ctx.lookahead_s = p->lookahead_s;
    /* the rates the path scaling below can follow with every bound met (its velocity bounds are at the
     * commanded q, as its own); with J_sq near singular (S/JVEM's det line) the acceleration bounds
     * RED_SINGULAR_ACCEL_SCALE times wider: a singular J_sq stops the solver, and S/JVEM needs room to
     * steer away; none with them: the velocity bounds alone */
    ctx.rate_lo_rad_s = R_ZERO;
    ctx.rate_hi_rad_s = R_ZERO;
    bool near_singular = r_lt(r_abs(f.det), r_add(p->sjvem_det_threshold, p->sjvem_det_band));
    real_t acc_scale = near_singular ? RED_SINGULAR_ACCEL_SCALE : R_ONE;
    ctx.rate_bounded = false;
    if (basis && p->feasible_rates) {
        real_t vneg[CHAIN_MAX_JOINTS];
        real_t vpos[CHAIN_MAX_JOINTS];
        velocity_bounds_all(m, p, st->q_cmd, vneg, vpos);
        ctx.rate_bounded = feasible_rates_vb(m, p, vneg, vpos, qd_task, qd_self, st->qd_cmd, acc_scale,
                                             &ctx.rate_lo_rad_s, &ctx.rate_hi_rad_s) ||
                           feasible_rates_vb(m, p, vneg, vpos, qd_task, qd_self, st->qd_cmd, R_ZERO,
                                             &ctx.rate_lo_rad_s, &ctx.rate_hi_rad_s);
    }
    hierarchy_error_t he = hierarchy_select(&ctx, &st->hier, &tm->hier);
    tm->sing_class = tm->hier.sing_class;
    if (he != HIER_OK) {
        hold_setpoints(m, st, sp);
        tm->theta_pre_rad = st->q_cmd[k - 1];
        tm->theta_pre_rate_rad_s = R_ZERO;
        return finish(he == HIER_ERR_NO_CANDIDATE ? RED_ERR_NO_CANDIDATE : RED_ERR_BAD_INPUT, st, p, tm);
    }

    /* ---- the rest from the square solve, then the path scaling ----
     * q̇ = b + c: b = the task part (V with the fixed joint still), c = the
     * self-motion of the fixed joint's rate (V = 0). Only b is scaled by α,
     * so slowing the path never slows the self-motion the hierarchy chose. */
    real_t b[CHAIN_MAX_JOINTS];
    real_t c[CHAIN_MAX_JOINTS];
    real_t zero6[6] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    if (basis) {
        /* b = a, c = θ̇_k·s: the same two solves as below, by linearity */
        real_t rate = tm->hier.theta_rate_rad_s;
        for (int i = 0; i < n; i++) {
            b[i] = qd_task[i];
            c[i] = r_mul(rate, qd_self[i]);
        }
        c[k - 1] = rate;
        tm->hier.back_substitutions += 2;
    } else {
        if (square_jacobian_solve_factored(&f, R_ZERO, v, b) != SQ_OK ||
            square_jacobian_solve_factored(&f, tm->hier.theta_rate_rad_s, zero6, c) != SQ_OK) {
            hold_setpoints(m, st, sp);
            return finish(RED_ERR_SINGULAR, st, p, tm);
        }
        tm->hier.back_substitutions += 2;
    }
    tm->hier.solves += 2;
    redundancy_scale_t sc = redundancy_path_scale(m, p, st->q_cmd, c, b, st->qd_cmd);
    tm->path_scale = sc.alpha;
    tm->scale_joint = sc.joint;
    tm->scale_reason = sc.reason;
    tm->accel_violation = sc.accel_violation;
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        if (i < n) {
            st->qd_cmd[i] = r_add(r_mul(sc.alpha, b[i]), r_mul(sc.self_scale, c[i]));
            st->q_cmd[i] = r_mac(st->qd_cmd[i], dt, st->q_cmd[i]);
        } else {
            st->qd_cmd[i] = R_ZERO;
        }
        sp->q[i] = st->q_cmd[i];
        sp->qd[i] = st->qd_cmd[i];
    }
    tm->theta_pre_rad = st->q_cmd[k - 1];
    tm->theta_pre_rate_rad_s = st->qd_cmd[k - 1];
    st->path_time_s = r_mac(sc.alpha, dt, st->path_time_s);
    return finish(RED_OK, st, p, tm);
}

redundancy_error_t redundancy_solve_pose(const chain_model_t *m, int task_dim, int fixed_joint, const frame_t *target,
                                         const real_t *q_seed, int max_iter, real_t tol_m, real_t tol_rad,
                                         real_t *q_out)
{
    if (m == NULL || target == NULL || q_seed == NULL || q_out == NULL || (task_dim != 3 && task_dim != 6) ||
        m->n_joints != task_dim + 1 || fixed_joint < 1 || fixed_joint > m->n_joints) {
        return RED_ERR_BAD_INPUT;
    }
    real_t q[CHAIN_MAX_JOINTS];
    for (int i = 0; i < m->n_joints; i++) {
        q[i] = q_seed[i];
    }
    redundancy_error_t res = RED_ERR_NO_CANDIDATE;
    for (int it = 0; it <= max_iter; it++) {
        kin_state_t ks;
        if (kinematics_compute(m, q, KIN_REF_TOOL, &ks) != KIN_OK) {
            return RED_ERR_KINEMATICS;
        }
        vec3_t ep = vec3_sub(target->p, ks.tool.p);
        vec3_t er = task_dim == 6 ? rot_error(&target->R, &ks.tool.R) : vec3_zero();
        if (r_le(vec3_norm(ep), tol_m) && r_le(vec3_norm(er), tol_rad)) {
            res = RED_OK;
            break;
        }
        if (it == max_iter) {
            break;
        }
        /* bounded steps (0.1 m, 0.3 rad) keep Newton inside its basin */
        ep = clamp_norm(ep, R(0.1));
        er = clamp_norm(er, R(0.3));
        real_t v[6] = {ep.x[0], ep.x[1], ep.x[2], er.x[0], er.x[1], er.x[2]};
        real_t dq[CHAIN_MAX_JOINTS];
        if (square_jacobian_solve(&ks.J, task_dim, fixed_joint, R_ZERO, v, R(1e-9), dq, NULL) != SQ_OK) {
            return RED_ERR_SINGULAR;
        }
        for (int i = 0; i < m->n_joints; i++) {
            q[i] = r_add(q[i], dq[i]);
        }
    }
    for (int i = 0; i < m->n_joints; i++) {
        q_out[i] = q[i];
    }
    return res;
}
