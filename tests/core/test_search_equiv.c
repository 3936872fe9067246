/* The fast θ_pre search (issue 18: two square solves for every candidate by
 * linearity in the fixed joint's rate, one look-ahead kinematics pass plus a
 * second-order expansion along the self-motion through the J-dot pass, the
 * IEO kinetic energy as a quadratic in the rate) against the reference
 * search it replaces (params.search_reference: one square solve and one full
 * kinematics pass per candidate, the code before issue 18), on the 7-DOF
 * WAM with config/controllers/default.ini's parameters:
 *   - the parts: kinematics_motion against central differences of the
 *     Jacobian; square_jacobian_basis against one solve per rate;
 *     linalg_det_inplace against lu_factor's determinant;
 *   - one cycle from identical states on a servo-like random walk (and with
 *     S/JVEM's determinant term weighted): θ̇_pre, θ_pre and q̇ of both;
 *   - whole closed-loop runs of Lau & Wai's line at 0.5 m/s and of a path
 *     near the determinant threshold: the largest difference over the run.
 * The tolerances are stated next to each check (double / float / Q12.20).
 * In double the fast search is the reference's up to rounding where the
 * costs are exact (the IEO-only line: 2e-10 rad/s) and to the expansion's
 * third-order remainder where S/JVEM's look-ahead determinant decides
 * (1e-5 rad/s per cycle, 1e-3 of the rate window). In float and Q12.20 both
 * searches round at the level of the costs' differences between candidates,
 * so a cycle may pick another rate of the same window (0.016 rad/s wide);
 * the runs must still agree within 1e-3 rad (float) / 2e-3 rad (Q12.20) on
 * θ_pre and keep the same strategy timeline (Q12.20 with S/JVEM's
 * determinant deciding all along: 1e-2 rad, the determinant's differences
 * between candidates being a few LSB there). */
#include "test_support.h"

#include <stdio.h>
#include <string.h>

#include "hierarchy.h"
#include "redundancy.h"
#include "strategy/strategy.h"

#define PLATE_TO_SHOULDER_M 0.346

/* xorshift64*, uniform in [0, 1) */
static double urand(unsigned long long *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return (double)((*s * 0x2545F4914F6CDD1Dull) >> 11) * (1.0 / 9007199254740992.0);
}

static void test_motion_vs_finite_difference(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    unsigned long long s = 12345;
    double worst1 = 0, worst2 = 0, worst_va = 0;
    for (int t = 0; t < 50; t++) {
        real_t q[7], d[7], qp[7], qm[7];
        for (int i = 0; i < 7; i++) {
            double lo = r_to_double(m.joint[i].q_min_rad), hi = r_to_double(m.joint[i].q_max_rad);
            q[i] = r_from_double(lo + 0.1 + (hi - lo - 0.2) * urand(&s));
            d[i] = r_from_double(2 * urand(&s) - 1);
        }
        double h = TOL(1e-4, 1e-2, 2e-2);
        for (int i = 0; i < 7; i++) {
            qp[i] = r_add(q[i], r_mul(r_from_double(h), d[i]));
            qm[i] = r_sub(q[i], r_mul(r_from_double(h), d[i]));
        }
        kin_state_t k0, kp, km;
        assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &k0), KIN_OK);
        assert_int_equal(kinematics_compute(&m, qp, KIN_REF_TOOL, &kp), KIN_OK);
        assert_int_equal(kinematics_compute(&m, qm, KIN_REF_TOOL, &km), KIN_OK);
        kin_motion_t mo;
        kinematics_motion(&k0, d, &mo);
        for (int r = 0; r < 6; r++) {
            for (int c = 0; c < 7; c++) {
                double jp = r_to_double(kp.J.a[r][c]), jm = r_to_double(km.J.a[r][c]), j0 = r_to_double(k0.J.a[r][c]);
                worst1 = fmax(worst1, fabs((jp - jm) / (2 * h) - r_to_double(mo.Jd.a[r][c])));
                worst2 = fmax(worst2, fabs((jp - 2 * j0 + jm) / (h * h) - r_to_double(mo.Jdd.a[r][c])));
            }
        }
        /* the tool point's velocity and acceleration, and a COM's through kinematics_point_motion */
        for (int r = 0; r < 3; r++) {
            double pp = r_to_double(kp.tool.p.x[r]), pm = r_to_double(km.tool.p.x[r]), p0 = r_to_double(k0.tool.p.x[r]);
            worst_va = fmax(worst_va, fabs((pp - pm) / (2 * h) - r_to_double(mo.v_ref.x[r])));
            worst_va = fmax(worst_va, fabs((pp - 2 * p0 + pm) / (h * h) - r_to_double(mo.a_ref.x[r])));
        }
        vec3_t x0 = frame_apply(&k0.frame[4], vec3_make(R(0.01), R(0.02), R(0.03)));
        vec3_t xp = frame_apply(&kp.frame[4], vec3_make(R(0.01), R(0.02), R(0.03)));
        vec3_t xm = frame_apply(&km.frame[4], vec3_make(R(0.01), R(0.02), R(0.03)));
        vec3_t v, a;
        kinematics_point_motion(&k0, &mo, 4, x0, &v, &a);
        for (int r = 0; r < 3; r++) {
            double pp = r_to_double(xp.x[r]), pm = r_to_double(xm.x[r]), p0 = r_to_double(x0.x[r]);
            worst_va = fmax(worst_va, fabs((pp - pm) / (2 * h) - r_to_double(v.x[r])));
            worst_va = fmax(worst_va, fabs((pp - 2 * p0 + pm) / (h * h) - r_to_double(a.x[r])));
        }
    }
    /* the O(n) link velocities against the per-point sum over the joints, and the frames-only pass */
    double worst_lv = 0, worst_fr = 0;
    for (int t = 0; t < 50; t++) {
        real_t q[7], qd[7];
        for (int i = 0; i < 7; i++) {
            double lo = r_to_double(m.joint[i].q_min_rad), hi = r_to_double(m.joint[i].q_max_rad);
            q[i] = r_from_double(lo + (hi - lo) * urand(&s));
            qd[i] = r_from_double(2 * urand(&s) - 1);
        }
        kin_state_t ks, kf;
        assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
        assert_int_equal(kinematics_compute_frames(&m, q, KIN_REF_TOOL, &kf), KIN_OK);
        for (int i = 0; i <= 7; i++) {
            for (int r = 0; r < 3; r++) {
                worst_fr = fmax(worst_fr, fabs(r_to_double(ks.frame[i].p.x[r]) - r_to_double(kf.frame[i].p.x[r])));
            }
        }
        for (int r = 0; r < 3; r++) {
            worst_fr = fmax(worst_fr, fabs(r_to_double(ks.tool.p.x[r]) - r_to_double(kf.tool.p.x[r])));
        }
        vec3_t w[8], vo[8];
        kinematics_link_velocities(&ks, qd, w, vo);
        for (int i = 1; i <= 7; i++) {
            vec3_t x = frame_apply(&ks.frame[i], vec3_make(R(0.02), R(-0.01), R(0.05)));
            vec3_t vr = strategy_point_velocity(&ks, i, x, qd);
            vec3_t v = vec3_add(vo[i], vec3_cross(w[i], vec3_sub(x, ks.frame[i].p)));
            for (int r = 0; r < 3; r++) {
                worst_lv = fmax(worst_lv, fabs(r_to_double(v.x[r]) - r_to_double(vr.x[r])));
            }
        }
    }
    print_message("kinematics_motion vs central differences: |dJ| %.2g, |d2J| %.2g, point v/a %.2g; link velocities "
                  "vs the per-point sum %.2g m/s; frames-only pass vs the full one %.2g m\n",
                  worst1, worst2, worst_va, worst_lv, worst_fr);
    assert_true(worst_lv <= TOL(1e-12, 1e-5, 1e-4));
    assert_true(worst_fr == 0.0);
    /* double: O(h²) truncation ~1e-8 and rounding ε/h² ~ 2e-8 */
    assert_true(worst1 <= TOL(1e-6, 2e-3, 2e-3));
    assert_true(worst2 <= TOL(1e-5, 5e-2, 5e-2));
    assert_true(worst_va <= TOL(1e-5, 5e-2, 5e-2));
}

static void test_basis_and_det(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    unsigned long long s = 777;
    double worst_qd = 0, worst_det = 0;
    for (int t = 0; t < 200; t++) {
        real_t q[7];
        for (int i = 0; i < 7; i++) {
            double lo = r_to_double(m.joint[i].q_min_rad), hi = r_to_double(m.joint[i].q_max_rad);
            q[i] = r_from_double(lo + (hi - lo) * urand(&s));
        }
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
        sq_factor_t f;
        if (square_jacobian_factor(&ks.J, 6, 3, R(1e-3), &f) != SQ_OK) {
            continue;
        }
        real_t v[6];
        for (int i = 0; i < 6; i++) {
            v[i] = r_from_double(urand(&s) - 0.5);
        }
        real_t a[7], b[7], ref[7];
        assert_int_equal(square_jacobian_basis(&f, v, a, b), SQ_OK);
        assert_real_near(a[2], R_ZERO, 0.0);
        assert_real_near(b[2], R_ONE, 0.0);
        for (int j = 0; j < 5; j++) {
            real_t rate = r_from_double(2 * urand(&s) - 1);
            assert_int_equal(square_jacobian_solve_factored(&f, rate, v, ref), SQ_OK);
            for (int i = 0; i < 7; i++) {
                worst_qd = fmax(worst_qd, fabs(r_to_double(r_mac(rate, b[i], a[i])) - r_to_double(ref[i])));
            }
        }
        double d = r_to_double(square_jacobian_det(&ks.J, NULL, NULL, R_ZERO, 6, 3));
        worst_det = fmax(worst_det, fabs(d - r_to_double(f.det)));
    }
    print_message("basis: worst |a + r·s − solve(r)| %.2g rad/s; det: worst |Δ| %.2g\n", worst_qd, worst_det);
    assert_true(worst_qd <= TOL(1e-9, 1e-3, 2e-3));
    /* the same elimination as lu_factor: the same determinant */
    assert_true(worst_det <= TOL(0.0, 0.0, 0.0));
}

/* One cycle of both searches from the same state; returns the differences. */
typedef struct {
    double rate;  /* |Δθ̇_pre| (rad/s) */
    double theta; /* |Δθ_pre| (rad) */
    double qd;    /* max_i |Δq̇_i| (rad/s) */
    double det_h; /* largest relative difference of a candidate's |det J_sq(q_h)| */
    double u_h;   /* largest difference of a candidate's potential energy (J) */
} diff_t;

static void cycle_pair(const chain_model_t *m, const redundancy_params_t *p, const traj_t *tr,
                       const redundancy_state_t *st0, const real_t *qm, diff_t *d, redundancy_state_t *st_next)
{
    redundancy_params_t pr = *p;
    pr.search_reference = true;
    redundancy_state_t sa = *st0, sb = *st0;
    redundancy_input_t in = {.q_meas = qm};
    redundancy_setpoint_t spa, spb;
    redundancy_telemetry_t ta, tb;
    redundancy_error_t ea = redundancy_step(m, p, tr, &sa, &in, &spa, &ta);
    redundancy_error_t eb = redundancy_step(m, &pr, tr, &sb, &in, &spb, &tb);
    assert_int_equal(ea, eb);
    d->rate = fmax(d->rate, fabs(r_to_double(ta.theta_pre_rate_rad_s) - r_to_double(tb.theta_pre_rate_rad_s)));
    d->theta = fmax(d->theta, fabs(r_to_double(ta.theta_pre_rad) - r_to_double(tb.theta_pre_rad)));
    for (int i = 0; i < m->n_joints; i++) {
        d->qd = fmax(d->qd, fabs(r_to_double(spa.qd[i]) - r_to_double(spb.qd[i])));
    }
    if (ea == RED_OK) {
        assert_int_equal(ta.hier.rule, tb.hier.rule);
        assert_int_equal(ta.hier.solves, tb.hier.solves);
        assert_true(ta.hier.back_substitutions <= 2);
        assert_true(ta.hier.kinematics_passes <= tb.hier.kinematics_passes);
    }
    if (st_next != NULL) {
        *st_next = sa;
    }
}

static void params_wam7(chain_model_t *m, redundancy_params_t *p)
{
    ts_load_robot("wam7", m);
    m->base.p.x[2] = r_from_double(PLATE_TO_SHOULDER_M);
    redundancy_params_default(p);
}

/* The look-ahead values of every candidate, directly (hierarchy_candidates vs the reference). */
static void candidates_pair(const chain_model_t *m, const redundancy_params_t *p, const real_t *q, const real_t *v,
                            const real_t *qd_prev, diff_t *d)
{
    kin_state_t ks;
    assert_int_equal(kinematics_compute(m, q, KIN_REF_TOOL, &ks), KIN_OK);
    sq_factor_t f;
    if (square_jacobian_factor(&ks.J, 6, p->fixed_joint, p->det_min, &f) != SQ_OK) {
        return;
    }
    real_t a[7], b[7];
    assert_int_equal(square_jacobian_basis(&f, v, a, b), SQ_OK);
    strategy_ctx_t ctx;
    memset(&ctx, 0, sizeof ctx);
    ctx.model = m;
    ctx.params = p;
    ctx.n = 7;
    ctx.k = p->fixed_joint;
    ctx.ks = &ks;
    ctx.sq = &f;
    ctx.v = v;
    ctx.q = q;
    ctx.qd_prev = qd_prev;
    ctx.dt_s = p->period_s;
    ctx.lookahead_s = p->lookahead_s;
    real_t da = r_mul(r_mul(p->fixed_accel_frac, m->joint[p->fixed_joint - 1].qdd_max_rad_s2), p->period_s);
    real_t lo = r_sub(qd_prev[p->fixed_joint - 1], da), hi = r_add(qd_prev[p->fixed_joint - 1], da);
    strategy_candidate_t cr[REDUNDANCY_MAX_CANDIDATES], cf[REDUNDANCY_MAX_CANDIDATES];
    int pr, pf;
    assert_true(hierarchy_candidates_reference(&ctx, lo, hi, p->candidates, STRATEGY_NEEDS_LOOKAHEAD, cr, &pr));
    ctx.qd_task = a;
    ctx.qd_self = b;
    assert_true(hierarchy_candidates(&ctx, lo, hi, p->candidates, STRATEGY_NEEDS_LOOKAHEAD, cf, &pf));
    assert_int_equal(pr, p->candidates);
    assert_true(pf == 1 || pf == p->candidates); /* the exact fallback when the window spans too much motion */
    for (int j = 0; j < p->candidates; j++) {
        assert_true(cf[j].ok && cr[j].ok && cf[j].has_lookahead && cr[j].has_lookahead);
        double dr = r_to_double(cr[j].det_h);
        d->det_h = fmax(d->det_h, fabs(r_to_double(cf[j].det_h) - dr) / fmax(dr, 1e-3));
        d->u_h = fmax(d->u_h, fabs(r_to_double(cf[j].potential_h) - r_to_double(cr[j].potential_h)));
        for (int i = 0; i < 7; i++) {
            d->qd = fmax(d->qd, fabs(r_to_double(cf[j].qd[i]) - r_to_double(cr[j].qd[i])));
        }
    }
}

/* A servo-like walk: each configuration a cycle from a state in steady motion (previous command =
 * the task velocity of a 0.5 m/s line through the tool point), both searches from the same state. */
static void walk(const redundancy_params_t *p0, const char *name, diff_t *d, diff_t *dc, int *cycles, int *interior)
{
    chain_model_t m;
    redundancy_params_t p;
    params_wam7(&m, &p);
    p = *p0;
    unsigned long long s = 0x9E3779B97F4A7C15ull;
    real_t q[7] = {R(0.1), R(-1.0), R(0.2), R(1.5), R(0.3), R(0.6), R(0.1)};
    static const double dir[3] = {-0.53 / 0.787, -0.05 / 0.787, -0.58 / 0.787};
    *cycles = 0;
    *interior = 0;
    for (int c = 0; c < 400; c++) {
        for (int i = 0; i < 7; i++) {
            double lo = r_to_double(m.joint[i].q_min_rad) + 0.05, hi = r_to_double(m.joint[i].q_max_rad) - 0.05;
            double x = r_to_double(q[i]) + (2 * urand(&s) - 1) * 0.01;
            q[i] = r_from_double(fmin(fmax(x, lo), hi));
        }
        frame_t t;
        assert_int_equal(kinematics_fk(&m, q, &t), KIN_OK);
        frame_t a = t, b = t;
        for (int r = 0; r < 3; r++) {
            b.p.x[r] = r_add(t.p.x[r], r_from_double(0.3 * dir[r]));
        }
        traj_t tr;
        assert_int_equal(traj_line(&tr, &a, &b, R(0.5), R(1.0), R(1.0), R(2.0), false), TRAJ_OK);
        redundancy_state_t st;
        redundancy_reset(&st, &m, q);
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
        sq_factor_t f;
        real_t v[6] = {r_from_double(0.5 * dir[0]), r_from_double(0.5 * dir[1]), r_from_double(0.5 * dir[2]),
                       R_ZERO, R_ZERO, R_ZERO};
        if (square_jacobian_factor(&ks.J, 6, 3, p.det_min, &f) != SQ_OK) {
            continue;
        }
        (void)square_jacobian_solve_factored(&f, r_from_double(0.3 * (2 * urand(&s) - 1)), v, st.qd_cmd);
        /* sampled past the start (0.2 s into the ramp): the path moves */
        st.path_time_s = R(0.2);
        if (c % 8 == 0) {
            /* every 8th: the fixed joint's previous rate settled (the reference's choice fed back, at most
             * 60 times) so that the choice lies inside the window, where the costs' shape decides */
            for (int it = 0; it < 60; it++) {
                redundancy_params_t pr = p;
                pr.search_reference = true;
                redundancy_state_t sr = st;
                redundancy_input_t in = {.q_meas = q};
                redundancy_setpoint_t sp;
                redundancy_telemetry_t tm;
                if (redundancy_step(&m, &pr, &tr, &sr, &in, &sp, &tm) != RED_OK) {
                    break;
                }
                double r = r_to_double(tm.hier.theta_rate_rad_s);
                st.qd_cmd[2] = tm.hier.theta_rate_rad_s;
                if (r > r_to_double(tm.hier.window_lo_rad_s) + 1e-6 && r < r_to_double(tm.hier.window_hi_rad_s) - 1e-6) {
                    (*interior)++;
                    break;
                }
            }
        }
        cycle_pair(&m, &p, &tr, &st, q, d, NULL);
        candidates_pair(&m, &p, q, v, st.qd_cmd, dc);
        (*cycles)++;
    }
    print_message("%s: %d cycles (%d settled inside the window); step: |dtheta_rate| %.2g rad/s, |dtheta_pre| %.2g rad, |dqd| %.2g rad/s; "
                  "candidates: det_h rel %.2g, U_h %.2g J, qd %.2g rad/s\n",
                  name, *cycles, *interior, d->rate, d->theta, d->qd, dc->det_h, dc->u_h, dc->qd);
}

static void test_walk_default(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    params_wam7(&m, &p);
    diff_t d = {0, 0, 0, 0, 0}, dc = {0, 0, 0, 0, 0};
    int n, ni;
    walk(&p, "walk, default.ini", &d, &dc, &n, &ni);
    assert_true(n >= 300);
    assert_true(ni >= 10);
    assert_true(d.rate <= TOL(1e-6, 2e-3, 5e-3));
    assert_true(d.theta <= TOL(1e-8, 1e-5, 2e-5));
    /* Q12.20: both searches round, and a cycle may pick the neighbouring rate in the same window
     * (0.016 rad/s wide): q̇ then differs by up to about the window (0.0089 rad/s measured with
     * default.ini's gain 10 1/s and 0.8 of the velocity limits) */
    assert_true(d.qd <= TOL(1e-6, 2e-3, 1.5e-2));
    assert_true(dc.det_h <= TOL(1e-6, 1e-3, 5e-2));
    assert_true(dc.u_h <= TOL(1e-6, 1e-3, 5e-3));
    /* S/JVEM with its determinant term weighted everywhere: the look-ahead |det J_sq| decides */
    p.sjvem_det_threshold = R(0.3);
    p.sjvem_det_band = R(0.2);
    diff_t e = {0, 0, 0, 0, 0}, ec = {0, 0, 0, 0, 0};
    walk(&p, "walk, S/JVEM det weighted", &e, &ec, &n, &ni);
    assert_true(ni >= 5);
    assert_true(e.rate <= TOL(1e-6, 2e-3, 5e-3));
    assert_true(e.theta <= TOL(1e-8, 1e-5, 2e-5));
    assert_true(e.qd <= TOL(1e-6, 2e-3, 5e-3));
}

/* Whole closed-loop runs, each search on its own: the largest differences of θ_pre and q̇. */
static void run_both(const chain_model_t *m, const redundancy_params_t *p, const frame_t *from, const frame_t *to,
                     const real_t *q0, double speed, int steps, const char *name, double *d_theta, double *d_qd,
                     double *d_cycle)
{
    redundancy_params_t pr = *p;
    pr.search_reference = true;
    traj_t tr;
    assert_int_equal(traj_line(&tr, from, to, r_from_double(speed), R(1.0), R(1.0), R(2.0), false), TRAJ_OK);
    static redundancy_state_t sa, sb;
    redundancy_reset(&sa, m, q0);
    redundancy_reset(&sb, m, q0);
    *d_theta = 0;
    *d_qd = 0;
    *d_cycle = 0;
    int changes_a = 0, changes_b = 0, last_a = -1, last_b = -1, interior = 0;
    for (int s = 0; s < steps; s++) {
        real_t qa[7], qb[7];
        memcpy(qa, sa.q_cmd, sizeof qa);
        memcpy(qb, sb.q_cmd, sizeof qb);
        redundancy_input_t ia = {.q_meas = qa}, ib = {.q_meas = qb};
        redundancy_setpoint_t spa, spb;
        redundancy_telemetry_t ta, tb;
        /* per cycle: the fast search from the reference run's own state */
        diff_t pc = {0, 0, 0, 0, 0};
        cycle_pair(m, p, &tr, &sb, qb, &pc, NULL);
        *d_cycle = fmax(*d_cycle, pc.rate);
        redundancy_error_t ea = redundancy_step(m, p, &tr, &sa, &ia, &spa, &ta);
        redundancy_error_t eb = redundancy_step(m, &pr, &tr, &sb, &ib, &spb, &tb);
        assert_int_equal(ea, RED_OK);
        assert_int_equal(eb, RED_OK);
        *d_theta = fmax(*d_theta, fabs(r_to_double(ta.theta_pre_rad) - r_to_double(tb.theta_pre_rad)));
        for (int i = 0; i < 7; i++) {
            *d_qd = fmax(*d_qd, fabs(r_to_double(spa.qd[i]) - r_to_double(spb.qd[i])));
        }
        double r = r_to_double(tb.hier.theta_rate_rad_s);
        interior += r > r_to_double(tb.hier.window_lo_rad_s) + 1e-6 && r < r_to_double(tb.hier.window_hi_rad_s) - 1e-6;
        changes_a += ta.hier.active != last_a;
        changes_b += tb.hier.active != last_b;
        last_a = ta.hier.active;
        last_b = tb.hier.active;
    }
    print_message("%s: %d cycles (%d with the rate inside the window); per cycle (same state) max |dtheta_rate| "
                  "%.2g rad/s; over the run max |dtheta_pre| %.2g rad, max |dqd| %.2g rad/s, strategy changes %d vs %d\n",
                  name, steps, interior, *d_cycle, *d_theta, *d_qd, changes_a, changes_b);
    assert_int_equal(changes_a, changes_b);
}

/* Lau & Wai's line on the 7-DOF WAM (orientation held) and its start configuration q0. */
static void lau_wai_line_wam7(chain_model_t *m, redundancy_params_t *p, frame_t *from, frame_t *to, real_t q0[7])
{
    params_wam7(m, p);
    real_t seed[7] = {R(0.52), R(0.45), R(0.0), R(1.7), R(-1.2), R(1.2), R(0.0)};
    frame_t fs;
    assert_int_equal(kinematics_fk(m, seed, &fs), KIN_OK);
    *from = (frame_t){fs.R, vec3_make(R(0.52), R(0.30), R(0.67))};
    *to = (frame_t){fs.R, vec3_make(R(-0.01), R(0.25), R(0.09))};
    assert_int_equal(redundancy_solve_pose(m, 6, 3, from, seed, 50, R(1e-6), R(1e-5), q0), RED_OK);
}

/* The controller's one kinematics pass per cycle (app_ctl: redundancy_input_t.ks_meas): a step given
 * the caller's kinematics of q_meas computes exactly what it computes from q_meas alone, and it really
 * reads the given pass (a pass of another configuration changes the set-points). */
static void test_shared_kinematics(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    frame_t from, to;
    real_t q0[7];
    lau_wai_line_wam7(&m, &p, &from, &to, q0);
    traj_t tr;
    assert_int_equal(traj_line(&tr, &from, &to, R(0.5), R(1.0), R(1.0), R(2.0), false), TRAJ_OK);
    static redundancy_state_t sa, sb, sc;
    redundancy_reset(&sa, &m, q0);
    redundancy_reset(&sb, &m, q0);
    redundancy_reset(&sc, &m, q0);
    double d_other = 0;
    for (int s = 0; s < 600; s++) {
        real_t qa[7], qb[7], qo[7];
        memcpy(qa, sa.q_cmd, sizeof qa);
        memcpy(qb, sb.q_cmd, sizeof qb);
        memcpy(qo, sc.q_cmd, sizeof qo);
        qo[1] = r_add(qo[1], R(0.01)); /* a pass of another configuration than q_meas */
        kin_state_t kb, ko;
        assert_int_equal(kinematics_compute(&m, qb, KIN_REF_TOOL, &kb), KIN_OK);
        assert_int_equal(kinematics_compute(&m, qo, KIN_REF_TOOL, &ko), KIN_OK);
        real_t qc[7];
        memcpy(qc, sc.q_cmd, sizeof qc);
        redundancy_input_t ia = {.q_meas = qa}, ib = {.q_meas = qb, .ks_meas = &kb}, ic = {.q_meas = qc, .ks_meas = &ko};
        redundancy_setpoint_t spa, spb, spc;
        redundancy_telemetry_t ta, tb, tc;
        assert_int_equal(redundancy_step(&m, &p, &tr, &sa, &ia, &spa, &ta), RED_OK);
        assert_int_equal(redundancy_step(&m, &p, &tr, &sb, &ib, &spb, &tb), RED_OK);
        (void)redundancy_step(&m, &p, &tr, &sc, &ic, &spc, &tc);
        assert_memory_equal(spa.q, spb.q, sizeof spa.q);
        assert_memory_equal(spa.qd, spb.qd, sizeof spa.qd);
        assert_memory_equal(&ta.theta_pre_rad, &tb.theta_pre_rad, sizeof ta.theta_pre_rad);
        if (s == 0) {
            for (int i = 0; i < 7; i++) {
                d_other = fmax(d_other, fabs(r_to_double(spc.qd[i]) - r_to_double(spa.qd[i])));
            }
        }
    }
    print_message("shared kinematics: 600 cycles identical; a pass of q + 0.01 rad on joint 2 moves q̇ by %.3g rad/s\n",
                  d_other);
    assert_true(d_other > 1e-3);
}

static void test_runs(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    frame_t from, to;
    real_t q0[7];
    lau_wai_line_wam7(&m, &p, &from, &to, q0);
    double dt, dq, dc;
    /* Lau & Wai's line at 0.5 m/s, to the end (1.9 s + 0.2 s) */
    run_both(&m, &p, &from, &to, q0, 0.5, 1050, "line 0.5 m/s, default.ini", &dt, &dq, &dc);
    assert_true(dc <= TOL(1e-5, 0.017, 0.017));
    assert_true(dt <= TOL(2e-6, 1e-3, 2e-3));
    assert_true(dq <= TOL(1e-5, 2e-2, 5e-2));
    /* the same with S/JVEM's determinant term weighted all along */
    p.sjvem_det_threshold = R(0.3);
    p.sjvem_det_band = R(0.2);
    run_both(&m, &p, &from, &to, q0, 0.5, 1050, "line 0.5 m/s, S/JVEM det weighted", &dt, &dq, &dc);
    assert_true(dc <= TOL(1e-5, 0.017, 0.017));
    /* Q12.20: |det J_sq| differences between candidates are a few LSB, the choice is rounding there */
    assert_true(dt <= TOL(2e-6, 1e-3, 1e-2));
    assert_true(dq <= TOL(1e-5, 2e-2, 0.1));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_motion_vs_finite_difference),
        cmocka_unit_test(test_basis_and_det),
        cmocka_unit_test(test_walk_default),
        cmocka_unit_test(test_runs),
        cmocka_unit_test(test_shared_kinematics),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
