/*
 * bench_redundancy - time of one redundancy-resolution cycle (redundancy_step:
 * trajectory sample, FK + Jacobian, square-Jacobian factor, singularity
 * measures, hierarchy search over the candidates with its look-ahead, the
 * split, path scaling) on the 7-DOF WAM, double build, along the paper's
 * line (bench_kin's full_step_ns times the same cycle on the KDL
 * benchmark's configurations).
 *
 *   bench_redundancy OUT.json
 *
 * Runs the paper's line (52, 30, 67) → (−1, 25, 9) cm at 0.5 m/s with the
 * default hierarchy (config/controllers/default.ini) and a hold with the
 * explicit policy only (no look-ahead), PASSES times each; reports the median
 * over passes of the mean ns per cycle, and the rates evaluated, triangular
 * solves and kinematics passes per cycle the telemetry counted. Writes a flat
 * JSON fragment.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "controller_config.h"
#include "redundancy.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "strategy/strategy.h"

#define PASSES 5

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

typedef struct {
    double ns_per_cycle;
    double solves;
    double back_subs;
    double passes;
    int cycles;
} result_t;

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

static result_t bench(const chain_model_t *m, const redundancy_params_t *p, const traj_t *tr, const real_t *q0,
                      int cycles)
{
    static redundancy_state_t st;
    double t[PASSES];
    result_t r = {0, 0, 0, 0, cycles};
    for (int pass = 0; pass < PASSES; pass++) {
        redundancy_reset(&st, m, q0);
        long solves = 0, kp = 0, bs = 0;
        double t0 = now_ns();
        for (int k = 0; k < cycles; k++) {
            redundancy_input_t in = {.q_meas = st.q_cmd};
            redundancy_setpoint_t sp;
            redundancy_telemetry_t tm;
            (void)redundancy_step(m, p, tr, &st, &in, &sp, &tm);
            solves += tm.hier.solves;
            bs += tm.hier.back_substitutions;
            kp += tm.hier.kinematics_passes;
        }
        t[pass] = (now_ns() - t0) / cycles;
        r.solves = (double)solves / cycles;
        r.back_subs = (double)bs / cycles;
        r.passes = (double)kp / cycles;
    }
    qsort(t, PASSES, sizeof t[0], cmp);
    r.ns_per_cycle = t[PASSES / 2];
    return r;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s OUT.json\n", argv[0]);
        return 2;
    }
    chain_model_t m;
    redundancy_params_t p;
    char err[256];
    if (robot_config_load("config/robots/wam7.ini", &m, err, sizeof err) != 0 ||
        controller_config_load("config/controllers/default.ini", &p, err, sizeof err) != 0) {
        fprintf(stderr, "bench_redundancy: %s\n", err);
        return 1;
    }
    m.base.p.x[2] = r_from_double(0.346);
    real_t seed[7] = {R(0.52), R(0.45), R(0.0), R(1.7), R(-1.2), R(1.2), R(0.0)};
    frame_t fs;
    real_t q0[7];
    (void)kinematics_fk(&m, seed, &fs);
    frame_t a = {fs.R, vec3_make(R(0.52), R(0.30), R(0.67))};
    frame_t b = {fs.R, vec3_make(R(-0.01), R(0.25), R(0.09))};
    if (redundancy_solve_pose(&m, 6, 3, &a, seed, 50, R(1e-6), R(1e-5), q0) != RED_OK) {
        fprintf(stderr, "bench_redundancy: no start configuration\n");
        return 1;
    }
    traj_t line, hold;
    (void)traj_line(&line, &a, &b, R(0.5), R(1.0), R(1.0), R(2.0), false);
    (void)traj_hold(&hold, &a, R(100.0));
    int cycles = (int)(r_to_double(traj_duration(&line)) / 0.002) + 100;
    result_t rl = bench(&m, &p, &line, q0, cycles);
    redundancy_params_t pe = p;
    pe.mode = HIER_MODE_GEOMETRIC;
    pe.default_policy = strategy_find("explicit");
    result_t re = bench(&m, &pe, &hold, q0, 2000);
    printf("redundancy_step, 7-DOF WAM, double:\n");
    printf("  line 0.5 m/s, rule hierarchy:  %8.0f ns/cycle, %.2f rates from %.2f square solves, %.2f look-ahead "
           "kinematics passes\n",
           rl.ns_per_cycle, rl.solves, rl.back_subs, rl.passes);
    printf("  hold, explicit policy only:    %8.0f ns/cycle, %.2f rates from %.2f square solves, %.2f kinematics passes\n",
           re.ns_per_cycle, re.solves, re.back_subs, re.passes);
    FILE *f = fopen(argv[1], "w");
    if (f == NULL) {
        perror(argv[1]);
        return 1;
    }
    fprintf(f,
            "{\"redundancy_cycle_rule_ns\": %.0f, \"redundancy_cycle_rule_solves\": %.2f, "
            "\"redundancy_cycle_rule_kin_passes\": %.2f, \"redundancy_cycle_rule_back_substitutions\": %.2f, "
            "\"redundancy_cycle_explicit_ns\": %.0f, "
            "\"redundancy_cycle_explicit_solves\": %.2f, \"redundancy_candidates\": %d}\n",
            rl.ns_per_cycle, rl.solves, rl.passes, rl.back_subs, re.ns_per_cycle, re.solves, p.candidates);
    fclose(f);
    return 0;
}
