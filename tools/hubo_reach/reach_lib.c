#include "reach_lib.h"

#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "body_config.h"
#include "debris.h"
#include "kinematics.h"
#include "proximity_ccd.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "singularity.h"
#include "trajectory.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* splitmix64 for the per-trial choices (the pile itself comes from sim_debris_generate). */
static uint64_t mix_next(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double mix_uniform(uint64_t *s, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(mix_next(s) >> 11) * (1.0 / 9007199254740992.0));
}

int reach_setup_init(reach_setup_t *s, const char *arm_ini, const char *body_ini, const char *constraint_ini,
                     char *err, size_t errlen)
{
    memset(s, 0, sizeof *s);
    body_constraint_info_t info;
    if (robot_config_load(arm_ini ? arm_ini : "config/robots/hubo_arm.ini", &s->arm, err, errlen) != 0 ||
        body_config_load(body_ini ? body_ini : "config/robots/hubo_body.ini", &s->body, err, errlen) != 0 ||
        body_constraint_load(constraint_ini ? constraint_ini : "config/robots/hubo_constraint.ini", &s->constraint,
                             &info, err, errlen) != 0) {
        return -1;
    }
    s->epsilon_m3 = info.epsilon_m3;
    if (s->arm.n_joints != 7) {
        snprintf(err, errlen, "the reach experiment needs the 7-joint HUBO arm");
        return -1;
    }
    s->opt = pelvis_opt_default_params();
    redundancy_params_default(&s->red);
    s->red.period_s = R(0.005); /* PODO's 200 Hz */
    /* the debris: boxes stacked on a low platform in front of the right arm (docs/humanoid.md) */
    memset(&s->debris, 0, sizeof s->debris);
    s->debris.enabled = 1;
    s->debris.n_boxes = 12;
    s->debris.region_min_m[0] = 0.35;
    s->debris.region_min_m[1] = -0.60;
    s->debris.region_max_m[0] = 0.70;
    s->debris.region_max_m[1] = 0.00;
    s->debris.base_z_m = 0.45;
    s->debris.size_min_m = 0.06;
    s->debris.size_max_m = 0.16;
    s->debris.density_kg_m3 = 400.0;
    s->debris.settle_s = 2.0;
    s->debris.settle_v_max_m_s = 0.005;
    const double ready[7] = {0.2, -0.2, 0.0, -1.2, 0.0, 1.0, 0.0}; /* hand down, wrist pitched 57° off its singularity */
    memcpy(s->q_ready, ready, sizeof ready);
    s->line_speed_m_s = 0.25;
    s->line_accel_m_s2 = 0.5;
    s->line_w_rad_s = 0.8;
    s->line_alpha_rad_s2 = 1.5;
    s->pelvis_move_s = 1.5;
    s->settle_s = 0.5;
    s->sing_upper_frac = 0.25;
    s->tol_pos_m = 0.005;
    s->tol_rot_rad = 0.02;
    s->approach_tilt_min_rad = 0.0 * M_PI / 180.0;
    s->approach_tilt_max_rad = 20.0 * M_PI / 180.0;
    return 0;
}

int reach_setup_self_check(reach_setup_t *s, const char *path, char *err, size_t errlen)
{
    if (collision_config_load(path, &s->self, err, errlen) != 0 ||
        collision_config_check(&s->self, &s->arm, err, errlen) != 0) {
        return -1;
    }
    s->self_check = true;
    return 0;
}

/* The nearest link–torso distance at ks, as app_body hands it to FCC/OA (prox_compute, the model's
 * base-fixed shapes as the obstacles). */
static double self_distance(const reach_setup_t *s, const kin_state_t *ks)
{
    prox_params_t pp;
    prox_params_default(&s->self, &pp);
    proximity_t p[1];
    prox_stats_t st;
    return prox_compute(&s->self, ks, NULL, 0, &pp, p, 1, &st) > 0 ? r_to_double(p[0].distance_m) : 1e9;
}

double reach_self_distance(const reach_setup_t *s, const real_t *q)
{
    kin_state_t ks;
    if (!s->self_check || kinematics_compute(&s->arm, q, KIN_REF_TOOL, &ks) != KIN_OK) {
        return 1e9;
    }
    return self_distance(s, &ks);
}

static vec3_t v3(double x, double y, double z) { return vec3_make(r_from_double(x), r_from_double(y), r_from_double(z)); }

int reach_make_target(const reach_setup_t *s, uint64_t base_seed, int i, reach_target_t *t)
{
    memset(t, 0, sizeof *t);
    sim_debris_params_t d = s->debris;
    d.seed = base_seed + (uint64_t)i;
    sim_object_t box[SIM_MAX_OBJECTS];
    int n = sim_debris_generate(&d, box, SIM_MAX_OBJECTS);
    if (n <= 0) {
        return -1;
    }
    /* boxes with nothing on top: no higher box whose footprint overlaps */
    int free_idx[SIM_MAX_OBJECTS], n_free = 0;
    for (int k = 0; k < n; k++) {
        double top_k = box[k].xyz_m[2] + 0.5 * box[k].size_m[2];
        bool covered = false;
        for (int j = 0; j < n && !covered; j++) {
            if (j == k || box[j].xyz_m[2] - 0.5 * box[j].size_m[2] < top_k - 0.01) {
                continue;
            }
            double rk = 0.5 * hypot(box[k].size_m[0], box[k].size_m[1]);
            double rj = 0.5 * hypot(box[j].size_m[0], box[j].size_m[1]);
            covered = hypot(box[j].xyz_m[0] - box[k].xyz_m[0], box[j].xyz_m[1] - box[k].xyz_m[1]) < rk + rj;
        }
        if (!covered) {
            free_idx[n_free++] = k;
        }
    }
    uint64_t rng = base_seed * 1000003ull + (uint64_t)i * 7919ull + 1;
    int k = free_idx[(int)(mix_uniform(&rng, 0, n_free)) % n_free];
    const sim_object_t *b = &box[k];
    double g[3] = {b->xyz_m[0], b->xyz_m[1], b->xyz_m[2] + 0.5 * b->size_m[2]};
    wb_pelvis_t u0 = {{R_ZERO, R_ZERO, R_ZERO, R_ZERO}};
    vec3_t sh = whole_body_shoulder_world(&s->body, &u0);
    double phi = atan2(g[1] - r_to_double(sh.x[1]), g[0] - r_to_double(sh.x[0]));
    double th = mix_uniform(&rng, s->approach_tilt_min_rad, s->approach_tilt_max_rad);
    double a[3] = {sin(th) * cos(phi), sin(th) * sin(phi), -cos(th)};
    /* the hand across the box: tool x along one of the box's four horizontal edge directions, the
     * one needing the least rotation from the ready pose (a parallel grasp works with any of them) */
    frame_t ready_arm;
    real_t q[7];
    for (int j = 0; j < 7; j++) {
        q[j] = r_from_double(s->q_ready[j]);
    }
    (void)kinematics_fk(&s->arm, q, &ready_arm);
    frame_t base0 = whole_body_arm_base(&s->body, &u0);
    frame_t ready_w = frame_compose(&base0, &ready_arm);
    double x[3] = {0, 0, 0}, best = 1e9;
    for (int opt = 0; opt < 4; opt++) {
        double yaw = b->rpy_rad[2] + opt * M_PI / 2;
        double e[3] = {cos(yaw), sin(yaw), 0};
        double ea = e[0] * a[0] + e[1] * a[1];
        double xc[3] = {e[0] - ea * a[0], e[1] - ea * a[1], -ea * a[2]};
        double xn = sqrt(xc[0] * xc[0] + xc[1] * xc[1] + xc[2] * xc[2]);
        double yc[3];
        for (int c = 0; c < 3; c++) {
            xc[c] /= xn;
        }
        yc[0] = a[1] * xc[2] - a[2] * xc[1];
        yc[1] = a[2] * xc[0] - a[0] * xc[2];
        yc[2] = a[0] * xc[1] - a[1] * xc[0];
        /* rotation angle between the ready orientation and this one: trace(R_readyᵀ·R) = 1 + 2 cos θ */
        double tr = 0;
        for (int r = 0; r < 3; r++) {
            tr += r_to_double(ready_w.R.m[r][0]) * xc[r] + r_to_double(ready_w.R.m[r][1]) * yc[r] +
                  r_to_double(ready_w.R.m[r][2]) * a[r];
        }
        double ang = acos(fmax(-1.0, fmin(1.0, 0.5 * (tr - 1.0))));
        if (ang < best) {
            best = ang;
            memcpy(x, xc, sizeof x);
        }
    }
    double y[3] = {a[1] * x[2] - a[2] * x[1], a[2] * x[0] - a[0] * x[2], a[0] * x[1] - a[1] * x[0]};
    t->trial = i;
    t->seed = d.seed;
    t->box = k;
    t->n_boxes = n;
    t->pose = frame_identity();
    for (int r = 0; r < 3; r++) {
        t->pose.R.m[r][0] = r_from_double(x[r]);
        t->pose.R.m[r][1] = r_from_double(y[r]);
        t->pose.R.m[r][2] = r_from_double(a[r]);
    }
    t->pose.p = v3(g[0], g[1], g[2]);
    frame_t tool_inv = frame_inverse(&s->arm.tool);
    frame_t f7 = frame_compose(&t->pose, &tool_inv);
    t->wrist = f7.p;
    return 0;
}

void reach_run(const reach_setup_t *s, const reach_target_t *t, bool use_pelvis, reach_result_t *res)
{
    memset(res, 0, sizeof *res);
    res->pelvis_used = use_pelvis;
    res->opt_status = PELVIS_OPT_OK;
    res->min_manipulability = 1e9;
    res->min_upper_arm_m3 = 1e9;
    res->min_self_distance_m = 1e9;
    wb_pelvis_t u0 = {{R_ZERO, R_ZERO, R_ZERO, R_ZERO}};
    wb_pelvis_t u = u0;
    res->r_target_m = r_to_double(pelvis_opt_distance(&s->body, &u0, t->wrist));
    if (use_pelvis) {
        pelvis_opt_result_t pr;
        /* the solve takes microseconds: the best of 5 batches of 40 (a shared machine preempts) */
        const int reps = 40;
        res->opt_time_us = 1e9;
        for (int batch = 0; batch < 5; batch++) {
            double t0 = now_s();
            for (int k = 0; k < reps; k++) {
                res->opt_status = pelvis_opt_solve(&s->body, &s->constraint, &s->opt, &u0, t->wrist, &u, &pr);
            }
            res->opt_time_us = fmin(res->opt_time_us, (now_s() - t0) / reps * 1e6);
        }
        res->opt_iterations = pr.iterations;
        res->pelvis_cost_m2 = r_to_double(pr.cost);
    }
    res->pelvis = u;
    vec3_t s0 = whole_body_shoulder_world(&s->body, &u0);
    vec3_t s1 = whole_body_shoulder_world(&s->body, &u);
    res->shoulder_shift_m = r_to_double(vec3_norm(vec3_sub(s1, s0)));
    res->r_final_target_m = r_to_double(pelvis_opt_distance(&s->body, &u, t->wrist));

    /* the pelvis moves first (pelvis_move_s) with the arm joints held: the arm rides along, its
     * configuration (and so its singularity class) does not change; then the arm reaches */
    real_t q[7];
    for (int j = 0; j < 7; j++) {
        q[j] = r_from_double(s->q_ready[j]);
    }
    frame_t target_arm = whole_body_world_to_arm(&s->body, &u, &t->pose);
    frame_t start;
    (void)kinematics_fk(&s->arm, q, &start);
    traj_t traj;
    if (traj_line(&traj, &start, &target_arm, r_from_double(s->line_speed_m_s), r_from_double(s->line_accel_m_s2),
                  r_from_double(s->line_w_rad_s), r_from_double(s->line_alpha_rad_s2), false) != TRAJ_OK) {
        res->outcome = REACH_FAILED;
        return;
    }
    double dur = r_to_double(traj_duration(&traj));
    double dt = r_to_double(s->red.period_s);
    int max_cycles = (int)((3.0 * dur + 2.0 + s->settle_s) / dt);
    redundancy_state_t st;
    redundancy_reset(&st, &s->arm, q);
    redundancy_setpoint_t sp;
    memcpy(sp.q, q, sizeof q);
    sing_thresholds_t th = singularity_default_thresholds();
    int settle_cycles = (int)(s->settle_s / dt), after_end = 0;
    res->last_error = RED_OK;
    for (int c = 0; c < max_cycles; c++) {
        real_t qm[7];
        memcpy(qm, sp.q, sizeof qm);
        redundancy_input_t in = {.q_meas = qm};
        redundancy_telemetry_t tm;
        redundancy_error_t e = redundancy_step(&s->arm, &s->red, &traj, &st, &in, &sp, &tm);
        res->cycles = c + 1;
        for (int j = 0; j < 7; j++) {
            double qj = r_to_double(sp.q[j]);
            double mg = fmin(qj - r_to_double(s->arm.joint[j].q_min_rad), r_to_double(s->arm.joint[j].q_max_rad) - qj);
            res->min_margin_rad[j] = c == 0 ? mg : fmin(res->min_margin_rad[j], mg);
        }
        kin_state_t ks;
        sing_measures_t ms;
        if (kinematics_compute(&s->arm, sp.q, KIN_REF_TOOL, &ks) == KIN_OK &&
            singularity_measure(&s->arm, &ks, 0, &ms) == SING_OK) {
            sing_class_t cl = singularity_classify(&ms, &th);
            double upper = r_to_double(ms.upper_arm);
            res->min_manipulability = fmin(res->min_manipulability, r_to_double(ms.manipulability));
            res->min_upper_arm_m3 = fmin(res->min_upper_arm_m3, upper);
            /* the upper-arm block near its stretch/fold rank loss is inescapable whatever w says: the
             * classifier's w_min lets the REB limit margin (0.02 rad short of the stretch) pass */
            bool upper_singular = upper < s->sing_upper_frac * s->epsilon_m3;
            if (cl != SING_REGULAR || upper_singular) {
                res->singular_cycles++;
            }
            if (cl == SING_INESCAPABLE || upper_singular) {
                res->inescapable_cycles++;
            }
            if (s->self_check) {
                res->min_self_distance_m = fmin(res->min_self_distance_m, self_distance(s, &ks));
            }
        }
        if (getenv("HUBO_REACH_DEBUG") && c % 100 == 0) {
            fprintf(stderr, "c %d e %d tau %.3f/%.3f alpha %.3f joint %d reason %d rule %d pe %.4f re %.4f q", c, (int)e,
                    r_to_double(st.path_time_s), dur, r_to_double(tm.path_scale), tm.scale_joint, (int)tm.scale_reason,
                    (int)tm.hier.rule, r_to_double(tm.pos_error_m), r_to_double(tm.rot_error_rad));
            for (int j = 0; j < 7; j++) {
                fprintf(stderr, " %.3f", r_to_double(sp.q[j]));
            }
            fprintf(stderr, "\n");
        }
        if (e != RED_OK) {
            res->last_error = e;
            break; /* safe stop: set-points held */
        }
        if (r_to_double(st.path_time_s) >= dur && ++after_end >= settle_cycles) {
            break;
        }
    }
    res->duration_s = res->cycles * dt;
    frame_t fin;
    (void)kinematics_fk(&s->arm, sp.q, &fin);
    res->pos_err_m = r_to_double(vec3_norm(vec3_sub(fin.p, target_arm.p)));
    vec3_t er = rot_error(&target_arm.R, &fin.R);
    res->rot_err_rad = r_to_double(vec3_norm(er));
    res->final_elbow_rad = r_to_double(sp.q[3]);
    for (int j = 0; j < 7; j++) {
        res->final_q[j] = r_to_double(sp.q[j]);
    }
    res->stalled_at_stretch = r_to_double(s->arm.joint[3].q_max_rad) - res->final_elbow_rad < 0.05;
    bool reached = res->pos_err_m < s->tol_pos_m && res->rot_err_rad < s->tol_rot_rad;
    if (!reached) {
        res->outcome = REACH_FAILED;
    } else {
        res->outcome = res->singular_cycles > 0 ? REACH_SINGULAR : REACH_OK;
    }
}

double reach_epsilon_m3(const reach_setup_t *s) { return s->epsilon_m3; }

const char *reach_outcome_name(reach_outcome_t o)
{
    switch (o) {
    case REACH_OK:
        return "ok";
    case REACH_SINGULAR:
        return "singular";
    case REACH_FAILED:
        return "failed";
    }
    return "?";
}
