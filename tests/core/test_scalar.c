/* The scalar type in each build: arithmetic, saturation and the
 * transcendental functions against libm (double reference). */
#include "test_support.h"

#include <math.h>

static void test_arithmetic(void **state)
{
    (void)state;
    assert_real_near(r_add(R(1.25), R(-0.5)), R(0.75), TOL(1e-15, 1e-7, 2e-6));
    assert_real_near(r_mul(R(1.5), R(-2.25)), R(-3.375), TOL(1e-15, 1e-6, 2e-6));
    assert_real_near(r_div(R(1.0), R(3.0)), R(1.0 / 3.0), TOL(1e-15, 1e-7, 2e-6));
    assert_real_near(r_div(R(-7.5), R(0.25)), R(-30.0), TOL(1e-12, 1e-5, 2e-6));
    assert_real_near(r_sqrt(R(2.0)), R(1.4142135623730951), TOL(1e-15, 1e-7, 2e-6));
    assert_real_near(r_sqrt(R(1e-4)), R(1e-2), TOL(1e-15, 1e-7, 2e-5));
    assert_real_near(r_sqrt(R(-1.0)), R(0.0), 0.0);
    assert_real_near(r_hypot(R(3.0), R(-4.0)), R(5.0), TOL(1e-15, 1e-6, 5e-6));
    assert_true(r_lt(R(-0.1), R(0.1)));
    assert_true(r_ge(R(0.1), R(0.1)));
    assert_int_equal(r_floor_int(R(-1.5)), -2);
    assert_int_equal(r_floor_int(R(2.999)), 2);
}

static void test_transcendental_against_libm(void **state)
{
    (void)state;
    ts_rng_t rng;
    ts_rng_seed(&rng, 1);
    const double tol = TOL(1e-15, 1e-6, 4e-6);
    for (int i = 0; i < 20000; i++) {
        double a = ts_rng_uniform(&rng, -12.0, 12.0);
        real_t ra = r_from_double(a);
        double aq = r_to_double(ra); /* the value actually represented */
        assert_near(r_to_double(r_sin(ra)), sin(aq), tol);
        assert_near(r_to_double(r_cos(ra)), cos(aq), tol);
        double y = ts_rng_uniform(&rng, -3.0, 3.0);
        double x = ts_rng_uniform(&rng, -3.0, 3.0);
        real_t ry = r_from_double(y), rx = r_from_double(x);
        double at = r_to_double(r_atan2(ry, rx));
        double want = atan2(r_to_double(ry), r_to_double(rx));
        double d = fabs(at - want);
        if (d > M_PI) {
            d = 2 * M_PI - d; /* ±π are the same angle */
        }
        assert_near(d, 0.0, TOL(1e-15, 1e-6, 5e-6));
    }
    assert_real_near(r_atan2(R(0.0), R(0.0)), R(0.0), 0.0);
    assert_real_near(r_acos(R(0.5)), R(M_PI / 3), TOL(1e-15, 1e-6, 5e-6));
    assert_real_near(r_wrap_pi(R(7.0)), R(7.0 - 2 * M_PI), TOL(1e-14, 1e-6, 5e-6));
}

static void test_fixed_point_saturates(void **state)
{
    (void)state;
#if defined(REAL_FIXED)
    real_t big = R(2000.0);
    assert_true(r_gt(r_add(big, big), big)); /* saturated, not wrapped negative */
    assert_false(r_isfinite(r_add(big, big)));
    assert_false(r_isfinite(r_mul(big, big)));
    assert_true(r_lt(r_mul(r_neg(big), big), R_ZERO));
    assert_false(r_isfinite(r_div(R_ONE, R_ZERO)));
    assert_true(r_isfinite(r_mul(R(40.0), R(40.0))));
#else
    assert_false(r_isfinite(r_div(R_ONE, R_ZERO)));
    assert_true(r_isfinite(r_mul(R(1e3), R(1e3))));
#endif
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_arithmetic),
        cmocka_unit_test(test_transcendental_against_libm),
        cmocka_unit_test(test_fixed_point_saturates),
    };
    return cmocka_run_group_tests_name("scalar_" REAL_NAME, tests, NULL, NULL);
}
