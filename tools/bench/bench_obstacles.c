/*
 * bench_obstacles - the costs of issue 17's building blocks on the WAM 7-DOF (double build):
 *   observer_ns                     one observer update as app_ctl runs it: mobs_input_rate (its own rate
 *                                   from the measured q) + mobs_update_aligned (M by CRBA, Cᵀq̇, g, the
 *                                   known torques' low-pass, the residual), kinematics given
 *   observer_mass_matrix_ns         rbd_mass_matrix alone
 *   observer_coriolis_ns            rbd_coriolis_transpose_qd alone
 *   observer_with_kinematics_ns     kinematics_compute + that update
 *   proximity_us_wam7_8_obstacles   prox_compute: every link shape (6) against 8 obstacles (3 spheres,
 *                                   3 boxes, 2 cylinders placed around the arm, several within the
 *                                   influence radius), kinematics given
 *   proximity_ccd_calls_mean        pairs per evaluation that reach libccd (past the bounding spheres)
 *   proximity_found_mean            proximities within the radius per evaluation
 * Configurations: a servo-like walk, q(t) = q_ref + 0.3·sin(ω_i t) rad with a different ω per joint,
 * 20 000 samples. Timing: blocks of 100 consecutive calls, 3 passes; the figure is the median of the
 * per-call block averages (as bench_kin).
 * Usage: bench_obstacles ROBOT.ini COLLISION.ini OUT.json
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "collision_config.h"
#include "dynamics.h"
#include "kinematics.h"
#include "momentum_observer.h"
#include "proximity_ccd.h"
#include "rigid_body_dynamics.h"
#include "robot_config.h"

#define NS 20000
#define BLOCK 100
#define PASSES 3

static double now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp);
    return v[n / 2];
}

static double Q[NS][7], QD[NS][7], TAU[NS][7];
static kin_state_t KS[NS];
static volatile double sink;

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: bench_obstacles ROBOT.ini COLLISION.ini OUT.json\n");
        return 2;
    }
    char err[512];
    chain_model_t m;
    coll_model_t c;
    if (robot_config_load(argv[1], &m, err, sizeof err) != 0 || collision_config_load(argv[2], &c, err, sizeof err) != 0 ||
        collision_config_check(&c, &m, err, sizeof err) != 0) {
        fprintf(stderr, "bench_obstacles: %s\n", err);
        return 1;
    }
    const int n = m.n_joints;
    const double qref[7] = {0.0, 0.6, 0.0, 1.6, 0.0, 0.3, 0.0};
    for (int k = 0; k < NS; k++) {
        double t = k * 0.002;
        for (int i = 0; i < n; i++) {
            double w = 0.7 + 0.23 * i;
            Q[k][i] = qref[i] + 0.3 * sin(w * t);
            QD[k][i] = 0.3 * w * cos(w * t);
            TAU[k][i] = 0.5 * sin(1.3 * w * t);
        }
        if (kinematics_compute(&m, Q[k], KIN_REF_TOOL, &KS[k]) != KIN_OK) {
            fprintf(stderr, "bench_obstacles: kinematics failed\n");
            return 1;
        }
    }
    /* ---- observer ---- */
    double gains[7] = {100, 100, 100, 100, 100, 100, 100};
    mobs_t o;
    mobs_input_t oi; /* default.ini [observer]: the rate low-pass at 180 rad/s, lag 1/4 period */
    if (mobs_init(&o, n, 0.002, gains) != MOBS_OK || !mobs_input_init(&oi, n, 0.002, 180.0, 0.25)) {
        return 1;
    }
    static double blk[4][PASSES * NS / BLOCK];
    int nb = 0;
    for (int p = 0; p < PASSES; p++) {
        mobs_reset(&o);
        for (int b = 0; b < NS / BLOCK; b++, nb++) {
            double r[7], t0 = now_ns();
            for (int k = b * BLOCK; k < (b + 1) * BLOCK; k++) {
                (void)mobs_input_rate(&oi, Q[k], 0.002);
                mobs_update_aligned(&o, &oi, &m, &KS[k], TAU[k], r);
            }
            double t1 = now_ns();
            rbd_mat_t M;
            for (int k = b * BLOCK; k < (b + 1) * BLOCK; k++) {
                rbd_mass_matrix(&m, &KS[k], true, &M);
                sink += M.a[1][2];
            }
            double t2 = now_ns();
            for (int k = b * BLOCK; k < (b + 1) * BLOCK; k++) {
                rbd_coriolis_transpose_qd(&m, &KS[k], QD[k], r);
                sink += r[1];
            }
            double t3 = now_ns();
            for (int k = b * BLOCK; k < (b + 1) * BLOCK; k++) {
                kin_state_t ks;
                kinematics_compute(&m, Q[k], KIN_REF_TOOL, &ks);
                (void)mobs_input_rate(&oi, Q[k], 0.002);
                mobs_update_aligned(&o, &oi, &m, &ks, TAU[k], r);
            }
            double t4 = now_ns();
            sink += r[0];
            blk[0][nb] = (t1 - t0) / BLOCK;
            blk[1][nb] = (t2 - t1) / BLOCK;
            blk[2][nb] = (t3 - t2) / BLOCK;
            blk[3][nb] = (t4 - t3) / BLOCK;
        }
    }
    double obs_ns = median(blk[0], nb), mm_ns = median(blk[1], nb), ct_ns = median(blk[2], nb),
           obsk_ns = median(blk[3], nb);
    /* ---- proximity: 8 obstacles around the arm at q_ref ---- */
    kin_state_t ks0;
    kinematics_compute(&m, qref, KIN_REF_TOOL, &ks0);
    coll_shape_t obs[8];
    const double I9[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    struct {
        int shape, frame;
        double off[3], size[3];
    } spec[8] = {
        {2, 3, {0.0, -0.15, 0.0}, {0.05, 0, 0}},   /* sphere beside the elbow */
        {2, 5, {0.10, 0.12, 0.0}, {0.04, 0, 0}},   /* sphere by the wrist */
        {2, 2, {0.25, 0.0, 0.2}, {0.06, 0, 0}},    /* sphere in front of the upper arm */
        {0, 3, {0.0, 0.0, -0.25}, {0.2, 0.2, 0.1}}, /* box under the elbow */
        {0, 7, {0.0, 0.0, 0.18}, {0.3, 0.3, 0.05}}, /* table-like slab past the tool */
        {0, 0, {0.6, 0.6, -0.3}, {0.2, 0.2, 0.2}},  /* a far box */
        {1, 4, {0.0, 0.2, 0.1}, {0.03, 0.6, 0}},   /* a pole beside the forearm */
        {1, 0, {-0.5, 0.0, 0.0}, {0.05, 1.0, 0}},  /* a pole behind the base */
    };
    for (int i = 0; i < 8; i++) {
        double xyz[3];
        for (int k = 0; k < 3; k++) {
            xyz[k] = ks0.frame[spec[i].frame].p.x[k] + spec[i].off[k];
        }
        if (coll_obstacle_make(spec[i].shape, xyz, I9, spec[i].size, &obs[i]) != 0) {
            fprintf(stderr, "bench_obstacles: bad obstacle %d\n", i);
            return 1;
        }
    }
    prox_params_t pp;
    prox_params_default(&c, &pp);
    static double pblk[PASSES * NS / BLOCK];
    double calls = 0, found = 0;
    long evals = 0;
    int np = 0;
    for (int p = 0; p < PASSES; p++) {
        for (int b = 0; b < NS / BLOCK; b++, np++) {
            proximity_t out[STRATEGY_MAX_PROXIMITIES];
            prox_stats_t st;
            double t0 = now_ns();
            for (int k = b * BLOCK; k < (b + 1) * BLOCK; k++) {
                int r = prox_compute(&c, &KS[k], obs, 8, &pp, out, STRATEGY_MAX_PROXIMITIES, &st);
                if (r < 0 || st.ccd_failures > 0) {
                    fprintf(stderr, "bench_obstacles: prox_compute failed\n");
                    return 1;
                }
                calls += st.ccd_calls;
                found += st.found;
                evals++;
            }
            pblk[np] = (now_ns() - t0) / BLOCK / 1e3;
        }
    }
    double prox_us = median(pblk, np);
    FILE *f = fopen(argv[3], "w");
    if (!f) {
        perror(argv[3]);
        return 1;
    }
    fprintf(f,
            "{\"observer_ns\": %.0f, \"observer_mass_matrix_ns\": %.0f, \"observer_coriolis_ns\": %.0f, "
            "\"observer_with_kinematics_ns\": %.0f, \"proximity_us_wam7_8_obstacles\": %.2f, "
            "\"proximity_ccd_calls_mean\": %.2f, \"proximity_found_mean\": %.2f}\n",
            obs_ns, mm_ns, ct_ns, obsk_ns, prox_us, calls / (double)evals, found / (double)evals);
    fclose(f);
    printf("observer %.0f ns (M %.0f ns, C^T qd %.0f ns; with kinematics %.0f ns); proximity %.2f us "
           "(%.2f libccd calls, %.2f proximities per evaluation)\n",
           obs_ns, mm_ns, ct_ns, obsk_ns, prox_us, calls / (double)evals, found / (double)evals);
    return sink == 12345.678 ? 3 : 0;
}
