/*
 * hubo_reach - the debris-reaching experiment (Jeong & Lee 2022) run
 * kinematically: N seeded targets (grasp points on randomly stacked debris),
 * each reached twice from the same ready pose: arm only with the pelvis fixed
 * at its nominal stance (the baseline), and with the pelvis optimisation
 * moving the pelvis first. See tools/hubo_reach/reach_lib.h, docs/humanoid.md.
 *
 * Usage: hubo_reach [--targets N] [--seed S] [--out DIR] [--robot F] [--body F] [--constraint F]
 *        hubo_reach --singular-targets N --seed S --pile P   (issue 19, see singular_targets below)
 * Writes DIR/reaches.csv (one line per reach) and DIR/summary.json with
 * success_rate and baseline_success_rate (fractions of the N targets reached
 * without singularity) and the other aggregates; prints a one-line summary.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <math.h>

#include "kinematics.h"
#include "reach_lib.h"
#include "scalar_conv.h"
#include "singularity.h"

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

/* The kinematic reach kept every joint but REB 0.3 rad or more inside its limits: the HIL's closed
 * loop (servo lag, FCC/OA against the torso) takes a slightly different joint path, and a first
 * draw without this margin stalled 15 of 100 arm-alone reaches at a wrist limit. */
static bool wrist_clear(const reach_result_t *r)
{
    for (int j = 0; j < 7; j++) {
        if (j != 3 && r->min_margin_rad[j] < 0.3) {
            return false;
        }
    }
    return true;
}

/* splitmix64: the draws of the singular targets (seeded, platform-independent) */
static uint64_t sm_next(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double sm_uniform(uint64_t *x, double lo, double hi)
{
    return lo + (hi - lo) * (double)(sm_next(x) >> 11) * (1.0 / 9007199254740992.0);
}

/* Closest distance of point p (arm base frame) to the torso box of config/robots/hubo_arm_collision.ini
 * [shape7] (centre (0, 0.242, -0.206), half sizes (0.125, 0.15, 0.225) m): the points' 0.10 m room below.
 * The links' clearance is the collision model's own, by libccd (reach_self_distance). */
static double torso_distance(vec3_t p)
{
    const double c[3] = {0, 0.242, -0.206}, h[3] = {0.125, 0.15, 0.225};
    double d2 = 0;
    for (int i = 0; i < 3; i++) {
        double x = fabs(r_to_double(p.x[i]) - c[i]) - h[i];
        d2 += x > 0 ? x * x : 0;
    }
    return sqrt(d2);
}

/* What the HIL run of the targets does differently from reach_setup_init's defaults (the scenario's
 * files, passed by tools/hil_experiment.py): the pre-check reaches as the run will. */
typedef struct {
    double clearance_m;        /* every link at least this far from the torso, all along (m): FCC/OA's margin + band */
    double approach_speed_m_s; /* the second line's tool speed ([reach] approach_speed_m_s) */
    double velocity_frac;      /* the path scaling's joint-velocity fraction (limits.velocity_frac) */
} run_like_t;

/*
 * The singularity version of the debris experiment (issue 19): targets the arm alone CAN reach from
 * the nominal pelvis, but whose reach ends near the inescapable stretch singularity. Each is drawn
 * in joint space: q uniform within the limits (0.1 rad inside), the wrist joints within ±0.5 rad
 * (the approach axis roughly along the forearm; RWP in [0.35, 0.8] rad, on the ready pose's side of
 * the escapable wrist singularity at RWP = 0: a first draw across it ended reaches in tracking faults) and REB (q4) 0.04-0.075 rad inside its -11.59 deg
 * stretch limit (beyond the controller's 0.02 rad position margin); its tool pose at the nominal
 * pelvis is the target. Kept when, checked here before any run:
 *   - the upper-arm measure at q is under sing_upper_frac·ε (the reach ends near an inescapable
 *     singularity) and the wrist lies beyond the constraint shell's r_max (pelvis_opt has work);
 *   - the tool point is in front of the robot over the pile's region (x >= 0.35 m, y in
 *     [-0.65, 0.05] m, world), it, the wrist and the approach point (0.10 m back along the tool z)
 *     at least 0.80 m above the ground (clear over the pile, whose boxes end under 0.65 m) and 0.10 m
 *     from the torso; the approach axis points away from the shoulder (cos >= 0.5);
 *   - the kinematic arm-alone reach (reach_run, pelvis fixed), as the HIL runs it: from the HIL
 *     scenario's ready pose to the approach point (not failed), then on from there to the target at
 *     the run's approach speed and joint-velocity fraction, which it reaches through the singularity
 *     (outcome singular: reached, not failed), every joint but REB 0.3 rad or more inside its limits
 *     on the way;
 *   - the arm clear of its own torso, by the controller's own computation (the collision model
 *     config/robots/hubo_arm_collision.ini, prox_compute with libccd, as app_body feeds FCC/OA): at
 *     the drawn configuration and at every cycle of both lines, every link at least clearance_m
 *     (FCC/OA's proximity margin + band of the scenario) from it, so the run's proximity rule never
 *     has to act and the simulator's torso never stops the arm. (Without this check a draw whose
 *     upper arm lay 27 mm inside the torso passed: its tool, wrist and approach point were clear.)
 * Prints [reachN] sections (box = -1) with the joint draw, r and the measure as comments.
 */
static int singular_targets(reach_setup_t *s, int n, unsigned long long seed, int pile, const run_like_t *rl)
{
    /* the HIL scenario's ready pose (config/scenarios/hubo_debris_singular.ini [start]) */
    const double ready[7] = {0.6, -0.25, 0, -2.0, 0, 0.9, 0};
    memcpy(s->q_ready, ready, sizeof ready);
    s->red.limit_velocity_frac = r_from_double(rl->velocity_frac);
    const double line_speed = s->line_speed_m_s;
    uint64_t rng = seed * 1000003ull + (uint64_t)pile * 7919ull + 19;
    wb_pelvis_t u0 = {{R_ZERO, R_ZERO, R_ZERO, R_ZERO}};
    frame_t base = whole_body_arm_base(&s->body, &u0);
    const chain_model_t *m = &s->arm;
    double thr = s->sing_upper_frac * s->epsilon_m3;
    int found = 0, tries = 0;
    while (found < n) {
        if (++tries > 200000) {
            fprintf(stderr, "hubo_reach: only %d singular targets in %d draws\n", found, tries - 1);
            return 1;
        }
        real_t q[7];
        for (int i = 0; i < 7; i++) {
            double lo = r_to_double(m->joint[i].q_min_rad) + 0.1, hi = r_to_double(m->joint[i].q_max_rad) - 0.1;
            if (i >= 4) {
                lo = fmax(lo, -0.5);
                hi = fmin(hi, 0.5);
            }
            if (i == 5) {
                lo = 0.35; /* RWP on the ready pose's side of its wrist singularity at 0 (ready: 0.9) */
                hi = 0.8;
            }
            if (i == 3) {
                hi = r_to_double(m->joint[3].q_max_rad) - 0.04;
                lo = hi - 0.035;
            }
            q[i] = r_from_double(sm_uniform(&rng, lo, hi));
        }
        kin_state_t ks;
        sing_measures_t ms;
        if (kinematics_compute(m, q, KIN_REF_TOOL, &ks) != KIN_OK || singularity_measure(m, &ks, 0, &ms) != SING_OK ||
            !ms.has_upper || !(r_to_double(ms.upper_arm) < thr)) {
            continue;
        }
        frame_t tw = frame_compose(&base, &ks.tool);
        vec3_t ww = frame_apply(&base, ks.wrist_center);
        double r = r_to_double(pelvis_opt_distance(&s->body, &u0, ww));
        if (!(r > r_to_double(s->constraint.r_max_m))) {
            continue;
        }
        vec3_t sh = whole_body_shoulder_world(&s->body, &u0);
        vec3_t a = {{tw.R.m[0][2], tw.R.m[1][2], tw.R.m[2][2]}};
        vec3_t via = vec3_sub(tw.p, vec3_scale(a, R(0.10)));
        vec3_t wdir = vec3_normalize(vec3_sub(ww, sh));
        vec3_t via_arm = vec3_sub(ks.tool.p, vec3_scale(vec3_make(ks.tool.R.m[0][2], ks.tool.R.m[1][2],
                                                                  ks.tool.R.m[2][2]), R(0.10)));
        if (r_to_double(tw.p.x[0]) < 0.35 || r_to_double(tw.p.x[1]) < -0.65 || r_to_double(tw.p.x[1]) > 0.05 ||
            r_to_double(tw.p.x[2]) < 0.80 || r_to_double(ww.x[2]) < 0.80 || r_to_double(via.x[2]) < 0.80 ||
            r_to_double(vec3_dot(a, wdir)) < 0.5 || torso_distance(ks.tool.p) < 0.10 ||
            torso_distance(ks.wrist_center) < 0.10 || torso_distance(via_arm) < 0.10 ||
            reach_self_distance(s, q) < rl->clearance_m) {
            continue;
        }
        reach_target_t t;
        memset(&t, 0, sizeof t);
        t.trial = found;
        t.seed = seed;
        t.box = -1;
        t.pose = tw;
        t.wrist = ww;
        reach_result_t res;
        reach_target_t tv = t;
        tv.pose.p = via;
        memcpy(s->q_ready, ready, sizeof ready);
        reach_run(s, &tv, false, &res); /* the approach point, on the way */
        if (res.outcome == REACH_FAILED || !wrist_clear(&res) || res.min_self_distance_m < rl->clearance_m) {
            continue;
        }
        double clear1 = res.min_self_distance_m;
        memcpy(s->q_ready, res.final_q, sizeof res.final_q); /* then on from there, as the HIL's two lines */
        s->line_speed_m_s = rl->approach_speed_m_s;
        reach_run(s, &t, false, &res);
        s->line_speed_m_s = line_speed;
        memcpy(s->q_ready, ready, sizeof ready);
        if (res.outcome != REACH_SINGULAR || !wrist_clear(&res) || res.min_self_distance_m < rl->clearance_m) {
            continue;
        }
        double clear = fmin(clear1, res.min_self_distance_m);
        found++;
        double qw[4], tr = r_to_double(tw.R.m[0][0]) + r_to_double(tw.R.m[1][1]) + r_to_double(tw.R.m[2][2]);
        double M[3][3];
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++) {
                M[i][j] = r_to_double(tw.R.m[i][j]);
            }
        }
        if (tr > M[0][0] && tr > M[1][1] && tr > M[2][2]) {
            double k = 2 * sqrt(1 + tr);
            qw[0] = 0.25 * k, qw[1] = (M[2][1] - M[1][2]) / k, qw[2] = (M[0][2] - M[2][0]) / k, qw[3] = (M[1][0] - M[0][1]) / k;
        } else if (M[0][0] > M[1][1] && M[0][0] > M[2][2]) {
            double k = 2 * sqrt(1 + M[0][0] - M[1][1] - M[2][2]);
            qw[0] = (M[2][1] - M[1][2]) / k, qw[1] = 0.25 * k, qw[2] = (M[0][1] + M[1][0]) / k, qw[3] = (M[0][2] + M[2][0]) / k;
        } else if (M[1][1] > M[2][2]) {
            double k = 2 * sqrt(1 + M[1][1] - M[0][0] - M[2][2]);
            qw[0] = (M[0][2] - M[2][0]) / k, qw[1] = (M[0][1] + M[1][0]) / k, qw[2] = 0.25 * k, qw[3] = (M[1][2] + M[2][1]) / k;
        } else {
            double k = 2 * sqrt(1 + M[2][2] - M[0][0] - M[1][1]);
            qw[0] = (M[1][0] - M[0][1]) / k, qw[1] = (M[0][2] + M[2][0]) / k, qw[2] = (M[1][2] + M[2][1]) / k, qw[3] = 0.25 * k;
        }
        double qn = sqrt(qw[0] * qw[0] + qw[1] * qw[1] + qw[2] * qw[2] + qw[3] * qw[3]);
        if (qw[0] < 0) {
            qn = -qn;
        }
        printf("[reach%d]\n# q_draw_rad = %.5f, %.5f, %.5f, %.5f, %.5f, %.5f, %.5f\n", found, r_to_double(q[0]),
               r_to_double(q[1]), r_to_double(q[2]), r_to_double(q[3]), r_to_double(q[4]), r_to_double(q[5]),
               r_to_double(q[6]));
        printf("# r_nominal_m = %.5f, upper_arm_m3 = %.5f (threshold %.5f), kinematic arm alone: %s, min upper %.5f\n",
               r, r_to_double(ms.upper_arm), thr, reach_outcome_name(res.outcome), res.min_upper_arm_m3);
        if (clear < 1e8) {
            printf("# torso clearance along the kinematic reach %.4f m (>= %.4f)\n", clear, rl->clearance_m);
        } else {
            printf("# torso clearance along the kinematic reach beyond the collision model's influence radius\n");
        }
        printf("target_m = %.6f, %.6f, %.6f\ntarget_quat_wxyz = %.9f, %.9f, %.9f, %.9f\nbox = -1\n\n",
               r_to_double(tw.p.x[0]), r_to_double(tw.p.x[1]), r_to_double(tw.p.x[2]), qw[0] / qn, qw[1] / qn,
               qw[2] / qn, qw[3] / qn);
    }
    return 0;
}

static void usage(void)
{
    fprintf(stderr, "usage: hubo_reach [--targets N] [--seed S] [--out DIR] [--base-z M] [--boxes N] [--robot F] [--body F] [--constraint F]\n"
                    "       hubo_reach --singular-targets N [--seed S] [--pile P] --clearance M --approach-speed V\n"
                    "                  --velocity-frac F [--collision F]\n");
}

int main(int argc, char **argv)
{
    int n = 100;
    unsigned long long seed = 1;
    const char *out = ".", *robot = NULL, *body = NULL, *cons = NULL;
    double base_z = -1, boxes = -1;
    int singular_n = 0, pile = 0;
    run_like_t rl = {-1, -1, -1};
    const char *collision = "config/robots/hubo_arm_collision.ini";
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
        } else if (strcmp(argv[i], "--singular-targets") == 0) {
            singular_n = (int)strtol(v, &end, 10);
        } else if (strcmp(argv[i], "--clearance") == 0) {
            rl.clearance_m = strtod(v, &end);
        } else if (strcmp(argv[i], "--approach-speed") == 0) {
            rl.approach_speed_m_s = strtod(v, &end);
        } else if (strcmp(argv[i], "--velocity-frac") == 0) {
            rl.velocity_frac = strtod(v, &end);
        } else if (strcmp(argv[i], "--collision") == 0) {
            collision = v;
        } else if (strcmp(argv[i], "--pile") == 0) {
            pile = (int)strtol(v, &end, 10);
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
    if (singular_n != 0) {
        if (singular_n < 1 || singular_n > 32 || pile < 0) {
            fprintf(stderr, "hubo_reach: --singular-targets must be 1..32 and --pile >= 0\n");
            return 2;
        }
        if (!(rl.clearance_m >= 0 && rl.clearance_m < 0.15) || !(rl.approach_speed_m_s > 0) ||
            !(rl.velocity_frac > 0 && rl.velocity_frac <= 1)) {
            fprintf(stderr, "hubo_reach: --singular-targets needs --clearance in [0, 0.15) m, --approach-speed > 0 "
                            "and --velocity-frac in (0, 1] (the HIL scenario's)\n");
            return 2;
        }
        if (reach_setup_self_check(&s, collision, err, sizeof err) != 0) {
            fprintf(stderr, "hubo_reach: %s\n", err);
            return 1;
        }
        return singular_targets(&s, singular_n, seed, pile, &rl);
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
