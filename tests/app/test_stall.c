/* tests/app/test_stall.c - a host stall shorter than the safety module's heartbeat timeout does not
 * fault the arm (issue 16): the 7-DOF WAM follows a line against a joint-space plant (each joint a
 * rigid inertia driven by the servo's torque; the plant's gravity is the model's, which the servo's
 * gravity term cancels), integrated at 0.1 ms. Mid-line the loop stalls 8 ms at 500 Hz and at 1 kHz:
 * the plant runs on with the last torques, and the next cycle is told the time it really spans
 * (app_ctl_set_cycle_time). The velocity estimate right after the stall stays with the plant's true
 * velocity (a nominal-period estimate would read ~5x it), the set-point advances by the time that
 * passed, and nothing faults. */
#include <math.h>
#include <string.h>

#include "app_ctl.h"
#include "dynamics.h"
#include "kinematics.h"
#include "scalar_conv.h"
#include "scenario_config.h"
#include "app_fixture.h"
#include "test_support.h"

/* Plant inertias about each axis (kg·m²): the WAM's order of magnitude (rotor inertias reflected
 * through the transmissions dominate the wrist, wam.md §3); exact values do not matter here. */
static const double inertia[7] = {1.5, 1.2, 0.5, 0.4, 0.006, 0.006, 0.001};

typedef struct {
    app_fixture_t f;
    double q[CHAIN_MAX_JOINTS], qd[CHAIN_MAX_JOINTS];
    double tau[CHAIN_MAX_JOINTS];
} fx_t;

static fx_t fx;

static void plant(double dt_s);
static void cycle(double dt_told);

static void setup(double rate_hz)
{
    app_fixture_load(&fx.f, "config/scenarios/rt_hold_wam7.ini");
    fx.f.p.rate_hz = rate_hz;
    fx.f.p.rp.period_s = r_from_double(1.0 / rate_hz);
    for (int i = 0; i < fx.f.m.n_joints; i++) {
        fx.q[i] = fx.f.q0[i];
        fx.qd[i] = 0;
        fx.tau[i] = 0;
    }
    app_fixture_enable(&fx.f);
    cycle(1.0 / rate_hz);
    plant(1.0 / rate_hz);
    assert_int_equal(fx.f.a.sup.state, SUP_HOLD);
}

/* The plant for dt_s seconds under the last torques: q̈ = (τ − g_model(q))/I, the gravity the servo
 * compensates being the model's. */
static void plant(double dt_s)
{
    int n = fx.f.m.n_joints;
    for (double t = 0; t < dt_s - 1e-12; t += 1e-4) {
        real_t qr[CHAIN_MAX_JOINTS], g[CHAIN_MAX_JOINTS];
        for (int i = 0; i < n; i++) {
            qr[i] = r_from_double(fx.q[i]);
        }
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&fx.f.m, qr, KIN_REF_TOOL, &ks), KIN_OK);
        dynamics_gravity_torques(&fx.f.m, &ks, g);
        for (int i = 0; i < n; i++) {
            double acc = (fx.tau[i] - r_to_double(g[i])) / inertia[i];
            fx.qd[i] += acc * 1e-4;
            fx.q[i] += fx.qd[i] * 1e-4;
        }
    }
}

/* One controller cycle on the plant's positions, told the span (or not: dt_told <= 0). */
static void cycle(double dt_told)
{
    real_t qr[CHAIN_MAX_JOINTS];
    for (int i = 0; i < fx.f.m.n_joints; i++) {
        qr[i] = r_from_double(fx.q[i]);
    }
    if (dt_told > 0) {
        app_ctl_set_cycle_time(&fx.f.a, dt_told);
    }
    app_cycle_out_t out;
    app_ctl_cycle(&fx.f.a, qr, true, &out);
    for (int i = 0; i < fx.f.m.n_joints; i++) {
        fx.tau[i] = r_to_double(out.tau_nm[i]);
    }
}

static void stall_run(double rate_hz)
{
    setup(rate_hz);
    double T = 1.0 / rate_hz;
    for (int k = 0; k < (int)(0.2 * rate_hz); k++) {
        cycle(T);
        plant(T);
    }
    frame_t tool;
    real_t qr[CHAIN_MAX_JOINTS];
    for (int i = 0; i < fx.f.m.n_joints; i++) {
        qr[i] = r_from_double(fx.q[i]);
    }
    assert_int_equal(kinematics_fk(&fx.f.m, qr, &tool), KIN_OK);
    app_goal_t g;
    memset(&g, 0, sizeof g);
    g.goal_id = 1;
    g.target_m[0] = r_to_double(tool.p.x[0]);
    g.target_m[1] = r_to_double(tool.p.x[1]) + 0.25;
    g.target_m[2] = r_to_double(tool.p.x[2]) - 0.1;
    g.speed_m_s = 0.3;
    g.loop = APP_LOOP_CLOSED;
    g.policy = APP_POLICY_HIERARCHY;
    char why[APP_REASON_LEN];
    assert_int_equal(app_ctl_submit_goal(&fx.f.a, &g, why, sizeof why), 0);
    /* run into the line's cruise, then stall 8 ms */
    for (int k = 0; k < (int)(0.4 * rate_hz); k++) {
        cycle(T);
        plant(T);
    }
    assert_true(fx.f.a.moving);
    double path_t0 = r_to_double(fx.f.a.rst.path_time_s);
    plant(0.008); /* the loop is stalled: the arm runs on the last torques */
    cycle(T + 0.008);
    double path_t1 = r_to_double(fx.f.a.rst.path_time_s);
    /* the estimate right after the stall against the plant's velocity */
    double worst = 0, vmax = 0;
    for (int i = 0; i < fx.f.m.n_joints; i++) {
        worst = fmax(worst, fabs(r_to_double(fx.f.a.qd[i]) - fx.qd[i]));
        vmax = fmax(vmax, fabs(fx.qd[i]));
    }
    print_message("%g Hz: after an 8 ms stall the velocity estimate is off by %.4f rad/s (fastest joint %.3f rad/s); "
                  "path time advanced %.2f ms\n",
                  rate_hz, worst, vmax, (path_t1 - path_t0) * 1e3);
    assert_true(vmax > 0.05);              /* the arm does move */
    assert_true(worst <= 0.3 * vmax);      /* a nominal-period estimate is off by ~4x vmax */
    assert_true(path_t1 - path_t0 > 0.5 * (T + 0.008)); /* the set-point kept up with the time (path scaling may slow it) */
    plant(T);
    for (int k = 0; k < (int)(3.0 * rate_hz) && fx.f.a.moving; k++) {
        cycle(T);
        plant(T);
        if (fx.f.a.sup.state == SUP_FAULT) {
            fail_msg("faulted after the stall: %s", fx.f.a.faults_n ? fx.f.a.faults[fx.f.a.faults_n - 1].text : "?");
        }
    }
    assert_int_equal(fx.f.a.sup.state, SUP_HOLD);
    assert_int_equal(fx.f.a.met.goals_done, 1);
    assert_true(fx.f.a.met.stalls >= 1);
    assert_near(fx.f.a.met.stall_max_s, T + 0.008, 1e-9);
}

static void test_stall_500hz(void **state)
{
    (void)state;
    stall_run(500.0);
}

static void test_stall_1khz(void **state)
{
    (void)state;
    stall_run(1000.0);
}

/* A stall past stall_fault_s (the arm ran too long on stale torques) is a fault, named. */
static void test_long_stall_faults(void **state)
{
    (void)state;
    setup(500.0);
    for (int k = 0; k < 50; k++) {
        cycle(0.002);
        plant(0.002);
    }
    plant(0.06);
    cycle(0.062);
    assert_int_equal(fx.f.a.sup.state, SUP_FAULT);
    assert_int_equal(fx.f.a.faults[fx.f.a.faults_n - 1].code, APP_FAULT_STALL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stall_500hz),
        cmocka_unit_test(test_stall_1khz),
        cmocka_unit_test(test_long_stall_faults),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
