/* The decoupled Jacobian J = U6·J_W (firmware/core/jacobian_decoupled.c) and
 * the singularity measures and classes (firmware/core/singularity.c), after
 * Jeong & Lee 2022; the rule is derived in docs/singularity.md.
 *
 *  - J = U6·J_W to rounding and det(J·Jᵀ) = det(J_W·J_Wᵀ) (Corollary 1) on
 *    1000 random configurations of the WAM 7-DOF and the HUBO arm;
 *  - every measure against the double reference (kin_ref.h) or geometry:
 *    w, sqrt(det J_C·J_Cᵀ), |sin q6|, |sin q2|, the shoulder–wrist distance,
 *    its extremes (vs a scan over q4), dr/dq4 (vs differences), det J_sq;
 *  - classification on constructed singular configurations of each robot
 *    (stretched elbow, wrist lock, shoulder lock, locks on the swivel axis),
 *    the same class in every scalar build;
 *  - agreement with a brute-force self-motion probe on random near-singular
 *    samples (the configurations above, perturbed by 2e-4 rad per joint).
 *
 * Tolerances (documented per check below): double identities 1e-9 relative
 * (det; measured 1.2e-14) and 1e-14 absolute (U6·J_W; measured 2.2e-16, one
 * rounding); float 1e-4 relative (measured 1.2e-5) / 2e-6 absolute; fixed
 * 2e-3 relative on det(J·Jᵀ) for w >= 0.01 (measured 3.2e-4: det = w² is
 * formed from 2^-20 Jacobian entries through the maximal minors) and 2e-5
 * absolute on U6·J_W (measured 1.9e-6). */
#include "test_support.h"

#include "jacobian_decoupled.h"
#include "kin_ref.h"
#include "kinematics.h"
#include "singularity.h"

#define N_RANDOM 1000

static void to_double(const real_t *q, double *qd, int n)
{
    for (int i = 0; i < n; i++) {
        qd[i] = r_to_double(q[i]);
    }
}

static void to_real(const double *qd, real_t *q, int n)
{
    for (int i = 0; i < n; i++) {
        q[i] = r_from_double(qd[i]);
    }
}

static void check_decoupled(const char *name, uint64_t seed)
{
    chain_model_t m;
    ts_load_robot(name, &m);
    ts_rng_t rng;
    ts_rng_seed(&rng, seed);
    double worst_rel = 0, worst_abs = 0;
    for (int s = 0; s < N_RANDOM; s++) {
        real_t q[7];
        ts_random_q(&rng, &m, 0.0, q);
        for (int ref = 0; ref < 2; ref++) {
            kin_state_t ks;
            assert_int_equal(kinematics_compute(&m, q, ref ? KIN_REF_WRIST : KIN_REF_TOOL, &ks), KIN_OK);
            jacd_t d;
            assert_int_equal(jacobian_decouple(&ks, &d), JACD_OK);
            mat_t j2;
            jacobian_recompose(&d, &j2);
            double e = r_to_double(mat_max_abs_diff(&j2, &ks.J));
            worst_abs = fmax(worst_abs, e);
            assert_near(e, 0.0, TOL(1e-14, 2e-6, 2e-5));
            /* the blocks are what the appendix says */
            for (int r = 0; r < 3; r++) {
                for (int c = 0; c < 4; c++) {
                    assert_real_near(d.JB[r][c], ks.J.a[r + 3][c], 0.0);
                }
                for (int c = 0; c < 3; c++) {
                    assert_real_near(d.JD.m[r][c], ks.J.a[r + 3][c + 4], 0.0);
                }
            }
            if (ref) {
                assert_near(r_to_double(vec3_norm(d.p_w)), 0.0, 1e-12); /* at the wrist: U6 = I */
            }
            /* det(A·Aᵀ) = Σ (maximal minors)² (Cauchy–Binet): J's and J_W's own minors */
            real_t mi[7];
            assert_int_equal(mat_maximal_minors(&ks.J, mi), LINALG_OK);
            double wjj = r_to_double(linalg_norm(mi, 7));
            assert_int_equal(mat_maximal_minors(&d.JW, mi), LINALG_OK);
            double wjw = r_to_double(linalg_norm(mi, 7));
            double djj = wjj * wjj;
            double djw = wjw * wjw;
            double scale = fmax(fabs(djj), 1e-300);
            double mjj = 0;
            {
                double qd[7], Jr[6][7];
                to_double(q, qd, 7);
                kr_model_t k;
                kr_from_model(&m, &k);
                kr_jacobian(&k, qd, ref, Jr, NULL, NULL);
                double w = kr_sqrt_det_jjt(6, 7, Jr);
                mjj = w * w;
            }
            if (mjj >= 1e-4) { /* w >= 0.01 */
                double rel = fabs(djj - djw) / scale;
                worst_rel = fmax(worst_rel, rel);
                assert_near(djw, djj, TOL(1e-9, 1e-4, 2e-3) * scale);
                assert_near(djj, mjj, TOL(1e-9, 1e-4, 2e-3) * mjj);
            } else {
                assert_near(djw, djj, TOL(1e-12, 1e-7, 1e-5));
            }
        }
    }
    print_message("%s: worst |U6·J_W - J| = %.3g, worst rel |det JJᵀ - det J_W J_Wᵀ| = %.3g (w >= 0.01)\n", name,
                  worst_abs, worst_rel);
}

static void test_decoupled_wam7(void **state)
{
    (void)state;
    check_decoupled("wam7", 101);
}

static void test_decoupled_hubo(void **state)
{
    (void)state;
    check_decoupled("hubo_arm", 103);
}

static void test_decoupled_needs_wrist(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam4", &m);
    real_t q[4] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    kin_state_t ks;
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    jacd_t d;
    assert_int_equal(jacobian_decouple(&ks, &d), JACD_ERR_NO_WRIST);
    assert_int_equal(jacobian_decouple(NULL, &d), JACD_ERR_BAD_INPUT);
}

/* r = |W - S| from the reference, W = wrist centre (or tool for 4 joints), S = o_2. */
static double ref_r(const kr_model_t *k, const double *q)
{
    kr_frame_t fr[8], t;
    kr_fk(k, q, fr, &t);
    const double *w = k->wc > 0 ? fr[k->wc].p : t.p;
    double d[3] = {w[0] - fr[2].p[0], w[1] - fr[2].p[1], w[2] - fr[2].p[2]};
    return kr_norm(d);
}

static void check_measures(const char *name, uint64_t seed)
{
    chain_model_t m;
    ts_load_robot(name, &m);
    kr_model_t k;
    kr_from_model(&m, &k);
    int n = m.n_joints;
    int task = n >= 6 ? 6 : 3;
    ts_rng_t rng;
    ts_rng_seed(&rng, seed);
    /* extremes of r over q4, by a fine scan of the reference (independent of the closed form) */
    double q0[7] = {0.3, 0.2, -0.4, 0.5, 0.1, 0.2, 0.3};
    double rmax = 0, rmin = 1e9;
    for (int i = 0; i <= 20000; i++) {
        double qq[7];
        memcpy(qq, q0, sizeof qq);
        qq[3] = -M_PI + 2 * M_PI * i / 20000.0;
        double r = ref_r(&k, qq);
        rmax = fmax(rmax, r);
        rmin = fmin(rmin, r);
    }
    for (int s = 0; s < 300; s++) {
        real_t q[7];
        ts_random_q(&rng, &m, 0.0, q);
        double qd[7];
        to_double(q, qd, n);
        kin_state_t ks;
        kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
        int kfix = 1 + s % n;
        sing_measures_t ms;
        assert_int_equal(singularity_measure(&m, &ks, kfix, &ms), SING_OK);
        assert_int_equal(ms.task_dim, task);
        double J[6][7];
        kr_jacobian(&k, qd, 0, J, NULL, NULL);
        double w = kr_sqrt_det_jjt(task, n, J);
        assert_near(r_to_double(ms.manipulability), w, TOL(1e-10, 1e-5, 1e-4) + TOL(1e-9, 1e-4, 5e-3) * w);
        /* w of the 6-D task does not depend on the reference point (det U6 = 1) */
        if (task == 6) {
            kin_state_t kw;
            kinematics_compute(&m, q, KIN_REF_WRIST, &kw);
            sing_measures_t mw;
            singularity_measure(&m, &kw, kfix, &mw);
            assert_near(r_to_double(mw.manipulability), r_to_double(ms.manipulability),
                        TOL(1e-10, 1e-5, 1e-4) + TOL(1e-9, 1e-4, 5e-3) * w);
            assert_true(ms.has_decoupled);
            assert_near(r_to_double(ms.det_jw), w * w, TOL(1e-10, 1e-6, 2e-5) + TOL(1e-9, 1e-4, 2e-2) * w * w);
        } else {
            assert_false(ms.has_decoupled);
        }
        /* det of the square Jacobian with joint kfix removed */
        if (n == task + 1) {
            double A[7][7];
            for (int r = 0; r < task; r++) {
                int c2 = 0;
                for (int c = 0; c < n; c++) {
                    if (c != kfix - 1) {
                        A[r][c2++] = J[r][c];
                    }
                }
            }
            double dref = kr_det(task, A);
            assert_near(r_to_double(ms.det_square), dref, TOL(1e-12, 2e-6, 2e-5) + TOL(1e-9, 1e-4, 2e-3) * fabs(dref));
        }
        /* upper arm, distance, extremes, rate */
        assert_true(ms.has_upper);
        double r = ref_r(&k, qd);
        assert_near(r_to_double(ms.sw_distance), r, TOL(1e-12, 1e-6, 1e-5));
        assert_near(r_to_double(ms.sw_distance_max), rmax, TOL(1e-8, 2e-6, 2e-5));
        assert_near(r_to_double(ms.sw_distance_min), rmin, TOL(1e-6, 5e-6, 4e-5)); /* scan step at the min */
        assert_true(r_to_double(ms.sw_margin) >= 0);
        assert_near(r_to_double(ms.sw_margin), fmin(rmax - r, r - rmin), TOL(1e-6, 5e-6, 4e-5));
        double qp[7], qm[7];
        memcpy(qp, qd, sizeof qp);
        memcpy(qm, qd, sizeof qm);
        qp[3] += 1e-6;
        qm[3] -= 1e-6;
        double rate = (ref_r(&k, qp) - ref_r(&k, qm)) / 2e-6;
        assert_near(r_to_double(ms.sw_rate_q4), rate, TOL(1e-8, 2e-6, 2e-5));
        /* sqrt(det J_C·J_Cᵀ): position rows of the Jacobian at W over joints 1-4 */
        double Jw[6][7];
        kr_jacobian(&k, qd, k.wc > 0, Jw, NULL, NULL);
        double u = kr_sqrt_det_jjt(3, 4, Jw);
        assert_near(r_to_double(ms.upper_arm), u, TOL(1e-12, 1e-6, 2e-5) + TOL(1e-9, 1e-4, 5e-3) * u);
        if (strcmp(name, "wam7") == 0) {
            assert_near(r_to_double(ms.wrist), fabs(sin(qd[5])), TOL(1e-12, 1e-6, 1e-5));
            assert_near(r_to_double(ms.shoulder), fabs(sin(qd[1])), TOL(1e-12, 1e-6, 1e-5));
        }
    }
}

static void test_measures_wam7(void **state)
{
    (void)state;
    check_measures("wam7", 7);
}

static void test_measures_wam4(void **state)
{
    (void)state;
    check_measures("wam4", 4);
}

static void test_measures_hubo(void **state)
{
    (void)state;
    check_measures("hubo_arm", 9);
}

/* ---- constructed singular configurations ------------------------------------ */

typedef double (*scalar_fn_t)(const kr_model_t *k, const double *q);

/* Root of f in q[j] on [lo, hi] by a sign-change scan + bisection (double). Returns 0 if none. */
static int find_root(const kr_model_t *k, double *q, int j, double lo, double hi, scalar_fn_t f)
{
    const int N = 720;
    double prev_x = lo, prev = 0;
    for (int i = 0; i <= N; i++) {
        double x = lo + (hi - lo) * i / N;
        q[j] = x;
        double v = f(k, q);
        if (i > 0 && ((prev <= 0 && v >= 0) || (prev >= 0 && v <= 0))) {
            double a = prev_x, b = x, fa = prev;
            for (int it = 0; it < 200; it++) {
                double mid = 0.5 * (a + b);
                q[j] = mid;
                double fm = f(k, q);
                if ((fa <= 0 && fm <= 0) || (fa >= 0 && fm >= 0)) {
                    a = mid;
                    fa = fm;
                } else {
                    b = mid;
                }
            }
            q[j] = 0.5 * (a + b);
            return 1;
        }
        prev_x = x;
        prev = v;
    }
    return 0;
}

static void axes(const kr_model_t *k, const double *q, double z[8][3], double *wpt, double *s)
{
    kr_frame_t fr[8], t;
    kr_fk(k, q, fr, &t);
    for (int i = 0; i <= k->n; i++) {
        for (int r = 0; r < 3; r++) {
            z[i][r] = fr[i].R[r][2];
        }
    }
    for (int r = 0; r < 3; r++) {
        wpt[r] = k->wc > 0 ? fr[k->wc].p[r] : t.p[r];
        s[r] = fr[2].p[r];
    }
}

/* dr/dq4 by differences. */
static double f_rate(const kr_model_t *k, const double *q)
{
    double qp[7], qm[7];
    memcpy(qp, q, sizeof qp);
    memcpy(qm, q, sizeof qm);
    qp[3] += 1e-7;
    qm[3] -= 1e-7;
    return ref_r(k, qp) - ref_r(k, qm);
}

/* (W - S)·(z_a × z_b): zero when the shoulder–wrist line lies in the plane of axes a, b (1-based). */
static double sw_in_plane(const kr_model_t *k, const double *q, int a, int b)
{
    double z[8][3], w[3], s[3];
    axes(k, q, z, w, s);
    double d[3] = {w[0] - s[0], w[1] - s[1], w[2] - s[2]};
    double c[3];
    kr_cross(z[a - 1], z[b - 1], c);
    return kr_dot(d, c);
}

static double f_wrist(const kr_model_t *k, const double *q) { return sw_in_plane(k, q, 5, 6); }
static double f_shoulder(const kr_model_t *k, const double *q) { return sw_in_plane(k, q, 1, 2); }

/* |z_a × ŵ|: sine of the angle between joint a's axis and the shoulder–wrist line. */
static double axis_off_sw(const kr_model_t *k, const double *q, int a)
{
    double z[8][3], w[3], s[3];
    axes(k, q, z, w, s);
    double d[3] = {w[0] - s[0], w[1] - s[1], w[2] - s[2]};
    double c[3];
    kr_cross(z[a - 1], d, c);
    return kr_norm(c) / kr_norm(d);
}

typedef enum { C_STRETCH, C_WRIST, C_SHOULDER, C_SHOULDER_ON_AXIS } construct_t;

/* Builds a singular configuration of the given kind from random joints; returns 0 if the
 * random draw admits none (then the caller draws again). */
static int construct(const char *name, const kr_model_t *k, construct_t c, ts_rng_t *rng, double *q)
{
    int n = k->n;
    for (int i = 0; i < n; i++) {
        q[i] = ts_rng_uniform(rng, k->qmin[i] + 0.1, k->qmax[i] - 0.1);
    }
    int hubo = strcmp(name, "hubo_arm") == 0;
    switch (c) {
    case C_STRETCH:
        if (hubo) {
            q[3] = -0.202249; /* the PODO REB limit is the stretch singularity */
            return 1;
        }
        return find_root(k, q, 3, -0.5, 1.0, f_rate); /* WAM: r(q4) peaks at q4 = 0.2305 */
    case C_WRIST:
        /* a pure lock: the draw must keep the elbow off the stretch tolerance (|dr/dq4| well above
         * rate_tol) and the locked axis off the shoulder–wrist line (well above align_tol), else the
         * configuration is also near an inescapable one and the probe rightly says so */
        q[5] = 0.0; /* WAM and HUBO: z5 ∥ z7 at q6 = 0 */
        return fabs(f_rate(k, q)) / 2e-7 > 0.03 && find_root(k, q, 4, -M_PI, M_PI, f_wrist) &&
               axis_off_sw(k, q, 5) > 0.1;
    case C_SHOULDER:
        q[1] = hubo ? -M_PI / 2 : 0.0; /* z1 ∥ z3 */
        return fabs(f_rate(k, q)) / 2e-7 > 0.03 && find_root(k, q, 2, -2.5, 2.5, f_shoulder) &&
               axis_off_sw(k, q, 1) > 0.1;
    case C_SHOULDER_ON_AXIS:
        if (hubo) {
            return 0;
        }
        q[1] = 0.0; /* WAM: upper arm along z1 and, with q4 = 0, the wrist centre/tool on it */
        q[3] = 0.0;
        return 1;
    }
    return 0;
}

static sing_class_t classify_core(const chain_model_t *m, const double *qd, sing_measures_t *ms)
{
    real_t q[7];
    to_real(qd, q, m->n_joints);
    kin_state_t ks;
    assert_int_equal(kinematics_compute(m, q, KIN_REF_TOOL, &ks), KIN_OK);
    assert_int_equal(singularity_measure(m, &ks, 3, ms), SING_OK);
    sing_thresholds_t th = singularity_default_thresholds();
    return singularity_classify(ms, &th);
}

typedef struct {
    const char *robot;
    construct_t kind;
    sing_class_t want;
} case_t;

static const case_t cases[] = {
    {"wam7", C_STRETCH, SING_INESCAPABLE},      {"wam7", C_WRIST, SING_ESCAPABLE},
    {"wam7", C_SHOULDER, SING_ESCAPABLE},       {"wam7", C_SHOULDER_ON_AXIS, SING_INESCAPABLE},
    {"wam4", C_STRETCH, SING_INESCAPABLE},      {"wam4", C_SHOULDER, SING_ESCAPABLE},
    {"wam4", C_SHOULDER_ON_AXIS, SING_INESCAPABLE}, {"hubo_arm", C_STRETCH, SING_INESCAPABLE},
    {"hubo_arm", C_WRIST, SING_ESCAPABLE},      {"hubo_arm", C_SHOULDER, SING_ESCAPABLE},
};
#define N_CASES (int)(sizeof cases / sizeof cases[0])

static const char *const kind_name[] = {"stretch", "wrist lock", "shoulder lock", "shoulder lock on the swivel axis"};

static void test_classify_constructed(void **state)
{
    (void)state;
    for (int c = 0; c < N_CASES; c++) {
        chain_model_t m;
        ts_load_robot(cases[c].robot, &m);
        kr_model_t k;
        kr_from_model(&m, &k);
        ts_rng_t rng;
        ts_rng_seed(&rng, 1000 + (uint64_t)c);
        int done = 0;
        for (int tries = 0; done < 20 && tries < 400; tries++) {
            double q[7];
            if (!construct(cases[c].robot, &k, cases[c].kind, &rng, q)) {
                continue;
            }
            double J[6][7];
            kr_jacobian(&k, q, 0, J, NULL, NULL);
            int task = k.n >= 6 ? 6 : 3;
            assert_near(kr_sigma_min(task, k.n, J), 0.0, 1e-6); /* it is singular (double reference) */
            sing_measures_t ms;
            sing_class_t got = classify_core(&m, q, &ms);
            if (got != cases[c].want) {
                print_error("%s %s: class %s, want %s (w %.3g, rate %.3g, wrist %.3g, shoulder %.3g)\n",
                            cases[c].robot, kind_name[cases[c].kind], singularity_class_name(got),
                            singularity_class_name(cases[c].want), r_to_double(ms.manipulability),
                            r_to_double(ms.sw_rate_q4), r_to_double(ms.wrist), r_to_double(ms.shoulder));
                fail();
            }
            done++;
        }
        assert_int_equal(done, 20);
    }
}

static void test_classify_regular(void **state)
{
    (void)state;
    const char *robots[3] = {"wam7", "wam4", "hubo_arm"};
    for (int r = 0; r < 3; r++) {
        chain_model_t m;
        ts_load_robot(robots[r], &m);
        kr_model_t k;
        kr_from_model(&m, &k);
        ts_rng_t rng;
        ts_rng_seed(&rng, 77);
        int checked = 0;
        for (int s = 0; s < 300; s++) {
            double q[7];
            for (int i = 0; i < k.n; i++) {
                q[i] = ts_rng_uniform(&rng, k.qmin[i], k.qmax[i]);
            }
            double J[6][7];
            kr_jacobian(&k, q, 0, J, NULL, NULL);
            if (kr_sqrt_det_jjt(k.n >= 6 ? 6 : 3, k.n, J) < 0.01) {
                continue;
            }
            sing_measures_t ms;
            assert_int_equal(classify_core(&m, q, &ms), SING_REGULAR);
            checked++;
        }
        assert_true(checked > 150);
    }
}

/* Brute force (double reference): does a self-motion raise the smallest singular value?
 * The samples start at sigma_min ~ 1e-7..1e-4 (2e-4 rad off the singular set). Following the
 * self-motion for 1 rad of joint travel each way, the inescapable ones stay below 1.3e-4 and
 * the escapable ones reach 1e-3..0.17 (measured over these samples), so "grown" is 5e-4. */
#define BF_STEPS 100
#define BF_STEP 0.01
#define BF_GROWN 5e-4

static void test_classify_vs_bruteforce(void **state)
{
    (void)state;
    int agree = 0;
    for (int c = 0; c < N_CASES; c++) {
        chain_model_t m;
        ts_load_robot(cases[c].robot, &m);
        kr_model_t k;
        kr_from_model(&m, &k);
        ts_rng_t rng;
        ts_rng_seed(&rng, 2000 + (uint64_t)c);
        int done = 0;
        double lo_esc = 1e9, hi_inesc = 0;
        for (int tries = 0; done < 6 && tries < 200; tries++) {
            double q[7];
            if (!construct(cases[c].robot, &k, cases[c].kind, &rng, q)) {
                continue;
            }
            for (int i = 0; i < k.n; i++) {
                q[i] += ts_rng_uniform(&rng, -2e-4, 2e-4); /* near-singular, not exactly singular */
            }
            sing_measures_t ms;
            sing_class_t got = classify_core(&m, q, &ms);
            assert_int_not_equal(got, SING_REGULAR); /* still within the tolerance */
            double sigma = kr_selfmotion_sigma_max(&k, q, BF_STEPS, BF_STEP);
            sing_class_t bf = sigma >= BF_GROWN ? SING_ESCAPABLE : SING_INESCAPABLE;
            if (bf == SING_ESCAPABLE) {
                lo_esc = fmin(lo_esc, sigma);
            } else {
                hi_inesc = fmax(hi_inesc, sigma);
            }
            if (got != bf) {
                print_error("%s %s: core says %s, self-motion probe reaches sigma_min %.3g (%s); w %.3g rate %.3g "
                            "shoulder %.3g axis1 %.3g wrist %.3g axis5 %.3g\n",
                            cases[c].robot, kind_name[cases[c].kind], singularity_class_name(got), sigma,
                            singularity_class_name(bf), r_to_double(ms.manipulability), r_to_double(ms.sw_rate_q4),
                            r_to_double(ms.shoulder), r_to_double(ms.sw_axis1), r_to_double(ms.wrist),
                            r_to_double(ms.sw_axis5));
                fail();
            }
            agree++;
            done++;
        }
        print_message("%s %s: self-motion sigma_min reached: escapable >= %.3g, inescapable <= %.3g\n",
                      cases[c].robot, kind_name[cases[c].kind], lo_esc > 1e8 ? 0 : lo_esc, hi_inesc);
        assert_int_equal(done, 6);
    }
    assert_int_equal(agree, 6 * N_CASES);
}

static void test_hubo_stretch(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("hubo_arm", &m);
    real_t q[7] = {R(0.2), R(-0.3), R(0.4), R(-0.202249), R(0.1), R(0.5), R(0.2)};
    kin_state_t ks;
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    sing_measures_t ms;
    singularity_measure(&m, &ks, 3, &ms);
    assert_near(r_to_double(ms.sw_distance), 0.6935424, TOL(1e-7, 2e-6, 1e-5));
    assert_near(r_to_double(ms.sw_distance_max), 0.6935424, TOL(1e-7, 2e-6, 1e-5));
    assert_near(r_to_double(ms.sw_distance_min), 0.0099489, TOL(1e-7, 2e-6, 1e-5));
    assert_near(r_to_double(ms.sw_rate_q4), 0.0, TOL(1e-6, 2e-6, 1e-5));
    assert_near(r_to_double(ms.sw_margin), 0.0, TOL(1e-7, 2e-6, 1e-5));
    sing_thresholds_t th = singularity_default_thresholds();
    assert_int_equal(singularity_classify(&ms, &th), SING_INESCAPABLE);
    /* 0.3 rad into the range: regular, margin grows quadratically */
    q[3] = R(-0.502249);
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    singularity_measure(&m, &ks, 3, &ms);
    assert_int_equal(singularity_classify(&ms, &th), SING_REGULAR);
    kr_model_t k;
    kr_from_model(&m, &k);
    double qd[7];
    to_double(q, qd, 7);
    assert_near(r_to_double(ms.sw_margin), 0.6935424 - ref_r(&k, qd), TOL(1e-7, 2e-6, 1e-5));
    assert_true(r_to_double(ms.sw_margin) > 0.005); /* ≈ ½·0.173 m/rad²·(0.3 rad)² */
}

static void test_bad_input(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    real_t q[7] = {R(0.1), R(0.2), R(0.3), R(0.4), R(0.5), R(0.6), R(0.7)};
    kin_state_t ks;
    kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
    sing_measures_t ms;
    assert_int_equal(singularity_measure(&m, &ks, 8, &ms), SING_ERR_BAD_INPUT);
    assert_int_equal(singularity_measure(&m, &ks, -1, &ms), SING_ERR_BAD_INPUT);
    assert_int_equal(singularity_measure(NULL, &ks, 3, &ms), SING_ERR_BAD_INPUT);
    chain_model_t m4;
    ts_load_robot("wam4", &m4);
    assert_int_equal(singularity_measure(&m4, &ks, 3, &ms), SING_ERR_BAD_INPUT); /* model mismatch */
    assert_string_equal(singularity_class_name(SING_INESCAPABLE), "inescapable");
    assert_non_null(singularity_strerror(SING_ERR_BAD_INPUT));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decoupled_wam7),       cmocka_unit_test(test_decoupled_hubo),
        cmocka_unit_test(test_decoupled_needs_wrist), cmocka_unit_test(test_measures_wam7),
        cmocka_unit_test(test_measures_wam4),        cmocka_unit_test(test_measures_hubo),
        cmocka_unit_test(test_classify_constructed), cmocka_unit_test(test_classify_regular),
        cmocka_unit_test(test_classify_vs_bruteforce), cmocka_unit_test(test_hubo_stretch),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
