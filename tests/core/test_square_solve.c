/* The fixed-joint square solve (firmware/core/square_solve.c), Lau & Wai
 * §2-3: J·q̇ reproduces V for every choice of the fixed joint k on random
 * configurations away from singularity (WAM 7-DOF 6×6 twist, HUBO 6×6, WAM
 * 4-DOF 3×3 position with any k), q̇_k is the given rate, the factor can be
 * reused, `singular` near singularity, bad input.
 *
 * Tolerances: residual |J·q̇ − V| ≤ 1e-9 in double (|V| ≤ 0.2); float and
 * fixed compare q̇ with the double reference solve (kin_ref.h) on
 * configurations with w ≥ 0.01 whose square Jacobian is not near singular
 * (double |det J_sq| ≥ 1e-3): float ≤ 1e-4 rad/s, fixed ≤ 1e-3 rad/s (the
 * issue's bound). */
#include "test_support.h"

#include "kin_ref.h"
#include "kinematics.h"
#include "singularity.h"
#include "square_solve.h"

#define N_CONFIGS 300

typedef struct {
    double worst_resid;
    double worst_vs_ref;
    int solved;
} sq_stats_t;

/* One configuration, every k: checks and updates stats. */
static void check_config(const chain_model_t *m, const kr_model_t *k, const real_t *q, int task, ts_rng_t *rng,
                         sq_stats_t *st)
{
    int n = m->n_joints;
    kin_state_t ks;
    assert_int_equal(kinematics_compute(m, q, KIN_REF_TOOL, &ks), KIN_OK);
    double qd[7];
    for (int i = 0; i < n; i++) {
        qd[i] = r_to_double(q[i]);
    }
    double Jr[6][7];
    kr_jacobian(k, qd, 0, Jr, NULL, NULL);
    if (kr_sqrt_det_jjt(task, n, Jr) < 0.01) {
        return; /* away from singularity only */
    }
    double v[6];
    real_t vr[6];
    for (int i = 0; i < task; i++) {
        v[i] = ts_rng_uniform(rng, -0.2, 0.2);
        vr[i] = r_from_double(v[i]);
    }
    for (int fk = 1; fk <= n; fk++) {
        double rate = (fk % 2) ? 0.0 : ts_rng_uniform(rng, -0.5, 0.5); /* stationary and moving */
        real_t rate_r = r_from_double(rate);
        rate = r_to_double(rate_r);
        /* double reference: J_sq·x = V − J_k·rate */
        double A[7][7], b[7], x[7];
        for (int r = 0; r < task; r++) {
            int c2 = 0;
            for (int c = 0; c < n; c++) {
                if (c != fk - 1) {
                    A[r][c2++] = Jr[r][c];
                }
            }
            b[r] = r_to_double(vr[r]) - Jr[r][fk - 1] * rate;
        }
        double det_ref = kr_det(task, A);
        if (fabs(det_ref) < 1e-3) {
            continue;
        }
        assert_true(kr_solve(task, A, b, x));
        /* keep the command physical: scale V and the rate so that every |q̇| <= 2 rad/s
         * (the joints' velocity limits are 1-4 rad/s); the error bound is on rad/s */
        double big = fabs(rate);
        for (int i = 0; i < task; i++) {
            big = fmax(big, fabs(x[i]));
        }
        real_t vs[6];
        double sc = big > 2.0 ? 2.0 / big : 1.0;
        rate_r = r_from_double(rate * sc);
        rate = r_to_double(rate_r);
        for (int r = 0; r < task; r++) {
            vs[r] = r_from_double(r_to_double(vr[r]) * sc);
            b[r] = r_to_double(vs[r]) - Jr[r][fk - 1] * rate;
        }
        assert_true(kr_solve(task, A, b, x));
        real_t qdot[7];
        real_t det;
        sq_status_t s = square_jacobian_solve(&ks.J, task, fk, rate_r, vs, SQ_DET_MIN_DEFAULT, qdot, &det);
        assert_int_equal(s, SQ_OK);
        assert_near(r_to_double(det), det_ref, TOL(1e-12, 1e-5, 1e-4) + TOL(1e-9, 1e-4, 1e-3) * fabs(det_ref));
        assert_near(r_to_double(qdot[fk - 1]), rate, 0.0);
        int c2 = 0;
        for (int c = 0; c < n; c++) {
            if (c == fk - 1) {
                continue;
            }
            double e = fabs(r_to_double(qdot[c]) - x[c2]);
            st->worst_vs_ref = fmax(st->worst_vs_ref, e);
            assert_near(r_to_double(qdot[c]), x[c2], TOL(1e-8, 1e-4, 1e-3));
            c2++;
        }
        /* the residual J·q̇ − V over the task rows, in double on the core's own J */
        for (int r = 0; r < task; r++) {
            double s2 = 0;
            for (int c = 0; c < n; c++) {
                s2 += r_to_double(ks.J.a[r][c]) * r_to_double(qdot[c]);
            }
            double e = fabs(s2 - r_to_double(vs[r]));
            st->worst_resid = fmax(st->worst_resid, e);
            assert_near(s2, r_to_double(vs[r]), TOL(1e-9, 2e-5, 2e-4));
        }
        st->solved++;
    }
}

static void check_robot(const char *name, int task, uint64_t seed)
{
    chain_model_t m;
    ts_load_robot(name, &m);
    kr_model_t k;
    kr_from_model(&m, &k);
    ts_rng_t rng;
    ts_rng_seed(&rng, seed);
    sq_stats_t st = {0, 0, 0};
    for (int s = 0; s < N_CONFIGS; s++) {
        real_t q[7];
        ts_random_q(&rng, &m, 0.0, q);
        check_config(&m, &k, q, task, &rng, &st);
    }
    print_message("%s task %d: %d solves, worst residual %.3g, worst |qdot - qdot_ref| %.3g rad/s\n", name, task,
                  st.solved, st.worst_resid, st.worst_vs_ref);
    assert_true(st.solved > N_CONFIGS); /* most configurations and ks qualify */
}

static void test_wam7_every_k(void **state)
{
    (void)state;
    check_robot("wam7", 6, 17);
}

static void test_hubo_every_k(void **state)
{
    (void)state;
    check_robot("hubo_arm", 6, 19);
}

static void test_wam4_position_every_k(void **state)
{
    (void)state;
    check_robot("wam4", 3, 23);
}

/* The paper's experiment: 4-DOF WAM, position only, joint 3 fixed: J_sq = columns 1, 2, 4. */
static void test_wam4_joint3_columns(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam4", &m);
    real_t q[4] = {R(0.3), R(0.5), R(-0.2), R(1.4)};
    kin_state_t ks;
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    sq_factor_t f;
    assert_int_equal(square_jacobian_factor(&ks.J, 3, 3, SQ_DET_MIN_DEFAULT, &f), SQ_OK);
    mat_t sq;
    mat_init(&sq, 3, 3);
    const int cols[3] = {0, 1, 3};
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            sq.a[r][c] = ks.J.a[r][cols[c]];
        }
        assert_real_near(f.jk[r], ks.J.a[r][2], 0.0);
    }
    assert_near(r_to_double(f.det), r_to_double(mat_det(&sq)), 0.0);
}

/* Factor once, solve many rates/twists: the same answers as one-shot solves. */
static void test_factor_reuse(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    real_t q[7] = {R(0.1), R(0.2), R(0.3), R(0.4), R(0.5), R(0.6), R(0.7)};
    kin_state_t ks;
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    sq_factor_t f;
    assert_int_equal(square_jacobian_factor(&ks.J, 6, 3, SQ_DET_MIN_DEFAULT, &f), SQ_OK);
    ts_rng_t rng;
    ts_rng_seed(&rng, 4);
    for (int t = 0; t < 20; t++) {
        real_t v[6];
        for (int i = 0; i < 6; i++) {
            v[i] = r_from_double(ts_rng_uniform(&rng, -0.1, 0.1));
        }
        real_t rate = r_from_double(ts_rng_uniform(&rng, -1, 1));
        real_t a[7], b[7];
        assert_int_equal(square_jacobian_solve_factored(&f, rate, v, a), SQ_OK);
        assert_int_equal(square_jacobian_solve(&ks.J, 6, 3, rate, v, SQ_DET_MIN_DEFAULT, b, NULL), SQ_OK);
        for (int i = 0; i < 7; i++) {
            assert_real_near(a[i], b[i], 0.0);
        }
        assert_real_near(a[2], rate, 0.0);
    }
}

/* k = 0 with a square J (n == task): plain solve. */
static void test_no_fixed_joint_square(void **state)
{
    (void)state;
    mat_t j;
    mat_init(&j, 6, 3);
    j.a[0][0] = R(2.0);
    j.a[1][1] = R(0.5);
    j.a[2][2] = R(-1.0);
    j.a[0][2] = R(0.25);
    real_t v[3] = {R(1.0), R(0.5), R(0.25)};
    real_t qd[3];
    real_t det;
    assert_int_equal(square_jacobian_solve(&j, 3, 0, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det), SQ_OK);
    assert_near(r_to_double(det), -1.0, TOL(1e-15, 1e-6, 2e-6));
    assert_near(r_to_double(qd[2]), -0.25, TOL(1e-15, 1e-6, 4e-6));
    assert_near(r_to_double(qd[1]), 1.0, TOL(1e-15, 1e-6, 4e-6));
    assert_near(r_to_double(qd[0]), (1.0 - 0.25 * -0.25) / 2.0, TOL(1e-15, 1e-6, 4e-6));
}

static void test_singular_status(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    /* home: q6 = 0 puts joints 5 and 7 on one axis through the wrist centre: columns 5 and 7 are
     * equal, so every J_sq that keeps both is singular; fixing 5 or 7 removes the duplicate */
    real_t q[7] = {R(0), R(-2), R(0), R(3.13), R(0), R(0), R(0)};
    kin_state_t ks;
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    real_t v[6] = {R(0.01), R(0), R(0), R(0), R(0), R(0)};
    real_t qd[7];
    real_t det;
    for (int k = 1; k <= 7; k++) {
        qd[0] = R(9.0);
        sq_status_t s = square_jacobian_solve(&ks.J, 6, k, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det);
        if (k == 5 || k == 7) {
            assert_int_equal(s, SQ_OK);
            assert_true(r_gt(r_abs(det), R(1e-3)));
        } else {
            assert_int_equal(s, SQ_SINGULAR);
            assert_true(r_lt(r_abs(det), R(1e-5)));
            for (int i = 0; i < 7; i++) {
                assert_true(r_is_zero(qd[i])); /* zeroed, never garbage */
            }
        }
    }
    /* approaching the wrist singularity: |det| falls linearly in q6; the threshold decides */
    /* (here det J_sq ≈ 0.0107·q6: q6 = 5e-4 gives 5.4e-6 < the default 1e-5) */
    q[5] = R(5e-4);
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    assert_int_equal(square_jacobian_solve(&ks.J, 6, 3, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det), SQ_SINGULAR);
    assert_near(r_to_double(det), 5.35e-6, TOL(5e-8, 5e-8, 1e-6));
#if !defined(REAL_FIXED)
    /* the threshold is the caller's: a smaller one accepts it (not in fixed point, where 5e-6 is 5 LSB) */
    assert_int_equal(square_jacobian_solve(&ks.J, 6, 3, R_ZERO, v, R(1e-7), qd, &det), SQ_OK);
#endif
    q[5] = R(0.3);
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    assert_int_equal(square_jacobian_solve(&ks.J, 6, 3, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det), SQ_OK);
}

static void test_bad_input(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    real_t q[7] = {R(0.1), R(0.2), R(0.3), R(0.4), R(0.5), R(0.6), R(0.7)};
    kin_state_t ks;
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    real_t v[6] = {R(0.01), R(0), R(0), R(0), R(0), R(0)};
    real_t qd[7];
    real_t det;
    assert_int_equal(square_jacobian_solve(&ks.J, 6, 0, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det), SQ_BAD_INPUT);
    assert_int_equal(square_jacobian_solve(&ks.J, 6, 8, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det), SQ_BAD_INPUT);
    assert_int_equal(square_jacobian_solve(&ks.J, 5, 3, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det), SQ_BAD_INPUT);
    assert_int_equal(square_jacobian_solve(&ks.J, 3, 3, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det), SQ_BAD_INPUT);
    assert_true(r_is_zero(det));
    assert_int_equal(square_jacobian_solve(NULL, 6, 3, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det), SQ_BAD_INPUT);
    v[4] = r_from_double(NAN);
    assert_int_equal(square_jacobian_solve(&ks.J, 6, 3, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det), SQ_BAD_INPUT);
    v[4] = R_ZERO;
    assert_int_equal(square_jacobian_solve(&ks.J, 6, 3, r_from_double(INFINITY), v, SQ_DET_MIN_DEFAULT, qd, &det),
                     SQ_BAD_INPUT);
    for (int i = 0; i < 7; i++) {
        assert_true(r_is_zero(qd[i]));
    }
    assert_string_equal(square_solve_strerror(SQ_SINGULAR), "singular");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wam7_every_k),       cmocka_unit_test(test_hubo_every_k),
        cmocka_unit_test(test_wam4_position_every_k), cmocka_unit_test(test_wam4_joint3_columns),
        cmocka_unit_test(test_factor_reuse),       cmocka_unit_test(test_no_fixed_joint_square),
        cmocka_unit_test(test_singular_status),    cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
