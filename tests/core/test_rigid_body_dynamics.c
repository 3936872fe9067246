/*
 * test_rigid_body_dynamics.c - M(q), Cᵀq̇, C·q̇ and the inverse dynamics of
 * rigid_body_dynamics.h against an independent plain-double model of the
 * same chain (tests/sim/sim_test_model.h: M from the link Jacobians, written
 * without this module's spatial algebra) and finite differences of it:
 *   - M symmetric positive definite, equal to the Jacobian-sum M (rotors on
 *     the diagonal), and ½q̇ᵀMq̇ = the link-by-link kinetic energy;
 *   - RNEA columns (q̈ = e_j, no gravity, q̇ = 0) equal M's columns, RNEA with
 *     gravity only equals dynamics_gravity_torques;
 *   - Cᵀq̇ equals ∂T/∂q by central differences of ½q̇ᵀM(q)q̇;
 *   - C·q̇ (RNEA, q̈ = 0) equals the Christoffel-symbol C·q̇ from finite
 *     differences of M, and Ṁ − 2C is skew (q̇ᵀ(Ṁq̇ − 2Cq̇) = 0, xᵀ(Ṁ − 2C)x = 0).
 * WAM 7, WAM 4 and the HUBO arm (rotated base), 50 random states each.
 */
#include "test_support.h"

#include <math.h>
#include <string.h>

#include "../sim/sim_test_model.h"
#include "dynamics.h"
#include "kinematics.h"
#include "rigid_body_dynamics.h"

#define NTRIALS 50

/* tolerances per build, relative to the size of the quantity */
#define TOL_M TOL(1e-10, 2e-5, 4e-4)    /* kg·m² */
#define TOL_TAU TOL(1e-7, 2e-4, 3e-3)   /* N·m, at |q̇| ≤ 1.5 rad/s */

static void to_real(const double *d, real_t *r, int n)
{
    for (int i = 0; i < n; i++) {
        r[i] = r_from_double(d[i]);
    }
}

static void ks_at(const chain_model_t *m, const double *q, kin_state_t *ks)
{
    real_t qr[CHAIN_MAX_JOINTS];
    to_real(q, qr, m->n_joints);
    assert_int_equal(kinematics_compute(m, qr, KIN_REF_TOOL, ks), KIN_OK);
}

/* T(q, q̇) of the independent model, double */
static double tm_T(const chain_model_t *m, const double *q, const double *qd)
{
    const int n = m->n_joints;
    double M[CHAIN_MAX_JOINTS * CHAIN_MAX_JOINTS], t = 0;
    tm_mass_matrix(m, q, 1, M);
    for (int a = 0; a < n; a++) {
        for (int b = 0; b < n; b++) {
            t += 0.5 * qd[a] * M[a * n + b] * qd[b];
        }
    }
    return t;
}

/* ∂M/∂q_k of the independent model by central differences (h = 1e-6 rad), into dM[k][a*n+b] */
static void tm_dM(const chain_model_t *m, const double *q, double dM[][CHAIN_MAX_JOINTS * CHAIN_MAX_JOINTS])
{
    const int n = m->n_joints;
    for (int k = 0; k < n; k++) {
        double qp[CHAIN_MAX_JOINTS], qm[CHAIN_MAX_JOINTS], Mp[49], Mm[49];
        memcpy(qp, q, sizeof qp);
        memcpy(qm, q, sizeof qm);
        qp[k] += 1e-6;
        qm[k] -= 1e-6;
        tm_mass_matrix(m, qp, 1, Mp);
        tm_mass_matrix(m, qm, 1, Mm);
        for (int i = 0; i < n * n; i++) {
            dM[k][i] = (Mp[i] - Mm[i]) / 2e-6;
        }
    }
}

static void random_state(ts_rng_t *r, const chain_model_t *m, double *q, double *qd)
{
    real_t qr[CHAIN_MAX_JOINTS];
    ts_random_q(r, m, 0.1, qr);
    for (int i = 0; i < m->n_joints; i++) {
        q[i] = r_to_double(qr[i]);
        qd[i] = ts_rng_uniform(r, -1.5, 1.5);
    }
}

static double scale_of(const double *v, int n)
{
    double s = 1.0;
    for (int i = 0; i < n; i++) {
        s = fmax(s, fabs(v[i]));
    }
    return s;
}

/* Cholesky in double: 0 when positive definite */
static int chol_ok(const rbd_mat_t *M)
{
    const int n = M->n;
    double L[CHAIN_MAX_JOINTS][CHAIN_MAX_JOINTS] = {{0}};
    for (int j = 0; j < n; j++) {
        double s = r_to_double(M->a[j][j]);
        for (int k = 0; k < j; k++) {
            s -= L[j][k] * L[j][k];
        }
        if (!(s > 0)) {
            return -1;
        }
        L[j][j] = sqrt(s);
        for (int i = j + 1; i < n; i++) {
            double t = r_to_double(M->a[i][j]);
            for (int k = 0; k < j; k++) {
                t -= L[i][k] * L[j][k];
            }
            L[i][j] = t / L[j][j];
        }
    }
    return 0;
}

static void mass_matrix_case(const char *robot)
{
    chain_model_t m;
    ts_load_robot(robot, &m);
    const int n = m.n_joints;
    ts_rng_t rng;
    ts_rng_seed(&rng, 17);
    for (int t = 0; t < NTRIALS; t++) {
        double q[CHAIN_MAX_JOINTS], qd[CHAIN_MAX_JOINTS], Mref[49], Mlinks[49];
        random_state(&rng, &m, q, qd);
        kin_state_t ks;
        ks_at(&m, q, &ks);
        rbd_mat_t M, M0;
        rbd_mass_matrix(&m, &ks, true, &M);
        rbd_mass_matrix(&m, &ks, false, &M0);
        tm_mass_matrix(&m, q, 1, Mref);
        tm_mass_matrix(&m, q, 0, Mlinks);
        assert_int_equal(M.n, n);
        for (int a = 0; a < n; a++) {
            for (int b = 0; b < n; b++) {
                assert_real_near(M.a[a][b], M.a[b][a], 1e-12);
                assert_near(r_to_double(M.a[a][b]), Mref[a * n + b], TOL_M);
                assert_near(r_to_double(M0.a[a][b]), Mlinks[a * n + b], TOL_M);
            }
        }
        assert_int_equal(chol_ok(&M), 0);
        assert_int_equal(chol_ok(&M0), 0);
        /* ½q̇ᵀMq̇ = T summed link by link */
        real_t qdr[CHAIN_MAX_JOINTS], Mq[CHAIN_MAX_JOINTS];
        to_real(qd, qdr, n);
        rbd_mat_mul_vec(&M, qdr, Mq);
        double T2 = 0;
        for (int a = 0; a < n; a++) {
            T2 += r_to_double(qdr[a]) * r_to_double(Mq[a]);
        }
        assert_near(0.5 * T2, r_to_double(rbd_kinetic_energy(&m, &ks, qdr)), TOL(1e-10, 1e-4, 2e-3));
        assert_near(0.5 * T2, tm_T(&m, q, qd), TOL(1e-9, 1e-4, 2e-3));
        /* RNEA's columns: τ(q, 0, e_j) without gravity = M e_j */
        real_t zero[CHAIN_MAX_JOINTS] = {R_INIT(0.0)}, tau[CHAIN_MAX_JOINTS];
        for (int j = 0; j < n; j++) {
            real_t e[CHAIN_MAX_JOINTS] = {R_INIT(0.0)};
            e[j] = R(1.0);
            rbd_inverse_dynamics(&m, &ks, zero, e, false, tau);
            for (int a = 0; a < n; a++) {
                assert_near(r_to_double(tau[a]), r_to_double(M.a[a][j]), TOL_M);
            }
        }
        /* RNEA with gravity only = the holding torques */
        real_t g[CHAIN_MAX_JOINTS];
        dynamics_gravity_torques(&m, &ks, g);
        rbd_inverse_dynamics(&m, &ks, zero, zero, true, tau);
        for (int a = 0; a < n; a++) {
            assert_near(r_to_double(tau[a]), r_to_double(g[a]), TOL(1e-9, 1e-3, 1e-2));
        }
    }
}

static void coriolis_case(const char *robot)
{
    chain_model_t m;
    ts_load_robot(robot, &m);
    const int n = m.n_joints;
    ts_rng_t rng;
    ts_rng_seed(&rng, 23);
    static double dM[CHAIN_MAX_JOINTS][CHAIN_MAX_JOINTS * CHAIN_MAX_JOINTS];
    for (int t = 0; t < NTRIALS; t++) {
        double q[CHAIN_MAX_JOINTS], qd[CHAIN_MAX_JOINTS];
        random_state(&rng, &m, q, qd);
        real_t qdr[CHAIN_MAX_JOINTS];
        to_real(qd, qdr, n);
        for (int i = 0; i < n; i++) {
            qd[i] = r_to_double(qdr[i]); /* the reference uses exactly the rates the core sees */
        }
        kin_state_t ks;
        ks_at(&m, q, &ks);
        /* Cᵀq̇ vs ∂T/∂q (central differences, h = 1e-6 rad) */
        real_t ctq[CHAIN_MAX_JOINTS];
        rbd_coriolis_transpose_qd(&m, &ks, qdr, ctq);
        rbd_mat_t Mb;
        real_t ctqb[CHAIN_MAX_JOINTS];
        rbd_mass_matrix_and_ctq(&m, &ks, qdr, &Mb, ctqb); /* the observer's one-pass form: the same numbers */
        rbd_mat_t Ma;
        rbd_mass_matrix(&m, &ks, true, &Ma);
        for (int a = 0; a < n; a++) {
            assert_memory_equal(Ma.a[a], Mb.a[a], sizeof(real_t) * (size_t)n);
        }
        assert_memory_equal(ctq, ctqb, sizeof(real_t) * (size_t)n);
        double dT[CHAIN_MAX_JOINTS];
        for (int i = 0; i < n; i++) {
            double qp[CHAIN_MAX_JOINTS], qm[CHAIN_MAX_JOINTS];
            memcpy(qp, q, sizeof qp);
            memcpy(qm, q, sizeof qm);
            qp[i] += 1e-6;
            qm[i] -= 1e-6;
            dT[i] = (tm_T(&m, qp, qd) - tm_T(&m, qm, qd)) / 2e-6;
        }
        double sc = scale_of(dT, n);
        for (int i = 0; i < n; i++) {
            assert_near(r_to_double(ctq[i]), dT[i], TOL_TAU * sc);
        }
        /* Christoffel C from ∂M/∂q: C_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) q̇_k */
        tm_dM(&m, q, dM);
        double C[CHAIN_MAX_JOINTS][CHAIN_MAX_JOINTS], Md[CHAIN_MAX_JOINTS][CHAIN_MAX_JOINTS];
        for (int i = 0; i < n; i++) {
            for (int j = 0; j < n; j++) {
                double s = 0, md = 0;
                for (int k = 0; k < n; k++) {
                    s += 0.5 * (dM[k][i * n + j] + dM[j][i * n + k] - dM[i][j * n + k]) * qd[k];
                    md += dM[k][i * n + j] * qd[k];
                }
                C[i][j] = s;
                Md[i][j] = md;
            }
        }
        real_t zero[CHAIN_MAX_JOINTS] = {R_INIT(0.0)}, cqd[CHAIN_MAX_JOINTS];
        rbd_inverse_dynamics(&m, &ks, qdr, zero, false, cqd);
        double cref[CHAIN_MAX_JOINTS], ctref[CHAIN_MAX_JOINTS], mdq[CHAIN_MAX_JOINTS];
        for (int i = 0; i < n; i++) {
            cref[i] = ctref[i] = mdq[i] = 0;
            for (int j = 0; j < n; j++) {
                cref[i] += C[i][j] * qd[j];
                ctref[i] += C[j][i] * qd[j];
                mdq[i] += Md[i][j] * qd[j];
            }
        }
        double sc2 = scale_of(cref, n);
        double power = 0;
        for (int i = 0; i < n; i++) {
            assert_near(r_to_double(cqd[i]), cref[i], TOL_TAU * sc2);
            assert_near(r_to_double(ctq[i]), ctref[i], TOL_TAU * sc);
            power += qd[i] * (mdq[i] - 2.0 * r_to_double(cqd[i]));
        }
        /* q̇ᵀ(Ṁ − 2C)q̇ = 0 with the core's C·q̇, and (Ṁ − 2C) skew for the Christoffel C */
        assert_near(power, 0.0, TOL(1e-6, 1e-3, 2e-2) * sc2);
        for (int i = 0; i < n; i++) {
            for (int j = 0; j < n; j++) {
                assert_near(Md[i][j] - 2 * C[i][j], -(Md[j][i] - 2 * C[j][i]), 1e-6);
            }
        }
    }
}

static void test_mass_matrix_wam7(void **s) { (void)s; mass_matrix_case("wam7"); }
static void test_mass_matrix_wam4(void **s) { (void)s; mass_matrix_case("wam4"); }
static void test_mass_matrix_hubo(void **s) { (void)s; mass_matrix_case("hubo_arm"); }
static void test_coriolis_wam7(void **s) { (void)s; coriolis_case("wam7"); }
static void test_coriolis_wam4(void **s) { (void)s; coriolis_case("wam4"); }
static void test_coriolis_hubo(void **s) { (void)s; coriolis_case("hubo_arm"); }

/* One link about a vertical axis, by hand: M = I_zz + m·r² + I_r, no Coriolis term. */
static void test_single_link_by_hand(void **s)
{
    (void)s;
    chain_model_t m;
    memset(&m, 0, sizeof m);
    m.n_joints = 1;
    m.base = frame_identity();
    m.tool = frame_identity();
    m.gravity_m_s2 = vec3_make(R(0.0), R(0.0), R(-9.81));
    m.joint[0].a_m = R(0.5);
    m.joint[0].mass_kg = R(2.0);
    m.joint[0].com_m = vec3_make(R(-0.25), R(0.0), R(0.0)); /* halfway along a, in the distal frame */
    m.joint[0].inertia_kgm2[2] = R(0.1);
    m.joint[0].rotor_inertia_kgm2 = R(0.05);
    m.joint[0].q_min_rad = R(-3.0);
    m.joint[0].q_max_rad = R(3.0);
    real_t q[1] = {R_INIT(0.7)}, qd[1] = {R_INIT(1.3)}, out[1];
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
    rbd_mat_t M;
    rbd_mass_matrix(&m, &ks, true, &M);
    assert_near(r_to_double(M.a[0][0]), 0.1 + 2.0 * 0.0625 + 0.05, TOL(1e-12, 1e-6, 1e-5));
    rbd_coriolis_transpose_qd(&m, &ks, qd, out);
    assert_near(r_to_double(out[0]), 0.0, TOL(1e-12, 1e-6, 1e-5));
    assert_near(r_to_double(rbd_kinetic_energy(&m, &ks, qd)), 0.5 * 0.275 * 1.69, TOL(1e-12, 1e-6, 2e-5));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_single_link_by_hand),
        cmocka_unit_test(test_mass_matrix_wam7),
        cmocka_unit_test(test_mass_matrix_wam4),
        cmocka_unit_test(test_mass_matrix_hubo),
        cmocka_unit_test(test_coriolis_wam7),
        cmocka_unit_test(test_coriolis_wam4),
        cmocka_unit_test(test_coriolis_hubo),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
