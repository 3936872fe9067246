/* tests/app/test_app_enable.c - issue 15 item 3: `enable` (at start-up, after `idle`, after E-stop and
 * `reset`) reaches HOLD only once the bus reports every puck confirmed in MODE = torque
 * (app_ctl_set_pucks_torque, fed from wam_bus_torque), faults with code torque_mode when the
 * confirmation times out, and eases the torques in from zero over torque_ramp_s.
 * The arm is held still (the measured joints never move), so with zero position error the full
 * torque is the gravity compensation and the ramp can be checked cycle by cycle. */
#include <math.h>
#include <string.h>

#include "app_ctl.h"
#include "app_fixture.h"
#include "test_support.h"

#ifndef TEST_RAMP_S
#define TEST_RAMP_S(a) ((a)->p.loop.torque_ramp_s)
#endif

static app_fixture_t fx;
static app_cycle_out_t fx_out;

static void setup(void)
{
    app_fixture_load(&fx, "config/scenarios/lau_wai_line.ini");
    app_fixture_start(&fx);
}

/* One cycle with the bus reporting st; the arm does not move. */
static void cycle(app_torque_t st, const char *text)
{
    app_ctl_set_pucks_torque(&fx.a, st, text);
    app_ctl_cycle(&fx.a, fx.q, true, &fx_out);
}

static double max_abs_tau(void)
{
    double m = 0;
    for (int i = 0; i < fx.m.n_joints; i++) {
        m = fmax(m, fabs(r_to_double(fx_out.tau_nm[i])));
    }
    return m;
}

/* Enable with the pucks confirming at once, then the ramp to full torque. */
static void enable_and_settle(void)
{
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_ENABLE, "test"), 0);
    cycle(APP_TORQUE_CONFIRMED, "4/4 pucks confirmed MODE = torque");
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    for (int k = 0; k < 100; k++) {
        cycle(APP_TORQUE_CONFIRMED, "4/4 pucks confirmed MODE = torque");
    }
    assert_true(max_abs_tau() > 1.0); /* gravity compensation at full torque */
}

/* The regression: after `idle`, `enable` used to put the arm in HOLD at once with the pucks still in
 * IDLE, and the next goal saturated every joint. */
static void test_enable_after_idle_waits_for_every_puck(void **state)
{
    (void)state;
    setup();
    enable_and_settle();
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_IDLE, "test"), 0);
    cycle(APP_TORQUE_CONFIRMED, "stale");
    assert_int_equal(fx.a.sup.state, SUP_IDLE);
    assert_true(fx_out.pucks_idle);
    assert_true(max_abs_tau() == 0.0);
    cycle(APP_TORQUE_OFF, "0/4 pucks confirmed MODE = torque");
    /* enable: accepted, but no HOLD and no torque while the pucks have not confirmed */
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_ENABLE, "test"), 0);
    for (int k = 0; k < 10; k++) {
        cycle(k < 3 ? APP_TORQUE_OFF : APP_TORQUE_PENDING, "3/4 pucks confirmed MODE = torque");
        assert_int_equal(fx.a.sup.state, SUP_IDLE);
        assert_false(fx_out.torque_enabled);
        assert_false(fx_out.pucks_idle); /* the pucks are asked for MODE = torque */
        assert_true(max_abs_tau() == 0.0);
    }
    /* every puck confirmed: HOLD, and the torques ease in linearly from zero */
    cycle(APP_TORQUE_CONFIRMED, "4/4 pucks confirmed MODE = torque");
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    const app_transition_t *t = &fx.a.trans[fx.a.trans_n - 1];
    assert_int_equal(t->t.from, SUP_IDLE);
    assert_int_equal(t->t.to, SUP_HOLD);
    assert_int_equal(t->t.event, SUP_EV_ENABLE);
    if (strstr(t->reason, "operator enable from test; 4/4 pucks confirmed MODE = torque") != t->reason) {
        fail_msg("reason: %s", t->reason);
    }
    double ramp = TEST_RAMP_S(&fx.a);
    assert_near(ramp, 0.02, 1e-12);
    int n_ramp = (int)lround(ramp * 500.0); /* 500 Hz: 10 cycles */
    /* the torque limit of joint i on the k-th torque cycle (k = 1 the first): tau_max_i·k/n_ramp, so
     * the first cycle sends at most tau_max/10 and the full torque comes only at the ramp's end */
    static double hist[64][CHAIN_MAX_JOINTS];
    for (int i = 0; i < fx.m.n_joints; i++) {
        hist[1][i] = r_to_double(fx_out.tau_nm[i]);
    }
    for (int k = 2; k < 60; k++) {
        cycle(APP_TORQUE_CONFIRMED, "4/4 pucks confirmed MODE = torque");
        for (int i = 0; i < fx.m.n_joints; i++) {
            hist[k][i] = r_to_double(fx_out.tau_nm[i]);
        }
    }
    int limited = 0;
    for (int k = 1; k < 60; k++) {
        double f = k < n_ramp ? (double)k / n_ramp : 1.0;
        for (int i = 0; i < fx.m.n_joints; i++) {
            double full = hist[59][i]; /* the full torque (zero error: gravity compensation) */
            double lim = f * r_to_double(fx.m.joint[i].tau_max_nm);
            double want = full > lim ? lim : (full < -lim ? -lim : full);
            assert_near(hist[k][i], want, 1e-6 * (1.0 + fabs(full)));
            limited += fabs(want) < fabs(full) - 1e-9;
        }
    }
    assert_true(limited >= 3); /* the ramp did hold back the largest gravity torque (joint 2, 10.3 N·m) */
    assert_true(fabs(hist[1][1]) <= r_to_double(fx.m.joint[1].tau_max_nm) / n_ramp + 1e-9);
    assert_true(fabs(hist[59][1]) > 5.0);
}

/* E-stop, reset, enable while a puck never confirms: a fault with the bus's text, no torque ever. */
static void test_estop_reset_enable_times_out(void **state)
{
    (void)state;
    setup();
    enable_and_settle();
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_ESTOP, "test"), 0);
    cycle(APP_TORQUE_OFF, "");
    assert_int_equal(fx.a.sup.state, SUP_ESTOP);
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_RESET, "test"), 0);
    cycle(APP_TORQUE_OFF, "");
    assert_int_equal(fx.a.sup.state, SUP_IDLE);
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_ENABLE, "test"), 0);
    for (int k = 0; k < 25; k++) {
        cycle(APP_TORQUE_PENDING, "3/4 pucks confirmed MODE = torque");
        assert_int_equal(fx.a.sup.state, SUP_IDLE);
        assert_true(max_abs_tau() == 0.0);
    }
    fx.a.faults_n = 0;
    static const char why[] = "puck 2 did not confirm MODE = torque within 0.050 s (reports MODE 0 = idle); 3/4 "
                              "pucks confirmed";
    cycle(APP_TORQUE_TIMEOUT, why);
    assert_int_equal(fx.a.sup.state, SUP_FAULT);
    assert_int_equal(fx.a.sup.fault_code, APP_FAULT_TORQUE_MODE);
    assert_string_equal(app_fault_name(APP_FAULT_TORQUE_MODE), "torque_mode");
    assert_int_equal(fx.a.faults_n, 1);
    assert_int_equal(fx.a.faults[0].code, APP_FAULT_TORQUE_MODE);
    if (strstr(fx.a.faults[0].text, "enable failed: puck 2 did not confirm MODE = torque") == NULL) {
        fail_msg("fault text: %s", fx.a.faults[0].text);
    }
    assert_true(fx_out.pucks_idle);
    assert_true(max_abs_tau() == 0.0);
    /* a late confirmation changes nothing: the fault holds until reset */
    cycle(APP_TORQUE_CONFIRMED, "4/4 pucks confirmed MODE = torque");
    assert_int_equal(fx.a.sup.state, SUP_FAULT);
}

/* No path into HOLD around the confirmation: the supervisor event itself is refused, and a
 * confirmation reported before the enable (the pucks' state from before an idle) does not count. */
static void test_enable_event_needs_confirmation(void **state)
{
    (void)state;
    setup();
    assert_int_equal(app_ctl_event(&fx.a, SUP_EV_ENABLE, APP_FAULT_NONE, "direct"), -1);
    assert_int_equal(fx.a.sup.state, SUP_IDLE);
    cycle(APP_TORQUE_CONFIRMED, "stale");
    assert_int_equal(app_ctl_event(&fx.a, SUP_EV_ENABLE, APP_FAULT_NONE, "direct"), -1);
    assert_int_equal(fx.a.sup.state, SUP_IDLE);
    /* start-up's enable takes the same way */
    assert_int_equal(app_ctl_request_enable(&fx.a, "safety module active"), 0);
    assert_int_equal(fx.a.sup.state, SUP_IDLE);
    cycle(APP_TORQUE_CONFIRMED, "4/4 pucks confirmed MODE = torque");
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    /* enable while holding: accepted in place, no new ramp */
    for (int k = 0; k < 40; k++) {
        cycle(APP_TORQUE_CONFIRMED, "");
    }
    double full = max_abs_tau();
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_ENABLE, "test"), 0);
    cycle(APP_TORQUE_CONFIRMED, "");
    assert_near(max_abs_tau(), full, 1e-9);
    /* a fault cancels a pending enable */
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_IDLE, "test"), 0);
    cycle(APP_TORQUE_OFF, "");
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_ENABLE, "test"), 0);
    assert_true(fx.a.enable_pending);
    assert_int_equal(app_ctl_event(&fx.a, SUP_EV_FAULT, APP_FAULT_CAN_LINK, "test fault"), 0);
    assert_false(fx.a.enable_pending);
    cycle(APP_TORQUE_CONFIRMED, "");
    assert_int_equal(fx.a.sup.state, SUP_FAULT);
}

static void test_ramp_and_timeout_bounds(void **state)
{
    (void)state;
    setup();
    char err[256];
    static app_ctl_t a;
    app_params_t p = fx.p;
    p.loop.torque_ramp_s = 0.0;
    assert_int_equal(app_ctl_init(&a, &fx.m, &p, fx.q, err, sizeof err), -1);
    assert_non_null(strstr(err, "torque ramp 0 s"));
    p = fx.p;
    p.loop.torque_confirm_timeout_s = NAN;
    assert_int_equal(app_ctl_init(&a, &fx.m, &p, fx.q, err, sizeof err), -1);
    p = fx.p;
    p.loop.torque_ramp_s = 6.0;
    assert_int_equal(app_ctl_init(&a, &fx.m, &p, fx.q, err, sizeof err), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_enable_after_idle_waits_for_every_puck),
        cmocka_unit_test(test_estop_reset_enable_times_out),
        cmocka_unit_test(test_enable_event_needs_confirmation),
        cmocka_unit_test(test_ramp_and_timeout_bounds),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
