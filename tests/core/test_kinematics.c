/* Forward kinematics and the geometric Jacobian (firmware/core/kinematics.c):
 * the FK vectors of wam.md §1.2, the Jacobian against central finite
 * differences (double) or the double reference kin_ref.h (float, fixed), the
 * reference-point shift, the wrist centre on the wrist axes, a base frame with
 * the WAM's 0.346 m plate offset, and bad input.
 *
 * Tolerances: FK vectors are given to 5 decimals, so 1e-5 m (+ 4e-5 in fixed:
 * CORDIC sin/cos err ~1e-6 per joint through 7 frames). Jacobian: double
 * ≤ 1e-7 vs central differences (h = 1e-6: truncation ~1e-12, rounding
 * ~1e-10); float ≤ 1e-6 and fixed ≤ 1e-5 vs the double reference (measured
 * 2.5e-7 and 3.6e-6 worst over the 3000 configurations; 7 chained
 * frames of 2^-23 / 2^-20 rounding, entries ≤ 1 m). */
#include "test_support.h"

#include "kin_ref.h"
#include "kinematics.h"

#define N_RANDOM 1000

static void q_from(const double *qd, real_t *q, int n)
{
    for (int i = 0; i < n; i++) {
        q[i] = r_from_double(qd[i]);
    }
}

static void test_fk_vectors_wam7(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    const double qs[3][7] = {{0, 0, 0, 0, 0, 0, 0}, {0, -2, 0, 3.13, 0, 0, 0}, {0.5, 0.3, -0.4, 1.2, 0.2, -0.6, 0.9}};
    const double ps[3][3] = {{0, 0, 0.9109}, {-0.21164, 0, 0.00672}, {0.52421, 0.12703, 0.62420}};
    for (int c = 0; c < 3; c++) {
        real_t q[7];
        q_from(qs[c], q, 7);
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
        frame_t t;
        assert_int_equal(kinematics_fk(&m, q, &t), KIN_OK);
        for (int i = 0; i < 3; i++) {
            assert_near(r_to_double(ks.tool.p.x[i]), ps[c][i], TOL(1e-5, 1e-5, 5e-5));
            assert_near(r_to_double(t.p.x[i]), r_to_double(ks.tool.p.x[i]), 1e-12);
        }
    }
}

static void test_fk_wam4_tool(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam4", &m);
    real_t q[4] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    frame_t t;
    assert_int_equal(kinematics_fk(&m, q, &t), KIN_OK);
    assert_near(r_to_double(t.p.x[2]), 0.91, TOL(1e-12, 1e-6, 1e-5)); /* wam.md §1.3 */
    assert_near(r_to_double(t.p.x[0]), 0.0, TOL(1e-12, 1e-6, 1e-5));
}

/* Rotation vector of Ra·Rbᵀ (double), for the angular FD. */
#if defined(REAL_DOUBLE)
static void rot_diff(double Ra[3][3], double Rb[3][3], double *w)
{
    double M[3][3];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            M[i][j] = 0;
            for (int k = 0; k < 3; k++) {
                M[i][j] += Ra[i][k] * Rb[j][k];
            }
        }
    }
    /* small angle: w ≈ vee(M - Mᵀ)/2, exact enough at 2h = 2e-6 rad */
    w[0] = 0.5 * (M[2][1] - M[1][2]);
    w[1] = 0.5 * (M[0][2] - M[2][0]);
    w[2] = 0.5 * (M[1][0] - M[0][1]);
}
#endif

static void check_jacobian_robot(const char *name, uint64_t seed)
{
    chain_model_t m;
    ts_load_robot(name, &m);
    kr_model_t k;
    kr_from_model(&m, &k);
    ts_rng_t rng;
    ts_rng_seed(&rng, seed);
    int n = m.n_joints;
    double worst = 0;
    for (int s = 0; s < N_RANDOM; s++) {
        real_t q[7];
        ts_random_q(&rng, &m, 0.0, q);
        double qd[7];
        for (int i = 0; i < n; i++) {
            qd[i] = r_to_double(q[i]);
        }
        for (int ref = 0; ref <= (m.wrist_center_frame > 0 ? 1 : 0); ref++) {
            kin_state_t ks;
            assert_int_equal(kinematics_compute(&m, q, ref ? KIN_REF_WRIST : KIN_REF_TOOL, &ks), KIN_OK);
            assert_int_equal(ks.J.rows, 6);
            assert_int_equal(ks.J.cols, n);
            double Jr[6][7];
#if defined(REAL_DOUBLE)
            /* central finite differences of the core's own FK */
            const double h = 1e-6;
            for (int c = 0; c < n; c++) {
                real_t qp[7], qm[7];
                memcpy(qp, q, sizeof qp);
                memcpy(qm, q, sizeof qm);
                qp[c] = q[c] + h;
                qm[c] = q[c] - h;
                kin_state_t kp, km;
                kinematics_compute(&m, qp, KIN_REF_TOOL, &kp);
                kinematics_compute(&m, qm, KIN_REF_TOOL, &km);
                vec3_t pp = ref ? kp.wrist_center : kp.tool.p;
                vec3_t pm = ref ? km.wrist_center : km.tool.p;
                double Ra[3][3], Rb[3][3];
                for (int i = 0; i < 3; i++) {
                    Jr[i][c] = (pp.x[i] - pm.x[i]) / (2 * h);
                    for (int j = 0; j < 3; j++) {
                        Ra[i][j] = kp.tool.R.m[i][j];
                        Rb[i][j] = km.tool.R.m[i][j];
                    }
                }
                double w[3];
                rot_diff(Ra, Rb, w);
                for (int i = 0; i < 3; i++) {
                    Jr[3 + i][c] = w[i] / (2 * h);
                }
            }
            (void)qd;
            (void)k;
#else
            kr_jacobian(&k, qd, ref, Jr, NULL, NULL);
#endif
            for (int r = 0; r < 6; r++) {
                for (int c = 0; c < n; c++) {
                    double e = fabs(r_to_double(ks.J.a[r][c]) - Jr[r][c]);
                    worst = fmax(worst, e);
                    assert_near(r_to_double(ks.J.a[r][c]), Jr[r][c], TOL(1e-7, 1e-6, 1e-5));
                }
            }
        }
    }
    print_message("%s: worst |J - J_ref| over %d configurations = %.3g\n", name, N_RANDOM, worst);
}

static void test_jacobian_wam7(void **state)
{
    (void)state;
    check_jacobian_robot("wam7", 71);
}

static void test_jacobian_wam4(void **state)
{
    (void)state;
    check_jacobian_robot("wam4", 41);
}

static void test_jacobian_hubo(void **state)
{
    (void)state;
    check_jacobian_robot("hubo_arm", 91);
}

/* The double reference itself agrees with FD (so the float/fixed comparison means something). */
static void test_reference_vs_fd(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    kr_model_t k;
    kr_from_model(&m, &k);
    ts_rng_t rng;
    ts_rng_seed(&rng, 5);
    for (int s = 0; s < 50; s++) {
        double q[7];
        for (int i = 0; i < 7; i++) {
            q[i] = ts_rng_uniform(&rng, k.qmin[i], k.qmax[i]);
        }
        double J[6][7];
        kr_jacobian(&k, q, 0, J, NULL, NULL);
        for (int c = 0; c < 7; c++) {
            double qp[7], qm[7];
            memcpy(qp, q, sizeof qp);
            memcpy(qm, q, sizeof qm);
            qp[c] += 1e-6;
            qm[c] -= 1e-6;
            kr_frame_t fr[8], tp, tm;
            kr_fk(&k, qp, fr, &tp);
            kr_fk(&k, qm, fr, &tm);
            for (int i = 0; i < 3; i++) {
                assert_near(J[i][c], (tp.p[i] - tm.p[i]) / 2e-6, 1e-7);
            }
        }
    }
}

static void test_jacobian_shift_and_wrist(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    ts_rng_t rng;
    ts_rng_seed(&rng, 8);
    for (int s = 0; s < 200; s++) {
        real_t q[7];
        ts_random_q(&rng, &m, 0.0, q);
        kin_state_t kt, kw;
        kinematics_compute(&m, q, KIN_REF_TOOL, &kt);
        kinematics_compute(&m, q, KIN_REF_WRIST, &kw);
        mat_t js;
        kinematics_jacobian_at(&kt, kw.wrist_center, &js);
        assert_near(r_to_double(mat_max_abs_diff(&js, &kw.J)), 0.0, TOL(1e-14, 2e-6, 2e-5));
        /* the wrist centre lies on the axes of joints 5, 6, 7 */
        for (int j = 5; j <= 7; j++) {
            vec3_t z = kinematics_axis(&kt, j);
            vec3_t d = vec3_sub(kt.wrist_center, kinematics_axis_origin(&kt, j));
            assert_near(r_to_double(vec3_norm(vec3_cross(z, d))), 0.0, TOL(1e-14, 2e-6, 2e-5));
        }
        /* the wrist centre is 0.0609 m behind the tool plate along z7 */
        vec3_t dz = vec3_sub(kt.tool.p, kt.wrist_center);
        assert_near(r_to_double(vec3_norm(dz)), 0.0609, TOL(1e-12, 1e-6, 1e-5));
    }
}

static void test_base_offset(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    chain_model_t mb = m;
    mb.base.p.x[2] = R(0.346); /* Barrett CAD: shoulder above the mounting plate */
    ts_rng_t rng;
    ts_rng_seed(&rng, 3);
    for (int s = 0; s < 50; s++) {
        real_t q[7];
        ts_random_q(&rng, &m, 0.0, q);
        kin_state_t a, b;
        kinematics_compute(&m, q, KIN_REF_TOOL, &a);
        kinematics_compute(&mb, q, KIN_REF_TOOL, &b);
        assert_near(r_to_double(b.tool.p.x[2]) - r_to_double(a.tool.p.x[2]), 0.346, TOL(1e-12, 1e-6, 4e-6));
        /* a pure translation of the base leaves the Jacobian unchanged */
        assert_near(r_to_double(mat_max_abs_diff(&a.J, &b.J)), 0.0, TOL(1e-12, 1e-6, 4e-6));
    }
}

static void test_limits_and_errors(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    real_t q[7];
    for (int i = 0; i < 7; i++) {
        q[i] = m.joint[i].home_rad;
    }
    assert_true(kinematics_within_limits(&m, q));
    q[1] = R(-2.1);
    assert_false(kinematics_within_limits(&m, q));
    q[1] = R(-2.0);
    kin_state_t ks;
    q[2] = r_from_double(NAN);
    assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_ERR_NOT_FINITE);
    frame_t t;
    assert_int_equal(kinematics_fk(&m, q, &t), KIN_ERR_NOT_FINITE);
    q[2] = R_ZERO;
    assert_int_equal(kinematics_compute(NULL, q, KIN_REF_TOOL, &ks), KIN_ERR_BAD_INPUT);
    assert_int_equal(kinematics_compute(&m, q, (kin_ref_t)7, &ks), KIN_ERR_BAD_INPUT);
    chain_model_t m4;
    ts_load_robot("wam4", &m4);
    assert_int_equal(kinematics_compute(&m4, q, KIN_REF_WRIST, &ks), KIN_ERR_NO_WRIST);
    assert_int_equal(kinematics_compute(&m4, q, KIN_REF_TOOL, &ks), KIN_OK);
    assert_false(ks.has_wrist);
    assert_non_null(kinematics_strerror(KIN_ERR_NO_WRIST));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fk_vectors_wam7),     cmocka_unit_test(test_fk_wam4_tool),
        cmocka_unit_test(test_jacobian_wam7),       cmocka_unit_test(test_jacobian_wam4),
        cmocka_unit_test(test_jacobian_hubo),       cmocka_unit_test(test_reference_vs_fd),
        cmocka_unit_test(test_jacobian_shift_and_wrist), cmocka_unit_test(test_base_offset),
        cmocka_unit_test(test_limits_and_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
