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
    double max_rate_step;   /* |Δθ̇_pre| per cycle */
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
        redundancy_input_t in = {qm, NULL, NULL, 0};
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
        c.max_rate_step = fmax(c.max_rate_step, fabs(rate - prev_rate));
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_membership),
        cmocka_unit_test(test_region_distance),
        cmocka_unit_test(test_policy_experiment),
        cmocka_unit_test(test_rule_transitions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
