/* config/robots/hubo_arm.ini (the DRC-HUBO+ right arm as standard DH rows)
 * reproduces the geometry of the public Gazebo model (JeongsooLim/drc_hubo
 * DRC_hubo.sdf) and the PODO library constants:
 *  - at q = 0 the arm hangs: elbow axis at (0.035, 0, -0.35), wrist centre at
 *    (0, 0, -0.69) from the shoulder, hand tip 0.16 m further down;
 *  - the joint axes at q = 0 are the SDF's: y, x, z, y, z, y, z;
 *  - for random q the DH chain equals the SDF-style chain
 *    Ry(RSP)·Rx(RSR)·Rz(RSY)·T(0.035,0,-0.35)·Ry(REB)·T(-0.035,0,-0.34)·
 *    Rz(RWY)·Ry(RWP)·Rz(RWY2) (elbow, wrist centre and hand rotation);
 *  - REB = -11.59° (the PODO limit) gives the maximum shoulder–wrist
 *    distance 0.6935 m, REB = 0 gives 0.69 m;
 *  - the PODO joint limits, and the SDF arm mass.
 * Tolerances: double 1e-12, float 2e-6, fixed 2e-5 m (geometry through 7
 * frames at 2^-20). */
#include "test_support.h"

#include "kin_ref.h"
#include "kinematics.h"
#include "singularity.h"

#define TOLG TOL(1e-12, 2e-6, 2e-5)

static void rx(double t, double R[3][3])
{
    double c = cos(t), s = sin(t);
    double M[3][3] = {{1, 0, 0}, {0, c, -s}, {0, s, c}};
    memcpy(R, M, sizeof M);
}
static void ry(double t, double R[3][3])
{
    double c = cos(t), s = sin(t);
    double M[3][3] = {{c, 0, s}, {0, 1, 0}, {-s, 0, c}};
    memcpy(R, M, sizeof M);
}
static void rz(double t, double R[3][3])
{
    double c = cos(t), s = sin(t);
    double M[3][3] = {{c, -s, 0}, {s, c, 0}, {0, 0, 1}};
    memcpy(R, M, sizeof M);
}
static void mul(double A[3][3], double B[3][3])
{
    double C[3][3];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            C[i][j] = A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j];
        }
    }
    memcpy(A, C, sizeof C);
}
static void apply(double R[3][3], const double *v, double *out)
{
    for (int i = 0; i < 3; i++) {
        out[i] = R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2];
    }
}

/* The SDF-style model: elbow E, wrist centre W, hand rotation R7 (torso axes). */
static void sdf_model(const double *q, double *E, double *W, double R7[3][3])
{
    static const double u[3] = {0.035, 0, -0.35}, v[3] = {-0.035, 0, -0.34};
    double R[3][3], T[3][3];
    ry(q[0], R);
    rx(q[1], T);
    mul(R, T);
    rz(q[2], T);
    mul(R, T);
    apply(R, u, E);
    ry(q[3], T);
    mul(R, T);
    double fw[3];
    apply(R, v, fw);
    for (int i = 0; i < 3; i++) {
        W[i] = E[i] + fw[i];
    }
    rz(q[4], T);
    mul(R, T);
    ry(q[5], T);
    mul(R, T);
    rz(q[6], T);
    mul(R, T);
    memcpy(R7, R, sizeof T);
}

static void test_zero_pose(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("hubo_arm", &m);
    assert_int_equal(m.n_joints, 7);
    assert_int_equal(m.wrist_center_frame, 5);
    real_t q[7] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
    const double elbow[3] = {0.035, 0, -0.35}, wrist[3] = {0, 0, -0.69}, hand[3] = {0, 0, -0.85};
    for (int i = 0; i < 3; i++) {
        assert_near(r_to_double(ks.frame[3].p.x[i]), elbow[i], TOLG);
        assert_near(r_to_double(ks.wrist_center.x[i]), wrist[i], TOLG);
        assert_near(r_to_double(ks.tool.p.x[i]), hand[i], TOLG);
    }
    /* the axes of RSP RSR RSY REB RWY RWP RWY2 at q = 0 (SDF <axis>) */
    const int axis[7] = {1, 0, 2, 1, 2, 1, 2};
    for (int j = 1; j <= 7; j++) {
        vec3_t z = kinematics_axis(&ks, j);
        for (int i = 0; i < 3; i++) {
            assert_near(r_to_double(z.x[i]), i == axis[j - 1] ? 1.0 : 0.0, TOLG);
        }
    }
    /* the tool z (approach) points out of the palm, down the hanging arm */
    assert_near(r_to_double(ks.tool.R.m[2][2]), -1.0, TOLG);
}

static void test_matches_sdf_chain(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("hubo_arm", &m);
    ts_rng_t rng;
    ts_rng_seed(&rng, 42);
    for (int s = 0; s < 500; s++) {
        real_t q[7];
        ts_random_q(&rng, &m, 0.0, q);
        double qd[7];
        for (int i = 0; i < 7; i++) {
            qd[i] = r_to_double(q[i]);
        }
        double E[3], W[3], R7[3][3];
        sdf_model(qd, E, W, R7);
        kin_state_t ks;
        kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
        for (int i = 0; i < 3; i++) {
            assert_near(r_to_double(ks.frame[3].p.x[i]), E[i], TOLG);
            assert_near(r_to_double(ks.wrist_center.x[i]), W[i], TOLG);
            for (int j = 0; j < 3; j++) {
                /* DH frame 7 = hand frame (tool adds the 0.16 m and flips z: compare frame 7) */
                assert_near(r_to_double(ks.frame[7].R.m[i][j]), R7[i][j], TOLG);
            }
            /* the hand tip: 0.16 m from the wrist centre along -z of the hand frame */
            assert_near(r_to_double(ks.tool.p.x[i]), W[i] - 0.16 * R7[i][2], TOLG);
        }
    }
}

static void test_stretch_distance(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("hubo_arm", &m);
    /* hubo-and-baselines.md §1: |p_sw| = 0.6935 at REB = -11.59°, 0.69 at 0, 0.1303 at -170° */
    const double reb[3] = {-0.202249, 0.0, -170.0 * M_PI / 180.0};
    const double want[3] = {0.6935424, 0.69, 0.1303};
    for (int c = 0; c < 3; c++) {
        real_t q[7] = {R(0.3), R(-0.4), R(0.2), r_from_double(reb[c]), R(0.1), R(0.2), R(0.3)};
        kin_state_t ks;
        kinematics_compute(&m, q, KIN_REF_TOOL, &ks);
        sing_measures_t ms;
        singularity_measure(&m, &ks, 3, &ms);
        assert_near(r_to_double(ms.sw_distance), want[c], c == 2 ? 5e-5 : TOL(1e-7, 2e-6, 2e-5));
        assert_near(r_to_double(ms.sw_distance_max), 0.6935424, TOL(1e-7, 2e-6, 2e-5));
    }
    /* the maximum is at the limit: a scan of REB over its whole range never exceeds it */
    kr_model_t k;
    kr_from_model(&m, &k);
    double best = 0, best_q = 0;
    for (int i = 0; i <= 100000; i++) {
        double q[7] = {0, 0, 0, -M_PI + 2 * M_PI * i / 100000.0, 0, 0, 0};
        kr_frame_t fr[8], t;
        kr_fk(&k, q, fr, &t);
        double r = kr_norm(fr[5].p);
        if (r > best) {
            best = r;
            best_q = q[3];
        }
    }
    assert_near(best, 0.6935424, TOL(1e-7, 1e-7, 2e-6)); /* fixed: the model's own 2^-20 lengths */
    assert_near(best_q, -0.202249, 1e-4);
}

static void test_limits_and_mass(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("hubo_arm", &m);
    const double deg = M_PI / 180.0;
    const double lo[7] = {-270, -179, -150, -179, -150, -90, -179};
    const double hi[7] = {270, 45, 150, -11.59, 150, 90, 179};
    for (int i = 0; i < 7; i++) {
        assert_near(r_to_double(m.joint[i].q_min_rad), lo[i] * deg, 2e-6);
        /* REB's upper limit is the library's -0.202249 rad (printed as -11.59 deg) */
        assert_near(r_to_double(m.joint[i].q_max_rad), i == 3 ? -0.202249 : hi[i] * deg, 2e-6);
    }
    double mass = 0;
    for (int i = 0; i < 7; i++) {
        mass += r_to_double(m.joint[i].mass_kg);
    }
    /* SDF: arm + hand 8.55 kg; the fingers (~0.2 kg) are not modelled */
    assert_near(mass, 8.34, 0.02);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_zero_pose),
        cmocka_unit_test(test_matches_sdf_chain),
        cmocka_unit_test(test_stretch_distance),
        cmocka_unit_test(test_limits_and_mass),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
