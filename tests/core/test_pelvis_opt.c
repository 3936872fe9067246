/* The humanoid body model (whole_body.c), its loader (body_config.c) and the pelvis
 * optimisation (pelvis_opt.c): geometry against hand computations, the optimum against a
 * brute-force grid, and an inescapable target made reachable without singularity. */
#include "test_support.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "body_config.h"
#include "kinematics.h"
#include "pelvis_opt.h"
#include "redundancy.h"
#include "singularity.h"
#include "whole_body.h"

#define BODY_INI "config/robots/hubo_body.ini"
#define CONSTRAINT_INI "config/robots/hubo_constraint.ini"

static void load_body(wb_body_t *b, pelvis_constraint_t *c)
{
    char err[512];
    if (body_config_load(BODY_INI, b, err, sizeof err) != 0) {
        print_error("%s\n", err);
        fail();
    }
    if (c != NULL && body_constraint_load(CONSTRAINT_INI, c, NULL, err, sizeof err) != 0) {
        print_error("%s\n", err);
        fail();
    }
}

static wb_pelvis_t pelvis_d(double x, double y, double z, double yaw)
{
    wb_pelvis_t u;
    u.u[WB_X] = r_from_double(x);
    u.u[WB_Y] = r_from_double(y);
    u.u[WB_Z] = r_from_double(z);
    u.u[WB_YAW] = r_from_double(yaw);
    return u;
}

/* ---- the model, in double, written independently of whole_body.c ---- */
static double h0_of(const wb_body_t *b)
{
    double l1 = r_to_double(b->upper_leg_m), l2 = r_to_double(b->lower_leg_m);
    return r_to_double(b->ankle_height_m) + sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * cos(r_to_double(b->knee_nominal_rad)));
}

static void shoulder_d(const wb_body_t *b, const double u[4], double s[3])
{
    double sx = r_to_double(b->waist_to_shoulder_m.x[0]), sy = r_to_double(b->waist_to_shoulder_m.x[1]);
    double c = cos(u[3]), sn = sin(u[3]);
    s[0] = u[0] + c * sx - sn * sy;
    s[1] = u[1] + sn * sx + c * sy;
    s[2] = h0_of(b) + u[2] + r_to_double(b->waist_to_shoulder_m.x[2]);
}

static double dist_d(const wb_body_t *b, const double u[4], const double w[3])
{
    double s[3];
    shoulder_d(b, u, s);
    return sqrt((s[0] - w[0]) * (s[0] - w[0]) + (s[1] - w[1]) * (s[1] - w[1]) + (s[2] - w[2]) * (s[2] - w[2]));
}

static void test_nominal_geometry(void **state)
{
    (void)state;
    wb_body_t b;
    load_body(&b, NULL);
    double h0 = 0.10 + sqrt(0.16 + 0.1444 + 2 * 0.40 * 0.38 * cos(50.0 * M_PI / 180.0));
    assert_near(r_to_double(whole_body_nominal_height(&b)), h0, TOL(1e-9, 1e-5, 1e-4));
    wb_pelvis_t u0 = pelvis_d(0, 0, 0, 0);
    vec3_t s = whole_body_shoulder_world(&b, &u0);
    assert_near(r_to_double(s.x[0]), 0.0, TOL(1e-12, 1e-6, 1e-5));
    assert_near(r_to_double(s.x[1]), -0.242, TOL(1e-12, 1e-6, 1e-5));
    assert_near(r_to_double(s.x[2]), h0 + 0.456, TOL(1e-9, 1e-5, 1e-4));
    /* a waist yaw of +90° turns the right shoulder to the front: (0.242, 0, .) about the waist */
    wb_pelvis_t u1 = pelvis_d(0.05, -0.02, -0.1, M_PI / 2);
    s = whole_body_shoulder_world(&b, &u1);
    assert_near(r_to_double(s.x[0]), 0.05 + 0.242, TOL(1e-9, 1e-5, 1e-4));
    assert_near(r_to_double(s.x[1]), -0.02, TOL(1e-9, 1e-5, 1e-4));
    assert_near(r_to_double(s.x[2]), h0 + 0.456 - 0.1, TOL(1e-9, 1e-5, 1e-4));
    /* turned by +90°, the torso's x axis points along world +y: a point 0.5 m along it from the shoulder */
    vec3_t p = whole_body_point_to_arm(&b, &u1, vec3_make(r_from_double(0.05 + 0.242), R(0.48), s.x[2]));
    assert_near(r_to_double(p.x[0]), 0.5, TOL(1e-9, 1e-5, 1e-4));
    assert_near(r_to_double(p.x[1]), 0.0, TOL(1e-9, 1e-5, 1e-4));
    assert_near(r_to_double(p.x[2]), 0.0, TOL(1e-9, 1e-5, 1e-4));
    /* world_to_arm ∘ arm_base = identity */
    frame_t base = whole_body_arm_base(&b, &u1);
    frame_t back = whole_body_world_to_arm(&b, &u1, &base);
    for (int i = 0; i < 3; i++) {
        assert_near(r_to_double(back.p.x[i]), 0.0, TOL(1e-12, 1e-5, 1e-4));
        assert_near(r_to_double(back.R.m[i][i]), 1.0, TOL(1e-12, 1e-5, 1e-4));
    }
}

static void test_leg_ik(void **state)
{
    (void)state;
    wb_body_t b;
    load_body(&b, NULL);
    wb_leg_t leg;
    wb_pelvis_t u0 = pelvis_d(0, 0, 0, 0);
    assert_int_equal(whole_body_leg_ik(&b, &u0, &leg), WB_OK);
    assert_near(r_to_double(leg.knee_rad), 50.0 * M_PI / 180.0, TOL(1e-9, 1e-4, 2e-3));
    ts_rng_t rng;
    ts_rng_seed(&rng, 7);
    for (int k = 0; k < 50; k++) {
        double x = ts_rng_uniform(&rng, -0.05, 0.12), z = ts_rng_uniform(&rng, -0.25, 0.03);
        wb_pelvis_t u = pelvis_d(x, 0, z, 0);
        assert_int_equal(whole_body_leg_ik(&b, &u, &leg), WB_OK);
        double hp = r_to_double(leg.hip_pitch_rad), kn = r_to_double(leg.knee_rad), ap = r_to_double(leg.ankle_pitch_rad);
        assert_near(hp + kn + ap, 0.0, TOL(1e-12, 1e-5, 1e-4)); /* sole flat */
        /* hip -> ankle through the thigh (pitch hp) and the shin (pitch hp + kn), rotation about +y:
         * the down vector (0, 0, -L) becomes (-L·sin θ, 0, -L·cos θ) */
        double ax = -0.40 * sin(hp) - 0.38 * sin(hp + kn);
        double az = -0.40 * cos(hp) - 0.38 * cos(hp + kn);
        double H = h0_of(&b) - 0.10 + z;
        assert_near(ax, -x, TOL(1e-9, 1e-4, 1e-3));
        assert_near(az, -H, TOL(1e-9, 1e-4, 1e-3));
        assert_true(kn > 20.0 * M_PI / 180.0 - 1e-3 && kn < 120.0 * M_PI / 180.0 + 1e-3);
    }
    /* beyond the knee range: out of limits */
    b.lo.u[WB_Z] = R(-0.5);
    wb_pelvis_t deep = pelvis_d(0, 0, -0.45, 0);
    assert_int_equal(whole_body_leg_ik(&b, &deep, &leg), WB_ERR_OUT_OF_LIMITS);
}

static void test_validate_rejects(void **state)
{
    (void)state;
    wb_body_t b0, b;
    load_body(&b0, NULL);
    assert_int_equal(whole_body_validate(&b0), WB_OK);
    b = b0;
    b.hi.u[WB_Z] = R(0.2); /* hip-ankle 0.907 m > 0.78 m of stretched legs */
    assert_int_equal(whole_body_validate(&b), WB_ERR_LEG_REACH);
    b = b0;
    b.lo.u[WB_Z] = R(-0.5); /* knee beyond 120° */
    assert_int_equal(whole_body_validate(&b), WB_ERR_LEG_REACH);
    b = b0;
    b.lo.u[WB_X] = R(0.01);
    assert_int_equal(whole_body_validate(&b), WB_ERR_LIMIT_ORDER);
    b = b0;
    b.weight.u[WB_YAW] = R(0.0);
    assert_int_equal(whole_body_validate(&b), WB_ERR_WEIGHT);
    b = b0;
    b.knee_nominal_rad = R(2.5);
    assert_int_equal(whole_body_validate(&b), WB_ERR_KNEE_RANGE);
    b = b0;
    b.upper_leg_m = R(0.0);
    assert_int_equal(whole_body_validate(&b), WB_ERR_LEG_LENGTHS);
    assert_int_equal(whole_body_validate(NULL), WB_ERR_BAD_INPUT);
}

/* Writes the body file with one line replaced (or one appended when from is NULL). */
static void write_variant(const char *path, const char *from, const char *to)
{
    FILE *in = fopen(BODY_INI, "r");
    FILE *out = fopen(path, "w");
    assert_non_null(in);
    assert_non_null(out);
    char line[512];
    while (fgets(line, sizeof line, in)) {
        if (from != NULL && strncmp(line, from, strlen(from)) == 0) {
            fprintf(out, "%s\n", to);
        } else {
            fputs(line, out);
        }
    }
    if (from == NULL) {
        fprintf(out, "%s\n", to);
    }
    fclose(in);
    fclose(out);
}

static void test_loader_errors(void **state)
{
    (void)state;
    char path[] = "/tmp/test_pelvis_opt_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    wb_body_t b;
    char err[512];
    write_variant(path, NULL, "bogus_m = 1");
    assert_int_equal(body_config_load(path, &b, err, sizeof err), -1);
    assert_non_null(strstr(err, "bogus_m"));
    assert_non_null(strstr(err, "unknown key"));
    write_variant(path, "upper_leg_m", "upper_leg_m = 0.4 m");
    assert_int_equal(body_config_load(path, &b, err, sizeof err), -1);
    assert_non_null(strstr(err, "[legs] upper_leg_m"));
    write_variant(path, "weight_z", "");
    assert_int_equal(body_config_load(path, &b, err, sizeof err), -1);
    assert_non_null(strstr(err, "weight_z: missing"));
    write_variant(path, "z_max_m", "z_max_m = 0.2");
    assert_int_equal(body_config_load(path, &b, err, sizeof err), -1);
    assert_non_null(strstr(err, "legs' reach"));
    pelvis_constraint_t c;
    assert_int_equal(body_constraint_load(path, &c, NULL, err, sizeof err), -1); /* a body file is no constraint */
    unlink(path);
    body_constraint_info_t info;
    assert_int_equal(body_constraint_load(CONSTRAINT_INI, &c, &info, err, sizeof err), 0);
    assert_true(info.samples >= 1000000);
    /* the shell lies inside the arm's distance range and below the stretch singularity */
    assert_true(r_to_double(c.r_min_m) > info.r_stretch_min_m);
    assert_true(r_to_double(c.r_max_m) < 0.6935 && r_to_double(c.r_max_m) > 0.66);
}

static void test_no_motion_when_satisfied(void **state)
{
    (void)state;
    wb_body_t b;
    pelvis_constraint_t c;
    load_body(&b, &c);
    pelvis_opt_params_t p = pelvis_opt_default_params();
    wb_pelvis_t cur = pelvis_d(0.02, -0.01, -0.05, 0.1), out;
    vec3_t s = whole_body_shoulder_world(&b, &cur);
    vec3_t w = vec3_add(s, vec3_make(R(0.3), R(-0.1), R(-0.4))); /* r = 0.51 m: inside */
    pelvis_opt_result_t res;
    assert_int_equal(pelvis_opt_solve(&b, &c, &p, &cur, w, &out, &res), PELVIS_OPT_OK);
    assert_false(res.moved);
    for (int i = 0; i < WB_N_VARS; i++) {
        assert_true(r_eq(out.u[i], cur.u[i]));
    }
    /* bad input: current pelvis outside its limits, bad params, bad constraint */
    wb_pelvis_t bad = pelvis_d(0.5, 0, 0, 0);
    assert_int_equal(pelvis_opt_solve(&b, &c, &p, &bad, w, &out, &res), PELVIS_OPT_BAD_INPUT);
    pelvis_opt_params_t bp = p;
    bp.max_iter = 0;
    assert_int_equal(pelvis_opt_solve(&b, &c, &bp, &cur, w, &out, &res), PELVIS_OPT_BAD_INPUT);
    pelvis_constraint_t bc = {R(0.5), R(0.51)};
    assert_int_equal(pelvis_opt_solve(&b, &bc, &p, &cur, w, &out, &res), PELVIS_OPT_BAD_CONSTRAINT);
    assert_int_equal(pelvis_opt_solve(&b, &c, &p, &cur, w, NULL, &res), PELVIS_OPT_BAD_INPUT);
}

/* "No point does better" (docs/humanoid.md): the 9^4 grid may not find a smaller violation than an
 * INFEASIBLE verdict reports. No slack: measured, the optimiser beats the grid by >= 1.2e-4 m in
 * double, float and fixed alike. */
#define GRID_SLACK_M 0.0

/* A random wrist point violating the shell at pelvis cur: in front of the robot, beyond r_max
 * (most) or inside r_min (every fifth). */
static void random_violating_target(ts_rng_t *rng, const wb_body_t *b, const pelvis_constraint_t *c,
                                    const wb_pelvis_t *cur, int k, double w[3])
{
    double u[4];
    for (int i = 0; i < 4; i++) {
        u[i] = r_to_double(cur->u[i]);
    }
    double s[3];
    shoulder_d(b, u, s);
    double az = ts_rng_uniform(rng, -1.0, 0.6), el = ts_rng_uniform(rng, -1.3, 0.2);
    double r = (k % 5 == 4) ? ts_rng_uniform(rng, 0.10, r_to_double(c->r_min_m) - 0.005)
                            : ts_rng_uniform(rng, r_to_double(c->r_max_m) + 0.005, r_to_double(c->r_max_m) + 0.2);
    w[0] = s[0] + r * cos(el) * cos(az);
    w[1] = s[1] + r * cos(el) * sin(az);
    w[2] = s[2] + r * sin(el);
}

static void test_random_targets_satisfy_constraint(void **state)
{
    (void)state;
    wb_body_t b;
    pelvis_constraint_t c;
    load_body(&b, &c);
    pelvis_opt_params_t p = pelvis_opt_default_params();
    ts_rng_t rng;
    ts_rng_seed(&rng, 42);
    int ok = 0, infeasible = 0, margin_short = 0, n = 1000;
    double worst_grid_gain = -1e9, min_grid_v = 1e9;
    double goal_tol = TOL(2e-4, 5e-4, 2e-3);
    for (int k = 0; k < n; k++) {
        wb_pelvis_t cur = pelvis_d(ts_rng_uniform(&rng, -0.02, 0.05), ts_rng_uniform(&rng, -0.05, 0.05),
                                   ts_rng_uniform(&rng, -0.1, 0.0), ts_rng_uniform(&rng, -0.3, 0.3));
        double w[3];
        random_violating_target(&rng, &b, &c, &cur, k, w);
        vec3_t wv = vec3_make(r_from_double(w[0]), r_from_double(w[1]), r_from_double(w[2]));
        wb_pelvis_t out;
        pelvis_opt_result_t res;
        pelvis_opt_status_t st = pelvis_opt_solve(&b, &c, &p, &cur, wv, &out, &res);
        assert_true(whole_body_within_limits(&b, &out)); /* always, whatever the status */
        assert_true(res.iterations <= p.max_iter);
        double uo[4];
        for (int i = 0; i < 4; i++) {
            uo[i] = r_to_double(out.u[i]);
        }
        double r = dist_d(&b, uo, w);
        if (st == PELVIS_OPT_OK) {
            ok++;
            assert_true(res.moved);
            assert_true(r >= r_to_double(c.r_min_m) && r <= r_to_double(c.r_max_m));
            /* on the margin-shrunk boundary (no more motion than needed), or, when the box does not
             * allow the margin, between the goal and the shell's edge */
            double goal = r_to_double(res.r_goal_m);
            bool far = r_to_double(res.r_before_m) > r_to_double(c.r_max_m);
            if (fabs(r - goal) > goal_tol) {
                assert_true(far ? r > goal : r < goal);
                margin_short++;
            }
        } else {
            assert_int_equal(st, PELVIS_OPT_INFEASIBLE_LIMITS);
            infeasible++;
            assert_true(r_to_double(res.violation_m) > 0);
            /* honest: no point of a 9^4 grid over the box satisfies the shell either (or only
             * barely: within what the grid can resolve of the optimiser's best point) */
            double lo[4], hi[4], g[4], best_v = 1e9;
            for (int i = 0; i < 4; i++) {
                lo[i] = r_to_double(b.lo.u[i]);
                hi[i] = r_to_double(b.hi.u[i]);
            }
            for (int i0 = 0; i0 < 9; i0++) {
                for (int i1 = 0; i1 < 9; i1++) {
                    for (int i2 = 0; i2 < 9; i2++) {
                        for (int i3 = 0; i3 < 9; i3++) {
                            const int id[4] = {i0, i1, i2, i3};
                            for (int i = 0; i < 4; i++) {
                                g[i] = lo[i] + (hi[i] - lo[i]) * id[i] / 8.0;
                            }
                            double rg = dist_d(&b, g, w);
                            double v = rg > r_to_double(c.r_max_m) ? rg - r_to_double(c.r_max_m)
                                                                    : fmax(0.0, r_to_double(c.r_min_m) - rg);
                            best_v = fmin(best_v, v);
                        }
                    }
                }
            }
            worst_grid_gain = fmax(worst_grid_gain, r_to_double(res.violation_m) - best_v);
            min_grid_v = fmin(min_grid_v, best_v);
            assert_true(best_v > 0); /* no grid point satisfies the shell */
            assert_true(best_v >= r_to_double(res.violation_m) - GRID_SLACK_M);
        }
    }
    print_message("pelvis_opt: %d ok (%d of them short of the margin at the box), %d infeasible of %d random "
                  "violating targets\n",
                  ok, margin_short, infeasible, n);
    print_message("pelvis_opt: infeasible verdicts: the 9^4 grid's least violation is at least %.3e m, and "
                  "beats the optimiser's by at most %.3e m (allowed %.1e)\n",
                  min_grid_v, worst_grid_gain, GRID_SLACK_M);
    /* docs/humanoid.md: 995 OK, 5 infeasible on x86-64 (the float and fixed builds: the same); 994 / 6
     * on aarch64, whose fused multiply-adds move one borderline target to infeasible (a verdict the
     * grid check above confirms): the count's bound is 990, every verdict is checked exactly */
    assert_true(ok >= 990);
    assert_true(margin_short <= n / 20);
}

/* Brute force: the least cost over a grid of the box among points with r on the goal's side. */
static double grid_search(const wb_body_t *b, const double cur[4], const double w[3], double goal, bool too_far,
                          const double lo[4], const double hi[4], const int n[4], double best_u[4])
{
    double wt[4];
    for (int i = 0; i < 4; i++) {
        wt[i] = r_to_double(b->weight.u[i]);
    }
    double best = 1e9;
    double u[4];
    for (int i0 = 0; i0 < n[0]; i0++) {
        u[0] = lo[0] + (hi[0] - lo[0]) * i0 / (n[0] - 1);
        for (int i1 = 0; i1 < n[1]; i1++) {
            u[1] = lo[1] + (hi[1] - lo[1]) * i1 / (n[1] - 1);
            for (int i2 = 0; i2 < n[2]; i2++) {
                u[2] = lo[2] + (hi[2] - lo[2]) * i2 / (n[2] - 1);
                for (int i3 = 0; i3 < n[3]; i3++) {
                    u[3] = lo[3] + (hi[3] - lo[3]) * i3 / (n[3] - 1);
                    double cost = 0;
                    for (int i = 0; i < 4; i++) {
                        cost += wt[i] * (u[i] - cur[i]) * (u[i] - cur[i]);
                    }
                    if (cost >= best) {
                        continue;
                    }
                    double r = dist_d(b, u, w);
                    if (too_far ? r <= goal : r >= goal) {
                        best = cost;
                        memcpy(best_u, u, sizeof u);
                    }
                }
            }
        }
    }
    return best;
}

/* A coarse grid over the whole box, then a 5x finer one around its best point. */
static double grid_best(const wb_body_t *b, const double cur[4], const double w[3], double goal, bool too_far,
                        double best_u[4], double *coarse)
{
    double lo[4], hi[4], flo[4], fhi[4], step[4];
    const int n[4] = {18, 21, 29, 49}, nf[4] = {11, 11, 11, 11};
    for (int i = 0; i < 4; i++) {
        lo[i] = r_to_double(b->lo.u[i]);
        hi[i] = r_to_double(b->hi.u[i]);
        step[i] = (hi[i] - lo[i]) / (n[i] - 1);
    }
    *coarse = grid_search(b, cur, w, goal, too_far, lo, hi, n, best_u);
    for (int i = 0; i < 4; i++) {
        flo[i] = fmax(lo[i], best_u[i] - step[i]);
        fhi[i] = fmin(hi[i], best_u[i] + step[i]);
    }
    double fine_u[4];
    double fine = grid_search(b, cur, w, goal, too_far, flo, fhi, nf, fine_u);
    if (fine < *coarse) {
        memcpy(best_u, fine_u, sizeof fine_u);
        return fine;
    }
    return *coarse;
}

static void test_not_larger_than_grid(void **state)
{
    (void)state;
    wb_body_t b;
    pelvis_constraint_t c;
    load_body(&b, &c);
    pelvis_opt_params_t p = pelvis_opt_default_params();
    ts_rng_t rng;
    ts_rng_seed(&rng, 5);
    int checked = 0;
    for (int k = 0; k < 12 && checked < 6; k++) {
        wb_pelvis_t cur = pelvis_d(0, 0, 0, 0);
        double w[3];
        random_violating_target(&rng, &b, &c, &cur, k == 3 ? 4 : k, w);
        vec3_t wv = vec3_make(r_from_double(w[0]), r_from_double(w[1]), r_from_double(w[2]));
        wb_pelvis_t out;
        pelvis_opt_result_t res;
        if (pelvis_opt_solve(&b, &c, &p, &cur, wv, &out, &res) != PELVIS_OPT_OK) {
            continue;
        }
        double cu[4] = {0, 0, 0, 0}, bu[4] = {0, 0, 0, 0};
        double goal = r_to_double(res.r_goal_m);
        bool far = r_to_double(res.r_before_m) > r_to_double(c.r_max_m);
        double coarse;
        double g = grid_best(&b, cu, w, goal, far, bu, &coarse);
        double cost = r_to_double(res.cost);
        print_message("case %d (%s): optimiser cost %.6f m^2, grid best %.6f (coarse %.6f) m^2 at (%.3f %.3f %.3f "
                      "%.3f)\n",
                      k, far ? "far" : "near", cost, g, coarse, bu[0], bu[1], bu[2], bu[3]);
        assert_true(g < 1e8); /* the grid found a feasible point */
        /* no grid point satisfying the same constraint is cheaper than the optimiser's answer ... */
        assert_true(cost <= g * (1 + TOL(1e-6, 1e-3, 5e-3)) + TOL(1e-9, 1e-6, 2e-5));
        /* ... and the grid closes in on it as it gets finer (the answer is the optimum, not a
         * lucky infeasible point: feasibility is asserted in the random-target test) */
        assert_true(g - cost <= 0.5 * (coarse - cost) + 2e-5);
        checked++;
    }
    assert_true(checked >= 4);
}

static void test_inescapable_target_reached_after_opt(void **state)
{
    (void)state;
    wb_body_t b;
    pelvis_constraint_t c;
    load_body(&b, &c);
    chain_model_t arm;
    ts_load_robot("hubo_arm", &arm);
    /* the arm stretched (REB at its -11.59° limit) reaching forward and down: the target pose */
    double qd[7] = {-0.9, -0.15, 0.2, -0.202249, 0.3, -0.6, 0.1};
    real_t q[7];
    for (int i = 0; i < 7; i++) {
        q[i] = r_from_double(qd[i]);
    }
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&arm, q, KIN_REF_TOOL, &ks), KIN_OK);
    sing_measures_t ms;
    assert_int_equal(singularity_measure(&arm, &ks, 0, &ms), SING_OK);
    sing_thresholds_t th = singularity_default_thresholds();
    assert_int_equal(singularity_classify(&ms, &th), SING_INESCAPABLE);
    wb_pelvis_t cur = pelvis_d(0, 0, 0, 0);
    frame_t base = whole_body_arm_base(&b, &cur);
    frame_t target_world = frame_compose(&base, &ks.tool);
    vec3_t wrist_world = frame_apply(&base, ks.wrist_center);
    assert_true(r_to_double(pelvis_opt_distance(&b, &cur, wrist_world)) > r_to_double(c.r_max_m));

    wb_pelvis_t out;
    pelvis_opt_result_t res;
    assert_int_equal(pelvis_opt_solve(&b, &c, &(pelvis_opt_params_t){R(0.02), R(1e-4), 20}, &cur, wrist_world, &out,
                                      &res),
                     PELVIS_OPT_OK);
    /* the same world target in the moved arm frame, solved from the elbow bent back a little */
    frame_t target_arm = whole_body_world_to_arm(&b, &out, &target_world);
    real_t qs[7];
    memcpy(qs, q, sizeof qs);
    qs[3] = R(-0.7);
    real_t qsol[7];
    redundancy_error_t re = redundancy_solve_pose(&arm, 6, 3, &target_arm, qs, 100, R(1e-4), R(1e-3), qsol);
    assert_int_equal(re, RED_OK);
    assert_true(kinematics_within_limits(&arm, qsol));
    assert_int_equal(kinematics_compute(&arm, qsol, KIN_REF_TOOL, &ks), KIN_OK);
    for (int i = 0; i < 3; i++) {
        assert_near(r_to_double(ks.tool.p.x[i]), r_to_double(target_arm.p.x[i]), TOL(2e-4, 1e-3, 3e-3));
    }
    assert_int_equal(singularity_measure(&arm, &ks, 0, &ms), SING_OK);
    assert_int_equal(singularity_classify(&ms, &th), SING_REGULAR);
    print_message("inescapable target: r %.4f -> %.4f m, upper-arm measure %.4f m^3, dr/dq4 %.4f m/rad\n",
                  r_to_double(res.r_before_m), r_to_double(res.r_after_m), r_to_double(ms.upper_arm),
                  r_to_double(ms.sw_rate_q4));
    assert_true(fabs(r_to_double(ms.sw_rate_q4)) > 10 * r_to_double(th.rate_tol));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_nominal_geometry),
        cmocka_unit_test(test_leg_ik),
        cmocka_unit_test(test_validate_rejects),
        cmocka_unit_test(test_loader_errors),
        cmocka_unit_test(test_no_motion_when_satisfied),
        cmocka_unit_test(test_random_targets_satisfy_constraint),
        cmocka_unit_test(test_not_larger_than_grid),
        cmocka_unit_test(test_inescapable_target_reached_after_opt),
    };
    return cmocka_run_group_tests_name("pelvis_opt_" REAL_NAME, tests, NULL, NULL);
}
