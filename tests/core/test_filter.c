/* The libbarrett-style velocity estimate: ramp tracking and the -3 dB corner. */
#include "test_support.h"

#include "filter.h"

static void test_ramp_is_tracked(void **state)
{
    (void)state;
    velocity_filter_t f;
    assert_true(velocity_filter_init(&f, 2, R(0.002), R(180.0)));
    real_t q[2];
    const real_t *qd = NULL;
    for (int k = 0; k < 500; k++) {
        double t = 0.002 * k;
        q[0] = r_from_double(0.5 * t);
        q[1] = r_from_double(-1.25 * t);
        qd = velocity_filter_update(&f, q);
    }
    assert_near(r_to_double(qd[0]), 0.5, TOL(1e-9, 1e-3, 2e-3));
    assert_near(r_to_double(qd[1]), -1.25, TOL(1e-9, 1e-3, 2e-3));
}

static void test_corner_frequency_gain(void **state)
{
    (void)state;
    /* a sine at the corner ω: amplitude of the estimate ≈ ω·A/√2 (1st order, -3 dB) */
    const double w = 180.0, dt = 0.0005, A = 0.01;
    velocity_filter_t f;
    assert_true(velocity_filter_init(&f, 1, r_from_double(dt), r_from_double(w)));
    double peak = 0;
    for (int k = 0; k < 8000; k++) {
        real_t q = r_from_double(A * sin(w * dt * k));
        const real_t *qd = velocity_filter_update(&f, &q);
        if (k > 4000 && fabs(r_to_double(qd[0])) > peak) {
            peak = fabs(r_to_double(qd[0]));
        }
    }
    assert_near(peak / (w * A), 1.0 / sqrt(2.0), TOL(0.03, 0.03, 0.05));
}

static void test_bad_setup_refused(void **state)
{
    (void)state;
    velocity_filter_t f;
    assert_false(velocity_filter_init(&f, 0, R(0.002), R(180.0)));
    assert_false(velocity_filter_init(&f, 8, R(0.002), R(180.0)));
    assert_false(velocity_filter_init(&f, 3, R(0.0), R(180.0)));
    assert_false(velocity_filter_init(&f, 3, R(0.002), R(-1.0)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ramp_is_tracked),
        cmocka_unit_test(test_corner_frequency_gain),
        cmocka_unit_test(test_bad_setup_refused),
    };
    return cmocka_run_group_tests_name("filter_" REAL_NAME, tests, NULL, NULL);
}
