/*
 * bench_sim - real-time factor of the ODE world in lockstep, no controller:
 * a joint PD hold with gravity feed-forward stands in for it.
 *   sim_rtf_wam7         WAM 7-DOF, free space (config/scenes/empty.ini without the floor)
 *   sim_rtf_hubo_debris  humanoid arm + pelvis, 30 settled boxes (config/scenes/hubo_debris.ini),
 *                        the arm swinging into and sweeping through the pile (knocking boxes over)
 * Usage: bench_sim OUT.json   (writes one flat JSON object; prints the figures)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "robot_config.h"
#include "scene.h"
#include "sim_config.h"
#include "world.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static sim_world_t *load(const char *scene_path, sim_scene_t *s, int with_scene)
{
    char err[512];
    chain_model_t m;
    sim_config_t c;
    if (sim_scene_load(scene_path, s, err, sizeof err) != 0 || robot_config_load(s->robot_file, &m, err, sizeof err) != 0 ||
        sim_config_load(s->sim_file, m.n_joints, &c, err, sizeof err) != 0) {
        fprintf(stderr, "bench_sim: %s\n", err);
        exit(1);
    }
    sim_world_t *w = sim_world_create(&m, &c, err, sizeof err);
    if (!w || (with_scene && sim_world_load_scene(w, s, err, sizeof err) != 0)) {
        fprintf(stderr, "bench_sim: %s\n", err);
        exit(1);
    }
    return w;
}

/* Runs sim_s of simulated time at a 1 ms control period; returns the real-time factor. With
 * sweep, joints 1 and 4 (the humanoid's RSP, REB) ramp from home over 1 s to a reach
 * forward and down, then sweep ±0.25 rad (RSP) so the hand ploughs through the debris pile. */
static double run(sim_world_t *w, double sim_s, int sweep, double *contacts_mean)
{
    const int n = sim_world_n_joints(w);
    double q0[SIM_MAX_JOINTS], M[SIM_MAX_JOINTS * SIM_MAX_JOINTS], kp[SIM_MAX_JOINTS], kd[SIM_MAX_JOINTS];
    sim_world_get_state(w, q0, NULL);
    sim_world_mass_matrix(w, 1, M);
    for (int j = 0; j < n; j++) {
        kp[j] = 400.0 * M[j * n + j]; /* 20 rad/s, critically damped */
        kd[j] = 40.0 * M[j * n + j];
    }
    long steps = (long)(sim_s / 0.001 + 0.5), contacts = 0;
    sim_snapshot_t *snap = malloc(sizeof *snap);
    double t0 = now_s();
    for (long k = 0; k < steps; k++) {
        double q[SIM_MAX_JOINTS], qd[SIM_MAX_JOINTS], g[SIM_MAX_JOINTS], tau[SIM_MAX_JOINTS];
        double target[SIM_MAX_JOINTS];
        memcpy(target, q0, sizeof target);
        if (sweep) {
            double t = 0.001 * (double)k, ramp = t < 1.0 ? t : 1.0;
            target[0] = q0[0] + ramp * (-0.95 + 0.25 * sin(3.0 * t) - q0[0]);
            target[3] = q0[3] + ramp * (-0.3 - q0[3]);
        }
        sim_world_get_state(w, q, qd);
        sim_world_gravity(w, g);
        for (int j = 0; j < n; j++) {
            tau[j] = g[j] + kp[j] * (target[j] - q[j]) - kd[j] * qd[j];
        }
        sim_world_set_torque(w, tau);
        if (sim_world_step(w, 0.001) != 0) {
            fprintf(stderr, "bench_sim: step failed\n");
            exit(1);
        }
        if (k % 100 == 0 && snap) {
            sim_world_snapshot(w, snap);
            contacts += snap->n_contacts;
        }
    }
    double wall = now_s() - t0;
    if (contacts_mean) {
        *contacts_mean = (double)contacts / (double)((steps + 99) / 100);
    }
    free(snap);
    return sim_s / wall;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: bench_sim OUT.json\n");
        return 2;
    }
    sim_scene_t *s = malloc(sizeof *s);
    if (!s) {
        return 1;
    }
    sim_world_t *w = load("config/scenes/empty.ini", s, 0);
    double best7 = 0;
    for (int r = 0; r < 3; r++) {
        double f = run(w, 5.0, 0, NULL);
        best7 = f > best7 ? f : best7;
    }
    sim_world_destroy(w);
    double nc = 0, besth = 0, vmax = 0;
    for (int r = 0; r < 3; r++) {
        w = load("config/scenes/hubo_debris.ini", s, 1); /* fresh pile each run */
        double f = run(w, 4.0, 1, &nc);
        besth = f > besth ? f : besth;
        vmax = sim_world_max_object_speed(w);
        sim_world_destroy(w);
    }
    free(s);
    FILE *f = fopen(argv[1], "w");
    if (!f) {
        perror(argv[1]);
        return 1;
    }
    fprintf(f, "{\"sim_rtf_wam7\": %.1f, \"sim_step_us_wam7\": %.2f, \"sim_rtf_hubo_debris\": %.1f, "
               "\"sim_step_us_hubo_debris\": %.2f, \"sim_hubo_debris_contacts_mean\": %.1f}\n",
            best7, 1000.0 / best7, besth, 1000.0 / besth, nc);
    printf("bench_sim: %ld ODE degenerate-LCP notices\n", sim_ode_message_count());
    fclose(f);
    printf("bench_sim: WAM7 free %.1fx real time (%.2f us/step); HUBO + pelvis + 30 boxes %.1fx (%.2f us/step, "
           "%.1f contacts on average, debris max speed at the end %.3f m/s)\n",
           best7, 1000.0 / best7, besth, 1000.0 / besth, nc, vmax);
    return 0;
}
