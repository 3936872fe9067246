#include "pelvis_opt.h"

/* Gradient entries below this (m/m, m/rad) leave their variable where it is: its
 * breakpoints would lie beyond the fixed-point range and it barely moves r. */
#define A_EPS R(1e-3)
#define N_BREAK (2 * WB_N_VARS)

pelvis_opt_params_t pelvis_opt_default_params(void)
{
    pelvis_opt_params_t p;
    p.margin_m = R(0.01);
    p.tol_m = R(1e-4);
    p.max_iter = 30;
    return p;
}

real_t pelvis_constraint_violation(const pelvis_constraint_t *c, real_t r_m)
{
    if (r_lt(r_m, c->r_min_m)) {
        return r_sub(c->r_min_m, r_m);
    }
    if (r_gt(r_m, c->r_max_m)) {
        return r_sub(r_m, c->r_max_m);
    }
    return R_ZERO;
}

real_t pelvis_opt_distance(const wb_body_t *b, const wb_pelvis_t *u, vec3_t wrist_world)
{
    return vec3_norm(vec3_sub(whole_body_shoulder_world(b, u), wrist_world));
}

/* ∂r/∂u at u, with r = |S(u) − W|, and the diagonal of ∂²r/∂u²: translation rows are the unit
 * vector e from W to S (second derivatives (1 − e_i²)/r); for the yaw, with t = ∂S/∂yaw =
 * ẑ × (Rz(yaw)·waist_to_shoulder) and ∂²S/∂yaw² = −(s_x, s_y, 0):
 * ∂r/∂yaw = e·t, ∂²r/∂yaw² = (|t|² − (e·t)²)/r − e·(s_x, s_y, 0). */
static real_t distance_derivatives(const wb_body_t *b, const wb_pelvis_t *u, vec3_t w, real_t a[WB_N_VARS],
                                   real_t h[WB_N_VARS])
{
    frame_t base = whole_body_arm_base(b, u);
    vec3_t d = vec3_sub(base.p, w);
    real_t r = vec3_norm(d);
    bool ok = r_gt(r, R(1e-3));
    vec3_t e = ok ? vec3_scale(d, r_div(R_ONE, r)) : vec3_make(r_neg(R_ONE), R_ZERO, R_ZERO);
    real_t inv_r = ok ? r_div(R_ONE, r) : R_ZERO;
    vec3_t s = mat3_mul_vec(&base.R, b->waist_to_shoulder_m);
    vec3_t t = vec3_make(r_neg(s.x[1]), s.x[0], R_ZERO);
    for (int i = 0; i < 3; i++) {
        a[i] = e.x[i];
        h[i] = r_mul(r_sub(R_ONE, r_sq(e.x[i])), inv_r);
    }
    a[WB_YAW] = vec3_dot(e, t);
    real_t tt = r_add(r_sq(t.x[0]), r_sq(t.x[1]));
    real_t es = r_add(r_mul(e.x[0], s.x[0]), r_mul(e.x[1], s.x[1]));
    h[WB_YAW] = r_sub(r_mul(r_sub(tt, r_sq(a[WB_YAW])), inv_r), es);
    return r;
}

/* The weighted least-distance problem of one step: weights w_i > 0 and centre c_i. */
typedef struct {
    real_t w[WB_N_VARS];
    real_t c[WB_N_VARS];
    real_t lo[WB_N_VARS]; /* the pelvis box intersected with the trust region */
    real_t hi[WB_N_VARS];
} step_qp_t;

/* u(λ)_i = clamp(c_i + λ·a_i/w_i) (variables with |a_i| < A_EPS stay at c_i, clamped); returns a·u(λ). */
static real_t line_point(const real_t *a, const step_qp_t *q, real_t lambda, wb_pelvis_t *u)
{
    real_t phi = R_ZERO;
    for (int i = 0; i < WB_N_VARS; i++) {
        real_t v = q->c[i];
        if (r_ge(r_abs(a[i]), A_EPS)) {
            v = r_add(v, r_mul(lambda, r_div(a[i], q->w[i])));
        }
        v = r_clamp(v, q->lo[i], q->hi[i]);
        u->u[i] = v;
        phi = r_mac(a[i], v, phi);
    }
    return phi;
}

/*
 * argmin Σ w_i·(u_i − c_i)² subject to a·u = beta and lo ≤ u ≤ hi, exactly: the
 * Lagrange condition gives u(λ) above, a·u(λ) is continuous, piecewise linear and
 * non-decreasing in λ with its kinks where a variable meets a limit. Writes λ; returns
 * false (and the box point nearest to a·u = beta) when beta is outside a·u's range over the box.
 */
static bool solve_line_box(const real_t *a, const step_qp_t *q, real_t beta, wb_pelvis_t *u,
                           real_t *lambda_out)
{
    real_t bp[N_BREAK];
    int n = 0;
    *lambda_out = R_ZERO;
    for (int i = 0; i < WB_N_VARS; i++) {
        if (r_lt(r_abs(a[i]), A_EPS)) {
            continue;
        }
        real_t k = r_div(q->w[i], a[i]);
        bp[n++] = r_mul(r_sub(q->lo[i], q->c[i]), k);
        bp[n++] = r_mul(r_sub(q->hi[i], q->c[i]), k);
    }
    if (n == 0) {
        (void)line_point(a, q, R_ZERO, u);
        return false;
    }
    for (int i = 1; i < n; i++) { /* insertion sort of at most 8 values */
        real_t v = bp[i];
        int j = i - 1;
        while (j >= 0 && r_gt(bp[j], v)) {
            bp[j + 1] = bp[j];
            j--;
        }
        bp[j + 1] = v;
    }
    wb_pelvis_t tmp;
    real_t phi_prev = line_point(a, q, bp[0], &tmp);
    if (r_le(beta, phi_prev)) {
        *u = tmp;
        *lambda_out = bp[0];
        return r_ge(beta, r_sub(phi_prev, R(1e-6)));
    }
    for (int j = 1; j < n; j++) {
        real_t phi = line_point(a, q, bp[j], &tmp);
        if (r_ge(phi, beta)) {
            real_t dphi = r_sub(phi, phi_prev);
            real_t t = r_gt(dphi, R(1e-9)) ? r_div(r_sub(beta, phi_prev), dphi) : R_ZERO;
            real_t lambda = r_add(bp[j - 1], r_mul(r_clamp(t, R_ZERO, R_ONE), r_sub(bp[j], bp[j - 1])));
            (void)line_point(a, q, lambda, u);
            *lambda_out = lambda;
            return true;
        }
        phi_prev = phi;
    }
    *u = tmp; /* beta above the largest a·u over the box */
    *lambda_out = bp[n - 1];
    return r_le(beta, r_add(phi_prev, R(1e-6)));
}

static bool params_ok(const pelvis_opt_params_t *p)
{
    return r_isfinite(p->margin_m) && r_isfinite(p->tol_m) && !r_lt(p->margin_m, R_ZERO) && r_gt(p->tol_m, R_ZERO) &&
           p->max_iter >= 1 && p->max_iter <= PELVIS_OPT_MAX_ITER;
}

static pelvis_opt_status_t finish(pelvis_opt_result_t *res, pelvis_opt_result_t *r)
{
    if (res != 0) {
        *res = *r;
    }
    return r->status;
}

pelvis_opt_status_t pelvis_opt_solve(const wb_body_t *b, const pelvis_constraint_t *c, const pelvis_opt_params_t *p,
                                     const wb_pelvis_t *current, vec3_t wrist_world, wb_pelvis_t *out,
                                     pelvis_opt_result_t *res)
{
    pelvis_opt_result_t r = {0};
    r.status = PELVIS_OPT_BAD_INPUT;
    if (b == 0 || c == 0 || p == 0 || current == 0 || out == 0) {
        if (out != 0 && current != 0) {
            *out = *current;
        }
        return finish(res, &r);
    }
    *out = *current;
    if (!params_ok(p) || !whole_body_within_limits(b, current) || !r_isfinite(wrist_world.x[0]) ||
        !r_isfinite(wrist_world.x[1]) || !r_isfinite(wrist_world.x[2])) {
        return finish(res, &r);
    }
    if (!r_isfinite(c->r_min_m) || !r_isfinite(c->r_max_m) || !r_gt(c->r_min_m, R_ZERO) ||
        !r_lt(r_add(c->r_min_m, r_mul(R(2.0), p->margin_m)), c->r_max_m)) {
        r.status = PELVIS_OPT_BAD_CONSTRAINT;
        return finish(res, &r);
    }

    r.r_before_m = pelvis_opt_distance(b, current, wrist_world);
    r.r_after_m = r.r_before_m;
    r.r_goal_m = r.r_before_m;
    if (r_is_zero(pelvis_constraint_violation(c, r.r_before_m))) {
        r.status = PELVIS_OPT_OK; /* escapable or regular from here: the pelvis stays */
        return finish(res, &r);
    }
    real_t goal = r_gt(r.r_before_m, c->r_max_m) ? r_sub(c->r_max_m, p->margin_m) : r_add(c->r_min_m, p->margin_m);
    r.r_goal_m = goal;

    /* SQP with the Lagrangian's Hessian kept on its diagonal, in a trust region: the step
     * minimises Σ w_i·(u_i − u_c,i)² + μ/2·Σ h_i·(u_i − u_k,i)² on the linearised constraint,
     * inside the pelvis box intersected with |u_i − u_k,i| <= ρ/sqrt(w_i); μ is the previous
     * step's multiplier (μ = −2λ) and h the diagonal of ∂²r/∂u². Without the μ term this is the
     * plain Gauss–Newton projection, which converges only linearly when the lightly weighted yaw
     * takes a large step on a curved r; the trust region stops steps across a local minimum of
     * r near the box (an infeasible target) from bouncing. Both keep the step diagonal and
     * box-shaped, so it keeps its closed form. */
    real_t scale[WB_N_VARS];
    for (int i = 0; i < WB_N_VARS; i++) {
        scale[i] = r_div(R_ONE, r_sqrt(b->weight.u[i]));
    }
    wb_pelvis_t u = *current;
    real_t mu = R_ZERO;
    real_t rho = R(0.1);
    bool stalled = false;
    for (int k = 0; k < p->max_iter; k++) {
        real_t a[WB_N_VARS], h[WB_N_VARS];
        real_t dist = distance_derivatives(b, &u, wrist_world, a, h);
        real_t g = r_sub(dist, goal);
        real_t beta = r_sub(r_add(r_add(r_mul(a[0], u.u[0]), r_mul(a[1], u.u[1])),
                                  r_add(r_mul(a[2], u.u[2]), r_mul(a[3], u.u[3]))),
                            g);
        step_qp_t q;
        for (int i = 0; i < WB_N_VARS; i++) {
            /* keep each weight at least half its own (the Hessian may be negative, e.g. when the
             * shoulder is pushed away from a too-near target) */
            real_t extra = r_max(r_mul(R(0.5), r_mul(mu, h[i])), r_mul(R(-0.5), b->weight.u[i]));
            q.w[i] = r_add(b->weight.u[i], extra);
            q.c[i] = r_div(r_add(r_mul(b->weight.u[i], current->u[i]), r_mul(extra, u.u[i])), q.w[i]);
            real_t reach = r_mul(rho, scale[i]);
            q.lo[i] = r_max(b->lo.u[i], r_sub(u.u[i], reach));
            q.hi[i] = r_min(b->hi.u[i], r_add(u.u[i], reach));
        }
        wb_pelvis_t next;
        real_t lambda;
        bool lin_feasible = solve_line_box(a, &q, beta, &next, &lambda);
        real_t g_next = r_sub(pelvis_opt_distance(b, &next, wrist_world), goal);
        real_t step = R_ZERO;
        bool at_trust = false;
        for (int i = 0; i < WB_N_VARS; i++) {
            step = r_max(step, r_abs(r_sub(next.u[i], u.u[i])));
            at_trust = at_trust || (r_le(next.u[i], q.lo[i]) && r_gt(q.lo[i], b->lo.u[i])) ||
                       (r_ge(next.u[i], q.hi[i]) && r_lt(q.hi[i], b->hi.u[i]));
        }
        r.iterations = k + 1;
        if (r_lt(r_abs(g_next), r_abs(g)) || r_lt(r_abs(g_next), p->tol_m)) {
            u = next; /* accepted */
            /* the multiplier is only meaningful when the step met the linearised constraint freely */
            mu = (lin_feasible && !at_trust) ? r_clamp(r_mul(R(-2.0), lambda), R(-4.0), R(4.0)) : R_ZERO;
            if (at_trust) {
                rho = r_min(r_mul(R(2.0), rho), R(1.0));
            }
            if (r_lt(r_abs(g_next), p->tol_m) && r_lt(step, p->tol_m)) {
                break; /* on the constraint and no longer moving along it */
            }
            if (r_lt(step, R(1e-6))) {
                stalled = true; /* the box leaves no move: pinned at its point of least error */
                break;
            }
        } else {
            rho = r_mul(R(0.25), rho); /* rejected: a shorter step */
            mu = R_ZERO;
            if (r_lt(rho, p->tol_m)) {
                stalled = true; /* no step inside the box reduces the error: a local minimum of it */
                break;
            }
        }
    }
    *out = u;
    r.moved = true;
    r.r_after_m = pelvis_opt_distance(b, &u, wrist_world);
    r.violation_m = pelvis_constraint_violation(c, r.r_after_m);
    r.cost = whole_body_motion_cost(b, &u, current);
    for (int i = 0; i < WB_N_VARS; i++) {
        if (r_le(u.u[i], b->lo.u[i]) || r_ge(u.u[i], b->hi.u[i])) {
            r.at_bound |= 1u << i;
        }
    }
    if (r_is_zero(r.violation_m)) {
        r.status = PELVIS_OPT_OK;
    } else {
        /* infeasible when the distance error cannot be reduced further inside the box at first
         * order: every variable that could reduce it is on the limit that blocks it */
        real_t a[WB_N_VARS], h[WB_N_VARS];
        (void)distance_derivatives(b, &u, wrist_world, a, h);
        real_t sign = r_gt(r.r_after_m, goal) ? R_ONE : r_neg(R_ONE); /* reduce r (far) or increase it (near) */
        real_t pg = R_ZERO;
        for (int i = 0; i < WB_N_VARS; i++) {
            real_t dir = r_neg(r_mul(sign, a[i])); /* the direction of u_i that helps */
            bool blocked = (r_gt(dir, R_ZERO) && r_ge(u.u[i], b->hi.u[i])) || (r_lt(dir, R_ZERO) && r_le(u.u[i], b->lo.u[i]));
            if (!blocked) {
                pg = r_add(pg, r_sq(a[i]));
            }
        }
        r.status = (stalled || r_lt(pg, R(0.0025))) ? PELVIS_OPT_INFEASIBLE_LIMITS : PELVIS_OPT_NO_CONVERGENCE;
    }
    return finish(res, &r);
}

const char *pelvis_opt_strerror(pelvis_opt_status_t s)
{
    switch (s) {
    case PELVIS_OPT_OK:
        return "ok";
    case PELVIS_OPT_INFEASIBLE_LIMITS:
        return "infeasible: no pelvis within its limits brings the wrist into the constraint shell";
    case PELVIS_OPT_NO_CONVERGENCE:
        return "no convergence within the iteration limit";
    case PELVIS_OPT_BAD_INPUT:
        return "bad input (NULL, non-finite, current pelvis outside its limits, or bad parameters)";
    case PELVIS_OPT_BAD_CONSTRAINT:
        return "bad constraint (need 0 < r_min + 2*margin < r_max)";
    }
    return "unknown pelvis_opt status";
}
