/*
 * test_momentum_observer.c - the generalized-momentum residual
 * (momentum_observer.h):
 *   - at rest with the joints held (τ = g + e, the holder's torque −e), r
 *     follows the exact discrete first-order response to −e (every build);
 *   - on the WAM 7 driven by PD + gravity along a joint sine (an RK4 plant in
 *     double built on the independent model of tests/sim/sim_test_model.h:
 *     M from link Jacobians, rotors included, C·q̇ from Christoffel symbols of
 *     its finite differences; torque held over each 2 ms period), r stays
 *     near 0 in free motion and tracks a known external joint torque pulse
 *     through the filter 1/(1 + s/K), in every scalar build;
 *   - bad input is refused and a non-finite rate leaves the state as it was.
 */
#include "test_support.h"

#include <math.h>
#include <string.h>

#include "dynamics.h"
#include "kinematics.h"
#include "momentum_observer.h"
#include "rigid_body_dynamics.h"
#include "../sim/sim_test_model.h"

#define DT 0.002
#define GAIN 100.0

static void init_obs(mobs_t *o, int n)
{
    real_t k[CHAIN_MAX_JOINTS];
    for (int i = 0; i < n; i++) {
        k[i] = r_from_double(GAIN);
    }
    assert_int_equal(mobs_init(o, n, r_from_double(DT), k), MOBS_OK);
}

static void test_held_at_rest(void **s)
{
    (void)s;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    const int n = m.n_joints;
    real_t q[CHAIN_MAX_JOINTS], qd[CHAIN_MAX_JOINTS], g[CHAIN_MAX_JOINTS], tau[CHAIN_MAX_JOINTS], r[CHAIN_MAX_JOINTS];
    const double e[7] = {1.5, -3.0, 0.8, 2.0, -0.4, 0.3, 0.1};
    for (int i = 0; i < n; i++) {
        q[i] = m.joint[i].home_rad;
        qd[i] = R(0.0);
    }
    q[1] = R(-1.0);
    q[3] = R(1.5);
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
    dynamics_gravity_torques(&m, &ks, g);
    for (int i = 0; i < n; i++) {
        tau[i] = r_add(g[i], r_from_double(e[i]));
    }
    mobs_t o;
    init_obs(&o, n);
    assert_int_equal(mobs_update(&o, &m, &ks, qd, tau, r), MOBS_OK);
    for (int i = 0; i < n; i++) {
        assert_near(r_to_double(r[i]), 0.0, 1e-12); /* the first update only captures p(0) */
    }
    for (int k = 1; k <= 200; k++) {
        assert_int_equal(mobs_update(&o, &m, &ks, qd, tau, r), MOBS_OK);
        double expect = 1.0 - pow(1.0 - GAIN * DT, k); /* r_k = r_{k-1} − K·dt·(e + r_{k-1}) */
        for (int i = 0; i < n; i++) {
            assert_near(r_to_double(r[i]), -e[i] * expect, TOL(1e-9, 1e-4, 5e-3));
        }
    }
}

static void test_bad_input(void **s)
{
    (void)s;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    mobs_t o;
    real_t k[CHAIN_MAX_JOINTS];
    for (int i = 0; i < 7; i++) {
        k[i] = R(100.0);
    }
    assert_int_equal(mobs_init(&o, 0, R(0.002), k), MOBS_ERR_BAD_INPUT);
    assert_int_equal(mobs_init(&o, 8, R(0.002), k), MOBS_ERR_BAD_INPUT);
    assert_int_equal(mobs_init(&o, 7, R(0.0), k), MOBS_ERR_BAD_INPUT);
    assert_int_equal(mobs_init(&o, 7, R(0.002), NULL), MOBS_ERR_BAD_INPUT);
    k[3] = R(600.0); /* K·dt = 1.2 > 1: unstable */
    assert_int_equal(mobs_init(&o, 7, R(0.002), k), MOBS_ERR_BAD_INPUT);
    k[3] = R(0.0);
    assert_int_equal(mobs_init(&o, 7, R(0.002), k), MOBS_ERR_BAD_INPUT);
    k[3] = R(100.0);
    assert_int_equal(mobs_init(&o, 7, R(0.002), k), MOBS_OK);
    real_t q[7], qd[7], tau[7], r[7];
    for (int i = 0; i < 7; i++) {
        q[i] = m.joint[i].home_rad;
        qd[i] = R(0.1);
        tau[i] = R(1.0);
    }
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
    assert_int_equal(mobs_update(&o, &m, &ks, qd, tau, r), MOBS_OK);
    assert_int_equal(mobs_update(&o, &m, &ks, qd, tau, r), MOBS_OK);
    mobs_t before = o;
#if defined(REAL_FIXED)
    qd[2] = r_from_raw(INT32_MAX);
#else
    qd[2] = R(NAN);
#endif
    assert_int_equal(mobs_update(&o, &m, &ks, qd, tau, r), MOBS_ERR_NOT_FINITE);
    assert_memory_equal(&before, &o, sizeof o);
    assert_int_equal(mobs_update(&o, &m, &ks, NULL, tau, r), MOBS_ERR_BAD_INPUT);
    chain_model_t m4;
    ts_load_robot("wam4", &m4);
    assert_int_equal(mobs_update(&o, &m4, &ks, qd, tau, r), MOBS_ERR_BAD_INPUT);
    assert_string_equal(mobs_strerror(MOBS_ERR_NOT_FINITE), "a rate, torque or dynamics term is not finite");
}

/* The plant, in double and independent of the module under test: M and g of tests/sim/sim_test_model.h
 * (link Jacobians), C·q̇ from the Christoffel symbols of central differences of that M. */
static void plant_accel(const chain_model_t *m, const double *q, const double *qd, const double *tau, double *qdd)
{
    const int n = m->n_joints;
    double M[49], G[7], dM[7][49], c[7];
    tm_mass_matrix(m, q, 1, M);
    tm_gravity(m, q, G);
    for (int k = 0; k < n; k++) {
        double qp[7], qm[7], Mp[49], Mm[49];
        memcpy(qp, q, sizeof qp);
        memcpy(qm, q, sizeof qm);
        qp[k] += 1e-6;
        qm[k] -= 1e-6;
        tm_mass_matrix(m, qp, 1, Mp);
        tm_mass_matrix(m, qm, 1, Mm);
        for (int e = 0; e < n * n; e++) {
            dM[k][e] = (Mp[e] - Mm[e]) / 2e-6;
        }
    }
    for (int i = 0; i < n; i++) {
        double sum = 0;
        for (int j = 0; j < n; j++) {
            for (int k = 0; k < n; k++) {
                sum += 0.5 * (dM[k][i * n + j] + dM[j][i * n + k] - dM[i][j * n + k]) * qd[j] * qd[k];
            }
        }
        c[i] = sum;
        qdd[i] = tau[i] - c[i] - G[i];
    }
    tm_solve(M, n, qdd);
}

/* How the observer gets its rate and torques in run_wam_sine. */
typedef enum {
    RATE_EXACT,      /* the plant's q̇ and the applied τ */
    RATE_OWN,        /* mobs_input: the observer's own filtered rate and the torques aligned with it */
    RATE_UNALIGNED,  /* the filtered rate against the raw torques: what the alignment prevents */
} rate_mode_t;

typedef struct {
    double free_max, free_max_all, track_max, last_err; /* free_max from start_s, free_max_all from 0 */
} motion_result_t;

/* The WAM 7 under PD + gravity along a joint sine, 2.5 s, a known external torque pulse during
 * [1.0, 1.6) s; RK4 plant (4 substeps per 2 ms period, torque held). The observer runs in the build's
 * scalar type on the plant's state, its rate and torques as mode says (omega_rad_s, lag: mobs_input's corner
 * and difference lag; the plant holds each torque over the period, its rate is continuous: λ = ½);
 * free motion counts from start_s (s); reset_s >= 0: the observer is reset (mobs_reset) at that time. */
static motion_result_t run_wam_sine(rate_mode_t mode, double omega_rad_s, double lag, double start_s, double reset_s)
{
    motion_result_t res = {0, 0, 0, 0};
    chain_model_t m;
    ts_load_robot("wam7", &m);
    const int n = m.n_joints;
    double q[7] = {0.0, -0.8, 0.0, 1.6, 0.0, 0.5, 0.0}, qd[7] = {0};
    const double q0[7] = {0.0, -0.8, 0.0, 1.6, 0.0, 0.5, 0.0};
    const double amp[7] = {0.5, 0.4, 0.6, 0.5, 0.8, 0.6, 0.8}; /* rad */
    const double text[7] = {2.0, -3.0, 1.5, 2.5, -0.4, 0.3, 0.1}; /* N·m, during [1.0, 1.6) s */
    double kp[7], kd[7]; /* PD at 6 Hz, damping ratio 0.8, scaled by M's diagonal at q0 */
    {
        double M0[49];
        tm_mass_matrix(&m, q0, 1, M0);
        const double wn = 2 * M_PI * 6;
        for (int i = 0; i < n; i++) {
            kp[i] = M0[i * n + i] * wn * wn;
            kd[i] = 2 * 0.8 * wn * M0[i * n + i];
        }
    }
    mobs_t o;
    init_obs(&o, n);
    mobs_input_t in;
    assert_true(mobs_input_init(&in, n, r_from_double(DT), r_from_double(omega_rad_s), r_from_double(lag)));
    double free_max = 0, track_max = 0, last_err = 0, tau_prev[7] = {0};
    const double w = 2.0 * M_PI * 0.5;
    for (int k = 0; k < 1250; k++) { /* 2.5 s */
        double t = k * DT;
        real_t qr[7], qdr[7], taur[7], rr[7];
        for (int i = 0; i < n; i++) {
            qr[i] = r_from_double(q[i]);
            qdr[i] = r_from_double(qd[i]);
            taur[i] = r_from_double(tau_prev[i]);
        }
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&m, qr, KIN_REF_TOOL, &ks), KIN_OK);
        if (mode == RATE_EXACT) {
            assert_int_equal(mobs_update(&o, &m, &ks, qdr, taur, rr), MOBS_OK);
        } else if (mode == RATE_OWN) {
            (void)mobs_input_rate(&in, qr, r_from_double(DT));
            if (reset_s >= 0 && fabs(t - reset_s) < 0.5 * DT) {
                mobs_reset(&o); /* what the controller does after a host stall: restart mid-motion */
            }
            assert_int_equal(mobs_update_aligned(&o, &in, &m, &ks, taur, rr), MOBS_OK);
        } else {
            assert_int_equal(mobs_update(&o, &m, &ks, mobs_input_rate(&in, qr, r_from_double(DT)), taur, rr), MOBS_OK);
        }
        double g[7], tau[7] = {0};
        tm_gravity(&m, q, g);
        for (int i = 0; i < n; i++) {
            double qdes = q0[i] + amp[i] * sin(w * t), qddes = amp[i] * w * cos(w * t);
            tau[i] = g[i] + kp[i] * (qdes - q[i]) + kd[i] * (qddes - qd[i]);
        }
        if (k == 0) {
            memcpy(tau_prev, tau, sizeof tau);
        }
        /* the reference: τ_ext through 1/(1 + s/K) */
        for (int i = 0; i < n; i++) {
            double r = r_to_double(rr[i]), ref = 0;
            if (t > 1.6) {
                ref = text[i] * (1 - exp(-GAIN * 0.6)) * exp(-GAIN * (t - 1.6));
            } else if (t > 1.0) {
                ref = text[i] * (1 - exp(-GAIN * (t - 1.0)));
            }
            double err = fabs(r - ref);
            if (t < 1.0 || t > 2.0) {
                if (t >= start_s) {
                    free_max = fmax(free_max, fabs(r));
                }
                res.free_max_all = fmax(res.free_max_all, fabs(r));
            } else {
                track_max = fmax(track_max, err);
            }
            if (t > 1.55 && t < 1.6) {
                last_err = fmax(last_err, err);
            }
        }
        memcpy(tau_prev, tau, sizeof tau);
        /* the plant over one period, RK4 in 4 substeps, torque held */
        double te[7];
        for (int i = 0; i < n; i++) {
            te[i] = tau[i] + ((t >= 1.0 - 1e-9 && t < 1.6 - 1e-9) ? text[i] : 0.0);
        }
        const double hh = DT / 4;
        for (int sub = 0; sub < 4; sub++) {
            double k1v[7], k2v[7], k3v[7], k4v[7], qa[7] = {0}, va[7] = {0}, v1[7], v2[7], v3[7];
            plant_accel(&m, q, qd, te, k1v);
            for (int i = 0; i < n; i++) {
                v1[i] = qd[i];
                qa[i] = q[i] + 0.5 * hh * v1[i], va[i] = qd[i] + 0.5 * hh * k1v[i];
            }
            memcpy(v2, va, sizeof va);
            plant_accel(&m, qa, va, te, k2v);
            for (int i = 0; i < n; i++) {
                qa[i] = q[i] + 0.5 * hh * v2[i], va[i] = qd[i] + 0.5 * hh * k2v[i];
            }
            memcpy(v3, va, sizeof va);
            plant_accel(&m, qa, va, te, k3v);
            for (int i = 0; i < n; i++) {
                qa[i] = q[i] + hh * v3[i], va[i] = qd[i] + hh * k3v[i];
            }
            plant_accel(&m, qa, va, te, k4v);
            for (int i = 0; i < n; i++) {
                q[i] += hh / 6 * (v1[i] + 2 * v2[i] + 2 * v3[i] + va[i]);
                qd[i] += hh / 6 * (k1v[i] + 2 * k2v[i] + 2 * k3v[i] + k4v[i]);
            }
        }
    }
    res.free_max = free_max;
    res.track_max = track_max;
    res.last_err = last_err;
    return res;
}

/* The WAM 7 under PD + gravity along a joint sine, 2.5 s, a known external torque pulse during
 * [1.0, 1.6) s; RK4 plant (4 substeps per 2 ms period, torque held). The observer runs in the build's
 * scalar type on the plant's state. */
static void test_tracks_known_torque_in_motion(void **s)
{
    (void)s;
    motion_result_t r = run_wam_sine(RATE_EXACT, 180.0, 0.5, 0.0, -1);
    double free_max = r.free_max, track_max = r.track_max, last_err = r.last_err;
    print_message("observer (%s) vs independent plant: free |r| max %.4f N·m, tracking error max %.4f N·m, "
                  "settled %.4f N·m\n",
                  REAL_NAME, free_max, track_max, last_err);
    assert_true(free_max < TOL(0.01, 0.01, 0.02)); /* N·m (joint rates up to 2.5 rad/s); measured 0.0024 / 0.0024 / 0.0058 */
    assert_true(last_err < TOL(0.005, 0.005, 0.01)); /* settled on the pulse; measured 0 / 0 / 0.0014 */
    assert_true(track_max < 0.25);                  /* includes the step edges, where the sample instant matters */
}

/* The same run with the observer's own rate (mobs_input: backward difference + Tustin at ω) and the
 * applied torques through the same low-pass: free motion stays near 0 and the pulse is read to the
 * same settled accuracy, at the libbarrett 180 rad/s and at the fastest corner 2/T = 1000 rad/s.
 * Without the alignment (raw torques against the filtered rate) every acceleration reads as an
 * external torque; without the difference's lag (λ = 0 on this λ = ½ plant) a part of it does. */
static void test_own_rate_aligned_torques(void **s)
{
    (void)s;
    const double omegas[2] = {180.0, 1000.0};
    for (int w = 0; w < 2; w++) {
        motion_result_t a = run_wam_sine(RATE_OWN, omegas[w], 0.5, 0.1, -1);
        print_message("own rate (%s) at %.0f rad/s: free |r| max %.4f N·m (%.4f with the start), settled %.4f N·m\n",
                      REAL_NAME, omegas[w], a.free_max, a.free_max_all, a.last_err);
        /* free (from 0.1 s: the filters start at rest, the plant with a jolt) measured double / float / fixed:
         * 180 rad/s 0.220 / 0.220 / 0.226, 1000 rad/s 0.068 / 0.071 / 0.097 N·m (the exact rate: 0.0024;
         * what is left is M(q)·q̇_o against the low-pass of M(q)·q̇ at joint rates up to 2.5 rad/s);
         * settled 0.066 / 0.066 / 0.071 and 0.022 / 0.022 / 0.056 N·m */
        assert_true(a.free_max < (w == 0 ? 0.3 : 0.13));
        assert_true(a.last_err < (w == 0 ? 0.1 : TOL(0.03, 0.03, 0.07)));
        if (w == 0) {
            motion_result_t l0 = run_wam_sine(RATE_OWN, omegas[w], 0.0, 0.1, -1);
            motion_result_t u = run_wam_sine(RATE_UNALIGNED, omegas[w], 0.5, 0.1, -1);
            print_message("  lag 0: free %.4f N·m; unaligned: free %.4f N·m\n", l0.free_max, u.free_max);
            /* unaligned: 1.354 / 1.354 / 1.354 N·m */
            assert_true(u.free_max > 2.5 * a.free_max);
            /* the difference's half period left out (λ = 0 on this λ = ½ plant): 0.364 / 0.364 / 0.363 N·m */
            assert_true(l0.free_max > 1.4 * a.free_max);
        }
    }
}

/* A restart mid-motion (the controller resets the observer after a host stall): the torque low-pass starts
 * settled on the current known torques, so free motion after the restart reads as little as before it. With
 * the first start's zero history the low-pass's catch-up read as an external torque (u·K/ω, the size of a
 * contact on a moving arm). */
static void test_restart_in_motion(void **s)
{
    (void)s;
    motion_result_t a = run_wam_sine(RATE_OWN, 180.0, 0.5, 0.1, -1);
    motion_result_t r = run_wam_sine(RATE_OWN, 180.0, 0.5, 0.1, 0.7); /* 0.7 s: joints near their fastest */
    print_message("own rate (%s), reset at 0.7 s in motion: free |r| max %.4f N·m (no reset %.4f)\n", REAL_NAME,
                  r.free_max, a.free_max);
    /* measured double / float / fixed: 0.220 / 0.220 / 0.226 (as without the reset); with the zero history at
     * the restart 1.547 N·m (double) */
    assert_true(r.free_max < 1.2 * a.free_max + 0.02);
}

/* The rate's delay, against an analytic signal: under a constant acceleration α the Tustin low-pass of
 * the backward difference settles on α·(t − T/2 − 1/ω) exactly (half a period for the difference,
 * 1/ω for the Tustin pole: its ramp lag Σk·h_k/Σh_k is 1/(ωT) periods). */
static void test_input_rate_delay(void **s)
{
    (void)s;
    const double omegas[3] = {180.0, 500.0, 1000.0}, alpha = 2.0; /* rad/s² */
    for (int w = 0; w < 3; w++) {
        mobs_input_t in;
        assert_true(mobs_input_init(&in, 1, r_from_double(DT), r_from_double(omegas[w]), R(0.5)));
        double err = 0, t = 0;
        for (int k = 0; k < 500; k++) { /* 1 s: the pole at 180 rad/s has decayed by e^-180 */
            t = k * DT;
            real_t q = r_from_double(0.5 * alpha * t * t);
            const real_t *qd = mobs_input_rate(&in, &q, r_from_double(DT));
            if (k > 400) {
                double expect = alpha * (t - DT / 2 - 1.0 / omegas[w]);
                err = fmax(err, fabs(r_to_double(qd[0]) - expect));
            }
        }
        print_message("rate delay (%s) at %.0f rad/s: |q̇_o − α(t − T/2 − 1/ω)| max %.2e rad/s\n", REAL_NAME,
                      omegas[w], err);
        /* 1e-4 rad/s = a delay error of 0.05 ms at α = 2 rad/s²; fixed: Q12.20 steps of q (1e-6 rad) over T */
        assert_true(err < TOL(1e-9, 2e-4, 2e-3));
    }
}

/* The rate's noise from encoder quantisation, against its analytic value: the Tustin low-pass of the
 * backward difference has impulse response b/T·(1, a, (a² − 1)·a^(k−2), ...), whose squares sum to
 * 2·(b/T)²; a quantisation error uniform over a step δ (variance δ²/12, independent from cycle to
 * cycle when the joint crosses many counts per cycle) gives the rate an RMS error of
 * √2·b·δ/(T·√12). The WAM's J2 step (2π/(4096·28.25) rad); in double and float only (Q12.20's own
 * step, 1e-6 rad, is 1/50 of δ but its products lose more). */
static void test_input_rate_quantisation_noise(void **s)
{
    (void)s;
#if defined(REAL_FIXED)
    skip();
#else
    const double delta = 2.0 * M_PI / (4096.0 * 28.25), omegas[3] = {180.0, 500.0, 1000.0};
    for (int w = 0; w < 3; w++) {
        mobs_input_t in, clean;
        assert_true(mobs_input_init(&in, 1, r_from_double(DT), r_from_double(omegas[w]), R(0.5)));
        assert_true(mobs_input_init(&clean, 1, r_from_double(DT), r_from_double(omegas[w]), R(0.5)));
        double sq = 0;
        int cnt = 0;
        for (int k = 0; k < 20000; k++) { /* 40 s of a 0.7 rad/s sine-modulated sweep */
            double t = k * DT, qt = 0.3 * sin(2.33 * t) + 0.1 * t;
            real_t qq = r_from_double(delta * floor(qt / delta + 0.5)), qc = r_from_double(qt);
            double vq = r_to_double(mobs_input_rate(&in, &qq, r_from_double(DT))[0]);
            double vc = r_to_double(mobs_input_rate(&clean, &qc, r_from_double(DT))[0]);
            if (k > 1000) {
                sq += (vq - vc) * (vq - vc);
                cnt++;
            }
        }
        double wt = omegas[w] * DT, b = wt / (2.0 + wt);
        double rms = sqrt(sq / cnt), expect = sqrt(2.0) * b * delta / (DT * sqrt(12.0));
        print_message("rate noise (%s) at %.0f rad/s: RMS %.3e rad/s, analytic %.3e\n", REAL_NAME, omegas[w], rms,
                      expect);
        assert_true(fabs(rms / expect - 1.0) < 0.1);
    }
#endif
}

static void test_input_bad_input(void **s)
{
    (void)s;
    mobs_input_t in;
    assert_false(mobs_input_init(&in, 0, R(0.002), R(180.0), R(0.5)));
    assert_false(mobs_input_init(&in, 8, R(0.002), R(180.0), R(0.5)));
    assert_false(mobs_input_init(&in, 7, R(0.0), R(180.0), R(0.5)));
    assert_false(mobs_input_init(&in, 7, R(0.002), R(0.0), R(0.5)));
    assert_false(mobs_input_init(&in, 7, R(0.002), R(1001.0), R(0.5))); /* ω·T > 2: the Tustin pole negative, rings */
    assert_true(mobs_input_init(&in, 7, R(0.002), R(1000.0), R(0.5)));
    assert_false(mobs_input_init(NULL, 7, R(0.002), R(180.0), R(0.5)));
    assert_false(mobs_input_init(&in, 7, R(0.002), R(180.0), R(-0.1))); /* the lag: [0, 1] period */
    assert_false(mobs_input_init(&in, 7, R(0.002), R(180.0), R(1.1)));
    assert_true(mobs_input_init(&in, 7, R(0.002), R(180.0), R(0.0)));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_held_at_rest),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_tracks_known_torque_in_motion),
        cmocka_unit_test(test_own_rate_aligned_torques),
        cmocka_unit_test(test_restart_in_motion),
        cmocka_unit_test(test_input_rate_delay),
        cmocka_unit_test(test_input_rate_quantisation_noise),
        cmocka_unit_test(test_input_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
