/* The joint servo: PID + gravity on a simulated unit-inertia joint, torque
 * saturation and integrator anti-windup. */
#include "test_support.h"

#include "servo.h"

static servo_gains_t gains(int n, double kp, double ki, double kd, double ilim, double taumax)
{
    servo_gains_t g;
    g.n = n;
    for (int i = 0; i < n; i++) {
        g.kp[i] = r_from_double(kp);
        g.ki[i] = r_from_double(ki);
        g.kd[i] = r_from_double(kd);
        g.integral_limit_nm[i] = r_from_double(ilim);
        g.tau_max_nm[i] = r_from_double(taumax);
    }
    return g;
}

static void test_pid_settles_against_a_constant_load(void **state)
{
    (void)state;
    /* J q'' = tau - 2 N·m load; integral action must remove the offset */
    servo_t s;
    servo_gains_t g = gains(1, 100.0, 50.0, 20.0, 5.0, 20.0);
    assert_true(servo_init(&s, &g, R(0.002)));
    double q = 0, qd = 0;
    const double J = 0.5, load = -2.0, dt = 0.002;
    for (int k = 0; k < 10000; k++) {
        real_t qr = r_from_double(q), qdr = r_from_double(qd), tau;
        real_t qdes = R(0.3), qddes = R(0.0);
        servo_update(&s, &qdes, &qddes, &qr, &qdr, NULL, NULL, &tau);
        double acc = (r_to_double(tau) + load) / J;
        qd += acc * dt;
        q += qd * dt;
    }
    assert_near(q, 0.3, TOL(1e-4, 1e-4, 1e-3));
    assert_near(qd, 0.0, TOL(1e-4, 1e-4, 1e-3));
}

static void test_gravity_feedforward_and_saturation(void **state)
{
    (void)state;
    servo_t s;
    servo_gains_t g = gains(2, 100.0, 0.0, 1.0, 0.0, 10.0);
    assert_true(servo_init(&s, &g, R(0.002)));
    real_t qd_[2] = {R(0.5), R(0.0)}, v0[2] = {R(0.0), R(0.0)}, q[2] = {R(0.5), R(0.0)};
    real_t tg[2] = {R(3.0), R(-4.0)}, tau[2];
    assert_int_equal(servo_update(&s, qd_, v0, q, v0, tg, NULL, tau), 0);
    assert_real_near(tau[0], R(3.0), TOL(1e-12, 1e-6, 3e-6)); /* on target: gravity only */
    assert_real_near(tau[1], R(-4.0), TOL(1e-12, 1e-6, 3e-6));
    real_t far[2] = {R(1.5), R(-1.5)};
    assert_int_equal(servo_update(&s, far, v0, q, v0, tg, NULL, tau), 2);
    assert_real_near(tau[0], R(10.0), 0.0);
    assert_real_near(tau[1], R(-10.0), 0.0);
}

static void test_bad_gains_refused(void **state)
{
    (void)state;
    servo_t s;
    servo_gains_t g = gains(1, -1.0, 0.0, 0.0, 0.0, 1.0);
    assert_false(servo_init(&s, &g, R(0.002)));
    g = gains(1, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert_false(servo_init(&s, &g, R(0.0)));
    g.n = 0;
    assert_false(servo_init(&s, &g, R(0.002)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pid_settles_against_a_constant_load),
        cmocka_unit_test(test_gravity_feedforward_and_saturation),
        cmocka_unit_test(test_bad_gains_refused),
    };
    return cmocka_run_group_tests_name("servo_" REAL_NAME, tests, NULL, NULL);
}
