/* Small linear algebra (firmware/core/linalg.c): vector and rotation
 * identities, exp/log maps (near 0 and near π), frames, LU with partial
 * pivoting (determinant, solve, singular and size errors, conditioning
 * estimates), maximal minors (Cauchy–Binet) and the scaled product.
 *
 * Tolerances: double 1e-12 (a few roundings of O(1) numbers); float 1e-5;
 * fixed 2e-5 (2^-20 = 9.5e-7 per operation, ~20 operations deep). Random
 * matrices have entries in [-1, 1]; their solves are checked on matrices with
 * |det| > 0.05 so the error bound stays condition-independent. */
#include "test_support.h"

#include "kin_ref.h"
#include "linalg.h"

#define EPS TOL(1e-12, 1e-5, 2e-5)

static vec3_t rand_vec(ts_rng_t *r, double s)
{
    return vec3_make(r_from_double(ts_rng_uniform(r, -s, s)), r_from_double(ts_rng_uniform(r, -s, s)),
                     r_from_double(ts_rng_uniform(r, -s, s)));
}

static void test_vec3(void **state)
{
    (void)state;
    ts_rng_t rng;
    ts_rng_seed(&rng, 1);
    for (int i = 0; i < 200; i++) {
        vec3_t a = rand_vec(&rng, 1.0), b = rand_vec(&rng, 1.0);
        vec3_t c = vec3_cross(a, b);
        assert_near(r_to_double(vec3_dot(c, a)), 0.0, EPS);
        assert_near(r_to_double(vec3_dot(c, b)), 0.0, EPS);
        vec3_t c2 = vec3_cross(b, a);
        for (int k = 0; k < 3; k++) {
            assert_near(r_to_double(c.x[k]), -r_to_double(c2.x[k]), EPS);
        }
        double ad[3] = {r_to_double(a.x[0]), r_to_double(a.x[1]), r_to_double(a.x[2])};
        assert_near(r_to_double(vec3_norm(a)), kr_norm(ad), EPS);
        vec3_t u = vec3_normalize(a);
        assert_near(r_to_double(vec3_norm(u)), 1.0, EPS);
        vec3_t s = vec3_sub(vec3_add(a, b), b);
        vec3_t m = vec3_mac(b, R(2.0), a); /* 2b + a */
        for (int k = 0; k < 3; k++) {
            assert_near(r_to_double(s.x[k]), ad[k], EPS);
            assert_near(r_to_double(m.x[k]), 2 * r_to_double(b.x[k]) + ad[k], EPS);
        }
        /* [a×]·b = a × b */
        mat3_t sk = mat3_skew(a);
        vec3_t sb = mat3_mul_vec(&sk, b);
        for (int k = 0; k < 3; k++) {
            assert_near(r_to_double(sb.x[k]), r_to_double(c.x[k]), EPS);
        }
    }
    /* a tiny vector keeps its norm in fixed point (scaled sum of squares) */
    vec3_t t = vec3_make(R(3e-4), R(4e-4), R_ZERO);
    assert_near(r_to_double(vec3_norm(t)), 5e-4, TOL(1e-15, 1e-10, 2e-6));
    assert_near(r_to_double(vec3_norm(vec3_zero())), 0.0, 0.0);
}

static void test_rotations(void **state)
{
    (void)state;
    ts_rng_t rng;
    ts_rng_seed(&rng, 2);
    for (int i = 0; i < 300; i++) {
        /* angles across (0, π), including the ends */
        double ang = i < 10 ? 1e-5 * i : (i < 20 ? M_PI - 1e-4 * (i - 9) : ts_rng_uniform(&rng, 0, M_PI));
        vec3_t u = vec3_normalize(rand_vec(&rng, 1.0));
        vec3_t w = vec3_scale(u, r_from_double(ang));
        mat3_t r = rot_exp(w);
        /* orthonormal, det +1 */
        mat3_t rtr = mat3_tmul(&r, &r);
        for (int a = 0; a < 3; a++) {
            for (int b = 0; b < 3; b++) {
                assert_near(r_to_double(rtr.m[a][b]), a == b ? 1.0 : 0.0, EPS);
            }
        }
        assert_near(r_to_double(mat3_det(&r)), 1.0, EPS);
        /* log(exp(w)) = w (angle < π) */
        vec3_t w2 = rot_log(&r);
        double tol = TOL(1e-9, 2e-4, 4e-4); /* near π the axis comes from the diagonal: √eps */
        for (int k = 0; k < 3; k++) {
            assert_near(r_to_double(w2.x[k]), r_to_double(w.x[k]), tol);
        }
        /* rot_error: exp(e)·R = Rd */
        vec3_t w3 = vec3_scale(vec3_normalize(rand_vec(&rng, 1.0)), r_from_double(ts_rng_uniform(&rng, 0, 3.0)));
        mat3_t rd = rot_exp(w3);
        vec3_t e = rot_error(&rd, &r);
        mat3_t re = rot_exp(e);
        mat3_t back = mat3_mul(&re, &r);
        for (int a = 0; a < 3; a++) {
            for (int b = 0; b < 3; b++) {
                assert_near(r_to_double(back.m[a][b]), r_to_double(rd.m[a][b]), TOL(1e-9, 2e-4, 4e-4));
            }
        }
    }
    mat3_t id = mat3_identity();
    vec3_t z = rot_log(&id);
    assert_near(r_to_double(vec3_norm(z)), 0.0, 0.0);
}

static void test_frames(void **state)
{
    (void)state;
    ts_rng_t rng;
    ts_rng_seed(&rng, 3);
    for (int i = 0; i < 100; i++) {
        frame_t f;
        f.R = rot_exp(rand_vec(&rng, 2.0));
        f.p = rand_vec(&rng, 1.0);
        frame_t g;
        g.R = rot_exp(rand_vec(&rng, 2.0));
        g.p = rand_vec(&rng, 1.0);
        frame_t fi = frame_inverse(&f);
        frame_t id = frame_compose(&f, &fi);
        for (int k = 0; k < 3; k++) {
            assert_near(r_to_double(id.p.x[k]), 0.0, EPS);
            for (int j = 0; j < 3; j++) {
                assert_near(r_to_double(id.R.m[k][j]), k == j ? 1.0 : 0.0, EPS);
            }
        }
        /* (f·g)(p) = f(g(p)) */
        vec3_t p = rand_vec(&rng, 1.0);
        frame_t fg = frame_compose(&f, &g);
        vec3_t a = frame_apply(&fg, p);
        vec3_t gp = frame_apply(&g, p);
        vec3_t b = frame_apply(&f, gp);
        vec3_t dgp = frame_apply_dir(&g, p);
        vec3_t dfgp = frame_apply_dir(&f, dgp);
        vec3_t dd = frame_apply_dir(&fg, p);
        for (int k = 0; k < 3; k++) {
            assert_near(r_to_double(a.x[k]), r_to_double(b.x[k]), EPS);
            assert_near(r_to_double(dd.x[k]), r_to_double(dfgp.x[k]), EPS);
        }
    }
    /* the DH layout of libbarrett: a = 1, α = π/2, d = 2, θ = π/2 */
    frame_t h = frame_dh(R_ZERO, R_ONE, R(2.0), R(1.0), R_ZERO, R_ONE);
    assert_near(r_to_double(h.p.x[0]), 0.0, EPS);
    assert_near(r_to_double(h.p.x[1]), 1.0, EPS);
    assert_near(r_to_double(h.p.x[2]), 2.0, EPS);
    assert_near(r_to_double(h.R.m[0][2]), 1.0, EPS); /* sθ·sα */
    assert_near(r_to_double(h.R.m[2][1]), 1.0, EPS); /* sα */
}

static void rand_mat(ts_rng_t *r, mat_t *m, int rows, int cols, double A[7][7])
{
    mat_init(m, rows, cols);
    for (int i = 0; i < rows; i++) {
        for (int j = 0; j < cols; j++) {
            double v = ts_rng_uniform(r, -1, 1);
            m->a[i][j] = r_from_double(v);
            A[i][j] = r_to_double(m->a[i][j]);
        }
    }
}

static void test_lu(void **state)
{
    (void)state;
    ts_rng_t rng;
    ts_rng_seed(&rng, 4);
    int solved = 0;
    double worst_ratio = 0;
    for (int i = 0; i < 500; i++) {
        int n = 1 + i % 6;
        mat_t m;
        double A[7][7];
        rand_mat(&rng, &m, n, n, A);
        lu_t lu;
        linalg_error_t e = lu_factor(&m, &lu);
        assert_int_equal(e, LINALG_OK);
        double det = kr_det(n, A);
        assert_near(r_to_double(lu.det), det, TOL(1e-12, 2e-5, 5e-5));
        assert_near(r_to_double(mat_det(&m)), det, TOL(1e-12, 2e-5, 5e-5));
        assert_true(r_to_double(lu.rcond) > 0 && r_to_double(lu.rcond) <= 1.0);
        if (fabs(det) < 0.05) {
            continue;
        }
        double b[7] = {0}, x[7] = {0};
        real_t br[6], xr[6];
        for (int k = 0; k < n; k++) {
            br[k] = r_from_double(ts_rng_uniform(&rng, -1, 1));
            b[k] = r_to_double(br[k]);
        }
        assert_true(kr_solve(n, A, b, x));
        assert_int_equal(lu_solve(&lu, br, xr), LINALG_OK);
        double xmax = 0;
        for (int k = 0; k < n; k++) {
            xmax = fmax(xmax, fabs(x[k]));
        }
        for (int k = 0; k < n; k++) {
            assert_near(r_to_double(xr[k]), x[k], TOL(1e-10, 1e-4, 1e-3) * fmax(1.0, xmax));
        }
        /* aliasing x = b is allowed */
        assert_int_equal(lu_solve(&lu, br, br), LINALG_OK);
        assert_near(r_to_double(br[0]), r_to_double(xr[0]), 0.0);
        /* Hager's estimate is a lower bound of ‖A⁻¹‖₁: rcond1 >= the truth, and within 10× of it
         * (measured worst 6.9 over these matrices) */
        double inv_norm = 0;
        for (int c = 0; c < n; c++) {
            double ec[7] = {0}, col[7];
            ec[c] = 1;
            kr_solve(n, A, ec, col);
            double s = 0;
            for (int k = 0; k < n; k++) {
                s += fabs(col[k]);
            }
            inv_norm = fmax(inv_norm, s);
        }
        double anorm = r_to_double(mat_norm1(&m));
        double rc_true = 1.0 / (anorm * inv_norm);
        double rc = r_to_double(lu_rcond1(&lu));
        assert_true(rc >= rc_true * TOL(0.999, 0.99, 0.95));
        worst_ratio = fmax(worst_ratio, rc / rc_true);
        assert_true(rc <= 10.0 * rc_true + TOL(1e-12, 1e-5, 1e-4));
        solved++;
    }
    print_message("rcond1 / true rcond: worst %.3g over %d matrices\n", worst_ratio, solved);
    assert_true(solved > 100);
    /* identity: rcond 1, det 1 */
    mat_t id;
    mat_identity(&id, 6);
    lu_t lu;
    lu_factor(&id, &lu);
    assert_near(r_to_double(lu.rcond), 1.0, 0.0);
    assert_near(r_to_double(lu_rcond1(&lu)), 1.0, TOL(1e-12, 1e-6, 1e-5));
    assert_near(r_to_double(lu.det), 1.0, 0.0);
}

static void test_lu_singular_and_size(void **state)
{
    (void)state;
    mat_t m;
    mat_init(&m, 3, 3);
    m.a[0][0] = R(1);
    m.a[0][1] = R(2);
    m.a[1][0] = R(2);
    m.a[1][1] = R(4); /* rank 1 in the top-left, zero last row */
    lu_t lu;
    assert_int_equal(lu_factor(&m, &lu), LINALG_ERR_SINGULAR);
    assert_true(r_is_zero(lu.det));
    assert_true(r_is_zero(lu.rcond));
    real_t b[3] = {R_ONE, R_ONE, R_ONE}, x[3];
    assert_int_equal(lu_solve(&lu, b, x), LINALG_ERR_SINGULAR);
    assert_true(r_is_zero(mat_det(&m)));
    mat_t r;
    mat_init(&r, 3, 4);
    assert_int_equal(lu_factor(&r, &lu), LINALG_ERR_SIZE);
    assert_int_equal(mat_init(&r, 7, 2), LINALG_ERR_SIZE);
    assert_int_equal(r.rows, 0);
    assert_int_equal(mat_init(&r, 2, 8), LINALG_ERR_SIZE);
    mat_t a, bb, out;
    mat_init(&a, 2, 3);
    mat_init(&bb, 2, 3);
    assert_int_equal(mat_mul(&a, &bb, &out), LINALG_ERR_SIZE);
    assert_non_null(linalg_strerror(LINALG_ERR_SIZE));
}

static void test_products_and_minors(void **state)
{
    (void)state;
    ts_rng_t rng;
    ts_rng_seed(&rng, 5);
    for (int i = 0; i < 200; i++) {
        int rows = 1 + i % 6;
        mat_t a;
        double A[7][7];
        rand_mat(&rng, &a, rows, rows + 1, A);
        /* A·Aᵀ by mat_mul of the transpose and by mat_mul_bt agree */
        mat_t at, g1, g2;
        assert_int_equal(mat_mul_bt(&a, &a, &g2), LINALG_OK);
        if (rows < 6) { /* a 7-row transpose does not fit mat_t */
            assert_int_equal(mat_transpose(&a, &at), LINALG_OK);
            assert_int_equal(mat_mul(&a, &at, &g1), LINALG_OK);
            assert_near(r_to_double(mat_max_abs_diff(&g1, &g2)), 0.0, EPS);
        } else {
            assert_int_equal(mat_transpose(&a, &at), LINALG_ERR_SIZE);
        }
        /* Cauchy–Binet: det(A·Aᵀ) = Σ minors² */
        real_t mi[7];
        assert_int_equal(mat_maximal_minors(&a, mi), LINALG_OK);
        double s = 0;
        for (int k = 0; k <= rows; k++) {
            s += r_to_double(mi[k]) * r_to_double(mi[k]);
        }
        double G[7][7];
        memset(G, 0, sizeof G);
        for (int p = 0; p < rows; p++) {
            for (int q = 0; q < rows; q++) {
                for (int c = 0; c <= rows; c++) {
                    G[p][q] += A[p][c] * A[q][c];
                }
            }
        }
        double dg = kr_det(rows, G);
        assert_near(s, dg, TOL(1e-11, 1e-4, 1e-3) * fmax(1.0, dg));
        assert_near(r_to_double(mat_det_aat(&a)), dg, TOL(1e-11, 1e-4, 1e-3) * fmax(1.0, dg));
        double nrm = r_to_double(linalg_norm(mi, rows + 1));
        assert_near(nrm * nrm, s, TOL(1e-11, 1e-4, 1e-3) * fmax(1.0, s));
        /* y = A·x */
        real_t x[7], y[6];
        for (int c = 0; c <= rows; c++) {
            x[c] = r_from_double(ts_rng_uniform(&rng, -1, 1));
        }
        mat_mul_vec(&a, x, y);
        for (int p = 0; p < rows; p++) {
            double e = 0;
            for (int c = 0; c <= rows; c++) {
                e += A[p][c] * r_to_double(x[c]);
            }
            assert_near(r_to_double(y[p]), e, EPS);
        }
    }
    /* a product of small factors keeps its relative precision in fixed point */
    real_t f[6] = {R(0.02), R(0.03), R(0.05), R(40.0), R(30.0), R(0.7)};
    double want = 1;
    for (int i = 0; i < 6; i++) {
        want *= r_to_double(f[i]); /* the representable inputs */
    }
    assert_near(r_to_double(linalg_product(f, 6)), want, TOL(1e-15 * want, 1e-7 * want, 1e-6)); /* fixed: 1 LSB */
    real_t g[3] = {R(0.001), R(0.002), R(0.5)};
    double want2 = r_to_double(g[0]) * r_to_double(g[1]) * r_to_double(g[2]);
    assert_near(r_to_double(linalg_product(g, 3)), want2, TOL(1e-18, 1e-12, 1e-6)); /* ~1 LSB in fixed */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vec3),  cmocka_unit_test(test_rotations),           cmocka_unit_test(test_frames),
        cmocka_unit_test(test_lu),    cmocka_unit_test(test_lu_singular_and_size), cmocka_unit_test(test_products_and_minors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
