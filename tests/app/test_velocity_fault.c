/* tests/app/test_velocity_fault.c - the controller's joint velocity fault (app_ctl cycle_checks): a
 * measured joint faster than velocity_fault_frac × its limit for velocity_fault_cycles consecutive
 * cycles ends in FAULT `velocity`, named with the joint; a shorter burst (one late sample in real
 * time) and a speed under the level do not. The measurements are a joint-1 ramp fed straight to the
 * cycle (no plant: the check reads the estimate of the measured positions, not the servo's doing). */
#include <math.h>
#include <string.h>

#include "app_ctl.h"
#include "app_fixture.h"
#include "scalar_conv.h"
#include "test_support.h"

static app_fixture_t fx;

/* The controller in HOLD at the scenario's start, one cycle run. */
static void setup_hold(void)
{
    app_fixture_load(&fx, "config/scenarios/rt_hold_wam7.ini");
    app_fixture_enable(&fx);
    app_cycle_out_t out;
    app_ctl_cycle(&fx.a, fx.q, true, &out);
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
}

/* Cycles with joint 1 moving at v (rad/s) for `fast` cycles, then at rest; returns the cycles run
 * until the first FAULT (-1: none within n). */
static int run_joint1(double v, int fast, int n)
{
    real_t q[CHAIN_MAX_JOINTS];
    memcpy(q, fx.q, sizeof q);
    double q1 = r_to_double(q[0]);
    for (int k = 1; k <= n; k++) {
        if (k <= fast) {
            q1 += v * fx.a.dt_s;
        }
        q[0] = r_from_double(q1);
        app_cycle_out_t out;
        app_ctl_cycle(&fx.a, q, true, &out);
        if (fx.a.sup.state == SUP_FAULT) {
            return k;
        }
    }
    return -1;
}

static double level(void)
{
    return fx.p.loop.velocity_fault_frac * r_to_double(fx.m.joint[0].qd_max_rad_s);
}

static void test_sustained_overspeed_faults(void **state)
{
    (void)state;
    setup_hold();
    double v = 1.3 * level();
    int k = run_joint1(v, 100, 100);
    print_message("joint 1 at %.2f rad/s (level %.2f): FAULT after %d cycles\n", v, level(), k);
    /* the estimate crosses the level within a few cycles (180 rad/s filter), then the debounce */
    assert_true(k >= fx.p.loop.velocity_fault_cycles && k <= fx.p.loop.velocity_fault_cycles + 6);
    const app_fault_event_t *f = &fx.a.faults[fx.a.faults_n - 1];
    assert_int_equal(f->code, APP_FAULT_VELOCITY);
    assert_non_null(strstr(f->text, "joint 1 velocity"));
}

static void test_under_the_level_runs(void **state)
{
    (void)state;
    setup_hold();
    assert_int_equal(run_joint1(0.9 * level(), 100, 100), -1);
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
}

static void test_short_burst_debounced(void **state)
{
    (void)state;
    setup_hold();
    /* one sample's jump (a late cycle's position read in real time): 3 periods' worth of 1.3 × the level */
    assert_int_equal(run_joint1(3.0 * 1.3 * level(), 1, 60), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sustained_overspeed_faults),
        cmocka_unit_test(test_under_the_level_runs),
        cmocka_unit_test(test_short_burst_debounced),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
