#include "app_ctl.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dynamics.h"
#include "scalar_conv.h"
#include "singularity.h"

const char *app_fault_name(app_fault_t f)
{
    switch (f) {
    case APP_FAULT_NONE:
        return "none";
    case APP_FAULT_STARTUP:
        return "startup";
    case APP_FAULT_CAN_LINK:
        return "can_link";
    case APP_FAULT_JOINT_LIMIT:
        return "joint_limit";
    case APP_FAULT_VELOCITY:
        return "velocity";
    case APP_FAULT_SOLVER:
        return "solver";
    case APP_FAULT_GOAL_REFUSED:
        return "goal_refused";
    case APP_FAULT_SAFETY_ESTOP:
        return "safety_estop";
    case APP_FAULT_TRACKING:
        return "tracking";
    case APP_FAULT_COMMAND_REFUSED:
        return "command_refused";
    case APP_FAULT_SAFETY_IDLE:
        return "safety_idle";
    case APP_FAULT_TORQUE_MODE:
        return "torque_mode";
    case APP_FAULT_STALL:
        return "stall";
    }
    return "?";
}

void app_params_default(app_params_t *p, const chain_model_t *m)
{
    memset(p, 0, sizeof *p);
    p->rate_hz = 500.0;
    loop_params_default(&p->loop);
    goal_limits_default(&p->goal);
    observer_params_default(&p->observer); /* = default.ini [observer] (observer_config.h) */
    redundancy_params_default(&p->rp);
    p->rp.task_dim = m->n_joints >= 6 ? 6 : 3;
    p->rp.fixed_joint = 3;
}

int app_params_set_servo(app_params_t *p, const chain_model_t *m, const servo_config_t *c)
{
    if (c->n != m->n_joints) {
        return -1;
    }
    p->gains.n = m->n_joints;
    for (int i = 0; i < m->n_joints; i++) {
        p->gains.kp[i] = r_from_double(c->kp_nm_rad[i]);
        p->gains.ki[i] = r_from_double(c->ki_nm_rad_s[i]);
        p->gains.kd[i] = r_from_double(c->kd_nm_s_rad[i]);
        p->gains.integral_limit_nm[i] = r_from_double(c->integral_limit_frac * r_to_double(m->joint[i].tau_max_nm));
        p->gains.tau_max_nm[i] = m->joint[i].tau_max_nm;
    }
    return 0;
}

static void record_reason(app_ctl_t *a, const char *reason)
{
    snprintf(a->state_reason, sizeof a->state_reason, "%s", reason ? reason : "");
}

static void push_fault(app_ctl_t *a, app_fault_t code, int severity, const char *text)
{
    if (a->faults_n >= APP_MAX_TRANSITIONS) {
        a->trans_dropped++;
        return;
    }
    app_fault_event_t *f = &a->faults[a->faults_n++];
    f->cycle = a->cycle;
    f->code = code;
    f->severity = severity;
    f->goal_id = a->goal.goal_id;
    snprintf(f->text, sizeof f->text, "%s", text);
}

int app_ctl_event(app_ctl_t *a, sup_event_t ev, app_fault_t fault, const char *reason)
{
    sup_transition_t t;
    sup_state_t before = a->sup.state;
    /* torque only with every puck confirmed in MODE = torque (app_ctl_request_enable) */
    if (ev == SUP_EV_ENABLE && !supervisor_output(&a->sup).torque_enabled && !a->pucks_torque_ok) {
        return -1;
    }
    sup_result_t r = supervisor_event(&a->sup, ev, (int32_t)fault, a->cycle, &t);
    if (r != SUP_OK) {
        return -1;
    }
    if (!supervisor_output(&a->sup).torque_enabled) {
        a->pucks_torque_ok = false; /* the pucks go IDLE: the next enable needs a new confirmation */
    }
    if (a->sup.state != SUP_IDLE) {
        a->enable_pending = false;
    }
    if (t.from != t.to || ev == SUP_EV_FAULT) {
        a->prev_state = (int)before;
        record_reason(a, reason);
        if (a->trans_n < APP_MAX_TRANSITIONS) {
            app_transition_t *x = &a->trans[a->trans_n++];
            x->t = t;
            snprintf(x->reason, sizeof x->reason, "%s", reason ? reason : "");
        } else {
            a->trans_dropped++;
        }
    }
    if (ev == SUP_EV_FAULT || ev == SUP_EV_ESTOP) {
        if (a->moving) {
            a->met.goals_aborted++;
        }
        a->moving = false;
        a->homing = false;
        a->queue_n = 0;
        a->met.faults++;
        push_fault(a, fault, ev == SUP_EV_ESTOP ? 3 : 2, reason ? reason : "");
    }
    /* torque (re-)enabled: hold where the arm is now, integrators cleared */
    if (supervisor_output(&a->sup).torque_enabled && !(before == SUP_HOLD || before == SUP_ACTIVE)) {
        memcpy(a->q_hold, a->q, sizeof a->q_hold);
        memcpy(a->q_sp, a->q, sizeof a->q_sp);
        memset(a->qd_sp, 0, sizeof a->qd_sp);
        servo_reset(&a->servo);
        a->ramp_t_s = 0.0;
    }
    return 0;
}

int app_ctl_request_enable(app_ctl_t *a, const char *reason)
{
    if (a->sup.state != SUP_IDLE || a->pucks_torque_ok) {
        return app_ctl_event(a, SUP_EV_ENABLE, APP_FAULT_NONE, reason);
    }
    a->enable_pending = true;
    snprintf(a->enable_reason, sizeof a->enable_reason, "%s", reason ? reason : "");
    return 0;
}

void app_ctl_set_pucks_torque(app_ctl_t *a, app_torque_t st, const char *text)
{
    a->pucks_torque = st;
    snprintf(a->pucks_torque_text, sizeof a->pucks_torque_text, "%s", text ? text : "");
    if (st != APP_TORQUE_CONFIRMED) {
        a->pucks_torque_ok = false;
    } else if (a->enable_pending) {
        a->pucks_torque_ok = true; /* confirmed for this enable (asked after the pucks were last idled) */
    }
}

/* The pending enable, at the start of a cycle: HOLD once confirmed, a fault on the timeout. */
static void enable_step(app_ctl_t *a)
{
    if (!a->enable_pending) {
        return;
    }
    char why[APP_REASON_LEN];
    if (a->pucks_torque_ok) {
        snprintf(why, sizeof why, "%.80s; %.40s, torque eases in over %.3f s", a->enable_reason,
                 a->pucks_torque_text, a->p.loop.torque_ramp_s);
        a->enable_pending = false;
        (void)app_ctl_event(a, SUP_EV_ENABLE, APP_FAULT_NONE, why);
    } else if (a->pucks_torque == APP_TORQUE_TIMEOUT) {
        snprintf(why, sizeof why, "enable failed: %.120s", a->pucks_torque_text);
        a->enable_pending = false;
        (void)app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_TORQUE_MODE, why);
    }
}

int app_ctl_init(app_ctl_t *a, const chain_model_t *m, const app_params_t *p, const real_t *q0, char *err,
                 size_t errlen)
{
    memset(a, 0, sizeof *a);
    a->verdict_id = -1; /* no goal yet (ids are >= 0) */
    a->p = *p;
    a->m = m;
    a->n = m->n_joints;
    if (!(p->rate_hz >= 1.0 && p->rate_hz <= 4000.0)) {
        snprintf(err, errlen, "control rate %g Hz outside 1..4000", p->rate_hz);
        return -1;
    }
    if (!(p->loop.torque_ramp_s > 0 && p->loop.torque_ramp_s <= 5.0) ||
        !(p->loop.torque_confirm_timeout_s > 0 && p->loop.torque_confirm_timeout_s <= 5.0)) {
        snprintf(err, errlen, "enable: torque ramp %g s or torque-mode confirmation timeout %g s outside (0, 5]",
                 p->loop.torque_ramp_s, p->loop.torque_confirm_timeout_s);
        return -1;
    }
    /* the admission checks a line's reach at one point every APP_REACH_STEP_M: its work is bounded only
     * while no line is longer than APP_REACH_MAX_STEPS of them */
    if (!(p->goal.line_length_max_m > 0 && p->goal.line_length_max_m <= APP_REACH_MAX_STEPS * APP_REACH_STEP_M)) {
        snprintf(err, errlen, "goal line_length_max_m %g m outside (0, %g]", p->goal.line_length_max_m,
                 APP_REACH_MAX_STEPS * APP_REACH_STEP_M);
        return -1;
    }
    a->dt_s = 1.0 / p->rate_hz;
    a->p.rp.period_s = r_from_double(a->dt_s);
    if (redundancy_params_check(m, &a->p.rp) != RED_OK) {
        snprintf(err, errlen, "controller parameters do not fit robot %s (fixed joint %d, task %d)", m->name,
                 a->p.rp.fixed_joint, a->p.rp.task_dim);
        return -1;
    }
    if (!velocity_filter_init(&a->vf, a->n, r_from_double(a->dt_s),
                              r_from_double(p->loop.velocity_filter_omega_rad_s))) {
        snprintf(err, errlen, "bad velocity filter (omega %g rad/s)", p->loop.velocity_filter_omega_rad_s);
        return -1;
    }
    if (p->gains.n != m->n_joints) {
        snprintf(err, errlen, "servo gains for %d joints, robot %s has %d (the robot file's [servo])", p->gains.n,
                 m->name, m->n_joints);
        return -1;
    }
    if (!servo_init(&a->servo, &p->gains, r_from_double(a->dt_s))) {
        snprintf(err, errlen, "bad servo gains");
        return -1;
    }
    real_t k_obs[CHAIN_MAX_JOINTS];
    for (int i = 0; i < a->n; i++) {
        k_obs[i] = r_from_double(p->observer.gain_1_s);
    }
    if (mobs_init(&a->obs, a->n, r_from_double(a->dt_s), k_obs) != MOBS_OK) {
        snprintf(err, errlen, "observer gain_1_s %g 1/s does not fit period %g s (0 < gain x period <= 1)",
                 p->observer.gain_1_s, a->dt_s);
        return -1;
    }
    if (!mobs_input_init(&a->obs_in, a->n, r_from_double(a->dt_s), r_from_double(p->observer.velocity_omega_rad_s),
                         r_from_double(p->observer.difference_lag_periods))) {
        snprintf(err, errlen, "observer velocity_omega_rad_s %g rad/s does not fit period %g s (0 < omega x period <= 2)",
                 p->observer.velocity_omega_rad_s, a->dt_s);
        return -1;
    }
    supervisor_init(&a->sup);
    for (int i = 0; i < a->n; i++) {
        a->q[i] = q0[i];
        a->q_hold[i] = q0[i];
        a->q_sp[i] = q0[i];
    }
    a->met.min_joint_limit_margin_rad = 1e9;
    a->met.min_manipulability = 1e9;
    a->met.min_det_square = 1e9;
    a->met.min_path_scale = 1.0;
    a->met.fcc_torque_first_t_s = -1;
    a->met.fcc_proximity_first_t_s = -1;
    a->last_class = 0;
    a->prev_state = SUP_INIT;
    record_reason(a, "starting");
    return 0;
}

int app_ctl_command(app_ctl_t *a, app_cmd_t cmd, const char *source)
{
    char why[APP_REASON_LEN];
    const char *src = source ? source : "operator";
    sup_event_t ev;
    switch (cmd) {
    case APP_CMD_ENABLE:
        ev = SUP_EV_ENABLE;
        break;
    case APP_CMD_IDLE:
        ev = SUP_EV_IDLE;
        break;
    case APP_CMD_ESTOP:
        ev = SUP_EV_ESTOP;
        break;
    case APP_CMD_RESET:
        ev = SUP_EV_RESET;
        break;
    case APP_CMD_HOME: {
        real_t home[CHAIN_MAX_JOINTS];
        for (int i = 0; i < a->n; i++) {
            home[i] = a->m->joint[i].home_rad;
        }
        return app_ctl_move_joints(a, home, "home", src);
    }
    default:
        snprintf(why, sizeof why, "unknown operator command %d from %s", (int)cmd, src);
        push_fault(a, APP_FAULT_COMMAND_REFUSED, 0, why);
        return -1;
    }
    snprintf(why, sizeof why, "operator %s from %s", supervisor_event_name(ev), src);
    int rc = ev == SUP_EV_ENABLE ? app_ctl_request_enable(a, why)
                                 : app_ctl_event(a, ev, ev == SUP_EV_ESTOP ? APP_FAULT_SAFETY_ESTOP : APP_FAULT_NONE, why);
    if (rc != 0) {
        snprintf(why, sizeof why, "operator %s from %s refused in state %s: %s", supervisor_event_name(ev), src,
                 supervisor_state_name(a->sup.state), supervisor_refusal_reason(a->sup.state, ev));
        push_fault(a, APP_FAULT_COMMAND_REFUSED, 0, why);
        return -1;
    }
    if (ev == SUP_EV_IDLE) {
        a->moving = false;
        a->homing = false;
        a->queue_n = 0;
    }
    return 0;
}

double app_segment_distance(const double p[3], const double a[3], const double b[3])
{
    double ab[3], ap[3], l2 = 0, t = 0;
    for (int i = 0; i < 3; i++) {
        ab[i] = b[i] - a[i];
        ap[i] = p[i] - a[i];
        l2 += ab[i] * ab[i];
        t += ap[i] * ab[i];
    }
    t = l2 > 0 ? t / l2 : 0;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    double d2 = 0;
    for (int i = 0; i < 3; i++) {
        double e = p[i] - (a[i] + t * ab[i]);
        d2 += e * e;
    }
    return sqrt(d2);
}

double app_reach_radius_m(const chain_model_t *m)
{
    double r = 0;
    for (int i = 0; i < m->n_joints; i++) {
        double a = r_to_double(m->joint[i].a_m), d = r_to_double(m->joint[i].d_m);
        r += sqrt(a * a + d * d);
    }
    double t = 0;
    for (int i = 0; i < 3; i++) {
        t += r_to_double(m->tool.p.x[i]) * r_to_double(m->tool.p.x[i]);
    }
    return r + sqrt(t);
}

frame_t app_frame_from_quat(const double p[3], const double q[4])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double n = sqrt(w * w + x * x + y * y + z * z);
    w /= n;
    x /= n;
    y /= n;
    z /= n;
    double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                      {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                      {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    frame_t f;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            f.R.m[i][j] = r_from_double(R[i][j]);
        }
        f.p.x[i] = r_from_double(p[i]);
    }
    return f;
}

/* The goal's own copy of the redundancy parameters: scheme, fixed joint and forced policies. */
static void goal_params(const app_ctl_t *a, const app_goal_t *g, redundancy_params_t *gp)
{
    *gp = a->p.rp;
    gp->scheme = g->loop == APP_LOOP_OPEN ? SCHEME_OPEN_LOOP : SCHEME_CLOSED_LOOP;
    if (g->fixed_joint > 0) {
        gp->fixed_joint = g->fixed_joint;
    }
    if (g->policy == APP_POLICY_HIERARCHY) {
        gp->mode = HIER_MODE_RULE;
    } else if (g->policy == APP_POLICY_REGIONS) {
        gp->mode = HIER_MODE_GEOMETRIC;
    }
    int forced = strategy_policy_strategy(g->policy); /* the strategy the policy forces, from the table */
    if (g->policy == APP_POLICY_SINE) {
        gp->explicit_amplitude_rad = r_from_double(g->sine_amplitude_rad);
        gp->explicit_frequency_hz = r_from_double(g->sine_period_s > 0 ? 1.0 / g->sine_period_s : 0.0);
    }
    if (forced >= 0) {
        /* one strategy decides: the other tiers never trigger, and its rate is its own (the path scaling
         * alone keeps the limits, as in the paper's policies) */
        gp->mode = HIER_MODE_RULE;
        gp->free_strategy = forced;
        gp->feasible_rates = false;
        for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
            gp->torque_freeing_max_nm[i] = R(1000.0);
        }
        gp->torque_band_nm = R_ZERO;
        gp->proximity_margin_m = R(1e-5); /* no proximities are passed to forced policies */
        gp->proximity_band_m = R_ZERO;
        gp->sjvem_velocity_frac = R(1000.0);
        gp->sjvem_velocity_band_frac = R_ZERO;
        gp->sjvem_det_threshold = R(2e-6); /* the smallest positive value every scalar build holds */
        gp->sjvem_det_band = R_ZERO;
        gp->mjac_margin_rad = R_ZERO;
        gp->mjac_band_rad = R_ZERO;
        gp->escape_enable = false;
    }
}

static int start_goal(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len);
static int admission_begin(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len);
static int admission_run(app_ctl_t *a, uint32_t budget, char *reason, size_t len);
static int prepare_line(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len);

static int refuse(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len, const char *why)
{
    snprintf(reason, len, "goal %d refused: %s", (int)g->goal_id, why);
    a->met.goals_refused++;
    a->verdict_id = g->goal_id;
    a->verdict_accepted = false;
    snprintf(a->verdict_reason, sizeof a->verdict_reason, "%s", reason);
    app_fault_event_t *f = NULL;
    if (a->faults_n < APP_MAX_TRANSITIONS) {
        f = &a->faults[a->faults_n++];
        f->cycle = a->cycle;
        f->code = APP_FAULT_GOAL_REFUSED;
        f->severity = 1;
        f->goal_id = g->goal_id;
        snprintf(f->text, sizeof f->text, "%s", reason);
    }
    return -1;
}

static void cancel_queue(app_ctl_t *a, const char *by);
static void cancel_admission(app_ctl_t *a, const char *by);

int app_ctl_move_joints(app_ctl_t *a, const real_t *q, const char *what, const char *src)
{
    char why[APP_REASON_LEN];
    if (!supervisor_output(&a->sup).torque_enabled) {
        snprintf(why, sizeof why, "%s from %s refused: torque is off (state %s)", what, src,
                 supervisor_state_name(a->sup.state));
        push_fault(a, APP_FAULT_COMMAND_REFUSED, 0, why);
        return -1;
    }
    if (traj_joint_move(&a->traj, a->m, a->q_sp, q, r_from_double(a->p.loop.home_vel_frac),
                        r_from_double(a->p.loop.home_vel_frac)) != TRAJ_OK) {
        snprintf(why, sizeof why, "%s from %s refused: no joint move there (limits?)", what, src);
        push_fault(a, APP_FAULT_COMMAND_REFUSED, 0, why);
        return -1;
    }
    snprintf(why, sizeof why, "%s (joint move) from %s", what, src);
    if (a->sup.state == SUP_HOLD && app_ctl_event(a, SUP_EV_GOAL, APP_FAULT_NONE, why) != 0) {
        return -1;
    }
    a->homing = true;
    a->moving = false;
    a->settling = false;
    cancel_queue(a, what);
    cancel_admission(a, what);
    a->home_t_s = 0;
    return 0;
}

/* Where the next line would start: the last queued line's target (a queued hold has none: holds are
 * never queued, see app_ctl_submit_goal), else the running line's end, else the set-point's pose. */
static void next_start(const app_ctl_t *a, double p[3])
{
    for (int k = a->queue_n - 1; k >= 0; k--) {
        if (!a->queue[k].hold) {
            memcpy(p, a->queue[k].target_m, sizeof(double) * 3);
            return;
        }
    }
    if (a->moving) {
        memcpy(p, a->line_p1, sizeof(double) * 3);
        return;
    }
    frame_t tool;
    if (kinematics_fk(a->m, a->q_sp, &tool) == KIN_OK) {
        for (int i = 0; i < 3; i++) {
            p[i] = r_to_double(tool.p.x[i]);
        }
    }
}

/* Ends the admission under way (if any) as refused, naming who cancelled it (by). */
static void cancel_admission(app_ctl_t *a, const char *by)
{
    if (!a->admitting) {
        return;
    }
    a->admitting = false;
    char why[APP_REASON_LEN], reason[APP_REASON_LEN];
    snprintf(why, sizeof why, "admission cancelled by %.120s", by);
    (void)refuse(a, &a->adm_goal, reason, sizeof reason, why);
}

/* Drops every queued goal, recording their ids and who cancelled them (by) as an info fault. */
static void cancel_queue(app_ctl_t *a, const char *by)
{
    if (a->queue_n == 0) {
        return;
    }
    char why[APP_REASON_LEN];
    int off = snprintf(why, sizeof why, "%s cancelled queued goal(s)", by);
    for (int k = 0; k < a->queue_n && off > 0 && (size_t)off < sizeof why; k++) {
        off += snprintf(why + off, sizeof why - (size_t)off, " %d", (int)a->queue[k].goal_id);
    }
    push_fault(a, APP_FAULT_COMMAND_REFUSED, 0, why);
    a->met.goals_cancelled += (uint64_t)a->queue_n;
    a->queue_n = 0;
}

/*
 * A hold stops what runs now, not after it: the running line or joint move ends this cycle with the
 * set-point where it is (zero set-point velocity; the servo brakes the arm), every queued goal is
 * cancelled (recorded, with their ids), and the arm holds there (state HOLD) until the next goal.
 */
static int hold_now(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len)
{
    char why[APP_REASON_LEN];
    snprintf(why, sizeof why, "hold (goal %d)", (int)g->goal_id);
    cancel_queue(a, why);
    bool was_moving = a->moving || a->homing || a->admitting;
    cancel_admission(a, "a hold");
    a->moving = false;
    a->homing = false;
    a->settling = false;
    memcpy(a->q_hold, a->q_sp, sizeof a->q_hold);
    memset(a->qd_sp, 0, sizeof a->qd_sp);
    snprintf(why, sizeof why, "goal %d: hold at the current set-point%s", (int)g->goal_id,
             was_moving ? " (motion stopped)" : "");
    if (a->sup.state == SUP_ACTIVE) {
        app_ctl_event(a, SUP_EV_GOAL_DONE, APP_FAULT_NONE, why);
    }
    snprintf(reason, len, "%s", why);
    return 0;
}

int app_ctl_post_goal(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len)
{
    char why[APP_REASON_LEN];
    /* the state-free checks against the one set of goal limits (goal_config.h) */
    goal_request_t rq = {g->hold, g->has_start, g->start_m, g->target_m, g->has_orientation ? g->target_quat_wxyz : NULL,
                         g->speed_m_s, g->angular_speed_rad_s, g->fixed_joint, a->n, g->policy == APP_POLICY_SINE,
                         g->sine_amplitude_rad, g->sine_period_s};
    if (goal_check_request(&a->p.goal, &rq, why, sizeof why) != 0) {
        return refuse(a, g, reason, len, why);
    }
    if (strategy_policy_name(g->policy) == NULL) {
        snprintf(why, sizeof why, "unknown policy %d", g->policy);
        return refuse(a, g, reason, len, why);
    }
    if (g->policy == APP_POLICY_REGIONS && a->p.rp.n_regions == 0) {
        return refuse(a, g, reason, len, "regions policy but the controller config has no regions");
    }
    sup_state_t st = a->sup.state;
    if (st != SUP_HOLD && st != SUP_ACTIVE) {
        snprintf(why, sizeof why, "state %s does not accept goals (enable first)", supervisor_state_name(st));
        return refuse(a, g, reason, len, why);
    }
    if (g->hold) {
        return hold_now(a, g, reason, len);
    }
    if (a->homing) {
        return refuse(a, g, reason, len, "homing in progress");
    }
    double p0[3] = {0, 0, 0};
    {
        if (g->target_m[2] < a->p.loop.workspace_z_min_m) {
            snprintf(why, sizeof why, "target z = %.4g m below the workspace floor %.3f m", g->target_m[2],
                     a->p.loop.workspace_z_min_m);
            return refuse(a, g, reason, len, why);
        }
        next_start(a, p0);
        if (g->has_start) {
            double d = sqrt((g->start_m[0] - p0[0]) * (g->start_m[0] - p0[0]) +
                            (g->start_m[1] - p0[1]) * (g->start_m[1] - p0[1]) +
                            (g->start_m[2] - p0[2]) * (g->start_m[2] - p0[2]));
            if (d > a->p.goal.start_tolerance_m) {
                snprintf(why, sizeof why, "line start is %.1f mm from the current set-point (tolerance %.1f mm)",
                         d * 1e3, a->p.goal.start_tolerance_m * 1e3);
                return refuse(a, g, reason, len, why);
            }
            memcpy(p0, g->start_m, sizeof p0);
        }
    }
    /* Bounded before any IK: nothing beyond the chain's reach sphere (an upper bound: every link's
     * length plus the tool's, around the base origin) and no line over line_length_max_m (at most
     * APP_REACH_MAX_STEPS steps, app_ctl_init) is admitted, so an admission's work is bounded for any
     * finite goal. */
    double reach = app_reach_radius_m(a->m), dist = 0, len_m = 0;
    for (int i = 0; i < 3; i++) {
        double d = g->target_m[i] - r_to_double(a->m->base.p.x[i]);
        dist += d * d;
        len_m += (g->target_m[i] - p0[i]) * (g->target_m[i] - p0[i]);
    }
    dist = sqrt(dist);
    len_m = sqrt(len_m);
    if (!(dist <= reach)) {
        snprintf(why, sizeof why, "target is %.3g m from the base, beyond the arm's reach of %.3f m: out of reach",
                 dist, reach);
        return refuse(a, g, reason, len, why);
    }
    if (!(len_m <= a->p.goal.line_length_max_m)) {
        snprintf(why, sizeof why, "line of %.3g m is out of the workspace (over %.3g m)", len_m,
                 a->p.goal.line_length_max_m);
        return refuse(a, g, reason, len, why);
    }
    if (a->moving || a->admitting) {
        if (a->queue_n >= APP_GOAL_QUEUE) {
            return refuse(a, g, reason, len, "goal queue full");
        }
        /* admitted (reach, limits) when it is next, from where the arm then really is */
        a->queue[a->queue_n++] = *g;
        snprintf(reason, len, "goal %d queued", (int)g->goal_id);
        return 0;
    }
    return admission_begin(a, g, reason, len);
}

int app_ctl_submit_goal(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len)
{
    int r = app_ctl_post_goal(a, g, reason, len);
    if (r != 0 || !a->admitting || a->adm_goal.goal_id != g->goal_id) {
        return r;
    }
    for (;;) {
        int k = admission_run(a, UINT32_MAX, reason, len);
        if (k != 1) {
            return k;
        }
    }
}

/* The admission's stages: reach, then (policy fixed) the joint path's limits, then the motion. */
enum { ADM_STAGE_REACH = 0, ADM_STAGE_LIMITS = 1 };

static int admission_begin(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len)
{
    frame_t from;
    if (kinematics_fk(a->m, a->q_sp, &from) != KIN_OK) {
        return refuse(a, g, reason, len, "kinematics of the set-point failed");
    }
    vec3_t p1 = vec3_make(r_from_double(g->target_m[0]), r_from_double(g->target_m[1]), r_from_double(g->target_m[2]));
    admission_reach_begin(&a->adm, a->m, a->q_sp, from.p, p1, R(APP_REACH_STEP_M), R(1e-5));
    if (a->adm.status == ADM_BAD_INPUT) {
        return refuse(a, g, reason, len, "the line is out of the workspace");
    }
    a->admitting = true;
    a->adm_goal = *g;
    a->adm_stage = ADM_STAGE_REACH;
    a->adm_cycles = 0;
    a->met.admission_ik_iterations_last = 0;
    snprintf(reason, len, "goal %d admitting", (int)g->goal_id);
    return 0;
}

/* The next queued goal, if any and nothing moves, starts its admission (a refusal is recorded). */
static void admit_next(app_ctl_t *a)
{
    while (!a->admitting && !a->moving && a->queue_n > 0) {
        app_goal_t g = a->queue[0];
        memmove(a->queue, a->queue + 1, sizeof(app_goal_t) * (size_t)(a->queue_n - 1));
        a->queue_n--;
        char reason[APP_REASON_LEN];
        (void)admission_begin(a, &g, reason, sizeof reason);
    }
}

/*
 * Runs the admission for at most budget units of work. 1: not done yet; 0: admitted and the
 * motion started; -1: refused (recorded, nothing moved).
 */
static int admission_run(app_ctl_t *a, uint32_t budget, char *reason, size_t len)
{
    const app_goal_t *g = &a->adm_goal;
    char why[APP_REASON_LEN];
    admission_status_t st = admission_step(&a->adm, a->m, &a->traj, budget);
    a->met.admission_ik_iterations_last = a->adm.work;
    if (st == ADM_PENDING) {
        return 1;
    }
    a->admitting = false;
    if (st == ADM_OUT_OF_REACH) {
        snprintf(why, sizeof why, "point (%.3f, %.3f, %.3f) m of the line is out of reach",
                 r_to_double(a->adm.fail_point.x[0]), r_to_double(a->adm.fail_point.x[1]),
                 r_to_double(a->adm.fail_point.x[2]));
    } else if (st == ADM_LIMIT) {
        const chain_joint_t *j = &a->m->joint[a->adm.fail_joint - 1];
        snprintf(why, sizeof why,
                 "joint %d would run into its %s limit %.3f rad (margin %.3f) at (%.3f, %.3f, %.3f) m of the line, "
                 "joint %d held",
                 a->adm.fail_joint, a->adm.fail_upper ? "upper" : "lower",
                 r_to_double(a->adm.fail_upper ? j->q_max_rad : j->q_min_rad),
                 r_to_double(a->adm_gp.limit_position_margin_rad), r_to_double(a->adm.fail_point.x[0]),
                 r_to_double(a->adm.fail_point.x[1]), r_to_double(a->adm.fail_point.x[2]), a->adm_gp.fixed_joint);
    } else if (st != ADM_OK) {
        snprintf(why, sizeof why, "admission failed (bad input)");
    }
    if (st != ADM_OK) {
        int r = refuse(a, g, reason, len, why);
        admit_next(a);
        return r;
    }
    if (a->adm_stage == ADM_STAGE_REACH) {
        int r = prepare_line(a, g, reason, len);
        if (r != 0) {
            admit_next(a);
            return r;
        }
        if (g->policy == APP_POLICY_FIXED && a->adm_gp.task_dim + 1 == a->n) {
            admission_limits_begin(&a->adm, a->m, a->q_sp, a->adm_gp.fixed_joint, a->adm_gp.task_dim,
                                   a->adm_gp.limit_position_margin_rad, APP_LIMIT_SAMPLES);
            a->adm_stage = ADM_STAGE_LIMITS;
            a->admitting = true;
            return 1;
        }
    }
    return start_goal(a, g, reason, len);
}

/* The goal's parameters and trajectory from the current set-point (a->adm_gp, a->traj). */
static int prepare_line(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len)
{
    frame_t from;
    if (kinematics_fk(a->m, a->q_sp, &from) != KIN_OK) {
        return refuse(a, g, reason, len, "kinematics of the set-point failed");
    }
    redundancy_params_t gp;
    goal_params(a, g, &gp);
    if (redundancy_params_check(a->m, &gp) != RED_OK) {
        return refuse(a, g, reason, len, "controller parameters do not fit the goal (fixed joint?)");
    }
    frame_t to = from;
    bool position_only = gp.task_dim < 6;
    if (g->has_orientation) {
        to = app_frame_from_quat(g->target_m, g->target_quat_wxyz);
    }
    for (int i = 0; i < 3; i++) {
        to.p.x[i] = r_from_double(g->target_m[i]);
    }
    traj_error_t te = traj_line(&a->traj, &from, &to, r_from_double(g->speed_m_s),
                                r_from_double(a->p.loop.line_accel_m_s2),
                                r_from_double(goal_angular_speed_rad_s(&a->p.goal, g->angular_speed_rad_s)),
                                r_from_double(a->p.loop.line_angular_accel_rad_s2), position_only);
    if (te != TRAJ_OK) {
        char why[96];
        snprintf(why, sizeof why, "no trajectory: %s", traj_strerror(te));
        return refuse(a, g, reason, len, why);
    }
    double dur_s = r_to_double(traj_duration(&a->traj));
    if (!(dur_s >= 0 && dur_s <= a->p.goal.duration_max_s)) {
        char why[APP_REASON_LEN];
        snprintf(why, sizeof why, "the line would take %.3g s, over the %.0f s a goal may take", dur_s,
                 a->p.goal.duration_max_s);
        return refuse(a, g, reason, len, why);
    }
    a->adm_gp = gp;
    a->adm_from = from;
    return 0;
}

/* Starts the admitted line (a->adm_gp, a->traj, a->adm_from). */
static int start_goal(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len)
{
    char why[APP_REASON_LEN];
    const frame_t *from = &a->adm_from;
    snprintf(why, sizeof why, "goal %d accepted: line at %.4g m/s, %s loop, policy %d, fixed joint %d",
             (int)g->goal_id, g->speed_m_s, g->loop == APP_LOOP_OPEN ? "open" : "closed", g->policy,
             a->adm_gp.fixed_joint);
    if (a->sup.state == SUP_HOLD) {
        if (app_ctl_event(a, SUP_EV_GOAL, APP_FAULT_NONE, why) != 0) {
            return refuse(a, g, reason, len, "the state machine refused the goal");
        }
    }
    a->gp = a->adm_gp;
    a->goal = *g;
    for (int i = 0; i < 3; i++) {
        a->line_p0[i] = r_to_double(from->p.x[i]);
        a->line_p1[i] = g->target_m[i];
    }
    redundancy_reset(&a->rst, a->m, a->q_sp);
    a->moving = true;
    a->settling = false;
    a->settle_s = 0;
    a->verdict_id = g->goal_id;
    a->verdict_accepted = true;
    snprintf(a->verdict_reason, sizeof a->verdict_reason, "%s", why);
    snprintf(reason, len, "%s", why);
    return 0;
}

app_verdict_t app_ctl_goal_verdict(const app_ctl_t *a, int32_t goal_id, char *reason, size_t len)
{
    bool waiting = a->admitting && a->adm_goal.goal_id == goal_id;
    for (int k = 0; !waiting && k < a->queue_n; k++) {
        waiting = a->queue[k].goal_id == goal_id;
    }
    if (waiting) {
        snprintf(reason, len, "goal %d admitting", (int)goal_id);
        return APP_VERDICT_PENDING;
    }
    if (a->verdict_id != goal_id) {
        snprintf(reason, len, "goal %d: no verdict (not posted, or another goal's came since)", (int)goal_id);
        return APP_VERDICT_UNKNOWN;
    }
    snprintf(reason, len, "%s", a->verdict_reason);
    return a->verdict_accepted ? APP_VERDICT_ACCEPTED : APP_VERDICT_REFUSED;
}

void app_ctl_refuse(app_ctl_t *a, const char *text) { push_fault(a, APP_FAULT_COMMAND_REFUSED, 0, text); }

void app_ctl_set_proximities(app_ctl_t *a, const proximity_t *p, int n)
{
    a->n_prox = n < 0 ? 0 : (n > STRATEGY_MAX_PROXIMITIES ? STRATEGY_MAX_PROXIMITIES : n);
    for (int i = 0; i < a->n_prox; i++) {
        a->prox[i] = p[i];
    }
}

const kin_state_t *app_ctl_measured_kinematics(const app_ctl_t *a) { return a->ks_ok ? &a->ks : NULL; }

bool app_ctl_idle_motion(const app_ctl_t *a)
{
    return !a->moving && !a->homing && !a->admitting && a->queue_n == 0;
}

static void goal_done(app_ctl_t *a)
{
    a->met.goals_done++;
    a->moving = false;
    memcpy(a->q_hold, a->q_sp, sizeof a->q_hold);
    memset(a->qd_sp, 0, sizeof a->qd_sp);
    char why[APP_REASON_LEN];
    snprintf(why, sizeof why, "goal %d done", (int)a->goal.goal_id);
    app_ctl_event(a, SUP_EV_GOAL_DONE, APP_FAULT_NONE, why);
    admit_next(a);
}

/* The arm's kinetic energy T = ½Σ m_i|v_ci|² + ½Σ I_rotor,i q̇_i² (J) at the joint rates qd (IEO's T:
 * link-COM translation and the reflected rotor inertias, strategy/ieo.c). */
static double kinetic_energy(const chain_model_t *m, const kin_state_t *ks, const real_t *qd)
{
    vec3_t w[CHAIN_MAX_JOINTS + 1];
    vec3_t vo[CHAIN_MAX_JOINTS + 1];
    kinematics_link_velocities(ks, qd, w, vo);
    double t = 0;
    for (int i = 1; i <= m->n_joints; i++) {
        vec3_t r = vec3_sub(dynamics_link_com(m, ks, i), ks->frame[i].p);
        vec3_t v = vec3_add(vo[i], vec3_cross(w[i], r));
        t += r_to_double(m->joint[i - 1].mass_kg) * r_to_double(vec3_dot(v, v)) +
             r_to_double(m->joint[i - 1].rotor_inertia_kgm2) * r_to_double(qd[i - 1]) * r_to_double(qd[i - 1]);
    }
    return 0.5 * t;
}

static void update_metrics(app_ctl_t *a, bool active, const kin_state_t *ks)
{
    app_metrics_t *mt = &a->met;
    mt->cycles++;
    double vr = 0;
    int vj = 0;
    double margin = 1e9;
    int mj = 0;
    double tr = 0;
    for (int i = 0; i < a->n; i++) {
        const chain_joint_t *j = &a->m->joint[i];
        double r = fabs(r_to_double(a->qd[i])) / r_to_double(j->qd_max_rad_s);
        if (r > vr) {
            vr = r;
            vj = i + 1;
        }
        double q = r_to_double(a->q[i]);
        double mg = fmin(q - r_to_double(j->q_min_rad), r_to_double(j->q_max_rad) - q);
        if (mg < margin) {
            margin = mg;
            mj = i + 1;
        }
        tr = fmax(tr, fabs(r_to_double(a->tau[i])) / r_to_double(j->tau_max_nm));
    }
    if (!supervisor_output(&a->sup).torque_enabled) {
        return;
    }
    if (vr > mt->max_joint_velocity_ratio) {
        mt->max_joint_velocity_ratio = vr;
        mt->max_velocity_joint = vj;
    }
    if (margin < mt->min_joint_limit_margin_rad) {
        mt->min_joint_limit_margin_rad = margin;
        mt->min_margin_joint = mj;
    }
    mt->torque_max_ratio = fmax(mt->torque_max_ratio, tr);
    if (a->tau_ext_valid) {
        for (int i = 0; i < a->n; i++) {
            double t = fabs(r_to_double(a->tau_ext[i]));
            if (t > mt->ext_torque_max_nm) {
                mt->ext_torque_max_nm = t;
                mt->ext_torque_max_joint = i + 1;
            }
        }
    }
    if (!active || !a->tm_valid) {
        return;
    }
    mt->active_cycles++;
    if (a->tau_ext_valid) {
        for (int i = 0; i < a->n; i++) {
            mt->ext_torque_line_max_nm = fmax(mt->ext_torque_line_max_nm, fabs(r_to_double(a->tau_ext[i])));
        }
    }
    const redundancy_telemetry_t *tm = &a->tm;
    mt->line_cycles++;
    if (ks != NULL) {
        double ke = kinetic_energy(a->m, ks, a->qd);
        mt->potential_energy_sum_j += r_to_double(dynamics_potential_energy(a->m, ks));
        mt->kinetic_energy_sum_j += ke;
        mt->kinetic_energy_max_j = fmax(mt->kinetic_energy_max_j, ke);
        mt->energy_cycles++;
    }
    mt->hier_solves_sum += (uint64_t)(tm->hier.solves > 0 ? tm->hier.solves : 0);
    mt->hier_kin_passes_sum += (uint64_t)(tm->hier.kinematics_passes > 0 ? tm->hier.kinematics_passes : 0);
    mt->path_sq_sum_m2 += a->path_err_m * a->path_err_m;
    mt->path_max_m = fmax(mt->path_max_m, a->path_err_m);
    mt->track_max_m = fmax(mt->track_max_m, a->track_err_m);
    if (a->gp.task_dim == 6) {
        mt->orientation_max_rad = fmax(mt->orientation_max_rad, r_to_double(tm->rot_error_rad));
    }
    mt->min_manipulability = fmin(mt->min_manipulability, r_to_double(tm->manipulability));
    mt->min_det_square = fmin(mt->min_det_square, fabs(r_to_double(tm->det_square)));
    int cls = (int)tm->sing_class;
    if (cls >= 0 && cls < 3) {
        mt->class_cycles[cls]++;
        if (cls != a->last_class) {
            mt->class_events[cls]++;
        }
        a->last_class = cls;
    }
    if (tm->hier.rule == HIER_RULE_FCC_TORQUE && mt->fcc_torque_first_t_s < 0) {
        mt->fcc_torque_first_t_s = a->t_s;
    }
    if (tm->hier.rule == HIER_RULE_FCC_PROXIMITY && mt->fcc_proximity_first_t_s < 0) {
        mt->fcc_proximity_first_t_s = a->t_s;
    }
    int act = tm->hier.active;
    if (act >= 0 && act < STRATEGY_MAX) {
        mt->strategy_cycles[act]++;
    }
    double scale = r_to_double(tm->path_scale);
    if (scale < 0.999999) {
        mt->scaled_cycles++;
    }
    mt->min_path_scale = fmin(mt->min_path_scale, scale);
    mt->max_theta_pre_rate_rad_s = fmax(mt->max_theta_pre_rate_rad_s, fabs(r_to_double(tm->theta_pre_rate_rad_s)));
    double jump = 0, qr = 0;
    for (int i = 0; i < a->n; i++) {
        jump = fmax(jump, fabs(r_to_double(a->qd_sp[i]) - r_to_double(a->qd_sp_prev[i])));
        qr = fmax(qr, fabs(r_to_double(a->qd_sp[i])) / r_to_double(a->m->joint[i].qd_max_rad_s));
    }
    mt->max_qd_cmd_ratio = fmax(mt->max_qd_cmd_ratio, qr);
    /* what the path would have needed without the path scaling α (the blow-up near a singularity) */
    mt->max_unscaled_velocity_ratio =
        fmax(mt->max_unscaled_velocity_ratio, scale > 1e-3 ? qr / scale : (qr > 0 ? 1e3 : mt->max_unscaled_velocity_ratio));
    mt->velocity_jump_max_rad_s = fmax(mt->velocity_jump_max_rad_s, jump);
    double wmax = 0;
    for (int s = 0; s < STRATEGY_MAX; s++) {
        wmax = fmax(wmax, r_to_double(tm->hier.weight[s]));
    }
    if (wmax < 0.999) {
        mt->border_cycles++;
        mt->velocity_jump_border_rad_s = fmax(mt->velocity_jump_border_rad_s, jump);
    }
}

void app_ctl_set_proximity_source(app_ctl_t *a, app_proximity_fn fn, void *ctx)
{
    a->prox_fn = fn;
    a->prox_ctx = ctx;
    a->n_prox = 0;
}

void app_ctl_set_cycle_time(app_ctl_t *a, double dt_s)
{
    a->dt_meas_s = isfinite(dt_s) && dt_s > 0 ? dt_s : 0;
}

void app_ctl_set_safety(app_ctl_t *a, app_safety_t s, const char *text)
{
    a->safety_in = s;
    a->safety_now = s;
    snprintf(a->safety_text, sizeof a->safety_text, "%s", text ? text : "safety module");
}

/* The measurements in: the span of this cycle, the velocity estimate, the kinematics (ks) and the
 * gravity torques. Returns whether the kinematics are valid; *dt_out is the span (s). */
static bool cycle_measure(app_ctl_t *a, const real_t *q_meas, kin_state_t *ks, double *dt_out)
{
    int n = a->n;
    /* the time this cycle's measurement really spans: a host stall makes it several periods */
    double dt = a->dt_s;
    if (a->dt_meas_s > 0) {
        dt = fmax(0.25 * a->dt_s, a->dt_meas_s);
        a->dt_meas_s = 0;
    }
    a->t_s += dt;
    memcpy(a->q, q_meas, sizeof(real_t) * (size_t)n);
    const real_t *qd = velocity_filter_update_dt(&a->vf, a->q, r_from_double(dt));
    memcpy(a->qd, qd, sizeof(real_t) * (size_t)n);
    (void)mobs_input_rate(&a->obs_in, a->q, r_from_double(dt));
    memcpy(a->qd_sp_prev, a->qd_sp, sizeof a->qd_sp_prev);
    a->tm_valid = false;

    bool kin_ok = kinematics_compute(a->m, a->q, KIN_REF_TOOL, ks) == KIN_OK;
    if (kin_ok) {
        dynamics_gravity_torques(a->m, ks, a->tau_g);
        for (int i = 0; i < 3; i++) {
            a->tool_p[i] = r_to_double(ks->tool.p.x[i]);
        }
    }
    /* τ̂_ext from the torques applied during the last period (last cycle's command); the integral
     * restarts whenever they were not (torque off) or the period was not the observer's (a stall) */
    a->tau_ext_valid = false;
    /* the momentum p = M·q̇ is built from the observer's own filtered rate, which lags q̇ by its
     * low-pass: the known torques it is integrated against go through the same low-pass, so the lag
     * cancels instead of reading as an external torque whenever the arm accelerates (mobs_input_t) */
    if (kin_ok && a->torque_was_on && dt <= 1.5 * a->dt_s &&
        mobs_update_aligned(&a->obs, &a->obs_in, a->m, ks, a->tau, a->tau_ext) == MOBS_OK) {
        a->tau_ext_valid = a->obs.started && a->obs_updates++ > 0;
    } else {
        mobs_reset(&a->obs);
        a->obs_updates = 0;
        memset(a->tau_ext, 0, sizeof a->tau_ext);
    }
    if (kin_ok && a->prox_fn != NULL && a->moving) {
        int np = a->prox_fn(a->prox_ctx, ks, a->prox, STRATEGY_MAX_PROXIMITIES);
        a->n_prox = np < 0 ? 0 : (np > STRATEGY_MAX_PROXIMITIES ? STRATEGY_MAX_PROXIMITIES : np);
    }
    *dt_out = dt;
    return kin_ok;
}

/* Faults from the measurements and the safety module, before anything moves. */
static void cycle_checks(app_ctl_t *a, bool link_ok, bool kin_ok, double dt)
{
    char why[APP_REASON_LEN];
    /* the safety module has braked the arm (its broadcast): the safe state at once, in this cycle */
    if (a->safety_in == APP_SAFETY_ESTOP && a->sup.state != SUP_ESTOP && a->sup.state != SUP_INIT) {
        app_ctl_event(a, SUP_EV_ESTOP, APP_FAULT_SAFETY_ESTOP, a->safety_text);
    } else if (a->safety_in == APP_SAFETY_IDLED && supervisor_output(&a->sup).torque_enabled) {
        app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_SAFETY_IDLE, a->safety_text);
    }
    a->safety_in = APP_SAFETY_OK;
    enable_step(a);
    /* checks on the measurements: faults before anything moves */
    if (!link_ok && a->sup.state != SUP_FAULT && a->sup.state != SUP_ESTOP && a->sup.state != SUP_INIT) {
        app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_CAN_LINK, "CAN link fault: pucks stopped answering");
    }
    if (!kin_ok && a->sup.state != SUP_FAULT) {
        app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_JOINT_LIMIT, "measured joint angles are not finite");
    }
    /* a stall the loop can ride through is below stall_fault_s (under the safety module's heartbeat
     * timeout); a longer one means the arm ran on stale torques for too long */
    if (dt > a->p.loop.stall_fault_s && supervisor_output(&a->sup).torque_enabled) {
        snprintf(why, sizeof why, "control loop stalled %.1f ms (more than %.1f ms)", dt * 1e3,
                 a->p.loop.stall_fault_s * 1e3);
        app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_STALL, why);
    }
    if (dt > 1.5 * a->dt_s) {
        a->met.stalls++;
        a->met.stall_max_s = fmax(a->met.stall_max_s, dt);
    }
    if (supervisor_output(&a->sup).torque_enabled) {
        for (int i = 0; i < a->n; i++) {
            const chain_joint_t *j = &a->m->joint[i];
            double q = r_to_double(a->q[i]);
            double lim = a->p.loop.limit_fault_margin_rad;
            if (q < r_to_double(j->q_min_rad) - lim || q > r_to_double(j->q_max_rad) + lim) {
                snprintf(why, sizeof why, "joint %d at %.4f rad outside its limits [%.4f, %.4f]", i + 1, q,
                         r_to_double(j->q_min_rad), r_to_double(j->q_max_rad));
                app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_JOINT_LIMIT, why);
                break;
            }
            double v = fabs(r_to_double(a->qd[i]));
            double vmax = a->p.loop.velocity_fault_frac * r_to_double(j->qd_max_rad_s);
            /* debounced: one late cycle in real time makes a one-sample spike of the estimate */
            a->vel_over[i] = v > vmax ? a->vel_over[i] + 1 : 0;
            if (a->vel_over[i] >= a->p.loop.velocity_fault_cycles) {
                snprintf(why, sizeof why, "joint %d velocity %.3f rad/s over %.3f rad/s", i + 1, v, vmax);
                app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_VELOCITY, why);
                break;
            }
        }
    }
}

/* A goal's admission: its share of the cycle, then the verdict when it is ready. */
static void cycle_admission(app_ctl_t *a)
{
    if (a->admitting) {
        if (a->sup.state != SUP_HOLD && a->sup.state != SUP_ACTIVE) {
            char why[APP_REASON_LEN];
            snprintf(why, sizeof why, "state %s", supervisor_state_name(a->sup.state));
            cancel_admission(a, why);
            cancel_queue(a, why);
        } else {
            a->adm_cycles++;
            a->met.admission_cycles_max = a->adm_cycles > a->met.admission_cycles_max ? a->adm_cycles
                                                                                      : a->met.admission_cycles_max;
            char reason[APP_REASON_LEN];
            (void)admission_run(a, a->p.loop.admission_work_per_cycle, reason, sizeof reason);
        }
    }
}

/* The operator's joint move (home), one sample further. */
static void motion_home(app_ctl_t *a, double dt)
{
    a->home_t_s += dt;
    traj_sample_t smp;
    traj_sample(&a->traj, r_from_double(a->home_t_s), &smp);
    memcpy(a->q_sp, smp.q, sizeof(real_t) * (size_t)a->n);
    memcpy(a->qd_sp, smp.qd, sizeof(real_t) * (size_t)a->n);
    if (smp.done) {
        a->homing = false;
        memcpy(a->q_hold, a->q_sp, sizeof a->q_hold);
        memset(a->qd_sp, 0, sizeof a->qd_sp);
        app_ctl_event(a, SUP_EV_GOAL_DONE, APP_FAULT_NONE, "home reached");
    }
}

/*
 * The line is at its end: done when the joints are at rest; if a joint still moves (the redundant
 * joint under a sine, Policy 2) the end pose is held and Policy 1 brings the redundant joint to rest
 * within its acceleration limit instead of stepping the set-point velocities to zero.
 */
static void line_end(app_ctl_t *a, const traj_sample_t *smp, double dt)
{
    double vmax = 0;
    for (int i = 0; i < a->n; i++) {
        vmax = fmax(vmax, fabs(r_to_double(a->qd_sp[i])));
    }
    if (a->settling) {
        a->settle_s += dt;
    }
    if ((a->settling && vmax < 5e-3) || (!a->settling && vmax < 2e-2) || a->settle_s > 2.0) {
        a->settling = false;
        goal_done(a);
    } else if (!a->settling) {
        /* The line is done but a joint still moves (the redundant joint under a sine, Policy 2):
         * hold the end pose and let Policy 1 bring the redundant joint to rest within its
         * acceleration limit instead of stepping the set-point velocities to zero. */
        frame_t end = smp->pose;
        if (traj_hold(&a->traj, &end, R_ZERO) == TRAJ_OK) {
            app_goal_t g = a->goal;
            g.policy = APP_POLICY_FIXED;
            goal_params(a, &g, &a->gp);
            a->settling = true;
            a->settle_s = 0;
        } else {
            goal_done(a);
        }
    }
}

/* One step of the running line (redundancy resolution, tracking check, its end). Returns whether
 * the line produced this cycle's set-points. */
static bool motion_line(app_ctl_t *a, double dt)
{
    char why[APP_REASON_LEN];
    bool active_line = false;
    /* a forced policy (one strategy decides, goal_params) and the settling hold see no incidents */
    bool forced = a->settling || (a->goal.policy != APP_POLICY_HIERARCHY && a->goal.policy != APP_POLICY_REGIONS);
    redundancy_input_t in = {
        .q_meas = a->q, .ks_meas = a->ks_ok ? &a->ks : NULL, .tau_ext_nm = a->tau_ext_valid && !forced ? a->tau_ext : NULL,
        .prox = a->n_prox > 0 && !forced ? a->prox : NULL, .n_prox = forced ? 0 : a->n_prox};
    redundancy_setpoint_t sp;
    a->gp.period_s = r_from_double(dt); /* the set-point advances by the time that really passed */
    redundancy_error_t re = redundancy_step(a->m, &a->gp, &a->traj, &a->rst, &in, &sp, &a->tm);
    a->tm_valid = true;
    if (re != RED_OK) {
        a->met.solver_stops++;
        snprintf(why, sizeof why, "redundancy resolution stopped at path time %.3f s: %s",
                 r_to_double(a->rst.path_time_s), redundancy_strerror(re));
        memset(a->qd_sp, 0, sizeof a->qd_sp);
        app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_SOLVER, why);
    } else {
        memcpy(a->q_sp, sp.q, sizeof(real_t) * (size_t)a->n);
        memcpy(a->qd_sp, sp.qd, sizeof(real_t) * (size_t)a->n);
        active_line = true;
        traj_sample_t smp;
        traj_sample(&a->traj, a->rst.path_time_s, &smp);
        for (int i = 0; i < 3; i++) {
            a->desired_p[i] = r_to_double(smp.pose.p.x[i]);
        }
        double e2 = 0;
        for (int i = 0; i < 3; i++) {
            e2 += (a->desired_p[i] - a->tool_p[i]) * (a->desired_p[i] - a->tool_p[i]);
        }
        a->track_err_m = sqrt(e2);
        a->path_err_m = app_segment_distance(a->tool_p, a->line_p0, a->line_p1);
        if (a->p.loop.tracking_fault_m > 0 && a->track_err_m > a->p.loop.tracking_fault_m) {
            snprintf(why, sizeof why, "tracking error %.1f mm over %.1f mm", a->track_err_m * 1e3,
                     a->p.loop.tracking_fault_m * 1e3);
            app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_TRACKING, why);
            active_line = false;
        } else if (r_ge(a->rst.path_time_s, traj_duration(&a->traj))) {
            line_end(a, &smp, dt);
        }
    }
    return active_line;
}

/* The servo torques from the set-points, or zero torque and the set-points following the arm. */
static void cycle_servo(app_ctl_t *a, bool kin_ok, app_cycle_out_t *out)
{
    sup_output_t so = supervisor_output(&a->sup);
    out->torque_enabled = so.torque_enabled;
    out->pucks_idle = so.pucks_idle && !(a->enable_pending && a->sup.state == SUP_IDLE);
    if (so.torque_enabled) {
        int sat = servo_update(&a->servo, a->q_sp, a->qd_sp, a->q, a->qd, kin_ok ? a->tau_g : NULL, NULL, a->tau);
        if (sat > 0) {
            a->met.saturated_cycles++;
        }
        /* enable's ease-in: the torque limit of every joint grows linearly from zero to tau_max over
         * torque_ramp_s, so no torque (a saturated one least) is applied at once, and the gravity
         * compensation is in as soon as the limit passes it */
        a->ramp_t_s += a->dt_s;
        if (a->ramp_t_s < a->p.loop.torque_ramp_s) {
            real_t k = r_from_double(a->ramp_t_s / a->p.loop.torque_ramp_s);
            for (int i = 0; i < a->n; i++) {
                real_t lim = r_mul(a->p.gains.tau_max_nm[i], k);
                a->tau[i] = r_gt(a->tau[i], lim) ? lim : (r_lt(a->tau[i], r_neg(lim)) ? r_neg(lim) : a->tau[i]);
            }
        }
    } else {
        memset(a->tau, 0, sizeof a->tau);
        memcpy(a->q_sp, a->q, sizeof a->q_sp);
        memcpy(a->q_hold, a->q, sizeof a->q_hold);
        memset(a->qd_sp, 0, sizeof a->qd_sp);
        servo_reset(&a->servo);
    }
    memcpy(out->tau_nm, a->tau, sizeof out->tau_nm);
    a->torque_was_on = so.torque_enabled;
}

void app_ctl_cycle(app_ctl_t *a, const real_t *q_meas, bool link_ok, app_cycle_out_t *out)
{
    a->cycle++;
    double dt = a->dt_s;
    bool kin_ok = cycle_measure(a, q_meas, &a->ks, &dt);
    a->ks_ok = kin_ok;
    cycle_checks(a, link_ok, kin_ok, dt);
    cycle_admission(a);
    sup_output_t so = supervisor_output(&a->sup);
    bool active_line = false;
    if (so.trajectory_enabled && a->homing) {
        motion_home(a, dt);
    } else if (so.trajectory_enabled && a->moving) {
        active_line = motion_line(a, dt);
    } else if (so.torque_enabled) {
        if (a->ramp_t_s < a->p.loop.torque_ramp_s && a->sup.state == SUP_HOLD) {
            /* still easing in: the hold point follows the arm (damping and gravity compensation only), so no
             * spring force builds up from the sag while the torque limit is low */
            memcpy(a->q_hold, a->q, sizeof a->q_hold);
            servo_reset(&a->servo);
        }
        memcpy(a->q_sp, a->q_hold, sizeof a->q_sp);
        memset(a->qd_sp, 0, sizeof a->qd_sp);
    }
    cycle_servo(a, kin_ok, out);
    update_metrics(a, active_line && !a->settling, kin_ok ? &a->ks : NULL);
}

static void json_num(FILE *f, const char *key, double v, bool comma)
{
    if (isfinite(v)) {
        fprintf(f, "  \"%s\": %.9g%s\n", key, v, comma ? "," : "");
    } else {
        fprintf(f, "  \"%s\": null%s\n", key, comma ? "," : "");
    }
}

void app_metrics_write_json(const app_ctl_t *a, FILE *f)
{
    const app_metrics_t *m = &a->met;
    double rms = m->line_cycles ? sqrt(m->path_sq_sum_m2 / (double)m->line_cycles) : 0.0;
    json_num(f, "path_rms_mm", rms * 1e3, true);
    json_num(f, "path_max_mm", m->path_max_m * 1e3, true);
    json_num(f, "tracking_max_mm", m->track_max_m * 1e3, true);
    fprintf(f, "  \"orientation_task\": %s,\n", a->p.rp.task_dim == 6 ? "true" : "false");
    json_num(f, "orientation_max_deg", m->orientation_max_rad * 180.0 / M_PI, true);
    fprintf(f, "  \"cycles\": %llu,\n", (unsigned long long)m->cycles);
    fprintf(f, "  \"active_cycles\": %llu,\n", (unsigned long long)m->active_cycles);
    json_num(f, "max_joint_velocity_ratio", m->max_joint_velocity_ratio, true);
    fprintf(f, "  \"max_velocity_joint\": %d,\n", m->max_velocity_joint);
    json_num(f, "max_commanded_velocity_ratio", m->max_qd_cmd_ratio, true);
    json_num(f, "max_unscaled_velocity_ratio", m->max_unscaled_velocity_ratio, true);
    json_num(f, "min_joint_limit_margin_rad", m->min_joint_limit_margin_rad < 1e8 ? m->min_joint_limit_margin_rad : NAN,
             true);
    fprintf(f, "  \"min_margin_joint\": %d,\n", m->min_margin_joint);
    json_num(f, "min_manipulability", m->min_manipulability < 1e8 ? m->min_manipulability : NAN, true);
    json_num(f, "min_det_square", m->min_det_square < 1e8 ? m->min_det_square : NAN, true);
    static const char *const cls[3] = {"regular", "escapable", "inescapable"};
    fprintf(f, "  \"singularity_events\": {");
    for (int c = 0; c < 3; c++) {
        fprintf(f, "\"%s\": %llu%s", cls[c], (unsigned long long)m->class_events[c], c < 2 ? ", " : "");
    }
    fprintf(f, "},\n  \"singularity_cycles\": {");
    for (int c = 0; c < 3; c++) {
        fprintf(f, "\"%s\": %llu%s", cls[c], (unsigned long long)m->class_cycles[c], c < 2 ? ", " : "");
    }
    fprintf(f, "},\n  \"strategy_share\": {");
    bool first = true;
    for (int s = 0; s < strategy_count && s < STRATEGY_MAX; s++) {
        if (m->strategy_cycles[s] == 0) {
            continue;
        }
        fprintf(f, "%s\"%s\": %.6f", first ? "" : ", ", strategy_table[s]->name,
                m->active_cycles ? (double)m->strategy_cycles[s] / (double)m->active_cycles : 0.0);
        first = false;
    }
    fprintf(f, "},\n");
    fprintf(f, "  \"path_scaled_cycles\": %llu,\n", (unsigned long long)m->scaled_cycles);
    json_num(f, "min_path_scale", m->min_path_scale, true);
    json_num(f, "max_theta_pre_rate_rad_s", m->max_theta_pre_rate_rad_s, true);
    json_num(f, "velocity_jump_max_rad_s", m->velocity_jump_max_rad_s, true);
    json_num(f, "velocity_jump_border_rad_s", m->velocity_jump_border_rad_s, true);
    fprintf(f, "  \"border_cycles\": %llu,\n", (unsigned long long)m->border_cycles);
    double ec = m->energy_cycles ? (double)m->energy_cycles : NAN;
    json_num(f, "potential_energy_mean_j", m->potential_energy_sum_j / ec, true);
    json_num(f, "kinetic_energy_mean_j", m->kinetic_energy_sum_j / ec, true);
    json_num(f, "kinetic_energy_max_j", m->kinetic_energy_max_j, true);
    double lc = m->line_cycles ? (double)m->line_cycles : NAN;
    json_num(f, "hierarchy_solves_per_cycle", (double)m->hier_solves_sum / lc, true);
    json_num(f, "hierarchy_kinematics_passes_per_cycle", (double)m->hier_kin_passes_sum / lc, true);
    double bound = 0;
    for (int i = 0; i < a->n; i++) {
        bound = fmax(bound, r_to_double(a->p.rp.limit_accel_frac) * r_to_double(a->m->joint[i].qdd_max_rad_s2) *
                                a->dt_s);
    }
    json_num(f, "velocity_jump_bound_rad_s", bound, true);
    json_num(f, "torque_max_ratio", m->torque_max_ratio, true);
    fprintf(f, "  \"saturated_cycles\": %llu,\n", (unsigned long long)m->saturated_cycles);
    fprintf(f, "  \"goals_done\": %llu,\n", (unsigned long long)m->goals_done);
    fprintf(f, "  \"goals_refused\": %llu,\n", (unsigned long long)m->goals_refused);
    fprintf(f, "  \"goals_cancelled\": %llu,\n", (unsigned long long)m->goals_cancelled);
    fprintf(f, "  \"stalled_cycles\": %llu,\n", (unsigned long long)m->stalls);
    json_num(f, "observer_gain_1_s", a->p.observer.gain_1_s, true);
    json_num(f, "observer_velocity_omega_rad_s", a->p.observer.velocity_omega_rad_s, true);
    json_num(f, "ext_torque_max_nm", m->ext_torque_max_nm, true);
    fprintf(f, "  \"ext_torque_max_joint\": %d,\n", m->ext_torque_max_joint);
    json_num(f, "ext_torque_line_max_nm", m->ext_torque_line_max_nm, true);
    json_num(f, "fcc_torque_first_t_s", m->fcc_torque_first_t_s >= 0 ? m->fcc_torque_first_t_s : NAN, true);
    json_num(f, "fcc_proximity_first_t_s", m->fcc_proximity_first_t_s >= 0 ? m->fcc_proximity_first_t_s : NAN, true);
    json_num(f, "stall_max_ms", m->stall_max_s * 1e3, true);
    fprintf(f, "  \"admission_cycles_max\": %u,\n", (unsigned)m->admission_cycles_max);
    fprintf(f, "  \"goals_aborted\": %llu,\n", (unsigned long long)m->goals_aborted);
    fprintf(f, "  \"solver_stops\": %llu,\n", (unsigned long long)m->solver_stops);
    fprintf(f, "  \"final_state\": \"%s\"\n", supervisor_state_name(a->sup.state));
}
