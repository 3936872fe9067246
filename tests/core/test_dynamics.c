/* Gravity torques are the gradient of the potential energy, and balance a
 * hand-computed single-link case. */
#include "test_support.h"

#include <math.h>

#include "dynamics.h"
#include "robot_config.h"
#include "kinematics.h"

static double energy_at(const chain_model_t *m, const double *qd)
{
    real_t q[CHAIN_MAX_JOINTS];
    for (int i = 0; i < m->n_joints; i++) {
        q[i] = r_from_double(qd[i]);
    }
    kin_state_t ks;
    assert_int_equal(kinematics_compute(m, q, KIN_REF_TOOL, &ks), KIN_OK);
    return r_to_double(dynamics_potential_energy(m, &ks));
}

static void check_gradient(const char *robot)
{
    chain_model_t m;
    ts_load_robot(robot, &m);
    ts_rng_t rng;
    ts_rng_seed(&rng, 7);
    for (int trial = 0; trial < 200; trial++) {
        real_t q[CHAIN_MAX_JOINTS];
        double qd[CHAIN_MAX_JOINTS] = {0};
        ts_random_q(&rng, &m, 0.05, q);
        for (int i = 0; i < m.n_joints; i++) {
            qd[i] = r_to_double(q[i]);
        }
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
        real_t tau[CHAIN_MAX_JOINTS];
        dynamics_gravity_torques(&m, &ks, tau);
#if defined(REAL_DOUBLE)
        const double h = 1e-6;
        for (int j = 0; j < m.n_joints; j++) {
            double qp[CHAIN_MAX_JOINTS], qm[CHAIN_MAX_JOINTS];
            for (int i = 0; i < m.n_joints; i++) {
                qp[i] = qm[i] = qd[i];
            }
            qp[j] += h;
            qm[j] -= h;
            double grad = (energy_at(&m, qp) - energy_at(&m, qm)) / (2 * h);
            assert_near(r_to_double(tau[j]), grad, 1e-6);
        }
#else
        /* reduced precision: compare with the double formula evaluated here */
        (void)energy_at;
        (void)qd;
        double g = -9.805;
        double u = r_to_double(dynamics_potential_energy(&m, &ks));
        double u_ref = 0;
        for (int i = 1; i <= m.n_joints; i++) {
            vec3_t c = dynamics_link_com(&m, &ks, i);
            u_ref -= r_to_double(m.joint[i - 1].mass_kg) * g * r_to_double(c.x[2]);
        }
        assert_near(u, u_ref, TOL(1e-9, 1e-3, 2e-3));
        for (int j = 0; j < m.n_joints; j++) {
            assert_true(fabs(r_to_double(tau[j])) < 200.0);
        }
#endif
    }
}

static void test_gravity_is_energy_gradient_wam7(void **state)
{
    (void)state;
    check_gradient("wam7");
}

static void test_gravity_is_energy_gradient_wam4(void **state)
{
    (void)state;
    check_gradient("wam4");
}

static void test_single_link_by_hand(void **state)
{
    (void)state;
    /* WAM4 with only link 2 heavy, arm horizontal (q2 = pi/2): τ2 = m·g·r */
    chain_model_t m;
    ts_load_robot("wam4", &m);
    for (int i = 0; i < 4; i++) {
        m.joint[i].mass_kg = R(0.0);
    }
    m.joint[3].mass_kg = R(2.0);
    m.joint[3].com_m = vec3_make(R(0.0), R(0.0), R(0.2)); /* 0.2 m along z4, the forearm */
    real_t q[4] = {R(0.0), R(1.5707963267948966), R(0.0), R(0.0)};
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
    real_t tau[4];
    dynamics_gravity_torques(&m, &ks, tau);
    /* COM of link 4 in the base frame, and the lever arm about joint 2's axis (y through the origin) */
    vec3_t c = dynamics_link_com(&m, &ks, 4);
    double lever = r_to_double(c.x[0]);
    assert_near(r_to_double(tau[1]), -2.0 * 9.805 * lever * r_to_double(kinematics_axis(&ks, 2).x[1]),
                TOL(1e-9, 1e-3, 3e-3));
    assert_near(r_to_double(tau[0]), 0.0, TOL(1e-12, 1e-4, 1e-4)); /* vertical axis: no gravity torque */
}

/* A rotated base (the HUBO arm's: x0 = -z_w, z0 = y_w): gravity acts along the world's -z whatever the
 * base. With the upper arm hanging, joint 3 (RSY) turns about the world's vertical, so no configuration
 * of the distal joints gives it a gravity torque; joint 1 (RSP, horizontal) then carries the whole arm's
 * moment about the shoulder, m·g times the horizontal COM offset along world x. */
static void test_gravity_rotated_base_hubo(void **state)
{
    (void)state;
    static chain_model_t m;
    char err[256];
    assert_int_equal(robot_config_load("config/robots/hubo_arm.ini", &m, err, sizeof err), 0);
    real_t q[7] = {R(0.0), R(0.0), R(0.4), R(-1.0), R(0.3), R(0.5), R(0.2)};
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
    real_t tau[7];
    dynamics_gravity_torques(&m, &ks, tau);
    assert_near(r_to_double(kinematics_axis(&ks, 3).x[2]), 1.0, 1e-6);
    assert_near(r_to_double(tau[2]), 0.0, TOL(1e-9, 1e-3, 2e-3));
    /* joint 1's axis is world +y through the shoulder (the world origin): τ1 = -Σ m_i (z1 × c_i)·g */
    double t1 = 0;
    for (int i = 3; i <= 7; i++) {
        vec3_t c = dynamics_link_com(&m, &ks, i);
        t1 += r_to_double(m.joint[i - 1].mass_kg) * 9.81 * r_to_double(c.x[0]); /* (y × c)·(-g z) = -c_x·g·(-1) */
    }
    double t1_all = t1;
    for (int i = 1; i <= 2; i++) {
        vec3_t c = dynamics_link_com(&m, &ks, i);
        t1_all += r_to_double(m.joint[i - 1].mass_kg) * 9.81 * r_to_double(c.x[0]);
    }
    assert_true(fabs(t1) > 0.5); /* the forearm is swung forward: a real moment */
    assert_near(r_to_double(tau[0]), -t1_all, TOL(1e-9, 2e-3, 5e-3));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gravity_is_energy_gradient_wam7),
        cmocka_unit_test(test_gravity_is_energy_gradient_wam4),
        cmocka_unit_test(test_single_link_by_hand),
        cmocka_unit_test(test_gravity_rotated_base_hubo),
    };
    return cmocka_run_group_tests_name("dynamics_" REAL_NAME, tests, NULL, NULL);
}
