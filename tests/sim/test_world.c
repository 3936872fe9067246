/*
 * test_world.c - the ODE world against an independent model of the same
 * chain_model_t (sim_test_model.h): gravity holding torques, the joint
 * acceleration a torque produces (rotor inertia included), joint torque
 * sensing, external torques from contacts, joint stops, and determinism.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "robot_config.h"
#include "sim_config.h"
#include "sim_test_model.h"
#include "test_support.h"
#include "world.h"

static sim_world_t *make_world(const char *robot, chain_model_t *m)
{
    char path[128], err[512];
    sim_config_t c;
    ts_load_robot(robot, m);
    snprintf(path, sizeof path, "config/sim/%s.ini", robot);
    if (sim_config_load(path, m->n_joints, &c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    sim_world_t *w = sim_world_create(m, &c, err, sizeof err);
    if (!w) {
        fail_msg("%s", err);
    }
    return w;
}

static void random_q(ts_rng_t *r, const chain_model_t *m, double margin, double *q)
{
    real_t qr[CHAIN_MAX_JOINTS];
    ts_random_q(r, m, margin, qr);
    for (int i = 0; i < m->n_joints; i++) {
        q[i] = r_to_double(qr[i]);
    }
}

/* Braked at rest, the joint torque sensors read the holding torques G(q) of the same masses and COMs. */
static void gravity_case(const char *robot)
{
    chain_model_t m;
    sim_world_t *w = make_world(robot, &m);
    ts_rng_t r;
    ts_rng_seed(&r, 7);
    double zero[SIM_MAX_JOINTS] = {0};
    for (int c = 0; c < 6; c++) {
        double q[CHAIN_MAX_JOINTS], G[CHAIN_MAX_JOINTS], tau[SIM_MAX_JOINTS], qs[SIM_MAX_JOINTS];
        random_q(&r, &m, 0.3, q);
        assert_int_equal(sim_world_set_q(w, q), 0);
        sim_world_get_state(w, qs, NULL);
        for (int i = 0; i < m.n_joints; i++) {
            assert_near(qs[i], q[i], 1e-9);
            sim_world_set_brake(w, i, 500);
        }
        sim_world_set_torque(w, zero);
        assert_int_equal(sim_world_step(w, 0.02), 0);
        sim_world_tau_measured(w, tau);
        tm_gravity(&m, q, G);
        double gmax = 0;
        for (int i = 0; i < m.n_joints; i++) {
            gmax = fmax(gmax, fabs(G[i]));
        }
        for (int i = 0; i < m.n_joints; i++) {
            /* 1 % of the joint's own torque, or 0.1 % of the largest for joints near zero */
            assert_near(tau[i], G[i], 0.01 * fabs(G[i]) + 1e-3 * gmax);
        }
        for (int i = 0; i < m.n_joints; i++) {
            sim_world_set_brake(w, i, 0);
        }
    }
    sim_world_destroy(w);
}

static void test_gravity_wam7(void **state)
{
    (void)state;
    gravity_case("wam7");
}

static void test_gravity_wam4(void **state)
{
    (void)state;
    gravity_case("wam4");
}

/* From rest under its holding torques, a torque step δ on joint j gives q̈ = (M + I_r)⁻¹ δ e_j. */
static void accel_case(const char *robot)
{
    chain_model_t m;
    sim_world_t *w = make_world(robot, &m);
    const int n = m.n_joints;
    ts_rng_t r;
    ts_rng_seed(&r, 11);
    for (int c = 0; c < 4; c++) {
        double q[CHAIN_MAX_JOINTS], G[SIM_MAX_JOINTS], tau[SIM_MAX_JOINTS], qd0[SIM_MAX_JOINTS], qd1[SIM_MAX_JOINTS];
        random_q(&r, &m, 0.3, q);
        assert_int_equal(sim_world_set_q(w, q), 0);
        tm_gravity(&m, q, G);
        sim_world_set_torque(w, G);
        assert_int_equal(sim_world_step(w, 0.01), 0);
        sim_world_get_state(w, NULL, qd0);
        for (int i = 0; i < n; i++) {
            assert_near(qd0[i], 0, 1e-4); /* the analytic G holds the simulated arm */
        }
        int j = c % n;
        double delta = 0.2 * r_to_double(m.joint[j].tau_max_nm);
        memcpy(tau, G, sizeof(double) * (size_t)n);
        tau[j] += delta;
        sim_world_set_torque(w, tau);
        assert_int_equal(sim_world_step(w, 0.001), 0);
        sim_world_get_state(w, NULL, qd1);
        double M[CHAIN_MAX_JOINTS * CHAIN_MAX_JOINTS], M0[CHAIN_MAX_JOINTS * CHAIN_MAX_JOINTS];
        double x[CHAIN_MAX_JOINTS] = {0}, x0[CHAIN_MAX_JOINTS] = {0};
        tm_mass_matrix(&m, q, 1, M);
        tm_mass_matrix(&m, q, 0, M0);
        x[j] = delta;
        x0[j] = delta;
        tm_solve(M, n, x);
        tm_solve(M0, n, x0);
        double en = 0, e0 = 0, nx = 0;
        for (int i = 0; i < n; i++) {
            double a = (qd1[i] - qd0[i]) / 0.001;
            en += (a - x[i]) * (a - x[i]);
            e0 += (a - x0[i]) * (a - x0[i]);
            nx += x[i] * x[i];
        }
        /* within 2 % with the rotors, and clearly not the rigid-body answer without them */
        assert_true(sqrt(en) <= 0.02 * sqrt(nx));
        assert_true(sqrt(e0) > 0.05 * sqrt(nx));
    }
    sim_world_destroy(w);
}

static void test_accel_wam7(void **state)
{
    (void)state;
    accel_case("wam7");
}

static void test_accel_wam4(void **state)
{
    (void)state;
    accel_case("wam4");
}

/* Held at rest by exactly its holding torques, the sensors read the applied torques. */
static void test_measured_equals_applied_at_rest(void **state)
{
    (void)state;
    chain_model_t m;
    sim_world_t *w = make_world("wam7", &m);
    double q[CHAIN_MAX_JOINTS] = {0.3, 0.8, -0.4, 1.5, 0.2, -0.5, 0.1}, G[SIM_MAX_JOINTS], tau[SIM_MAX_JOINTS];
    assert_int_equal(sim_world_set_q(w, q), 0);
    tm_gravity(&m, q, G);
    sim_world_set_torque(w, G);
    assert_int_equal(sim_world_step(w, 0.05), 0);
    sim_world_tau_measured(w, tau);
    for (int i = 0; i < m.n_joints; i++) {
        assert_near(tau[i], G[i], 2e-3); /* docs/sim.md: 2 mN·m */
    }
    sim_world_destroy(w);
}

/* A Coulomb friction torque holds a joint against a smaller torque; the sensor sees both. */
static void test_coulomb_friction_holds(void **state)
{
    (void)state;
    chain_model_t m;
    char err[256];
    sim_config_t c;
    ts_load_robot("wam7", &m);
    assert_int_equal(sim_config_load("config/sim/wam7.ini", 7, &c, err, sizeof err), 0);
    c.coulomb_nm[0] = 2.0;
    sim_world_t *w = sim_world_create(&m, &c, err, sizeof err);
    assert_non_null(w);
    double q[CHAIN_MAX_JOINTS] = {0, 0.5, 0, 1.0, 0, 0, 0}, G[SIM_MAX_JOINTS], qd[SIM_MAX_JOINTS];
    assert_int_equal(sim_world_set_q(w, q), 0);
    tm_gravity(&m, q, G);
    G[0] += 1.5; /* below the 2 N·m friction */
    sim_world_set_torque(w, G);
    assert_int_equal(sim_world_step(w, 0.1), 0);
    sim_world_get_state(w, NULL, qd);
    assert_near(qd[0], 0, 1e-6);
    G[0] += 1.5; /* now above it: it moves */
    sim_world_set_torque(w, G);
    assert_int_equal(sim_world_step(w, 0.05), 0);
    sim_world_get_state(w, NULL, qd);
    assert_true(qd[0] > 0.01);
    sim_world_destroy(w);
}

/* The arm sags onto a box under the forearm: the contact's external torque opposes gravity on
 * the shoulder pitch joint, is about the missing holding torque, and is zero beyond the link. */
static void test_contact_external_torque(void **state)
{
    (void)state;
    chain_model_t m;
    sim_world_t *w = make_world("wam7", &m);
    const int n = m.n_joints;
    double q[CHAIN_MAX_JOINTS] = {0, 1.45, 0, 0.3, 0, 0, 0}, G[SIM_MAX_JOINTS], tau[SIM_MAX_JOINTS];
    tm_frame_t F[CHAIN_MAX_JOINTS + 1];
    assert_int_equal(sim_world_set_q(w, q), 0);
    tm_fk(&m, q, F);
    /* box top just under the forearm, 0.1 m before the wrist centre (frame 5) */
    double e[3], wr[3], u[3];
    memcpy(e, F[4].p, sizeof e);
    memcpy(wr, F[5].p, sizeof wr);
    for (int i = 0; i < 3; i++) {
        u[i] = wr[i] - e[i];
    }
    double L = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    sim_object_t box;
    memset(&box, 0, sizeof box);
    box.shape = SIM_SHAPE_BOX;
    box.size_m[0] = 0.08, box.size_m[1] = 0.3, box.size_m[2] = 0.1;
    box.xyz_m[0] = wr[0] - 0.1 * u[0] / L;
    box.xyz_m[1] = wr[1];
    box.xyz_m[2] = wr[2] - 0.1 * u[2] / L - 0.04 - 0.005 - 0.05;
    assert_int_equal(sim_world_add_object(w, &box), 0);
    tm_gravity(&m, q, G);
    for (int i = 0; i < n; i++) {
        tau[i] = 0.6 * G[i];
        tau[i] = i == 1 ? tau[i] : G[i];
    }
    sim_world_set_torque(w, tau);
    assert_int_equal(sim_world_step(w, 0.5), 0);
    sim_snapshot_t *s = malloc(sizeof *s);
    assert_non_null(s);
    sim_world_snapshot(w, s);
    assert_true(s->n_contacts > 0);
    int deepest = 0;
    for (int c = 0; c < s->n_contacts; c++) {
        assert_int_equal(s->contact[c].a_kind, SIM_TOUCH_LINK);
        assert_int_equal(s->contact[c].b_kind, SIM_TOUCH_OBJECT);
        assert_int_equal(s->contact[c].b_index, 0);
        deepest = s->contact[c].a_index > deepest ? s->contact[c].a_index : deepest;
    }
    /* the joint-2 torque the contact must supply: G2 at the resting pose minus what is applied */
    double Gr[SIM_MAX_JOINTS];
    tm_gravity(&m, s->q, Gr);
    double need = Gr[1] - tau[1];
    assert_true(G[1] < 0);       /* gravity pulls q2 positive: holding it is negative */
    assert_true(s->tau_ext[1] < 0); /* the box pushes the arm up: negative about joint 2 */
    assert_near(s->tau_ext[1], need, 0.1 * fabs(need));
    assert_near(s->tau_ext[0], 0, 0.02 * fabs(need)); /* vertical forces: no torque about the vertical axis */
    for (int i = deepest + 1; i < n; i++) {
        assert_near(s->tau_ext[i], 0, 1e-12); /* distal of the touching link */
    }
    free(s);
    sim_world_destroy(w);
}

/* A large torque drives joint 1 into its stop and no further. */
static void test_joint_stop(void **state)
{
    (void)state;
    chain_model_t m;
    sim_world_t *w = make_world("wam4", &m);
    double q[CHAIN_MAX_JOINTS] = {2.3, 0, 0, 1.0}, G[SIM_MAX_JOINTS], qs[SIM_MAX_JOINTS];
    assert_int_equal(sim_world_set_q(w, q), 0);
    tm_gravity(&m, q, G);
    G[0] = 20;
    sim_world_set_torque(w, G);
    assert_int_equal(sim_world_step(w, 1.0), 0);
    sim_world_get_state(w, qs, NULL);
    assert_near(qs[0], r_to_double(m.joint[0].q_max_rad), 0.02);
    sim_world_destroy(w);
}

static char *run_scenario(size_t *len)
{
    chain_model_t m;
    sim_world_t *w = make_world("wam7", &m);
    sim_object_t o;
    memset(&o, 0, sizeof o);
    o.shape = SIM_SHAPE_BOX;
    o.size_m[0] = o.size_m[1] = o.size_m[2] = 0.2;
    o.xyz_m[0] = 0.5, o.xyz_m[2] = -0.25;
    assert_int_equal(sim_world_add_object(w, &o), 0);
    o.shape = SIM_SHAPE_SPHERE;
    o.size_m[0] = 0.04;
    o.xyz_m[0] = 0.45, o.xyz_m[2] = 0.1;
    o.mass_kg = 0.3;
    assert_int_equal(sim_world_add_object(w, &o), 1);
    assert_int_equal(sim_world_add_ground(w, -0.346), 0);
    double q[CHAIN_MAX_JOINTS] = {0, 1.2, 0, 0.8, 0, 0.3, 0};
    assert_int_equal(sim_world_set_q(w, q), 0);
    char *buf = NULL;
    FILE *f = open_memstream(&buf, len);
    assert_non_null(f);
    for (int k = 0; k < 150; k++) {
        double tau[SIM_MAX_JOINTS], qs[SIM_MAX_JOINTS], qd[SIM_MAX_JOINTS], G[SIM_MAX_JOINTS];
        double M[SIM_MAX_JOINTS * SIM_MAX_JOINTS];
        sim_world_get_state(w, qs, qd);
        sim_world_gravity(w, G);
        sim_world_mass_matrix(w, 1, M);
        for (int i = 0; i < m.n_joints; i++) {
            /* PD at 20 rad/s, critically damped, per joint inertia: stable at the 2 ms period */
            double Mi = M[i * m.n_joints + i], target = q[i] + 0.3 * sin(0.02 * k + i);
            tau[i] = G[i] + 400.0 * Mi * (target - qs[i]) - 40.0 * Mi * qd[i];
        }
        sim_world_set_torque(w, tau);
        assert_int_equal(sim_world_step(w, 0.002), 0);
        assert_int_equal(sim_world_dump(w, f), 0);
    }
    fclose(f);
    sim_world_destroy(w);
    return buf;
}

/* Two lockstep runs of the same scenario (arm, obstacle, falling ball, ground) dump identical logs. */
static void test_lockstep_deterministic(void **state)
{
    (void)state;
    size_t la, lb;
    char *a = run_scenario(&la);
    char *b = run_scenario(&lb);
    assert_true(la > 1000);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    assert_non_null(strstr(a, "contacts 1")); /* the scenario does touch something */
    free(a);
    free(b);
}

/* Tool pose = FK of the controller's model; a step that is not a whole number of dt is refused. */
static void test_tool_pose_and_step_check(void **state)
{
    (void)state;
    chain_model_t m;
    sim_world_t *w = make_world("wam7", &m);
    double q[CHAIN_MAX_JOINTS] = {0.5, 0.3, -0.4, 1.2, 0.2, -0.6, 0.9};
    assert_int_equal(sim_world_set_q(w, q), 0);
    sim_snapshot_t *s = malloc(sizeof *s);
    assert_non_null(s);
    sim_world_snapshot(w, s);
    /* wam.md §1.2 test vector */
    assert_near(s->tool_p_m[0], 0.52421, 1e-5);
    assert_near(s->tool_p_m[1], 0.12703, 1e-5);
    assert_near(s->tool_p_m[2], 0.62420, 1e-5);
    assert_int_equal(sim_world_step(w, 0.0015), -1);
    double bad[CHAIN_MAX_JOINTS] = {3.0, 0, 0, 0, 0, 0, 0};
    assert_int_equal(sim_world_set_q(w, bad), -1);
    free(s);
    sim_world_destroy(w);
}

/* A world with internal step dt_s, a static 0.2 m box 2 m from the arm's base (k > 0: its contact spring,
 * N/m, and damper, N*s/m; else the sim config's ERP/CFM) and a ball of mass_kg (radius 5 cm) 2 mm above it,
 * the arm holding still. */
static sim_world_t *ball_over_box(double dt_s, double k, double c, double mass_kg)
{
    chain_model_t m;
    char err[512];
    sim_config_t cfg;
    ts_load_robot("wam7", &m);
    if (sim_config_load("config/sim/wam7.ini", m.n_joints, &cfg, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    cfg.dt_s = dt_s;
    sim_world_t *w = sim_world_create(&m, &cfg, err, sizeof err);
    assert_non_null(w);
    sim_object_t o;
    memset(&o, 0, sizeof o);
    o.shape = SIM_SHAPE_BOX;
    o.size_m[0] = o.size_m[1] = o.size_m[2] = 0.2;
    o.xyz_m[0] = 2.0;
    o.contact_stiffness_n_m = k;
    o.contact_damping_ns_m = c;
    assert_int_equal(sim_world_add_object(w, &o), 0);
    memset(&o, 0, sizeof o);
    o.shape = SIM_SHAPE_SPHERE;
    o.size_m[0] = 0.05;
    o.xyz_m[0] = 2.0, o.xyz_m[2] = 0.1 + 0.05 + 0.002;
    o.mass_kg = mass_kg;
    assert_int_equal(sim_world_add_object(w, &o), 1);
    double G[SIM_MAX_JOINTS];
    sim_world_gravity(w, G);
    sim_world_set_torque(w, G);
    return w;
}

/* Depth (m) a 1 kg ball settles at on a static box, with internal step dt_s; k > 0: the box's contact spring
 * (N/m) and damper (N*s/m), else the sim config's ERP/CFM. */
static double ball_depth(double dt_s, double k, double c)
{
    sim_world_t *w = ball_over_box(dt_s, k, c, 1.0);
    sim_snapshot_t *s = malloc(sizeof *s);
    assert_non_null(s);
    /* the ball sleeps once slower than 5 mm/s (world.c): the last step its contact carried it is the one at
     * rest (in the step it falls asleep the contact joint has no feedback) */
    double depth = -1, fz = 0;
    for (int k_step = 0; k_step < 1000; k_step++) {
        assert_int_equal(sim_world_step(w, dt_s), 0);
        sim_world_snapshot(w, s);
        double dk = -1, fk = 0;
        for (int i = 0; i < s->n_contacts; i++) {
            if (s->contact[i].a_kind == SIM_TOUCH_OBJECT && s->contact[i].b_kind == SIM_TOUCH_OBJECT) {
                dk = fmax(dk, s->contact[i].depth_m);
                fk += fabs(s->contact[i].force_n[2]);
            }
        }
        if (dk >= 0 && fk > 0) {
            depth = dk, fz = fk;
        }
    }
    assert_near(fz, 9.81, 0.05 * 9.81); /* nearly at rest: the contact carries the ball */
    free(s);
    sim_world_destroy(w);
    return depth;
}

/* An object's contact compliance is a spring-damper whatever the step, from the first overlap: the ball rests at
 * the depth where k times the depth carries its weight, at 1 ms and at 0.25 ms steps (ODE's 0.5 mm surface
 * layer, which a rigid contact keeps, would add 0.5 mm). The sim config's ERP/CFM (no compliance given) is a
 * step-dependent spring, k = ERP / (h * CFM). */
static void test_contact_compliance(void **state)
{
    (void)state;
    const double layer = SIM_CONTACT_SURFACE_LAYER_M, k = 2e3, c = 2 * sqrt(k * 1.0); /* critically damped, 1 kg */
    for (int i = 0; i < 2; i++) {
        double h = i == 0 ? 1e-3 : 2.5e-4;
        double d = ball_depth(h, k, c);
        print_message("compliant box, h = %.2g s: depth %.4f mm (m g / k = %.4f mm)\n", h, d * 1e3, 9.81 / k * 1e3);
        assert_near(d, 9.81 / k, 0.05 * 9.81 / k);
    }
    /* without: ERP 0.2, CFM 1e-5 (config/sim/wam7.ini) are k = ERP / (h CFM) = 2e7 N/m at 1 ms and 8e7 N/m at
     * 0.25 ms: rigid, the ball stays within the surface layer */
    double d1 = ball_depth(1e-3, 0, 0) - layer, d4 = ball_depth(2.5e-4, 0, 0) - layer;
    print_message("sim config's ERP/CFM: %.3g / %.3g mm beyond the layer at 1 / 0.25 ms\n", d1 * 1e3, d4 * 1e3);
    assert_true(d1 < 5e-5 && d4 < 5e-5);
}

/* A 20 kg ball dropped 2 mm onto a box as stiff as the WAM's pole (config/scenes/wam7_pole.ini: 3.2e5 N/m,
 * 340 N*s/m) with internal step dt_s: its deepest overlap (m) and largest contact force (N). */
static void ball_impact(double dt_s, double k, double c, double *depth_max, double *force_max)
{
    sim_world_t *w = ball_over_box(dt_s, k, c, 20.0);
    sim_snapshot_t *s = malloc(sizeof *s);
    assert_non_null(s);
    *depth_max = 0, *force_max = 0;
    int n_steps = (int)(0.06 / dt_s + 0.5); /* 20 ms of fall, the first bounce within the next 15 ms */
    for (int k_step = 0; k_step < n_steps; k_step++) {
        assert_int_equal(sim_world_step(w, dt_s), 0);
        sim_world_snapshot(w, s);
        double fz = 0;
        for (int i = 0; i < s->n_contacts; i++) {
            if (s->contact[i].a_kind == SIM_TOUCH_OBJECT && s->contact[i].b_kind == SIM_TOUCH_OBJECT) {
                *depth_max = fmax(*depth_max, s->contact[i].depth_m);
                fz += fabs(s->contact[i].force_n[2]);
            }
        }
        *force_max = fmax(*force_max, fz);
    }
    free(s);
    sim_world_destroy(w);
}

/* The compliant contact in motion: an impact on the pole's spring-damper reaches the overlap and force of
 * m x'' = m g - k x - c x' (x >= 0 the overlap, from the ball's speed when it first touches, sqrt(2 g 2 mm)),
 * at 1 ms and at 0.25 ms steps. Inside ODE's surface layer a contact has no spring, only the step-dependent
 * damper h k + c: left there, the first 0.5 mm of every contact on the pole went uncompressed (the overlap
 * ~0.5 mm deeper, the force after it step-dependent). */
static void test_contact_compliance_impact(void **state)
{
    (void)state;
    const double k = 3.2e5, c = 340, mass = 20.0, g = 9.81;
    /* the reference: the fall and the contact at 1 us (semi-implicit Euler, as ODE) */
    double x = -0.002, v = 0, x_ref = 0, f_ref = 0;
    for (int i = 0; i < 60000; i++) {
        double f = x > 0 ? fmax(0, k * x + c * v) : 0;
        v += 1e-6 * (g - f / mass);
        x += 1e-6 * v;
        x_ref = fmax(x_ref, x);
        f_ref = fmax(f_ref, f);
    }
    double d[2], f[2];
    for (int i = 0; i < 2; i++) {
        double h = i == 0 ? 1e-3 : 2.5e-4;
        ball_impact(h, k, c, &d[i], &f[i]);
        print_message("impact on the pole's spring, h = %.2g s: deepest %.3f mm (reference %.3f), force max %.0f N "
                      "(reference %.0f)\n", h, d[i] * 1e3, x_ref * 1e3, f[i], f_ref);
    }
    /* measured: 1.879 / 2.014 mm, 609 / 649 N against 2.060 mm, 663 N; ODE's step is implicit, so at 1 ms
     * (omega h = 0.13 for the 20 kg ball) it damps the bounce a little more than c does: closer at 0.25 ms.
     * With the surface layer left uncorrected: 2.43 / 2.60 mm */
    assert_near(d[1], x_ref, 0.04 * x_ref);
    assert_near(f[1], f_ref, 0.04 * f_ref);
    assert_near(d[0], x_ref, 0.12 * x_ref);
    assert_near(f[0], f_ref, 0.12 * f_ref);
    assert_true(fabs(d[1] - x_ref) < fabs(d[0] - x_ref));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gravity_wam7),
        cmocka_unit_test(test_gravity_wam4),
        cmocka_unit_test(test_accel_wam7),
        cmocka_unit_test(test_accel_wam4),
        cmocka_unit_test(test_measured_equals_applied_at_rest),
        cmocka_unit_test(test_coulomb_friction_holds),
        cmocka_unit_test(test_contact_external_torque),
        cmocka_unit_test(test_joint_stop),
        cmocka_unit_test(test_contact_compliance),
        cmocka_unit_test(test_contact_compliance_impact),
        cmocka_unit_test(test_lockstep_deterministic),
        cmocka_unit_test(test_tool_pose_and_step_check),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
