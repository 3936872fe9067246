#include "app_body.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "cfg_parse.h"
#include "kinematics.h"
#include "scalar_conv.h"
#include "singularity.h"

/* ---- the controller file ------------------------------------------------------------------------ */

typedef struct {
    const char *section, *key;
    double *dst;
    int n;
    double lo, hi;
} body_key_t;

typedef struct {
    cfg_error_t *err;
    const body_key_t *keys;
    int n_keys;
    unsigned long seen;
} body_loader_t;

static int body_handler(void *user, const char *section, const char *key, const char *value)
{
    body_loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    for (int k = 0; k < L->n_keys; k++) {
        const body_key_t *d = &L->keys[k];
        if (strcmp(section, d->section) != 0 || strcmp(key, d->key) != 0) {
            continue;
        }
        if (L->seen & (1ul << k)) {
            cfg_error(L->err, section, key, "given twice");
            return 0;
        }
        L->seen |= 1ul << k;
        if (cfg_parse_vector(value, d->dst, d->n) != 0) {
            cfg_error(L->err, section, key, "'%s' is not %d number%s", value, d->n, d->n > 1 ? "s" : "");
            return 0;
        }
        for (int i = 0; i < d->n; i++) {
            if (!(d->dst[i] >= d->lo && d->dst[i] <= d->hi)) {
                cfg_error(L->err, section, key, "entry %d (%g) outside [%g, %g]", i + 1, d->dst[i], d->lo, d->hi);
                return 0;
            }
        }
        return 1;
    }
    cfg_error(L->err, section, key, "unknown %s", strcmp(section, "pelvis_servo") == 0 ||
                                                        strcmp(section, "pelvis_motion") == 0 ||
                                                        strcmp(section, "reach") == 0
                                                    ? "key"
                                                    : "section");
    return 0;
}

int app_body_params_load(const char *path, app_body_params_t *p, char *err, size_t errlen)
{
    memset(p, 0, sizeof *p);
    const body_key_t keys[] = {
        {"pelvis_servo", "kp", p->kp, WB_N_VARS, 0, 1e7},
        {"pelvis_servo", "ki", p->ki, WB_N_VARS, 0, 1e7},
        {"pelvis_servo", "kd", p->kd, WB_N_VARS, 0, 1e6},
        {"pelvis_servo", "i_max", p->i_max, WB_N_VARS, 0, 1e4},
        {"pelvis_servo", "feedforward", p->feedforward, WB_N_VARS, -1e4, 1e4},
        {"pelvis_servo", "velocity_filter_omega_rad_s", &p->velocity_filter_omega_rad_s, 1, 1, 1e4},
        {"pelvis_motion", "v_max", p->v_max, WB_N_VARS, 1e-4, 10},
        {"pelvis_motion", "move_min_s", &p->move_min_s, 1, 0, 60},
        {"pelvis_motion", "settle_tol", p->settle_tol, WB_N_VARS, 1e-6, 1},
        {"pelvis_motion", "settle_timeout_s", &p->settle_timeout_s, 1, 0, 60},
        {"pelvis_motion", "margin_m", &p->margin_m, 1, 0, 0.2},
        {"pelvis_motion", "plan_before_reach", &p->plan_before_reach, 1, 0, 1},
        {"reach", "speed_m_s", &p->speed_m_s, 1, 1e-3, 2},
        {"reach", "approach_m", &p->approach_m, 1, 0, 0.5},
        {"reach", "approach_speed_m_s", &p->approach_speed_m_s, 1, 1e-3, 2},
        {"reach", "tol_pos_m", &p->tol_pos_m, 1, 1e-5, 0.5},
        {"reach", "tol_rot_rad", &p->tol_rot_rad, 1, 1e-5, 1},
        {"reach", "sing_upper_frac", &p->sing_upper_frac, 1, 0, 1},
        {"reach", "react_upper_frac", &p->react_upper_frac, 1, 0, 1},
        {"reach", "timeout_s", &p->timeout_s, 1, 0.1, 600},
        {"reach", "stall_s", &p->stall_s, 1, 0.01, 600},
        {"reach", "settle_s", &p->settle_s, 1, 0, 60},
    };
    cfg_error_t e;
    cfg_error_init(&e, path, err, errlen);
    body_loader_t L = {&e, keys, (int)(sizeof keys / sizeof keys[0]), 0};
    int ret = cfg_ini_parse_file(path, body_handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    for (int k = 0; k < L.n_keys; k++) {
        if (!(L.seen & (1ul << k)) && keys[k].dst == &p->plan_before_reach) {
            p->plan_before_reach = 1; /* optional: optimise before each reach */
            continue;
        }
        if (!(L.seen & (1ul << k)) && keys[k].dst == &p->react_upper_frac) {
            p->react_upper_frac = 0.5; /* optional: react at half of ε, before a cycle counts as singular */
            continue;
        }
        if (!(L.seen & (1ul << k))) {
            cfg_error(&e, keys[k].section, keys[k].key, "missing");
            return cfg_error_finish(&e, 0);
        }
    }
    return 0;
}

const char *app_reach_outcome_name(app_reach_outcome_t o)
{
    switch (o) {
    case BODY_REACH_OK:
        return "ok";
    case BODY_REACH_SINGULAR:
        return "singular";
    default:
        return "failed";
    }
}

/* ---- helpers ------------------------------------------------------------------------------------ */

static wb_pelvis_t to_wb(const double u[WB_N_VARS])
{
    wb_pelvis_t w;
    for (int i = 0; i < WB_N_VARS; i++) {
        w.u[i] = r_from_double(u[i]);
    }
    return w;
}

/* Shepperd's method: the largest of the four squared components first, so no near-zero division. */
static void quat_from_frame(const frame_t *f, double q[4])
{
    double m[3][3];
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            m[r][c] = r_to_double(f->R.m[r][c]);
        }
    }
    double tr = m[0][0] + m[1][1] + m[2][2];
    if (tr > m[0][0] && tr > m[1][1] && tr > m[2][2]) {
        double s = 2 * sqrt(1 + tr);
        q[0] = 0.25 * s, q[1] = (m[2][1] - m[1][2]) / s, q[2] = (m[0][2] - m[2][0]) / s, q[3] = (m[1][0] - m[0][1]) / s;
    } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
        double s = 2 * sqrt(1 + m[0][0] - m[1][1] - m[2][2]);
        q[0] = (m[2][1] - m[1][2]) / s, q[1] = 0.25 * s, q[2] = (m[0][1] + m[1][0]) / s, q[3] = (m[0][2] + m[2][0]) / s;
    } else if (m[1][1] > m[2][2]) {
        double s = 2 * sqrt(1 + m[1][1] - m[0][0] - m[2][2]);
        q[0] = (m[0][2] - m[2][0]) / s, q[1] = (m[0][1] + m[1][0]) / s, q[2] = 0.25 * s, q[3] = (m[1][2] + m[2][1]) / s;
    } else {
        double s = 2 * sqrt(1 + m[2][2] - m[0][0] - m[1][1]);
        q[0] = (m[1][0] - m[0][1]) / s, q[1] = (m[0][2] + m[2][0]) / s, q[2] = (m[1][2] + m[2][1]) / s, q[3] = 0.25 * s;
    }
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) {
        q[i] /= n;
    }
}

static double wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec * 1e-3;
}

/* A quintic move of the pelvis set-point from the current set-point to target (rest to rest). */
static void pelvis_move_to(app_body_t *b, const double target[WB_N_VARS])
{
    double T = b->p.move_min_s;
    for (int i = 0; i < WB_N_VARS; i++) {
        b->mv_a[i] = b->u_sp[i];
        b->mv_b[i] = target[i];
        /* the quintic's peak rate is 1.875·|Δ|/T */
        T = fmax(T, 1.875 * fabs(target[i] - b->u_sp[i]) / b->p.v_max[i]);
    }
    b->mv_T = T;
    b->mv_t = 0;
    b->mv_active = true;
}

static void pelvis_move_step(app_body_t *b, double dt)
{
    if (!b->mv_active) {
        for (int i = 0; i < WB_N_VARS; i++) {
            b->ud_sp[i] = 0;
        }
        return;
    }
    b->mv_t += dt;
    double s = fmin(1.0, b->mv_t / b->mv_T);
    double h = s * s * s * (10 - 15 * s + 6 * s * s);
    double hd = 30 * s * s * (1 - s) * (1 - s) / b->mv_T;
    for (int i = 0; i < WB_N_VARS; i++) {
        b->u_sp[i] = b->mv_a[i] + h * (b->mv_b[i] - b->mv_a[i]);
        b->ud_sp[i] = hd * (b->mv_b[i] - b->mv_a[i]);
    }
    if (s >= 1.0) {
        b->mv_active = false;
    }
}

static bool pelvis_settled(const app_body_t *b)
{
    if (b->mv_active) {
        return false;
    }
    for (int i = 0; i < WB_N_VARS; i++) {
        if (fabs(b->u[i] - b->u_sp[i]) > b->p.settle_tol[i]) {
            return false;
        }
    }
    return true;
}

/* The arm has caught up with its set-point and come to rest (a joint move ends on the set-point's
 * schedule; the servo lags it): a line started earlier would begin with that lag as tracking error. */
static bool arm_at_rest(const app_ctl_t *a)
{
    for (int i = 0; i < a->n; i++) {
        if (fabs(r_to_double(r_sub(a->q[i], a->q_sp[i]))) > 0.005 || fabs(r_to_double(a->qd[i])) > 0.02) {
            return false;
        }
    }
    return true;
}

/*
 * The arm's links against its own torso: the collision model's link shapes (capsules, the hand sphere)
 * against its base-fixed torso box, by libccd (app_obstacles_proximities). Passed to the arm
 * controller for FCC/OA; their minimum is recorded.
 */
static void torso_proximities(app_body_t *b, app_ctl_t *a, const kin_state_t *ks)
{
    if (ks == NULL || b->self == NULL) {
        app_ctl_set_proximities(a, NULL, 0);
        return;
    }
    proximity_t pr[STRATEGY_MAX_PROXIMITIES];
    int n = app_obstacles_proximities(b->self, ks, pr, STRATEGY_MAX_PROXIMITIES);
    if (n > 0) {
        b->min_torso_distance_m = fmin(b->min_torso_distance_m, r_to_double(pr[0].distance_m)); /* nearest first */
    }
    app_ctl_set_proximities(a, pr, n);
}

/* The tool pose in the world from the measured arm joints and pelvis. */
static frame_t tool_world(const app_body_t *b, const app_ctl_t *a)
{
    frame_t tool;
    (void)kinematics_fk(a->m, a->q, &tool);
    wb_pelvis_t w = to_wb(b->u);
    frame_t base = whole_body_arm_base(&b->body, &w);
    return frame_compose(&base, &tool);
}

/* ---- the layer ---------------------------------------------------------------------------------- */

int app_body_init(app_body_t *b, const app_body_params_t *p, const wb_body_t *body, const pelvis_constraint_t *c,
                  double epsilon_m3, const scenario_t *scn, const real_t *q_ready, double start_after_s, char *err,
                  size_t errlen)
{
    memset(b, 0, sizeof *b);
    b->p = *p;
    b->body = *body;
    b->cons = *c;
    b->epsilon_m3 = epsilon_m3;
    b->opt = pelvis_opt_default_params();
    b->opt.margin_m = r_from_double(p->margin_m);
    b->optimise = scn->pelvis_optimise;
    b->n_reaches = scn->n_reaches;
    memcpy(b->reach, scn->reach, sizeof b->reach);
    memcpy(b->q_ready, q_ready, sizeof b->q_ready);
    b->start_after_s = start_after_s;
    b->h0_m = r_to_double(whole_body_nominal_height(body));
    b->phase = b->n_reaches > 0 ? BODY_PH_WAIT : BODY_PH_DONE;
    b->rec_advance = true;
    b->cmd_v_scale = 1.0;
    b->st.class_before = b->st.class_after = -1;
    if (whole_body_validate(body) != WB_OK) {
        snprintf(err, errlen, "body model invalid: %s", whole_body_strerror(whole_body_validate(body)));
        return -1;
    }
    return 0;
}

void app_body_set_self_collision(app_body_t *b, app_obstacles_t *o) { b->self = o; }

void app_body_home_mount(const app_body_t *b, real_t out[WB_N_VARS])
{
    wb_pelvis_t u0 = {{R_ZERO, R_ZERO, R_ZERO, R_ZERO}};
    whole_body_mount_joints(&b->body, &u0, out);
}

/*
 * The reach's target in the world. A parallel grasp across the box works with the hand turned half a
 * turn about its approach axis too: the second attempt (after a stall at a joint limit, app_body.h)
 * uses that orientation, R·Rz(π).
 */
static frame_t reach_target(const app_body_t *b, const scn_reach_t *t)
{
    frame_t f = app_frame_from_quat(t->target_m, t->target_quat_wxyz);
    if (b->attempt > 0) {
        for (int r = 0; r < 3; r++) {
            f.R.m[r][0] = r_neg(f.R.m[r][0]);
            f.R.m[r][1] = r_neg(f.R.m[r][1]);
        }
    }
    return f;
}

/* The arm's joint move back to the start (it also stops any motion still running) and the pelvis's move
 * back to the nominal stance, together. */
static void start_return(app_body_t *b, app_ctl_t *a)
{
    const double zero[WB_N_VARS] = {0, 0, 0, 0};
    pelvis_move_to(b, zero);
    if (app_ctl_move_joints(a, b->q_ready, "reach return", "whole-body sequence") != 0) {
        b->phase = BODY_PH_DONE; /* torque is off: a fault ended the sequence */
        return;
    }
    b->phase = BODY_PH_RETURN;
    b->t_phase_s = 0;
}

static void finish_reach(app_body_t *b, app_ctl_t *a, app_reach_outcome_t o, const char *reason)
{
    app_reach_result_t *r = &b->res[b->idx];
    r->outcome = o;
    snprintf(r->reason, sizeof r->reason, "%s", reason);
    /* a line the joint limits stopped (not a refusal for reach, not a fault) gets one more attempt with
     * the other grasp orientation */
    b->retry = o == BODY_REACH_FAILED && b->attempt == 0 &&
               (strstr(reason, "stalled") != NULL || strstr(reason, "timeout") != NULL ||
                strstr(reason, "would run into its") != NULL || strstr(reason, "not reached") != NULL);
    if (b->retry) {
        snprintf(r->first_reason, sizeof r->first_reason, "%s", reason);
    }
    r->duration_s = a->t_s - r->t_start_s;
    r->pelvis_track_max_m = b->track_max_m;
    r->min_torso_distance_m = b->min_torso_distance_m;
    /* back to the start. A hand at rest near its target first retracts along its approach axis, out of
     * the pile (a joint-space move from there would sweep it through the neighbouring boxes); a line
     * still running (a timeout) is stopped by the joint move itself */
    if (app_ctl_idle_motion(a) && a->sup.state == SUP_HOLD && b->p.approach_m > 0) {
        frame_t tool;
        if (kinematics_fk(a->m, a->q_sp, &tool) == KIN_OK) {
            app_goal_t g;
            memset(&g, 0, sizeof g);
            g.goal_id = 1900 + b->idx;
            for (int i = 0; i < 3; i++) {
                g.target_m[i] = r_to_double(r_sub(tool.p.x[i], r_mul(r_from_double(b->p.approach_m), tool.R.m[i][2])));
            }
            g.has_orientation = true;
            quat_from_frame(&tool, g.target_quat_wxyz);
            g.speed_m_s = b->p.approach_speed_m_s;
            g.loop = APP_LOOP_CLOSED;
            g.policy = APP_POLICY_HIERARCHY;
            char why[APP_REASON_LEN];
            /* admitted over the next cycles: BODY_PH_RETRACT waits for the line (or its refusal) to end */
            if (app_ctl_post_goal(a, &g, why, sizeof why) == 0) {
                b->phase = BODY_PH_RETRACT;
                b->t_phase_s = 0;
                return;
            }
        }
    }
    start_return(b, a);
}

static void start_reach(app_body_t *b, app_ctl_t *a)
{
    app_reach_result_t *r = &b->res[b->idx];
    const scn_reach_t *t = &b->reach[b->idx];
    char first[APP_REASON_LEN];
    snprintf(first, sizeof first, "%s", b->attempt > 0 ? r->first_reason : "");
    int first_inesc = b->attempt > 0 ? r->inescapable_cycles : 0;
    memset(r, 0, sizeof *r);
    memcpy(r->first_reason, first, sizeof first);
    r->first_inescapable_cycles = first_inesc;
    r->attempts = b->attempt + 1;
    r->run = true;
    r->t_start_s = a->t_s;
    r->min_manipulability = 1e9;
    r->min_upper_arm_m3 = 1e9;
    r->opt_status = PELVIS_OPT_OK;
    b->track_max_m = 0;
    b->min_torso_distance_m = 1e9;
    b->react_armed = true;
    frame_t target = reach_target(b, t);
    frame_t tool_inv = frame_inverse(&a->m->tool);
    frame_t f7 = frame_compose(&target, &tool_inv);
    wb_pelvis_t u_now = to_wb(b->u_sp), u_set = u_now;
    r->r_target_m = r_to_double(pelvis_opt_distance(&b->body, &u_now, f7.p));
    if (b->optimise && b->p.plan_before_reach > 0.5) {
        pelvis_opt_result_t pr;
        double t0 = wall_us();
        r->opt_status = pelvis_opt_solve(&b->body, &b->cons, &b->opt, &u_now, f7.p, &u_set, &pr);
        r->opt_time_us = wall_us() - t0;
        r->opt_iterations = pr.iterations;
        r->pelvis_cost_m2 = r_to_double(pr.cost);
        if (r->opt_status != PELVIS_OPT_OK && r->opt_status != PELVIS_OPT_INFEASIBLE_LIMITS) {
            u_set = u_now; /* no usable set-point: the arm tries from where the pelvis is */
        }
    }
    double target_u[WB_N_VARS];
    double moved = 0;
    for (int i = 0; i < WB_N_VARS; i++) {
        r->u_set[i] = target_u[i] = r_to_double(u_set.u[i]);
        moved = fmax(moved, fabs(target_u[i] - b->u_sp[i]));
    }
    vec3_t s0 = whole_body_shoulder_world(&b->body, &u_now);
    vec3_t s1 = whole_body_shoulder_world(&b->body, &u_set);
    r->shoulder_shift_m = r_to_double(vec3_norm(vec3_sub(s1, s0)));
    r->pelvis_moved = moved > 1e-6;
    if (r->pelvis_moved) {
        pelvis_move_to(b, target_u);
    }
    b->phase = BODY_PH_PELVIS;
    b->t_phase_s = 0;
}

/* Posts the reach's line b->leg (app_ctl_post_goal: admitted over the next cycles); a refusal at once
 * ends the reach (failed, with the reason). 0 if taken. */
static int post_leg(app_body_t *b, app_ctl_t *a)
{
    const frame_t *to = &b->leg_target[b->leg];
    app_goal_t g;
    memset(&g, 0, sizeof g);
    g.goal_id = 1000 + 2 * b->idx + b->leg;
    for (int i = 0; i < 3; i++) {
        g.target_m[i] = r_to_double(to->p.x[i]);
    }
    g.has_orientation = true;
    quat_from_frame(to, g.target_quat_wxyz);
    g.speed_m_s = b->leg == 0 ? b->p.speed_m_s : b->p.approach_speed_m_s;
    g.loop = APP_LOOP_CLOSED;
    g.policy = APP_POLICY_HIERARCHY;
    char why[APP_REASON_LEN];
    if (app_ctl_post_goal(a, &g, why, sizeof why) != 0) {
        finish_reach(b, a, BODY_REACH_FAILED, why);
        return -1;
    }
    return 0;
}

static void start_arm(app_body_t *b, app_ctl_t *a)
{
    app_reach_result_t *r = &b->res[b->idx];
    const scn_reach_t *t = &b->reach[b->idx];
    frame_t target = reach_target(b, t);
    wb_pelvis_t w = to_wb(b->u);
    b->target_arm = whole_body_world_to_arm(&b->body, &w, &target);
    frame_t tool_inv = frame_inverse(&a->m->tool);
    frame_t f7 = frame_compose(&target, &tool_inv);
    r->r_final_m = r_to_double(pelvis_opt_distance(&b->body, &w, f7.p));
    /* two lines, as a grasp is approached: to a point approach_m back along the tool's z (the approach
     * direction) at the target orientation, clear above the pile, then down the approach axis */
    frame_t via = b->target_arm;
    for (int i = 0; i < 3; i++) {
        via.p.x[i] = r_sub(via.p.x[i], r_mul(r_from_double(b->p.approach_m), b->target_arm.R.m[i][2]));
    }
    b->leg_target[0] = via;
    b->leg_target[1] = b->target_arm;
    b->leg = b->p.approach_m > 0 ? 0 : 1;
    if (post_leg(b, a) == 0) {
        b->phase = BODY_PH_ADMIT;
        b->t_phase_s = 0;
    }
}

/* BODY_PH_ADMIT: the posted line's verdict. Admitted: the next line is posted (it waits in the
 * controller's queue behind the running one) or the arm phase starts; refused: the reach failed with
 * the controller's reason, as every other goal's refusal. */
static void admit_leg(app_body_t *b, app_ctl_t *a)
{
    char why[APP_REASON_LEN];
    app_verdict_t v = app_ctl_goal_verdict(a, 1000 + 2 * b->idx + b->leg, why, sizeof why);
    if (v == APP_VERDICT_PENDING) {
        if (b->t_phase_s > b->p.timeout_s) {
            snprintf(why, sizeof why, "timeout: the line's admission did not end within %.1f s", b->p.timeout_s);
            finish_reach(b, a, BODY_REACH_FAILED, why);
        }
        return;
    }
    if (v != APP_VERDICT_ACCEPTED) {
        finish_reach(b, a, BODY_REACH_FAILED, why);
        return;
    }
    if (b->leg == 0) {
        b->leg = 1;
        if (post_leg(b, a) != 0) {
            return;
        }
    }
    b->phase = BODY_PH_ARM;
    b->t_phase_s = 0;
    b->stall_s = 0;
}

static void observe_arm(app_body_t *b, const app_ctl_t *a, const kin_state_t *ks)
{
    app_reach_result_t *r = &b->res[b->idx];
    sing_measures_t ms;
    if (ks == NULL || singularity_measure(a->m, ks, 0, &ms) != SING_OK) {
        return;
    }
    sing_thresholds_t th = singularity_default_thresholds();
    sing_class_t cl = singularity_classify(&ms, &th);
    double upper = ms.has_upper ? r_to_double(ms.upper_arm) : 1e9;
    bool upper_singular = upper < b->p.sing_upper_frac * b->epsilon_m3;
    r->cycles++;
    r->min_manipulability = fmin(r->min_manipulability, r_to_double(ms.manipulability));
    r->min_upper_arm_m3 = fmin(r->min_upper_arm_m3, upper);
    if (cl != SING_REGULAR || upper_singular) {
        r->singular_cycles++;
        r->near_cycles[2]++;
    }
    if (cl == SING_INESCAPABLE || upper_singular) {
        r->inescapable_cycles++;
        r->near_cycles[1]++;
    } else if (cl == SING_ESCAPABLE) {
        r->near_cycles[0]++;
    }
    /* the pelvis during the reach: the inescapable measure under its threshold */
    double react_thr = b->p.react_upper_frac * b->epsilon_m3;
    if (upper > 1.25 * react_thr) {
        b->react_armed = true; /* hysteresis: the measure is a function of the arm's joints alone, so it stays
                                  low while the pelvis moves; the next re-solve waits until it has recovered */
    }
    if (upper < react_thr && b->react_armed && b->optimise && r->react_moves < APP_BODY_MAX_REACT) {
        b->react_pending = true;
        b->react_armed = false;
    }
}

/* Stops the arm where it is (a hold acts at once), re-solves the pelvis optimisation from the current
 * set-point for the target's wrist with a doubled margin, and moves the pelvis; the arm's lines are
 * re-planned once it has settled (BODY_PH_REACT). */
static void start_react(app_body_t *b, app_ctl_t *a)
{
    app_reach_result_t *r = &b->res[b->idx];
    b->react_pending = false;
    r->react_moves++;
    app_goal_t g;
    memset(&g, 0, sizeof g);
    g.goal_id = 1800 + b->idx;
    g.hold = true;
    char why[APP_REASON_LEN];
    (void)app_ctl_post_goal(a, &g, why, sizeof why);
    frame_t target = reach_target(b, &b->reach[b->idx]);
    frame_t tool_inv = frame_inverse(&a->m->tool);
    frame_t f7 = frame_compose(&target, &tool_inv);
    wb_pelvis_t u_now = to_wb(b->u_sp), u_set = u_now;
    pelvis_opt_params_t op = b->opt;
    op.margin_m = r_from_double(2.0 * b->p.margin_m * (double)r->react_moves);
    pelvis_opt_result_t pr;
    double t0 = wall_us();
    pelvis_opt_status_t st = pelvis_opt_solve(&b->body, &b->cons, &op, &u_now, f7.p, &u_set, &pr);
    r->opt_time_us = fmax(r->opt_time_us, wall_us() - t0);
    r->opt_iterations += pr.iterations;
    if (st == PELVIS_OPT_OK || st == PELVIS_OPT_INFEASIBLE_LIMITS) {
        double tu[WB_N_VARS], moved = 0;
        for (int i = 0; i < WB_N_VARS; i++) {
            tu[i] = r->u_set[i] = r_to_double(u_set.u[i]);
            moved = fmax(moved, fabs(tu[i] - b->u_sp[i]));
        }
        if (moved > 1e-6) {
            vec3_t s0 = whole_body_shoulder_world(&b->body, &(wb_pelvis_t){{R_ZERO, R_ZERO, R_ZERO, R_ZERO}});
            vec3_t s1 = whole_body_shoulder_world(&b->body, &u_set);
            r->shoulder_shift_m = r_to_double(vec3_norm(vec3_sub(s1, s0)));
            r->pelvis_moved = true;
            r->pelvis_cost_m2 = r_to_double(pr.cost);
            pelvis_move_to(b, tu);
        }
    }
    r->opt_status = st;
    b->phase = BODY_PH_REACT;
    b->t_phase_s = 0;
}

/* The reaches from idx on cannot run: why, for the report. */
static void abandon(app_body_t *b, const char *why)
{
    snprintf(b->not_run_reason, sizeof b->not_run_reason, "%s", why);
    b->phase = BODY_PH_DONE;
}

static void take_outcome(app_body_t *b, app_ctl_t *a)
{
    app_reach_result_t *r = &b->res[b->idx];
    const scn_reach_t *t = &b->reach[b->idx];
    frame_t target = reach_target(b, t);
    frame_t fin = tool_world(b, a);
    r->pos_err_m = r_to_double(vec3_norm(vec3_sub(fin.p, target.p)));
    vec3_t er = rot_error(&target.R, &fin.R);
    r->rot_err_rad = r_to_double(vec3_norm(er));
    if (r->pos_err_m < b->p.tol_pos_m && r->rot_err_rad < b->p.tol_rot_rad) {
        finish_reach(b, a, r->singular_cycles > 0 ? BODY_REACH_SINGULAR : BODY_REACH_OK, "");
    } else {
        char why[APP_REASON_LEN];
        snprintf(why, sizeof why, "not reached: %.1f mm, %.3f rad from the target", r->pos_err_m * 1e3,
                 r->rot_err_rad);
        finish_reach(b, a, BODY_REACH_FAILED, why);
    }
}

/*
 * The controller faulted (or was E-stopped) during the sequence: the reach it hit gets its outcome, and
 * the recovery starts (BODY_PH_RECOVER), unless there were too many. True when it acted.
 */
static bool stage_fault(app_body_t *b, app_ctl_t *a)
{
    bool faulted = a->sup.state == SUP_FAULT || a->sup.state == SUP_ESTOP;
    if (!faulted || b->phase == BODY_PH_DONE || b->phase == BODY_PH_RECOVER) {
        return false;
    }
    char why[APP_REASON_LEN];
    snprintf(why, sizeof why, "controller %s: %.120s", supervisor_state_name(a->sup.state), a->state_reason);
    /* the reach this fault hit has its outcome; one between reaches (WAIT) has not started */
    b->rec_advance = b->phase != BODY_PH_WAIT;
    if (b->phase != BODY_PH_WAIT && b->phase != BODY_PH_RETURN && b->phase != BODY_PH_RETRACT) {
        app_reach_result_t *r = &b->res[b->idx];
        r->outcome = BODY_REACH_FAILED;
        snprintf(r->reason, sizeof r->reason, "%s", why);
        r->duration_s = a->t_s - r->t_start_s;
        r->pelvis_track_max_m = b->track_max_m;
        r->min_torso_distance_m = b->min_torso_distance_m;
    }
    if (b->phase != BODY_PH_WAIT) {
        b->res[b->idx].fault_recovered = true;
    }
    b->retry = false;
    b->react_pending = false;
    if (++b->recoveries > APP_BODY_MAX_RECOVERIES) {
        char txt[APP_REASON_LEN];
        snprintf(txt, sizeof txt, "not run: more than %d fault recoveries; the last %.90s", APP_BODY_MAX_RECOVERIES,
                 why);
        if (b->rec_advance) {
            b->idx++;
        }
        abandon(b, txt);
        return true;
    }
    b->phase = BODY_PH_RECOVER;
    b->rec_step = 0;
    b->t_phase_s = 0;
    return true;
}

/* BODY_PH_ARM: the lines run; the pelvis reacts to the inescapable measure, a line stalled at a joint's
 * limit margin or running past the timeout ends the reach (failed), an ended line settles. */
static void stage_arm(app_body_t *b, app_ctl_t *a, double dt, const kin_state_t *ks)
{
    observe_arm(b, a, ks);
    if (b->react_pending) {
        start_react(b, a);
        return;
    }
    b->stall_s = a->tm_valid && r_to_double(a->tm.path_scale) < 1e-6 && a->tm.scale_reason == RED_LIMIT_POSITION
                     ? b->stall_s + dt
                     : 0.0;
    if (b->stall_s > b->p.stall_s) {
        char why[APP_REASON_LEN];
        snprintf(why, sizeof why, "stalled at joint %d's limit margin for %.1f s", a->tm.scale_joint, b->p.stall_s);
        b->stall_s = 0;
        finish_reach(b, a, BODY_REACH_FAILED, why);
        return;
    }
    if (app_ctl_idle_motion(a) && a->sup.state == SUP_HOLD) {
        b->phase = BODY_PH_ARM_SETTLE;
        b->t_phase_s = 0;
    } else if (b->t_phase_s > b->p.timeout_s) {
        char why[APP_REASON_LEN];
        if (a->tm_valid && r_to_double(a->tm.path_scale) < 1e-6 && a->tm.scale_reason == RED_LIMIT_POSITION) {
            snprintf(why, sizeof why, "timeout: the line stalled at joint %d's limit margin for %.1f s",
                     a->tm.scale_joint, b->p.timeout_s);
        } else {
            snprintf(why, sizeof why, "timeout: the arm's line did not end within %.1f s", b->p.timeout_s);
        }
        finish_reach(b, a, BODY_REACH_FAILED, why);
    }
}

/* BODY_PH_RETURN: back at the start pose, the next reach (or the second attempt of this one) waits. */
static void stage_return(app_body_t *b, app_ctl_t *a)
{
    if (!a->homing && app_ctl_idle_motion(a) && pelvis_settled(b) && arm_at_rest(a)) {
        if (b->retry) {
            b->retry = false;
            b->attempt = 1;
        } else if (b->rec_advance) {
            b->idx++;
            b->attempt = 0;
        } else {
            b->attempt = 0; /* a fault between reaches: the reach that had not started runs now */
        }
        b->rec_advance = true;
        b->phase = b->idx < b->n_reaches ? BODY_PH_WAIT : BODY_PH_DONE;
    } else if (b->t_phase_s > b->p.timeout_s) {
        b->idx++;
        /* the start pose is not regained: the rest cannot run fairly */
        abandon(b, "not run: the arm and pelvis did not regain the start pose after the previous reach");
    }
}

/* BODY_PH_RECOVER, as an operator would: reset the fault, enable (armctl puts the pucks back in torque
 * mode), home. */
static void stage_recover(app_body_t *b, app_ctl_t *a, double dt)
{
    if (b->t_phase_s > APP_BODY_RECOVER_TIMEOUT_S) {
        char txt[APP_REASON_LEN];
        snprintf(txt, sizeof txt, "not run: the fault recovery did not get back to hold within %.0f s (state %s: %.60s)",
                 APP_BODY_RECOVER_TIMEOUT_S, supervisor_state_name(a->sup.state), a->state_reason);
        if (b->rec_advance) {
            b->idx++;
        }
        abandon(b, txt);
        return;
    }
    if (a->sup.state == SUP_FAULT || a->sup.state == SUP_ESTOP) {
        /* (again, when a second fault came during the recovery) */
        if (app_ctl_command(a, APP_CMD_RESET, "whole-body recovery") == 0) {
            b->rec_step = 1;
            b->rec_rest_s = 0;
        }
    } else if (b->rec_step <= 1 && a->sup.state == SUP_IDLE) {
        /* enable only once the braked arm has come to rest (0.3 s under 0.05 rad/s on every joint): an
         * enable into a moving arm tripped the safety module's velocity fault (measured); and only once
         * the module is active again (its TORQUE broadcast: the operator's activate): an enable before
         * it waits on pucks that cannot take torque, and whether its handshake was still pending at
         * the activate decided the recovery (measured: pile 8 of hubo_debris_singular) */
        bool still = true;
        for (int i = 0; i < a->n; i++) {
            still = still && fabs(r_to_double(a->qd[i])) < 0.05;
        }
        b->rec_rest_s = still ? b->rec_rest_s + dt : 0.0;
        if (b->rec_rest_s >= 0.3 && a->safety_now == APP_SAFETY_OK &&
            app_ctl_command(a, APP_CMD_ENABLE, "whole-body recovery") == 0) {
            b->rec_step = 2;
        }
    } else if (a->sup.state == SUP_HOLD) {
        bool adv = b->rec_advance;
        start_return(b, a); /* the arm home to its start, the pelvis to its nominal stance */
        b->rec_advance = adv;
        b->t_phase_s = 0;
    }
}

/* The reach sequence, one stage per phase: WAIT → PELVIS → ADMIT (each line) → ARM → ARM_SETTLE →
 * RETRACT → RETURN → WAIT ..., REACT inside ARM, RECOVER after a fault. */
static void sequence(app_body_t *b, app_ctl_t *a, double dt, const kin_state_t *ks)
{
    if (stage_fault(b, a)) {
        return;
    }
    b->t_phase_s += dt;
    switch (b->phase) {
    case BODY_PH_WAIT:
        if (a->sup.state == SUP_HOLD && app_ctl_idle_motion(a) && a->t_s >= b->start_after_s) {
            start_reach(b, a);
        }
        break;
    case BODY_PH_PELVIS:
        if ((pelvis_settled(b) && arm_at_rest(a)) ||
            (!b->mv_active && b->t_phase_s > b->mv_T + b->p.settle_timeout_s)) {
            start_arm(b, a);
        }
        break;
    case BODY_PH_ADMIT:
        admit_leg(b, a);
        break;
    case BODY_PH_ARM:
        stage_arm(b, a, dt, ks);
        break;
    case BODY_PH_ARM_SETTLE:
        observe_arm(b, a, ks);
        if (b->t_phase_s >= b->p.settle_s) {
            take_outcome(b, a);
        }
        break;
    case BODY_PH_RETRACT:
        if ((app_ctl_idle_motion(a) && a->sup.state == SUP_HOLD) || b->t_phase_s > b->p.timeout_s) {
            start_return(b, a);
        }
        break;
    case BODY_PH_RETURN:
        stage_return(b, a);
        break;
    case BODY_PH_REACT:
        observe_arm(b, a, ks);
        if ((pelvis_settled(b) && arm_at_rest(a) && app_ctl_idle_motion(a)) ||
            (!b->mv_active && b->t_phase_s > b->mv_T + b->p.settle_timeout_s)) {
            start_arm(b, a); /* the lines again, from where the arm stands, at the moved pelvis */
        }
        break;
    case BODY_PH_RECOVER:
        stage_recover(b, a, dt);
        break;
    default:
        break;
    }
}

void app_body_cycle(app_body_t *b, app_ctl_t *a, const real_t *mount, double dt_s, real_t effort[WB_N_VARS])
{
    double u[WB_N_VARS];
    for (int i = 0; i < WB_N_VARS; i++) {
        u[i] = r_to_double(mount[i]);
    }
    u[WB_Z] -= b->h0_m;
    double alpha = 1.0 - exp(-b->p.velocity_filter_omega_rad_s * dt_s);
    for (int i = 0; i < WB_N_VARS; i++) {
        double raw = b->have_u ? (u[i] - b->u_prev[i]) / dt_s : 0.0;
        b->ud[i] += alpha * (raw - b->ud[i]);
        b->u_prev[i] = b->u[i] = u[i];
    }
    b->have_u = true;
    bool torque = supervisor_output(&a->sup).torque_enabled;
    if (!torque) {
        /* no torque: the drives brake; the set-point follows, so enabling does not jump */
        memcpy(b->u_sp, b->u, sizeof b->u_sp);
        memset(b->integ, 0, sizeof b->integ);
        b->mv_active = false;
    }
    /* the controller's kinematics pass of this cycle's measured arm (app_ctl_cycle ran first) serves the
     * torso distances and the reach's singularity watch */
    const kin_state_t *ksp = app_ctl_measured_kinematics(a);
    torso_proximities(b, a, ksp);
    sequence(b, a, dt_s, ksp);
    pelvis_move_step(b, dt_s);
    double tr = 0;
    for (int i = 0; i < WB_N_VARS; i++) {
        double e = b->u_sp[i] - b->u[i];
        if (i < WB_YAW) {
            tr += e * e;
        }
        if (torque) {
            b->integ[i] += b->p.ki[i] * e * dt_s;
            b->integ[i] = fmax(-b->p.i_max[i], fmin(b->p.i_max[i], b->integ[i]));
        }
        double f = b->p.feedforward[i] + b->p.kp[i] * e + b->p.kd[i] * (b->ud_sp[i] - b->ud[i]) + b->integ[i];
        b->effort[i] = torque ? f : 0.0;
        effort[i] = r_from_double(b->effort[i]);
    }
    b->track_max_m = fmax(b->track_max_m, sqrt(tr));
}

bool app_body_done(const app_body_t *b) { return b->phase == BODY_PH_DONE; }

void app_body_write_json(const app_body_t *b, FILE *f)
{
    fprintf(f, "  \"body\": {\"pelvis\": \"%s\", \"plan_before_reach\": %s, \"epsilon_m3\": %.6g, \"n_reaches\": %d, "
               "\"recoveries\": %d, \"reaches\": [\n",
            b->optimise ? "optimise" : "fixed", b->p.plan_before_reach > 0.5 ? "true" : "false", b->epsilon_m3,
            b->n_reaches, b->recoveries);
    for (int k = 0; k < b->n_reaches; k++) {
        const app_reach_result_t *r = &b->res[k];
        char torso[32]; /* null: no link came within the collision model's influence radius of the torso */
        if (r->min_torso_distance_m > 1e8) {
            snprintf(torso, sizeof torso, "null");
        } else {
            snprintf(torso, sizeof torso, "%.4f", r->min_torso_distance_m);
        }
        fprintf(f,
                "    {\"reach\": %d, \"box\": %d, \"run\": %s, \"outcome\": \"%s\", \"reason\": \"", k + 1,
                b->reach[k].box, r->run ? "true" : "false", r->run ? app_reach_outcome_name(r->outcome) : "failed");
        for (const char *c = r->run ? r->reason : (b->not_run_reason[0] ? b->not_run_reason : "not run"); *c; c++) {
            fputc(*c == '"' || *c == '\\' ? '\'' : *c, f);
        }
        fprintf(f, "\", \"attempts\": %d, \"first_reason\": \"", r->attempts);
        for (const char *c = r->first_reason; *c; c++) {
            fputc(*c == '"' || *c == '\\' ? '\'' : *c, f);
        }
        fprintf(f,
                "\", \"pelvis_moved\": %s, \"opt_status\": \"%s\", \"opt_iterations\": %d, \"opt_time_us\": %.3f, "
                "\"u_set\": [%.5f, %.5f, %.5f, %.5f], \"pelvis_cost_m2\": %.6g, \"shoulder_shift_m\": %.5f, "
                "\"r_target_m\": %.5f, \"r_final_m\": %.5f, \"pelvis_track_max_m\": %.5f, \"min_torso_distance_m\": %s, "
                "\"min_manipulability\": %.6g, \"min_upper_arm_m3\": %.6g, \"singular_cycles\": %d, "
                "\"inescapable_cycles\": %d, \"cycles\": %d, \"pos_err_m\": %.6f, \"rot_err_rad\": %.6f, "
                "\"t_start_s\": %.3f, \"duration_s\": %.3f, \"fault_recovered\": %s, \"react_moves\": %d, "
                "\"near_cycles\": {\"escapable\": %d, \"inescapable\": %d, \"any\": %d}, \"first_inescapable_cycles\": %d}%s\n",
                r->pelvis_moved ? "true" : "false", pelvis_opt_strerror(r->opt_status), r->opt_iterations,
                r->opt_time_us, r->u_set[0], r->u_set[1], r->u_set[2], r->u_set[3], r->pelvis_cost_m2,
                r->shoulder_shift_m, r->r_target_m, r->r_final_m, r->pelvis_track_max_m,
                torso,
                r->min_manipulability > 1e8 ? 0.0 : r->min_manipulability,
                r->min_upper_arm_m3 > 1e8 ? 0.0 : r->min_upper_arm_m3, r->singular_cycles, r->inescapable_cycles,
                r->cycles, r->pos_err_m, r->rot_err_rad, r->t_start_s, r->duration_s,
                r->fault_recovered ? "true" : "false", r->react_moves, r->near_cycles[0], r->near_cycles[1],
                r->near_cycles[2], r->first_inescapable_cycles, k + 1 < b->n_reaches ? "," : "");
    }
    fprintf(f, "  ]}");
}

/* ---- ARM_PELVIS_CMD and the whole-body status ----------------------------------------------------- */

static int pcmd_refuse(char *why, size_t len, const char *fmt, const char *detail)
{
    snprintf(why, len, fmt, detail);
    return -1;
}

int app_body_pelvis_command(app_body_t *b, const app_ctl_t *a, const app_pelvis_cmd_t *c, char *why, size_t len)
{
    char tmp[APP_REASON_LEN];
    if (why == NULL || len == 0) {
        why = tmp;
        len = sizeof tmp;
    }
    if (b == NULL || a == NULL || c == NULL) {
        return pcmd_refuse(why, len, "pelvis command refused: %s", "no command");
    }
    if (c->mode != BODY_PCMD_HOLD && c->mode != BODY_PCMD_TARGET && c->mode != BODY_PCMD_AUTO) {
        return pcmd_refuse(why, len, "pelvis command refused: %s", "unknown mode (0 hold, 1 target, 2 auto)");
    }
    if (!(c->max_speed_m_s > 0 && c->max_speed_m_s <= 2) ||
        !(c->max_angular_speed_rad_s > 0 && c->max_angular_speed_rad_s <= 10)) {
        return pcmd_refuse(why, len, "pelvis command refused: %s",
                           "speed limits must be in (0, 2] m/s and (0, 10] rad/s");
    }
    for (int i = 0; i < WB_N_VARS; i++) {
        if (!isfinite(c->target_u[i]) || (i < 3 && !isfinite(c->wrist_world_m[i]))) {
            return pcmd_refuse(why, len, "pelvis command refused: %s", "a target value is not finite");
        }
    }
    if (b->phase != BODY_PH_DONE) {
        return pcmd_refuse(why, len, "pelvis command refused: %s",
                           "the scenario's whole-body sequence drives the pelvis");
    }
    if (a->sup.state == SUP_FAULT || a->sup.state == SUP_ESTOP || !supervisor_output(&a->sup).torque_enabled) {
        return pcmd_refuse(why, len, "pelvis command refused: %s", "no torque (enable first) or a fault");
    }
    double goal[WB_N_VARS];
    memcpy(goal, b->u_sp, sizeof goal);
    b->st.command_id = c->command_id;
    b->st.mode = c->mode;
    if (c->mode == BODY_PCMD_TARGET) {
        wb_pelvis_t w = to_wb(c->target_u);
        if (!whole_body_within_limits(&b->body, &w)) {
            return pcmd_refuse(why, len, "pelvis command refused: %s", "target outside the pelvis limits");
        }
        memcpy(goal, c->target_u, sizeof goal);
        b->st.optimiser_state = 2;
    } else if (c->mode == BODY_PCMD_AUTO) {
        wb_pelvis_t u_now = to_wb(b->u_sp), u_set = u_now;
        vec3_t wv = vec3_make(r_from_double(c->wrist_world_m[0]), r_from_double(c->wrist_world_m[1]),
                              r_from_double(c->wrist_world_m[2]));
        pelvis_opt_result_t pr;
        pelvis_opt_status_t st = pelvis_opt_solve(&b->body, &b->cons, &b->opt, &u_now, wv, &u_set, &pr);
        b->st.iterations = pr.iterations;
        b->st.cost = r_to_double(pr.cost);
        if (st != PELVIS_OPT_OK) {
            b->st.optimiser_state = 4;
            snprintf(why, len, "pelvis command refused: the optimisation found no pelvis: %s", pelvis_opt_strerror(st));
            return -1;
        }
        for (int i = 0; i < WB_N_VARS; i++) {
            goal[i] = r_to_double(u_set.u[i]);
        }
        b->st.optimiser_state = 2;
    } else {
        b->mv_active = false; /* hold: the set-point stays where the move has brought it */
        b->st.optimiser_state = 0;
        memcpy(b->st.u_target, b->u_sp, sizeof b->st.u_target);
        return 0;
    }
    /* limited: the move's peak rates are the lower of the command's and v_max */
    double vs = 1.0;
    for (int i = 0; i < WB_N_VARS; i++) {
        double lim = i < 3 ? c->max_speed_m_s : c->max_angular_speed_rad_s;
        vs = fmin(vs, lim / b->p.v_max[i]);
    }
    double vsave[WB_N_VARS];
    memcpy(vsave, b->p.v_max, sizeof vsave);
    for (int i = 0; i < WB_N_VARS; i++) {
        b->p.v_max[i] *= vs;
    }
    pelvis_move_to(b, goal);
    memcpy(b->p.v_max, vsave, sizeof vsave);
    b->cmd_v_scale = vs;
    memcpy(b->st.u_target, goal, sizeof b->st.u_target);
    return 0;
}

void app_body_status(const app_body_t *b, app_body_status_t *out)
{
    *out = b->st;
    memcpy(out->u_actual, b->u, sizeof out->u_actual);
    if (b->phase != BODY_PH_DONE && b->idx < b->n_reaches) {
        const app_reach_result_t *r = &b->res[b->idx];
        out->command_id = 0;
        out->mode = b->optimise ? BODY_PCMD_AUTO : BODY_PCMD_HOLD;
        memcpy(out->u_target, r->u_set, sizeof out->u_target);
        out->optimiser_state = b->mv_active ? 2 : (r->opt_status == PELVIS_OPT_OK ? 3 : 4);
        out->iterations = r->opt_iterations;
        out->cost = r->pelvis_cost_m2;
        out->manipulability_after = r->min_manipulability < 1e8 ? r->min_manipulability : 0.0;
    } else if (b->st.optimiser_state == 2 && !b->mv_active) {
        out->optimiser_state = 3;
    }
}
