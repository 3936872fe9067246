/* The hierarchy: fuzzy memberships, workspace regions, and continuity of
 * θ_pre across every strategy and region transition:
 *   - Lau & Wai's Policy 1/2 experiment (Figs. 10-11, geometric mode,
 *     config/controllers/lau_wai_policies.ini): the 7-DOF WAM's tool moves
 *     (72, 0, 13.5) → (0, 55, 23.5) cm across the border between "hold" and
 *     the sine of Policy 2;
 *   - the rule mode with a torque that rises over the freeing threshold and
 *     falls back (FCC/OA in and out), fuzzy (default.ini) and crisp
 *     (lau_wai.ini).
 * Every cycle: |θ_pre(k+1) − θ_pre(k)| <= theta_pre_step_max_rad (the
 * configured band), |Δθ̇_pre| <= fixed_accel_frac·q̈max·Δt, weights sum to 1.
 * Tolerances: 1e-9 (double), 1e-5 (float), 5e-6 (fixed) on those bounds. */
#include "test_support.h"

#include <stdio.h>
#include <string.h>

#include "controller_config.h"
#include "redundancy.h"
#include "strategy/strategy.h"

static void test_membership(void **state)
{
    (void)state;
    double tol = TOL(1e-12, 1e-6, 1e-5);
    assert_near(r_to_double(hierarchy_membership(R(2.5), R(3.0), R(1.0))), 0.0, tol);
    assert_near(r_to_double(hierarchy_membership(R(3.0), R(3.0), R(1.0))), 0.5, tol);
    assert_near(r_to_double(hierarchy_membership(R(3.5), R(3.0), R(1.0))), 1.0, tol);
    assert_near(r_to_double(hierarchy_membership(R(10.0), R(3.0), R(1.0))), 1.0, tol);
    double prev = -1;
    for (int i = 0; i <= 100; i++) {
        double mu = r_to_double(hierarchy_membership(r_from_double(2.4 + 0.012 * i), R(3.0), R(1.0)));
        assert_true(mu >= prev - tol);
        assert_true(mu >= 0 && mu <= 1);
        prev = mu;
    }
    /* band 0: the crisp rule */
    assert_near(r_to_double(hierarchy_membership(R(2.99), R(3.0), R_ZERO)), 0.0, 0);
    assert_near(r_to_double(hierarchy_membership(R(3.01), R(3.0), R_ZERO)), 1.0, 0);
}

static void test_region_distance(void **state)
{
    (void)state;
    double tol = TOL(1e-12, 1e-6, 1e-5);
    region_t r;
    memset(&r, 0, sizeof r);
    vec3_t o = vec3_zero();
    r.shape = REGION_BOX;
    r.min_m = vec3_make(R(0.0), R(0.0), R(0.0));
    r.max_m = vec3_make(R(1.0), R(1.0), R(1.0));
    assert_near(r_to_double(hierarchy_region_distance(&r, vec3_make(R(0.5), R(0.5), R(0.9)), o)), 0.1, tol);
    assert_near(r_to_double(hierarchy_region_distance(&r, vec3_make(R(0.5), R(1.2), R(0.5)), o)), -0.2, tol);
    r.shape = REGION_AZIMUTH;
    r.az_min_rad = R(0.0);
    r.az_max_rad = R_HALF_PI;
    /* radius 1 at 30 deg: 30 deg of arc to the near border */
    assert_near(r_to_double(hierarchy_region_distance(&r, vec3_make(R(0.8660254), R(0.5), R(0.3)), o)), M_PI / 6,
                TOL(1e-6, 1e-5, 1e-4));
    assert_true(r_to_double(hierarchy_region_distance(&r, vec3_make(R(-0.5), R(-0.5), R(0.0)), o)) < 0);
    r.shape = REGION_SHELL;
    r.r_min_m = R(0.3);
    r.r_max_m = R(0.8);
    assert_near(r_to_double(hierarchy_region_distance(&r, vec3_make(R(0.0), R(0.6), R(0.0)), o)), 0.2, tol);
    assert_near(r_to_double(hierarchy_region_distance(&r, vec3_make(R(0.1), R(0.0), R(0.0)), o)), -0.2, tol);
}

typedef struct {
    double max_step;        /* |Δθ_pre| per cycle */
    double max_rate_step;   /* |Δθ̇_pre| per cycle, FCC/OA's torque rule off */
    double max_yield_step;  /* the same while it is on (the yield's acceleration, fcc_accel_frac) */
    double max_wsum_err;
    int transitions;        /* changes of the strategy with the largest weight */
    int blended;            /* cycles with two strategies weighted in (0.02, 0.98) */
    double max_dev_m;
    int fails;
} cont_t;

typedef void (*tau_fn)(double t, real_t *tau);

static cont_t run_continuity(const chain_model_t *m, const redundancy_params_t *p, const traj_t *tr, const real_t *q0,
                             double seconds, tau_fn tf, bool print)
{
    static redundancy_state_t st;
    cont_t c;
    memset(&c, 0, sizeof c);
    redundancy_reset(&st, m, q0);
    double prev_theta = r_to_double(q0[p->fixed_joint - 1]), prev_rate = 0;
    int prev_active = -1, printed = 0;
    int steps = (int)(seconds / r_to_double(p->period_s) + 0.5);
    for (int k = 0; k < steps; k++) {
        real_t qm[CHAIN_MAX_JOINTS];
        memcpy(qm, st.q_cmd, sizeof qm);
        real_t tau[CHAIN_MAX_JOINTS] = {R_ZERO};
        redundancy_input_t in = {.q_meas = qm};
        if (tf != NULL) {
            tf(r_to_double(st.t_s), tau);
            in.tau_ext_nm = tau;
        }
        redundancy_setpoint_t sp;
        redundancy_telemetry_t tm;
        if (redundancy_step(m, p, tr, &st, &in, &sp, &tm) != RED_OK) {
            c.fails++;
            continue;
        }
        double th = r_to_double(tm.theta_pre_rad), rate = r_to_double(tm.theta_pre_rate_rad_s);
        c.max_step = fmax(c.max_step, fabs(th - prev_theta));
        if (tm.hier.rule == HIER_RULE_FCC_TORQUE) {
            c.max_yield_step = fmax(c.max_yield_step, fabs(rate - prev_rate));
        } else {
            c.max_rate_step = fmax(c.max_rate_step, fabs(rate - prev_rate));
        }
        prev_theta = th;
        prev_rate = rate;
        double ws = 0;
        int mid = 0;
        for (int i = 0; i < strategy_count; i++) {
            double w = r_to_double(tm.hier.weight[i]);
            ws += w;
            mid += (w > 0.02 && w < 0.98);
        }
        c.max_wsum_err = fmax(c.max_wsum_err, fabs(ws - 1));
        c.blended += mid >= 2;
        c.max_dev_m = fmax(c.max_dev_m, r_to_double(tm.pos_error_m));
        if (tm.hier.active != prev_active) {
            c.transitions += prev_active >= 0;
            if (print && printed++ < 20) {
                printf("    t=%6.3f s  active=%-8s (w %.2f) rule=%-13s region=%d theta_pre=%+.4f rad rate=%+.4f rad/s\n",
                       r_to_double(tm.t_s), strategy_table[tm.hier.active]->name,
                       r_to_double(tm.hier.weight[tm.hier.active]), hierarchy_rule_name(tm.hier.rule), tm.hier.region,
                       th, rate);
            }
            prev_active = tm.hier.active;
        }
    }
    return c;
}

static void check_continuity(const chain_model_t *m, const redundancy_params_t *p, const cont_t *c, const char *name)
{
    int k = p->fixed_joint - 1;
    double dt = r_to_double(p->period_s);
    double step_band = r_to_double(p->theta_pre_step_max_rad);
    double acc = r_to_double(p->fixed_accel_frac) * r_to_double(m->joint[k].qdd_max_rad_s2);
    double tol = TOL(1e-9, 1e-5, 5e-6);
    printf("  %s: transitions %d, blended cycles %d, max |d theta_pre| %.3e rad/cycle (band %.3e), max |d rate| "
           "%.3e rad/s/cycle (a*dt %.3e), weight-sum err %.1e, pose err %.2e m, fails %d\n",
           name, c->transitions, c->blended, c->max_step, step_band, c->max_rate_step, acc * dt, c->max_wsum_err,
           c->max_dev_m, c->fails);
    assert_int_equal(c->fails, 0);
    assert_true(c->max_step <= step_band + tol);
    assert_true(c->max_rate_step <= acc * dt + tol / dt * 1e-3 + TOL(1e-9, 1e-5, 2e-5));
    /* the torque rule's yield accelerates at fcc_accel_frac (hierarchy.h); and no faster */
    double acc_yield = fmax(acc, r_to_double(p->fcc_accel_frac) * r_to_double(m->joint[k].qdd_max_rad_s2));
    printf("    yield: max |d rate| %.3e rad/s/cycle (a*dt %.3e)\n", c->max_yield_step, acc_yield * dt);
    assert_true(c->max_yield_step <= acc_yield * dt + tol / dt * 1e-3 + TOL(1e-9, 1e-5, 2e-5));
    assert_true(c->max_wsum_err <= TOL(1e-9, 1e-5, 1e-4));
    assert_true(c->max_dev_m <= TOL(1e-4, 1e-4, 2e-4));
}

static void test_policy_experiment(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    m.base.p.x[2] = R(0.346);
    redundancy_params_t p;
    char err[256];
    assert_int_equal(controller_config_load("config/controllers/lau_wai_policies.ini", &p, err, sizeof err), 0);
    real_t seed[7] = {R(0.0), R(1.2), R(0.0), R(1.2), R(-1.2), R(1.2), R(0.0)};
    frame_t fs;
    assert_int_equal(kinematics_fk(&m, seed, &fs), KIN_OK);
    frame_t a = {fs.R, vec3_make(R(0.72), R(0.0), R(0.135))};
    frame_t b = {fs.R, vec3_make(R(0.0), R(0.55), R(0.235))};
    real_t q0[7];
    assert_int_equal(redundancy_solve_pose(&m, 6, 3, &a, seed, 60, R(1e-6), R(1e-5), q0), RED_OK);
    traj_t tr;
    assert_int_equal(traj_line(&tr, &a, &b, R(0.1), R(0.5), R(1.0), R(1.0), false), TRAJ_OK);
    printf("  Policy 1 (hold) -> Policy 2 (sine) across azimuth 45 deg, %.2f s:\n", r_to_double(traj_duration(&tr)));
    cont_t c = run_continuity(&m, &p, &tr, q0, r_to_double(traj_duration(&tr)) + 0.2, NULL, true);
    check_continuity(&m, &p, &c, "policies");
    assert_true(c.transitions >= 1);
    assert_true(c.blended > 0);
}

static void tau_ramp(double t, real_t *tau)
{
    /* 0 → 6 N·m on joint 3 over 1 s, then back to 0 over 1 s */
    double x = t < 1.0 ? 6.0 * t : (t < 2.0 ? 6.0 * (2.0 - t) : 0.0);
    tau[2] = r_from_double(x);
}

static void test_rule_transitions(void **state)
{
    (void)state;
    const char *files[2] = {"config/controllers/default.ini", "config/controllers/lau_wai.ini"};
    for (int f = 0; f < 2; f++) {
        chain_model_t m;
        ts_load_robot("wam7", &m);
        redundancy_params_t p;
        char err[256];
        assert_int_equal(controller_config_load(files[f], &p, err, sizeof err), 0);
        real_t q0[7] = {R(0.3), R(0.6), R(0.0), R(1.6), R(-0.3), R(0.7), R(0.2)};
        frame_t pose;
        assert_int_equal(kinematics_fk(&m, q0, &pose), KIN_OK);
        traj_t tr;
        assert_int_equal(traj_hold(&tr, &pose, R(10.0)), TRAJ_OK);
        printf("  %s, torque ramp on joint 3:\n", files[f]);
        cont_t c = run_continuity(&m, &p, &tr, q0, 2.5, tau_ramp, true);
        check_continuity(&m, &p, &c, f == 0 ? "fuzzy rule" : "crisp rule");
        assert_true(c.transitions >= 2); /* into FCC/OA and out again */
        if (f == 0) {
            assert_true(c.blended > 0);
        }
    }
}

/* Fuzzy against crisp on the same run: the same parameters with every band set to 0 (the crisp
 * rule, hierarchy.h), over the run (its only event is the border crossing):
 *   - the largest per-cycle change of any commanded joint rate, max |q̇_i(k+1) − q̇_i(k)|: the
 *     rate window (a·Δt) sets it in both, fuzzy and crisp alike (measured: equal, 8.0e-3 rad/s
 *     per cycle in the rule mode), so it cannot tell them apart and is only reported;
 *   - the largest change of that change at the border (the cycles whose torque is within the fuzzy
 *     band of the threshold, 2.5-3.5 N·m: the same cycles in both runs), max |Δ²q̇_i| (the jerk of
 *     the set-point; just outside the band the fixed-point build's free strategy chatters by
 *     ±0.005 rad/s per cycle in both runs): the crisp rule
 *     steps the rate's slope from 0 to a·Δt in one cycle; the fuzzy blend ramps it. Asserted:
 *     fuzzy <= 0.5 × crisp in the rule mode (measured 4.65e-4 vs 8.00e-3 in double, 4.40e-4 in
 *     float, 3.14e-3 vs 8.00e-3 in fixed point). The window alone would allow up to 2·a·Δt, so this
 *     is the blend's doing, not a clamp's.
 *   - the geometric mode (Policy 1 -> 2 across the azimuth border) is reported, not asserted: there
 *     the fuzzy blend is NOT smoother in the other joints' rates (measured 2.18e-2 vs 1.22e-2 rad/s
 *     per cycle; the blend mixes the sine's rate in while the tool moves, see docs/redundancy.md). */
static void crisp_of(redundancy_params_t *p)
{
    p->torque_band_nm = R_ZERO;
    p->proximity_band_m = R_ZERO;
    p->sjvem_velocity_band_frac = R_ZERO;
    p->sjvem_det_band = R_ZERO;
    p->mjac_band_rad = R_ZERO;
    p->escape_w_band = R_ZERO;
    for (int i = 0; i < p->n_regions; i++) {
        p->region[i].band_m = R_ZERO;
    }
}

typedef struct {
    double max_qd_step;  /* max_k max_i |q̇_i(k+1) − q̇_i(k)| (rad/s per cycle) */
    double max_qd_jerk;  /* max_k max_i |second difference of q̇_i| at the border (rad/s per cycle²) */
    double max_th_step;  /* the fixed joint's |Δθ̇_pre| per cycle */
    int blended;
    int fails;
} smooth_t;

static smooth_t run_smooth(const chain_model_t *m, const redundancy_params_t *p, const traj_t *tr, const real_t *q0,
                           double seconds, tau_fn tf, const redundancy_params_t *border_p)
{
    static redundancy_state_t st;
    smooth_t c;
    memset(&c, 0, sizeof c);
    redundancy_reset(&st, m, q0);
    double prev[CHAIN_MAX_JOINTS] = {0}, prev_d[CHAIN_MAX_JOINTS] = {0};
    int steps = (int)(seconds / r_to_double(p->period_s) + 0.5);
    for (int k = 0; k < steps; k++) {
        real_t qm[CHAIN_MAX_JOINTS];
        memcpy(qm, st.q_cmd, sizeof qm);
        real_t tau[CHAIN_MAX_JOINTS] = {R_ZERO};
        redundancy_input_t in = {.q_meas = qm};
        if (tf != NULL) {
            tf(r_to_double(st.t_s), tau);
            in.tau_ext_nm = tau;
        }
        redundancy_setpoint_t sp;
        redundancy_telemetry_t tm;
        if (redundancy_step(m, p, tr, &st, &in, &sp, &tm) != RED_OK) {
            c.fails++;
            continue;
        }
        int mid = 0;
        for (int i = 0; i < strategy_count; i++) {
            double w = r_to_double(tm.hier.weight[i]);
            mid += (w > 0.02 && w < 0.98);
        }
        c.blended += mid >= 2;
        /* at the border: the torque within the fuzzy band (± half of it) of the threshold, plus 0.3 N·m either
         * side (the same cycles in the fuzzy and the crisp run: the torque schedule is the same) */
        bool border = true;
        if (tf != NULL) {
            real_t tb[CHAIN_MAX_JOINTS] = {R_ZERO};
            tf(r_to_double(st.t_s) - r_to_double(p->period_s), tb);
            border = fabs(r_to_double(tb[2]) - r_to_double(border_p->torque_freeing_max_nm[2])) <=
                     0.5 * r_to_double(border_p->torque_band_nm);
        }
        for (int i = 0; i < m->n_joints; i++) {
            double v = r_to_double(sp.qd[i]);
            double d = v - prev[i];
            if (k >= 1) {
                c.max_qd_step = fmax(c.max_qd_step, fabs(d));
                if (i == p->fixed_joint - 1) {
                    c.max_th_step = fmax(c.max_th_step, fabs(d));
                }
            }
            if (k >= 2 && border) {
                c.max_qd_jerk = fmax(c.max_qd_jerk, fabs(d - prev_d[i]));
            }
            prev[i] = v;
            prev_d[i] = d;
        }
    }
    return c;
}

static void smooth_report(const char *name, const smooth_t *f, const smooth_t *c, double a_dt)
{
    printf("  %s: max |d qdot| fuzzy %.4e crisp %.4e rad/s/cycle (ratio %.3f), fixed joint %.4e / %.4e (a*dt "
           "%.4e), max |d2 qdot| %.4e / %.4e, blended cycles %d / %d\n",
           name, f->max_qd_step, c->max_qd_step, f->max_qd_step / c->max_qd_step, f->max_th_step, c->max_th_step,
           a_dt, f->max_qd_jerk, c->max_qd_jerk, f->blended, c->blended);
}

static void test_fuzzy_smoother_than_crisp(void **state)
{
    (void)state;
    /* 1. the rule mode: the torque ramp through the FCC/OA threshold and back */
    chain_model_t m;
    ts_load_robot("wam7", &m);
    redundancy_params_t pf, pc;
    char err[256];
    assert_int_equal(controller_config_load("config/controllers/default.ini", &pf, err, sizeof err), 0);
    pc = pf;
    crisp_of(&pc);
    real_t q0[7] = {R(0.3), R(0.6), R(0.0), R(1.6), R(-0.3), R(0.7), R(0.2)};
    frame_t pose;
    assert_int_equal(kinematics_fk(&m, q0, &pose), KIN_OK);
    traj_t tr;
    assert_int_equal(traj_hold(&tr, &pose, R(10.0)), TRAJ_OK);
    double a_dt = r_to_double(pf.fixed_accel_frac) * r_to_double(m.joint[2].qdd_max_rad_s2) * r_to_double(pf.period_s);
    smooth_t f = run_smooth(&m, &pf, &tr, q0, 2.5, tau_ramp, &pf);
    smooth_t c = run_smooth(&m, &pc, &tr, q0, 2.5, tau_ramp, &pf);
    smooth_report("rule mode, torque ramp", &f, &c, a_dt);
    assert_int_equal(f.fails + c.fails, 0);
    /* the crisp switch reaches the window's full slope step; the fuzzy one stays under it by the margin */
    assert_true(c.max_qd_jerk >= 0.95 * a_dt);
    assert_true(f.max_qd_jerk <= 0.5 * c.max_qd_jerk);
    assert_true(f.blended > 0);
    assert_int_equal(c.blended, 0);
    /* 2. the geometric mode: Policy 1 -> Policy 2 across the azimuth border */
    assert_int_equal(controller_config_load("config/controllers/lau_wai_policies.ini", &pf, err, sizeof err), 0);
    pc = pf;
    crisp_of(&pc);
    m.base.p.x[2] = R(0.346);
    real_t seed[7] = {R(0.0), R(1.2), R(0.0), R(1.2), R(-1.2), R(1.2), R(0.0)};
    frame_t fs;
    assert_int_equal(kinematics_fk(&m, seed, &fs), KIN_OK);
    frame_t a = {fs.R, vec3_make(R(0.72), R(0.0), R(0.135))};
    frame_t b = {fs.R, vec3_make(R(0.0), R(0.55), R(0.235))};
    real_t q1[7];
    assert_int_equal(redundancy_solve_pose(&m, 6, 3, &a, seed, 60, R(1e-6), R(1e-5), q1), RED_OK);
    assert_int_equal(traj_line(&tr, &a, &b, R(0.1), R(0.5), R(1.0), R(1.0), false), TRAJ_OK);
    double dur = r_to_double(traj_duration(&tr)) + 0.2;
    smooth_t f2 = run_smooth(&m, &pf, &tr, q1, dur, NULL, &pf);
    smooth_t c2 = run_smooth(&m, &pc, &tr, q1, dur, NULL, &pf);
    a_dt = r_to_double(pf.fixed_accel_frac) * r_to_double(m.joint[2].qdd_max_rad_s2) * r_to_double(pf.period_s);
    smooth_report("geometric mode, policy border", &f2, &c2, a_dt);
    assert_int_equal(f2.fails + c2.fails, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_membership),
        cmocka_unit_test(test_region_distance),
        cmocka_unit_test(test_policy_experiment),
        cmocka_unit_test(test_rule_transitions),
        cmocka_unit_test(test_fuzzy_smoother_than_crisp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
