/*
 * hubo_reach - the debris-reaching experiment (Jeong & Lee 2022) run
 * kinematically: N seeded targets (grasp points on randomly stacked debris),
 * each reached twice from the same ready pose: arm only with the pelvis fixed
 * at its nominal stance (the baseline), and with the pelvis optimisation
 * moving the pelvis first. See tools/hubo_reach/reach_lib.h, docs/humanoid.md.
 *
 * Usage: hubo_reach [--targets N] [--seed S] [--out DIR] [--robot F] [--body F] [--constraint F]
 * Writes DIR/reaches.csv (one line per reach) and DIR/summary.json with
 * success_rate and baseline_success_rate (fractions of the N targets reached
 * without singularity) and the other aggregates; prints a one-line summary.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "reach_lib.h"
#include "scalar_conv.h"

#define MAX_TARGETS 10000

typedef struct {
    int n, ok, singular, failed;
    double min_w_sum, opt_us_sum, opt_us_max, shift_sum, shift_max, cost_sum;
    int opt_n, infeasible, near_singular, stalled;
} agg_t;

static void add(agg_t *a, const reach_result_t *r, double eps)
{
    a->n++;
    a->near_singular += r->min_upper_arm_m3 < eps;
    a->stalled += r->stalled_at_stretch;
    a->ok += r->outcome == REACH_OK;
    a->singular += r->outcome == REACH_SINGULAR;
    a->failed += r->outcome == REACH_FAILED;
    a->min_w_sum += r->min_manipulability;
    if (r->pelvis_used) {
        a->opt_n++;
        a->opt_us_sum += r->opt_time_us;
        a->opt_us_max = r->opt_time_us > a->opt_us_max ? r->opt_time_us : a->opt_us_max;
        a->shift_sum += r->shoulder_shift_m;
        a->shift_max = r->shoulder_shift_m > a->shift_max ? r->shoulder_shift_m : a->shift_max;
        a->cost_sum += r->pelvis_cost_m2;
        a->infeasible += r->opt_status != PELVIS_OPT_OK;
    }
}

static void usage(void)
{
    fprintf(stderr, "usage: hubo_reach [--targets N] [--seed S] [--out DIR] [--base-z M] [--boxes N] [--robot F] [--body F] [--constraint F]\n");
}

int main(int argc, char **argv)
{
    int n = 100;
    unsigned long long seed = 1;
    const char *out = ".", *robot = NULL, *body = NULL, *cons = NULL;
    double base_z = -1, boxes = -1;
    for (int i = 1; i < argc; i++) {
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (v == NULL) {
            usage();
            return 2;
        }
        char *end = NULL;
        if (strcmp(argv[i], "--targets") == 0) {
            n = (int)strtol(v, &end, 10);
        } else if (strcmp(argv[i], "--seed") == 0) {
            seed = strtoull(v, &end, 10);
        } else if (strcmp(argv[i], "--out") == 0) {
            out = v;
        } else if (strcmp(argv[i], "--base-z") == 0) {
            base_z = strtod(v, &end);
        } else if (strcmp(argv[i], "--boxes") == 0) {
            boxes = strtod(v, &end);
        } else if (strcmp(argv[i], "--robot") == 0) {
            robot = v;
        } else if (strcmp(argv[i], "--body") == 0) {
            body = v;
        } else if (strcmp(argv[i], "--constraint") == 0) {
            cons = v;
        } else {
            usage();
            return 2;
        }
        if (end != NULL && *end != 0) {
            fprintf(stderr, "hubo_reach: %s: '%s' is not a number\n", argv[i], v);
            return 2;
        }
        i++;
    }
    if (n < 1 || n > MAX_TARGETS) {
        fprintf(stderr, "hubo_reach: --targets must be 1..%d\n", MAX_TARGETS);
        return 2;
    }
    if (mkdir(out, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "hubo_reach: cannot create %s\n", out);
        return 1;
    }
    static reach_setup_t s;
    char err[512];
    if (reach_setup_init(&s, robot, body, cons, err, sizeof err) != 0) {
        fprintf(stderr, "hubo_reach: %s\n", err);
        return 1;
    }
    if (base_z >= 0) {
        s.debris.base_z_m = base_z;
    }
    if (boxes >= 1) {
        s.debris.n_boxes = (int)boxes;
    }
    char path[1024];
    snprintf(path, sizeof path, "%s/reaches.csv", out);
    FILE *csv = fopen(path, "w");
    if (csv == NULL) {
        fprintf(stderr, "hubo_reach: cannot write %s\n", path);
        return 1;
    }
    fprintf(csv, "trial,mode,outcome,opt_status,target_x_m,target_y_m,target_z_m,r_nominal_m,r_final_m,"
                 "pelvis_x_m,pelvis_y_m,pelvis_z_m,pelvis_yaw_rad,shoulder_shift_m,pelvis_cost_m2,opt_time_us,"
                 "opt_iterations,min_manipulability,min_upper_arm_m3,singular_cycles,inescapable_cycles,pos_err_m,"
                 "rot_err_rad,duration_s,final_elbow_rad,stalled_at_stretch\n");
    agg_t base = {0}, pel = {0};
    for (int i = 0; i < n; i++) {
        reach_target_t t;
        if (reach_make_target(&s, seed, i, &t) != 0) {
            fprintf(stderr, "hubo_reach: trial %d: no debris\n", i);
            return 1;
        }
        for (int mode = 0; mode < 2; mode++) {
            reach_result_t r;
            reach_run(&s, &t, mode == 1, &r);
            add(mode ? &pel : &base, &r, reach_epsilon_m3(&s));
            fprintf(csv, "%d,%s,%s,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.6f,%.2f,%d,%.6g,%.6g,%d,%d,%.6f,%.6f,%.3f,%.4f,%d\n",
                    i, mode ? "pelvis" : "baseline", reach_outcome_name(r.outcome), (int)r.opt_status,
                    r_to_double(t.pose.p.x[0]), r_to_double(t.pose.p.x[1]), r_to_double(t.pose.p.x[2]), r.r_target_m,
                    r.r_final_target_m, r_to_double(r.pelvis.u[0]), r_to_double(r.pelvis.u[1]),
                    r_to_double(r.pelvis.u[2]), r_to_double(r.pelvis.u[3]), r.shoulder_shift_m, r.pelvis_cost_m2,
                    r.opt_time_us, r.opt_iterations, r.min_manipulability, r.min_upper_arm_m3, r.singular_cycles,
                    r.inescapable_cycles, r.pos_err_m, r.rot_err_rad, r.duration_s, r.final_elbow_rad,
                    (int)r.stalled_at_stretch);
        }
    }
    fclose(csv);
    snprintf(path, sizeof path, "%s/summary.json", out);
    FILE *js = fopen(path, "w");
    if (js == NULL) {
        fprintf(stderr, "hubo_reach: cannot write %s\n", path);
        return 1;
    }
    double sr = (double)pel.ok / n, bsr = (double)base.ok / n;
    fprintf(js,
            "{\n  \"targets\": %d,\n  \"seed\": %llu,\n  \"success_rate\": %.4f,\n  \"baseline_success_rate\": %.4f,\n"
            "  \"epsilon_m3\": %g,\n"
            "  \"pelvis\": {\"ok\": %d, \"singular\": %d, \"failed\": %d, \"opt_infeasible\": %d, \"near_singular\": %d, "
            "\"stalled_at_stretch\": %d,\n"
            "             \"mean_min_manipulability\": %.6g, \"mean_opt_time_us\": %.3f, \"max_opt_time_us\": %.3f,\n"
            "             \"mean_shoulder_shift_m\": %.4f, \"max_shoulder_shift_m\": %.4f, \"mean_pelvis_cost_m2\": %.6f},\n"
            "  \"baseline\": {\"ok\": %d, \"singular\": %d, \"failed\": %d, \"near_singular\": %d, \"stalled_at_stretch\": %d, "
            "\"mean_min_manipulability\": %.6g},\n"
            "  \"constraint\": {\"r_min_m\": %.4f, \"r_max_m\": %.4f},\n"
            "  \"debris\": {\"n_boxes\": %d, \"region_min_m\": [%.3f, %.3f], \"region_max_m\": [%.3f, %.3f], "
            "\"base_z_m\": %.3f, \"size_m\": [%.3f, %.3f]}\n}\n",
            n, seed, sr, bsr, reach_epsilon_m3(&s), pel.ok, pel.singular, pel.failed, pel.infeasible, pel.near_singular,
            pel.stalled, pel.min_w_sum / n,
            pel.opt_n ? pel.opt_us_sum / pel.opt_n : 0.0, pel.opt_us_max, pel.opt_n ? pel.shift_sum / pel.opt_n : 0.0,
            pel.shift_max, pel.opt_n ? pel.cost_sum / pel.opt_n : 0.0, base.ok, base.singular, base.failed,
            base.near_singular, base.stalled, base.min_w_sum / n, r_to_double(s.constraint.r_min_m), r_to_double(s.constraint.r_max_m),
            s.debris.n_boxes, s.debris.region_min_m[0], s.debris.region_min_m[1], s.debris.region_max_m[0],
            s.debris.region_max_m[1], s.debris.base_z_m, s.debris.size_min_m, s.debris.size_max_m);
    fclose(js);
    printf("hubo_reach: %d targets, seed %llu: with pelvis optimisation %d ok / %d singular / %d failed "
           "(success_rate %.2f); arm only %d / %d / %d (baseline_success_rate %.2f); optimisation %.1f us mean\n",
           n, seed, pel.ok, pel.singular, pel.failed, sr, base.ok, base.singular, base.failed, bsr,
           pel.opt_n ? pel.opt_us_sum / pel.opt_n : 0.0);
    return 0;
}
