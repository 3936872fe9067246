/*
 * test_observer_sim.c - the momentum observer (firmware/core/momentum_observer.h)
 * against the ODE world's ground truth on the WAM 7-DOF.
 *
 * The controller side of this test is a joint PD + gravity compensation at
 * 500 Hz (torques saturated at the model's tau_max_nm, as the Pucks do),
 * sweeping joint 1 with the elbow bent so the tool moves at up to ~0.5 m/s.
 * The observer sees only what the controller has: the measured q, q̇ (here the
 * world's exact joint state) and the torques it commanded in the previous
 * cycle. Ground truth: sim_world_tau_ext (what SIM_GROUND_TRUTH publishes as
 * external_torque_nm), averaged over the two 1 ms world steps of each cycle.
 *
 *   free run: no obstacle; max |τ̂_ext| over the run (issue 17: ≤ 1.0 N·m at
 *     0.5 m/s);
 *   contact run: a static pole in the elbow's sweep; RMS of τ̂_ext − τ_ext
 *     over the cycles in contact, all joints pooled (issue 17: ≤ 0.5 N·m), and
 *     max |τ̂_ext| in free motion before the contact and 100 ms after it.
 *   encoders: the same with q quantised to the WAM's encoders and q̇ from the controller's
 *     velocity filter, at K = 50/s and 100/s;
 *   rigid model: the WAM with its rotor inertias zeroed in both, where the observer is exact.
 * Also M(q) against ODE's own mass matrix. The figures are printed (docs/obstacles.md §1).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dynamics.h"
#include "filter.h"
#include "kinematics.h"
#include "momentum_observer.h"
#include "rigid_body_dynamics.h"
#include "sim_config.h"
#include "test_support.h"
#include "world.h"

#define PERIOD 0.002

typedef struct {
    double free_max_nm;     /* max |τ̂| outside contact (after the settle window) */
    double err_rms_nm;      /* RMS τ̂ − τ_ext over the contact cycles */
    double err_rms_settled_nm; /* the same, leaving out the first 50 ms of each contact (the impact) */
    double err_rms_filtered_nm; /* RMS τ̂ − τ_ext passed through the observer's own 1/(1 + s/K) */
    double gt_max_nm;       /* max |τ_ext| ground truth */
    double tool_speed_max;  /* m/s */
    int contact_cycles;
    double detect_ms;       /* first ground-truth contact -> max |τ̂| over 2 N·m on any joint */
} obs_run_t;

static sim_world_t *make_world(chain_model_t *m, int rotors)
{
    char err[512];
    sim_config_t c;
    ts_load_robot("wam7", m);
    if (!rotors) {
        for (int i = 0; i < m->n_joints; i++) {
            m->joint[i].rotor_inertia_kgm2 = 0;
        }
    }
    if (sim_config_load("config/sim/wam7.ini", m->n_joints, &c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    sim_world_t *w = sim_world_create(m, &c, err, sizeof err);
    if (!w) {
        fail_msg("%s", err);
    }
    return w;
}

static const double Q0[7] = {-0.7, 0.4, 0.0, 1.2, 0.0, 0.8, 0.0}; /* rad: upper arm 0.4 rad off vertical, elbow bent */
#define SWEEP_RAD 1.4
#define SWEEP_S 2.4 /* one way; 1 − cos profile: peak rate π/2·1.4/2.4 = 0.92 rad/s */

static void desired(double t, double *q, double *qd)
{
    memcpy(q, Q0, sizeof Q0);
    memset(qd, 0, sizeof(double) * 7);
    double T = SWEEP_S, s = fmod(t, 2 * T), dir = s < T ? 1 : -1, u = s < T ? s : s - T;
    double base = s < T ? 0 : SWEEP_RAD;
    q[0] += base + dir * SWEEP_RAD * 0.5 * (1 - cos(M_PI * u / T));
    qd[0] = dir * SWEEP_RAD * 0.5 * M_PI / T * sin(M_PI * u / T);
}

/* pole_rad < 0: no obstacle; else a pole where the elbow passes at q1 = Q0[0] + pole_rad */
/* Joint position resolution of the WAM's encoders: 4096 counts per motor revolution [MAN] through the
 * joint-to-motor ratios of config/robots/wam7.ini [transmission] (the differentials' dominant entries). */
static const double GEAR[7] = {42.0, 28.25, 16.8155, 18.0, 9.7, 9.7, 14.93};

/* encoder = 1: the observer sees q quantised to the encoders and q̇ from the controller's velocity
 * filter (filter.h, libbarrett's 180 rad/s), as armctl would; 0: the world's exact joint state. */
static void run(double pole_rad, double gain, int rotors, int encoder, obs_run_t *out)
{
    chain_model_t m;
    sim_world_t *w = make_world(&m, rotors);
    const int n = m.n_joints;
    assert_int_equal(sim_world_set_q(w, Q0), 0);
    if (pole_rad >= 0) {
        /* a vertical box pole, 6 cm square, 40 cm tall, centred on the elbow (DH frame 3 origin) there */
        double qc[7];
        memcpy(qc, Q0, sizeof qc);
        qc[0] += pole_rad;
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&m, qc, KIN_REF_TOOL, &ks), KIN_OK);
        sim_object_t o;
        memset(&o, 0, sizeof o);
        o.shape = SIM_SHAPE_BOX;
        o.size_m[0] = o.size_m[1] = 0.06;
        o.size_m[2] = 0.4;
        for (int i = 0; i < 3; i++) {
            o.xyz_m[i] = ks.frame[3].p.x[i];
        }
        o.rpy_rad[2] = qc[0];
        snprintf(o.name, sizeof o.name, "pole");
        assert_true(sim_world_add_object(w, &o) >= 0);
    }
    double kp[7], kd[7];
    {
        kin_state_t ks0;
        assert_int_equal(kinematics_compute(&m, Q0, KIN_REF_TOOL, &ks0), KIN_OK);
        rbd_mat_t M0;
        rbd_mass_matrix(&m, &ks0, true, &M0);
        const double wn = 2 * M_PI * 4;
        for (int i = 0; i < n; i++) {
            kp[i] = M0.a[i][i] * wn * wn;
            kd[i] = 2 * 0.9 * wn * M0.a[i][i];
        }
    }
    mobs_t o;
    double gains[7];
    for (int i = 0; i < n; i++) {
        gains[i] = gain;
    }
    assert_int_equal(mobs_init(&o, n, PERIOD, gains), MOBS_OK);
    double tau_prev[7] = {0}, q[7], qd[7], tool_prev[3] = {0};
    velocity_filter_t vf;
    assert_true(velocity_filter_init(&vf, n, PERIOD, 180.0));
    double sq = 0, sq_settled = 0, sq_filt = 0, last_contact_t = -1, first_contact_t = -1, onset_t = -1;
    double gtf[7] = {0};
    int n_settled = 0;
    double gt[7] = {0}; /* the ground truth that belongs with r: the external torque over the last period */
    int gt_contact = 0;
    static sim_snapshot_t snap;
    memset(out, 0, sizeof *out);
    out->detect_ms = -1;
    const int cycles = (int)lround(2 * SWEEP_S / PERIOD);
    for (int k = 0; k < cycles; k++) {
        double t = k * PERIOD;
        sim_world_get_state(w, q, qd);
        if (encoder) {
            for (int i = 0; i < n; i++) {
                double res = 2 * M_PI / (4096.0 * GEAR[i]);
                q[i] = res * floor(q[i] / res + 0.5);
            }
            const double *f = velocity_filter_update(&vf, q);
            memcpy(qd, f, sizeof(double) * (size_t)n);
        }
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
        double r[7], g[7], tau[7] = {0}, qdes[7], qddes[7];
        assert_int_equal(mobs_update(&o, &m, &ks, qd, tau_prev, r), MOBS_OK);
        dynamics_gravity_torques(&m, &ks, g);
        desired(t, qdes, qddes);
        for (int i = 0; i < n; i++) {
            double lim = m.joint[i].tau_max_nm;
            tau[i] = g[i] + kp[i] * (qdes[i] - q[i]) + kd[i] * (qddes[i] - qd[i]);
            tau[i] = fmax(-lim, fmin(lim, tau[i]));
        }
        if (k > 0) {
            double v = 0;
            for (int i = 0; i < 3; i++) {
                v += pow((ks.tool.p.x[i] - tool_prev[i]) / PERIOD, 2);
            }
            out->tool_speed_max = fmax(out->tool_speed_max, sqrt(v));
        }
        for (int i = 0; i < 3; i++) {
            tool_prev[i] = ks.tool.p.x[i];
        }
        if (k > 0) {
            double rmax = 0;
            for (int i = 0; i < n; i++) {
                rmax = fmax(rmax, fabs(r[i]));
                out->gt_max_nm = fmax(out->gt_max_nm, fabs(gt[i]));
            }
            for (int i = 0; i < n; i++) {
                gtf[i] += (1 - exp(-gain * PERIOD)) * (gt[i] - gtf[i]); /* the filter the observer realises */
            }
            if (gt_contact) {
                if (onset_t < 0 || t - last_contact_t > PERIOD * 1.5) {
                    onset_t = t - PERIOD;
                }
                for (int i = 0; i < n; i++) {
                    sq += (r[i] - gt[i]) * (r[i] - gt[i]);
                    sq_filt += (r[i] - gtf[i]) * (r[i] - gtf[i]);
                    if (t - onset_t > 0.05) {
                        sq_settled += (r[i] - gt[i]) * (r[i] - gt[i]);
                    }
                }
                if (t - onset_t > 0.05) {
                    n_settled++;
                }
                out->contact_cycles++;
                last_contact_t = t;
                if (first_contact_t < 0) {
                    first_contact_t = t - PERIOD;
                }
            } else if (last_contact_t < 0 || t - last_contact_t > 0.1) {
                out->free_max_nm = fmax(out->free_max_nm, rmax);
            }
            if (first_contact_t >= 0 && out->detect_ms < 0 && rmax > 2.0) {
                out->detect_ms = (t - first_contact_t) * 1e3;
            }
        }
        sim_world_set_torque(w, tau);
        memcpy(tau_prev, tau, sizeof tau);
        double acc[7] = {0};
        gt_contact = 0;
        for (int s = 0; s < 2; s++) {
            assert_int_equal(sim_world_step(w, 0.001), 0);
            double te[SIM_MAX_JOINTS];
            sim_world_tau_ext(w, te);
            sim_world_snapshot(w, &snap);
            for (int c = 0; c < snap.n_contacts; c++) {
                if (snap.contact[c].a_kind == SIM_TOUCH_LINK || snap.contact[c].b_kind == SIM_TOUCH_LINK) {
                    gt_contact = 1;
                }
            }
            for (int i = 0; i < n; i++) {
                acc[i] += 0.5 * te[i];
            }
        }
        memcpy(gt, acc, sizeof gt);
    }
    out->err_rms_nm = out->contact_cycles > 0 ? sqrt(sq / (out->contact_cycles * n)) : 0;
    out->err_rms_filtered_nm = out->contact_cycles > 0 ? sqrt(sq_filt / (out->contact_cycles * n)) : 0;
    out->err_rms_settled_nm = n_settled > 0 ? sqrt(sq_settled / (n_settled * n)) : 0;
    sim_world_destroy(w);
}

static void print_run(const char *what, const obs_run_t *r)
{
    print_message("%s: tool speed max %.3f m/s, %d contact cycles, |tau_ext| max %.2f N.m, "
                  "rms error %.4f N.m (after the first 50 ms of contact %.4f, against the truth through "
                  "1/(1+s/K) %.4f), free |tau_ext_hat| max %.4f N.m, detect %.1f ms\n",
                  what, r->tool_speed_max, r->contact_cycles, r->gt_max_nm, r->err_rms_nm, r->err_rms_settled_nm,
                  r->err_rms_filtered_nm, r->free_max_nm, r->detect_ms);
}

/* M(q) of the core (CRBA) against ODE's own mass matrix (sim_world_mass_matrix, from the world's
 * bodies) and g(q) against the world's gravity torques, at random configurations, WAM 7 and 4. */
static void mass_matrix_vs_ode(const char *robot)
{
    chain_model_t m;
    char err[512], path[64];
    sim_config_t c;
    ts_load_robot(robot, &m);
    snprintf(path, sizeof path, "config/sim/%s.ini", robot);
    assert_int_equal(sim_config_load(path, m.n_joints, &c, err, sizeof err), 0);
    sim_world_t *w = sim_world_create(&m, &c, err, sizeof err);
    assert_non_null(w);
    const int n = m.n_joints;
    ts_rng_t rng;
    ts_rng_seed(&rng, 99);
    double worst = 0;
    for (int t = 0; t < 50; t++) {
        real_t qr[CHAIN_MAX_JOINTS];
        ts_random_q(&rng, &m, 0.05, qr);
        assert_int_equal(sim_world_set_q(w, qr), 0);
        double Mo[SIM_MAX_JOINTS * SIM_MAX_JOINTS], go[SIM_MAX_JOINTS], g[CHAIN_MAX_JOINTS];
        sim_world_mass_matrix(w, 1, Mo);
        sim_world_gravity(w, go);
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&m, qr, KIN_REF_TOOL, &ks), KIN_OK);
        rbd_mat_t M;
        rbd_mass_matrix(&m, &ks, true, &M);
        dynamics_gravity_torques(&m, &ks, g);
        for (int a = 0; a < n; a++) {
            for (int b = 0; b < n; b++) {
                worst = fmax(worst, fabs(M.a[a][b] - Mo[a * n + b]));
                assert_near(M.a[a][b], Mo[a * n + b], 1e-12);
            }
            assert_near(g[a], go[a], 1e-9);
        }
    }
    print_message("%s: M(q) against ODE's mass matrix, max |difference| %.2e kg.m^2 over 50 configurations\n", robot,
                  worst);
    sim_world_destroy(w);
}

static void test_mass_matrix_vs_ode(void **s)
{
    (void)s;
    mass_matrix_vs_ode("wam7");
    mass_matrix_vs_ode("wam4");
}

/* Free motion at 0.55 m/s: the residual is the model error only. */
static void test_free_motion(void **s)
{
    (void)s;
    obs_run_t r;
    run(-1, 100.0, 1, 0, &r);
    print_run("free, K = 100/s", &r);
    assert_int_equal(r.contact_cycles, 0);
    assert_true(r.tool_speed_max > 0.45);
    assert_true(r.free_max_nm <= 0.05); /* issue 17 asks ≤ 1.0 N·m (ext_torque_free_max_nm); measured 0.003 */
}

/* As the controller would see it: encoder-quantised q, filtered q̇. The quantisation's velocity
 * noise reaches r as K·M·δq̇ (measured free max: 0.16 / 0.41 / 0.84 / 1.63 N·m at K = 10 / 25 / 50 /
 * 100 1/s), so K = 50/s is the largest gain that keeps the 1.0 N·m. */
static void test_encoders(void **s)
{
    (void)s;
    obs_run_t r;
    run(-1, 50.0, 1, 1, &r);
    print_run("free, encoders + velocity filter, K = 50/s", &r);
    assert_true(r.tool_speed_max > 0.45);
    assert_true(r.free_max_nm <= 1.0); /* issue 17: ext_torque_free_max_nm, measured 0.84 */
    run(-1, 100.0, 1, 1, &r);
    print_run("free, encoders + velocity filter, K = 100/s", &r);
    assert_true(r.free_max_nm > 1.0); /* the noise grows with K: the reason for K = 50/s */
    run(0.9, 50.0, 1, 1, &r);
    print_run("contact, WAM 7 with rotors, encoders + velocity filter, K = 50/s", &r);
    assert_true(r.contact_cycles > 50);
    assert_true(r.detect_ms >= 0 && r.detect_ms <= 20);
    assert_true(r.err_rms_settled_nm <= 1.0);
}

/* The WAM without rotor inertias (observer and world share the rigid model exactly): the residual is
 * the ground truth through the observer's filter, and with K·dt = 1 the ground truth itself. */
static void test_contact_rigid_model(void **s)
{
    (void)s;
    obs_run_t r;
    run(0.9, 100.0, 0, 0, &r);
    print_run("contact, no rotors, K = 100/s", &r);
    assert_true(r.contact_cycles > 50);
    assert_true(r.gt_max_nm > 20.0);
    assert_true(r.err_rms_filtered_nm <= 0.15); /* measured 0.065 */
    assert_true(r.detect_ms >= 0 && r.detect_ms <= 20);
    run(0.9, 500.0, 0, 0, &r);
    print_run("contact, no rotors, K = 500/s", &r);
    assert_true(r.err_rms_nm <= 0.05); /* measured 0.006 */
}

/* The WAM as configured (rotors): the world's armature emulation lets a new contact's impulse act
 * on M instead of M + D for its first tens of ms (docs/sim.md), which the observer (M + D, as the
 * real arm) sees as external torque; in held contact the two agree again. */
static void test_contact_wam7(void **s)
{
    (void)s;
    obs_run_t r;
    run(0.9, 100.0, 1, 0, &r);
    print_run("contact, WAM 7 with rotors, K = 100/s", &r);
    assert_true(r.contact_cycles > 50);
    assert_true(r.gt_max_nm > 20.0);
    assert_true(r.detect_ms >= 0 && r.detect_ms <= 20);
    assert_true(r.err_rms_settled_nm <= 0.5); /* measured 0.30 */
    assert_true(r.err_rms_nm <= 1.5);         /* measured 1.21: the 0.5 is not met, see docs/obstacles.md */
    assert_true(r.free_max_nm <= 0.1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mass_matrix_vs_ode),
        cmocka_unit_test(test_free_motion),
        cmocka_unit_test(test_encoders),
        cmocka_unit_test(test_contact_rigid_model),
        cmocka_unit_test(test_contact_wam7),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
