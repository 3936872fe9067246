/* Trajectory generator: the line stays on the segment, reaches its ends,
 * respects the speed and acceleration it was given, interpolates the
 * orientation on the SO(3) geodesic; holds hold; joint moves arrive together
 * within the joint limits; sampled at 2 ms and 1 ms. Tolerances: 1e-9 (double),
 * 1e-4 (float), 2e-4 (fixed: Q12.20 resolution 1e-6 times the ~100 operations
 * of a sample) on positions (m) and rates. */
#include "test_support.h"

#include <stdio.h>
#include <string.h>

#include "trajectory.h"

static frame_t make_frame(double x, double y, double z, double ax, double ay, double az, double ang)
{
    frame_t f;
    double n = sqrt(ax * ax + ay * ay + az * az);
    f.R = rot_from_axis_angle(vec3_make(r_from_double(ax / n), r_from_double(ay / n), r_from_double(az / n)),
                              r_from_double(ang));
    f.p = vec3_make(r_from_double(x), r_from_double(y), r_from_double(z));
    return f;
}

static double dist3(vec3_t a, vec3_t b)
{
    double s = 0;
    for (int i = 0; i < 3; i++) {
        double d = r_to_double(a.x[i]) - r_to_double(b.x[i]);
        s += d * d;
    }
    return sqrt(s);
}

static void check_line(double dt, double v, double a)
{
    frame_t from = make_frame(0.52, 0.30, 0.67, 0, 0, 1, 0.2);
    frame_t to = make_frame(-0.01, 0.25, 0.09, 1, 1, 0, 0.9);
    traj_t t;
    assert_int_equal(traj_line(&t, &from, &to, r_from_double(v), r_from_double(a), R(1.0), R(2.0), false), TRAJ_OK);
    double dur = r_to_double(traj_duration(&t));
    double len = dist3(from.p, to.p);
    double tol = TOL(1e-9, 1e-4, 2e-4);
    int steps = (int)(dur / dt) + 2;
    traj_sample_t s, prev;
    memset(&s, 0, sizeof s);
    memset(&prev, 0, sizeof prev);
    double vmax = 0, amax = 0, dev = 0, wmax = 0, fd_err = 0;
    for (int k = 0; k <= steps; k++) {
        assert_int_equal(traj_sample(&t, r_from_double(k * dt), &s), TRAJ_OK);
        /* on the segment: |p - p0| + |p1 - p| == |p1 - p0| */
        dev = fmax(dev, dist3(s.pose.p, from.p) + dist3(to.p, s.pose.p) - len);
        vmax = fmax(vmax, dist3(s.v_m_s, vec3_zero()));
        wmax = fmax(wmax, dist3(s.w_rad_s, vec3_zero()));
        if (k > 0) {
            amax = fmax(amax, dist3(s.v_m_s, prev.v_m_s) / dt);
            /* the twist is the derivative of the pose (midpoint rule) */
            for (int i = 0; i < 3; i++) {
                double fd = (r_to_double(s.pose.p.x[i]) - r_to_double(prev.pose.p.x[i])) / dt;
                double mid = 0.5 * (r_to_double(s.v_m_s.x[i]) + r_to_double(prev.v_m_s.x[i]));
                fd_err = fmax(fd_err, fabs(fd - mid));
            }
            vec3_t er = rot_error(&s.pose.R, &prev.pose.R);
            for (int i = 0; i < 3; i++) {
                double fd = r_to_double(er.x[i]) / dt;
                double mid = 0.5 * (r_to_double(s.w_rad_s.x[i]) + r_to_double(prev.w_rad_s.x[i]));
                fd_err = fmax(fd_err, fabs(fd - mid) * 0.1); /* rad/s, compared at 1/10 weight */
            }
        }
        prev = s;
    }
    printf("  dt=%.3f v=%.4g a=%.3g: duration %.3f s, off-line %.2e m, |v|max %.5f, |a|max %.4f, |w|max %.4f, "
           "fd err %.2e\n",
           dt, v, a, dur, dev, vmax, amax, wmax, fd_err);
    assert_true(dev <= tol);
    assert_true(vmax <= v * (1 + 1e-6) + tol);
    assert_true(wmax <= 1.0 + tol);
    assert_true(amax <= a + TOL(1e-6, 2e-3, 5e-3));
    assert_true(fd_err <= TOL(1e-6, 2e-2, 5e-2) + a * dt);
    assert_true(s.done);
    assert_true(dist3(s.pose.p, to.p) <= tol);
    vec3_t er = rot_error(&to.R, &s.pose.R);
    assert_true(dist3(er, vec3_zero()) <= TOL(1e-9, 1e-4, 5e-4));
    /* start at rest at the start pose */
    assert_int_equal(traj_sample(&t, R_ZERO, &s), TRAJ_OK);
    assert_true(dist3(s.pose.p, from.p) <= tol);
    assert_true(dist3(s.v_m_s, vec3_zero()) <= tol);
}

static void test_line_2ms_and_1ms(void **state)
{
    (void)state;
    check_line(0.002, 0.5, 1.0);
    check_line(0.001, 0.5, 1.0);
    check_line(0.002, 9.186e-3, 1.0);
    check_line(0.002, 0.5, 0.2); /* too short for cruise at 0.5 m/s: triangular */
}

static void test_profile_shape(void **state)
{
    (void)state;
    traj_profile_t p;
    frame_t a = make_frame(0, 0, 0, 0, 0, 1, 0);
    frame_t b = make_frame(1, 0, 0, 0, 0, 1, 0);
    traj_t t;
    /* 1 m at 0.5 m/s, 1 m/s^2: 0.5 s up, 1.5 s cruise, 0.5 s down = 2.5 s */
    assert_int_equal(traj_line(&t, &a, &b, R(0.5), R(1.0), R(1.0), R(1.0), true), TRAJ_OK);
    p = t.prof;
    assert_near(r_to_double(p.t_acc_s), 0.5, TOL(1e-12, 1e-6, 1e-5));
    assert_near(r_to_double(p.t_total_s), 2.5, TOL(1e-12, 1e-5, 1e-4));
    /* triangular: 1 m at 2 m/s, 1 m/s^2: peak 1 m/s at 1 s, total 2 s */
    assert_int_equal(traj_line(&t, &a, &b, R(2.0), R(1.0), R(1.0), R(1.0), true), TRAJ_OK);
    assert_near(r_to_double(t.prof.t_total_s), 2.0, TOL(1e-12, 1e-5, 1e-4));
    assert_near(r_to_double(t.prof.sd_1_s), 1.0, TOL(1e-12, 1e-5, 1e-4));
    traj_sample_t s;
    assert_int_equal(traj_sample(&t, R(1.0), &s), TRAJ_OK);
    assert_near(r_to_double(s.pose.p.x[0]), 0.5, TOL(1e-12, 1e-5, 1e-4));
}

static void test_hold_and_bad_input(void **state)
{
    (void)state;
    frame_t a = make_frame(0.3, 0.1, 0.2, 1, 0, 0, 0.4);
    traj_t t;
    traj_sample_t s;
    assert_int_equal(traj_hold(&t, &a, R(1.0)), TRAJ_OK);
    assert_int_equal(traj_sample(&t, R(0.5), &s), TRAJ_OK);
    assert_true(dist3(s.pose.p, a.p) == 0.0);
    assert_true(dist3(s.v_m_s, vec3_zero()) == 0.0);
    assert_false(s.done);
    assert_int_equal(traj_sample(&t, R(1.5), &s), TRAJ_OK);
    assert_true(s.done);
    assert_int_equal(traj_line(&t, &a, &a, R_ZERO, R(1.0), R(1.0), R(1.0), false), TRAJ_ERR_BAD_INPUT);
    assert_int_equal(traj_line(&t, &a, &a, R(0.1), R(-1.0), R(1.0), R(1.0), false), TRAJ_ERR_BAD_INPUT);
    assert_int_equal(traj_hold(&t, &a, R(-1.0)), TRAJ_ERR_BAD_INPUT);
    assert_int_equal(traj_line(NULL, &a, &a, R(0.1), R(1.0), R(1.0), R(1.0), false), TRAJ_ERR_BAD_INPUT);
    /* a zero-length line is a valid, instant motion */
    assert_int_equal(traj_line(&t, &a, &a, R(0.1), R(1.0), R(1.0), R(1.0), false), TRAJ_OK);
    assert_true(r_to_double(traj_duration(&t)) == 0.0);
}

static void test_joint_move(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    real_t q0[7], q1[7];
    for (int i = 0; i < 7; i++) {
        q0[i] = m.joint[i].home_rad;
        q1[i] = R_ZERO;
    }
    q1[3] = R(1.5);
    traj_t t;
    assert_int_equal(traj_joint_move(&t, &m, q0, q1, R(0.5), R(0.5)), TRAJ_OK);
    double dur = r_to_double(traj_duration(&t));
    double dt = 0.002, tol = TOL(1e-9, 1e-4, 5e-4);
    traj_sample_t s, prev;
    memset(&s, 0, sizeof s);
    memset(&prev, 0, sizeof prev);
    double vr = 0, ar = 0;
    for (int k = 0; k * dt <= dur + 0.01; k++) {
        assert_int_equal(traj_sample(&t, r_from_double(k * dt), &s), TRAJ_OK);
        for (int i = 0; i < 7; i++) {
            vr = fmax(vr, fabs(r_to_double(s.qd[i])) / r_to_double(m.joint[i].qd_max_rad_s));
            if (k > 0) {
                ar = fmax(ar, fabs(r_to_double(s.qd[i]) - r_to_double(prev.qd[i])) / dt /
                                  r_to_double(m.joint[i].qdd_max_rad_s2));
            }
        }
        prev = s;
    }
    printf("  joint move: %.3f s, max |qd|/limit %.4f, max |qdd|/limit %.4f\n", dur, vr, ar);
    assert_true(vr <= 0.5 + tol);
    assert_true(ar <= 0.5 + 1e-3 + tol / dt);
    for (int i = 0; i < 7; i++) {
        assert_near(r_to_double(s.q[i]), r_to_double(q1[i]), tol);
    }
    q1[0] = R(3.0); /* beyond joint 1's 2.6 rad */
    assert_int_equal(traj_joint_move(&t, &m, q0, q1, R(0.5), R(0.5)), TRAJ_ERR_RANGE);
    assert_int_equal(traj_joint_move(&t, &m, q0, q0, R(0.0), R(0.5)), TRAJ_ERR_BAD_INPUT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_line_2ms_and_1ms),
        cmocka_unit_test(test_profile_shape),
        cmocka_unit_test(test_hold_and_bad_input),
        cmocka_unit_test(test_joint_move),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
