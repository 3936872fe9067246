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
    }
    return "?";
}

/* libbarrett wam7w.conf joint-position PID (wam.md §5). */
static const double lb_kp[7] = {900, 2500, 600, 500, 50, 50, 8};
static const double lb_ki[7] = {2.5, 5, 2, 0.5, 0.5, 0.5, 0.1};
static const double lb_kd[7] = {10, 20, 5, 2, 0.5, 0.5, 0.05};

void app_params_default(app_params_t *p, const chain_model_t *m)
{
    memset(p, 0, sizeof *p);
    p->rate_hz = 500.0;
    p->velocity_filter_omega_rad_s = 180.0;
    p->line_accel_m_s2 = 2.0;
    p->line_angular_speed_rad_s = 1.0;
    p->line_angular_accel_rad_s2 = 4.0;
    p->home_vel_frac = 0.3;
    p->tracking_fault_m = 0.05;
    p->velocity_fault_frac = 1.5;
    p->velocity_fault_cycles = 5; /* 10 ms at 500 Hz */
    p->limit_fault_margin_rad = 0.01;
    p->start_tolerance_m = 0.01;
    p->workspace_z_min_m = -10.0;
    /* [PRJ] enable's ease-in: every joint's torque limit ramps from 0 to tau_max in 0.02 s (10 cycles at
     * 500 Hz). A trade: the light elbow falls while its limit is below its gravity torque; measured on the
     * wam4 hold (lcm-commands check), peak joint speed 2.7 % of the limit at 0.02 s, 4.0 % at 0.05 s
     * (docs/can.md "Torque mode") */
    p->torque_ramp_s = 0.02;
    /* [PRJ] the emulated pucks confirm by the next cycle (tests/hal test_torque_mode_handshake); 50 ms = 25
     * cycles at 500 Hz leaves a real bus room, and is short because pucks that did switch hold zero torque
     * (the arm unbraked) meanwhile */
    p->torque_confirm_timeout_s = 0.05;
    p->gains.n = m->n_joints;
    for (int i = 0; i < m->n_joints; i++) {
        p->gains.kp[i] = r_from_double(lb_kp[i]);
        p->gains.ki[i] = r_from_double(lb_ki[i]);
        p->gains.kd[i] = r_from_double(lb_kd[i]);
        p->gains.integral_limit_nm[i] = r_from_double(0.2 * r_to_double(m->joint[i].tau_max_nm));
        p->gains.tau_max_nm[i] = m->joint[i].tau_max_nm;
    }
    redundancy_params_default(&p->rp);
    p->rp.task_dim = m->n_joints >= 6 ? 6 : 3;
    p->rp.fixed_joint = 3;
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
                 a->pucks_torque_text, a->p.torque_ramp_s);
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
    a->p = *p;
    a->m = m;
    a->n = m->n_joints;
    if (!(p->rate_hz >= 1.0 && p->rate_hz <= 4000.0)) {
        snprintf(err, errlen, "control rate %g Hz outside 1..4000", p->rate_hz);
        return -1;
    }
    if (!(p->torque_ramp_s > 0 && p->torque_ramp_s <= 5.0) ||
        !(p->torque_confirm_timeout_s > 0 && p->torque_confirm_timeout_s <= 5.0)) {
        snprintf(err, errlen, "enable: torque ramp %g s or torque-mode confirmation timeout %g s outside (0, 5]",
                 p->torque_ramp_s, p->torque_confirm_timeout_s);
        return -1;
    }
    a->dt_s = 1.0 / p->rate_hz;
    a->p.rp.period_s = r_from_double(a->dt_s);
    if (redundancy_params_check(m, &a->p.rp) != RED_OK) {
        snprintf(err, errlen, "controller parameters do not fit robot %s (fixed joint %d, task %d)", m->name,
                 a->p.rp.fixed_joint, a->p.rp.task_dim);
        return -1;
    }
    if (!velocity_filter_init(&a->vf, a->n, r_from_double(a->dt_s), r_from_double(p->velocity_filter_omega_rad_s))) {
        snprintf(err, errlen, "bad velocity filter (omega %g rad/s)", p->velocity_filter_omega_rad_s);
        return -1;
    }
    if (!servo_init(&a->servo, &p->gains, r_from_double(a->dt_s))) {
        snprintf(err, errlen, "bad servo gains");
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

static bool finite3(const double *v)
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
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

/*
 * Is point target reachable within the joint limits (any configuration)? Position-only damped least
 * squares from seed (rad); on success seed is replaced by the solution, so a caller walking along a
 * line continues from the previous point (a solution far from the seed's branch is not searched).
 */
static bool reachable(const chain_model_t *m, real_t *seed, const double target[3])
{
    int n = m->n_joints;
    double q[CHAIN_MAX_JOINTS];
    for (int i = 0; i < n; i++) {
        q[i] = r_to_double(seed[i]);
    }
    for (int it = 0; it < 300; it++) {
        real_t qr[CHAIN_MAX_JOINTS];
        for (int i = 0; i < n; i++) {
            qr[i] = r_from_double(q[i]);
        }
        kin_state_t ks;
        if (kinematics_compute(m, qr, KIN_REF_TOOL, &ks) != KIN_OK) {
            return false;
        }
        double e[3], en = 0;
        for (int r = 0; r < 3; r++) {
            e[r] = target[r] - r_to_double(ks.tool.p.x[r]);
            en += e[r] * e[r];
        }
        if (en < 1e-10) {
            for (int i = 0; i < n; i++) {
                seed[i] = qr[i];
            }
            return true;
        }
        /* dq = Jᵀ(JJᵀ + λ²I)⁻¹e by a 3x3 Gauss elimination */
        double A[3][4];
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) {
                double s = 0;
                for (int j = 0; j < n; j++) {
                    s += r_to_double(ks.J.a[r][j]) * r_to_double(ks.J.a[c][j]);
                }
                A[r][c] = s + (r == c ? 1e-4 : 0);
            }
            A[r][3] = e[r];
        }
        for (int c = 0; c < 3; c++) {
            int piv = c;
            for (int r = c + 1; r < 3; r++) {
                if (fabs(A[r][c]) > fabs(A[piv][c])) {
                    piv = r;
                }
            }
            for (int k = 0; k < 4; k++) {
                double t = A[c][k];
                A[c][k] = A[piv][k];
                A[piv][k] = t;
            }
            for (int r = 0; r < 3; r++) {
                if (r != c) {
                    double f = A[r][c] / A[c][c];
                    for (int k = c; k < 4; k++) {
                        A[r][k] -= f * A[c][k];
                    }
                }
            }
        }
        double y[3] = {A[0][3] / A[0][0], A[1][3] / A[1][1], A[2][3] / A[2][2]};
        double smax = 0, dq[CHAIN_MAX_JOINTS];
        for (int j = 0; j < n; j++) {
            dq[j] = 0;
            for (int r = 0; r < 3; r++) {
                dq[j] += r_to_double(ks.J.a[r][j]) * y[r];
            }
            smax = fmax(smax, fabs(dq[j]));
        }
        double sc = smax > 0.2 ? 0.2 / smax : 1.0;
        for (int j = 0; j < n; j++) {
            q[j] += sc * dq[j];
            q[j] = fmin(fmax(q[j], r_to_double(m->joint[j].q_min_rad)), r_to_double(m->joint[j].q_max_rad));
        }
    }
    return false;
}

/* The goal's own copy of the redundancy parameters: scheme, fixed joint and forced policies. */
static void goal_params(const app_ctl_t *a, const app_goal_t *g, redundancy_params_t *gp)
{
    *gp = a->p.rp;
    gp->scheme = g->loop == APP_LOOP_OPEN ? SCHEME_OPEN_LOOP : SCHEME_CLOSED_LOOP;
    if (g->fixed_joint > 0) {
        gp->fixed_joint = g->fixed_joint;
    }
    const char *forced = NULL;
    switch (g->policy) {
    case APP_POLICY_HIERARCHY:
        gp->mode = HIER_MODE_RULE;
        break;
    case APP_POLICY_REGIONS:
        gp->mode = HIER_MODE_GEOMETRIC;
        break;
    case APP_POLICY_FIXED:
        forced = "hold";
        break;
    case APP_POLICY_SINE:
        forced = "explicit";
        gp->explicit_amplitude_rad = r_from_double(g->sine_amplitude_rad);
        gp->explicit_frequency_hz = r_from_double(g->sine_period_s > 0 ? 1.0 / g->sine_period_s : 0.0);
        break;
    case APP_POLICY_FCC_OA:
        forced = "fcc_oa";
        break;
    case APP_POLICY_SJVEM:
        forced = "sjvem";
        break;
    case APP_POLICY_MJAC:
        forced = "mjac";
        break;
    case APP_POLICY_IEO:
        forced = "ieo";
        break;
    default:
        break;
    }
    if (forced != NULL) {
        /* one strategy decides: the other tiers never trigger */
        gp->mode = HIER_MODE_RULE;
        gp->free_strategy = strategy_find(forced);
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

static int refuse(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len, const char *why)
{
    snprintf(reason, len, "goal %d refused: %s", (int)g->goal_id, why);
    a->met.goals_refused++;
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

/* The set-point the next goal starts from: the end of the queue, or where the arm is commanded now. */
int app_ctl_move_joints(app_ctl_t *a, const real_t *q, const char *what, const char *src)
{
    char why[APP_REASON_LEN];
    if (!supervisor_output(&a->sup).torque_enabled) {
        snprintf(why, sizeof why, "%s from %s refused: torque is off (state %s)", what, src,
                 supervisor_state_name(a->sup.state));
        push_fault(a, APP_FAULT_COMMAND_REFUSED, 0, why);
        return -1;
    }
    if (traj_joint_move(&a->traj, a->m, a->q_sp, q, r_from_double(a->p.home_vel_frac),
                        r_from_double(a->p.home_vel_frac)) != TRAJ_OK) {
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
    a->queue_n = 0;
    a->home_t_s = 0;
    return 0;
}

static void next_start(const app_ctl_t *a, double p[3])
{
    if (a->queue_n > 0) {
        memcpy(p, a->queue[a->queue_n - 1].target_m, sizeof(double) * 3);
        return;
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

static int start_goal(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len);

int app_ctl_submit_goal(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len)
{
    char why[APP_REASON_LEN];
    if (!finite3(g->target_m) || (g->has_start && !finite3(g->start_m)) || !isfinite(g->speed_m_s) ||
        !isfinite(g->sine_amplitude_rad) || !isfinite(g->sine_period_s)) {
        return refuse(a, g, reason, len, "a number is NaN or infinite");
    }
    if (g->has_orientation) {
        double n2 = 0;
        for (int i = 0; i < 4; i++) {
            if (!isfinite(g->target_quat_wxyz[i])) {
                return refuse(a, g, reason, len, "orientation is NaN or infinite");
            }
            n2 += g->target_quat_wxyz[i] * g->target_quat_wxyz[i];
        }
        if (fabs(n2 - 1.0) > 1e-3) {
            return refuse(a, g, reason, len, "orientation is not a unit quaternion");
        }
    }
    if (!g->hold && !(g->speed_m_s > 0 && g->speed_m_s <= 2.0)) {
        snprintf(why, sizeof why, "speed %g m/s outside (0, 2]", g->speed_m_s);
        return refuse(a, g, reason, len, why);
    }
    if (g->policy < 0 || g->policy >= APP_POLICY_COUNT) {
        snprintf(why, sizeof why, "unknown policy %d", g->policy);
        return refuse(a, g, reason, len, why);
    }
    if (g->fixed_joint < 0 || g->fixed_joint > a->n) {
        snprintf(why, sizeof why, "fixed joint %d outside 1..%d", g->fixed_joint, a->n);
        return refuse(a, g, reason, len, why);
    }
    if (g->policy == APP_POLICY_SINE && !(g->sine_period_s > 0)) {
        return refuse(a, g, reason, len, "sine policy needs a period > 0");
    }
    if (g->policy == APP_POLICY_REGIONS && a->p.rp.n_regions == 0) {
        return refuse(a, g, reason, len, "regions policy but the controller config has no regions");
    }
    sup_state_t st = a->sup.state;
    if (st != SUP_HOLD && st != SUP_ACTIVE) {
        snprintf(why, sizeof why, "state %s does not accept goals (enable first)", supervisor_state_name(st));
        return refuse(a, g, reason, len, why);
    }
    if (a->homing) {
        return refuse(a, g, reason, len, "homing in progress");
    }
    if (!g->hold) {
        if (g->target_m[2] < a->p.workspace_z_min_m) {
            snprintf(why, sizeof why, "target z = %.3f m below the workspace floor %.3f m", g->target_m[2],
                     a->p.workspace_z_min_m);
            return refuse(a, g, reason, len, why);
        }
        /* the whole line must be reachable: check every 2 cm along it */
        double p0[3] = {0, 0, 0};
        next_start(a, p0);
        if (g->has_start) {
            double d = sqrt((g->start_m[0] - p0[0]) * (g->start_m[0] - p0[0]) +
                            (g->start_m[1] - p0[1]) * (g->start_m[1] - p0[1]) +
                            (g->start_m[2] - p0[2]) * (g->start_m[2] - p0[2]));
            if (d > a->p.start_tolerance_m) {
                snprintf(why, sizeof why, "line start is %.1f mm from the current set-point (tolerance %.1f mm)",
                         d * 1e3, a->p.start_tolerance_m * 1e3);
                return refuse(a, g, reason, len, why);
            }
            memcpy(p0, g->start_m, sizeof p0);
        }
        double len_m = sqrt((g->target_m[0] - p0[0]) * (g->target_m[0] - p0[0]) +
                            (g->target_m[1] - p0[1]) * (g->target_m[1] - p0[1]) +
                            (g->target_m[2] - p0[2]) * (g->target_m[2] - p0[2]));
        int steps = (int)(len_m / 0.02) + 1;
        real_t seed[CHAIN_MAX_JOINTS];
        memcpy(seed, a->q_sp, sizeof seed);
        if (steps > 500) {
            snprintf(why, sizeof why, "line of %.2f m is out of the workspace", len_m);
            return refuse(a, g, reason, len, why);
        }
        for (int s = 0; s <= steps; s++) {
            double t = (double)s / steps, pt[3];
            for (int i = 0; i < 3; i++) {
                pt[i] = p0[i] + t * (g->target_m[i] - p0[i]);
            }
            bool ok = reachable(a->m, seed, pt);
            if (!ok) {
                /* a seed at a singularity (the folded home pose: elbow at pi, joints on their limits)
                 * gives the Newton steps no direction: retry from a seed pulled towards mid-range */
                static const double pull[3] = {0.2, 0.6, 1.0};
                for (int tr = 0; tr < 3 && !ok; tr++) {
                    real_t alt[CHAIN_MAX_JOINTS];
                    for (int i = 0; i < a->n; i++) {
                        real_t mid = r_mul(R(0.5), r_add(a->m->joint[i].q_min_rad, a->m->joint[i].q_max_rad));
                        alt[i] = r_add(seed[i], r_mul(r_from_double(pull[tr]), r_sub(mid, seed[i])));
                    }
                    ok = reachable(a->m, alt, pt);
                    if (ok) {
                        memcpy(seed, alt, sizeof seed);
                    }
                }
            }
            if (!ok) {
                snprintf(why, sizeof why, "point (%.3f, %.3f, %.3f) m of the line is out of reach", pt[0], pt[1],
                         pt[2]);
                return refuse(a, g, reason, len, why);
            }
        }
    }
    if (a->moving) {
        if (a->queue_n >= APP_GOAL_QUEUE) {
            return refuse(a, g, reason, len, "goal queue full");
        }
        a->queue[a->queue_n++] = *g;
        snprintf(reason, len, "goal %d queued", (int)g->goal_id);
        return 0;
    }
    return start_goal(a, g, reason, len);
}

/*
 * Policy fixed holds the fixed joint, so the line's joint path is the IK with that joint held
 * (redundancy_solve_pose), continued from the set-point along a->traj (LIMIT_SAMPLES samples in
 * time). The resolution's path scaling stops a joint limit_position_margin_rad inside its limit, so
 * a path that leaves [q_min + margin, q_max − margin] (or, for a joint starting inside that band,
 * moves further out) would stall there short of the target: false, with the joint and the point in
 * why. A sample Newton cannot reach (singular) ends the prediction: the runtime checks take over.
 */
#define LIMIT_SAMPLES 200
static bool line_clears_limits(const app_ctl_t *a, const redundancy_params_t *gp, char *why, size_t len)
{
    const chain_model_t *m = a->m;
    if (m->n_joints != gp->task_dim + 1) {
        return true;
    }
    double margin = r_to_double(gp->limit_position_margin_rad);
    double lo[CHAIN_MAX_JOINTS], hi[CHAIN_MAX_JOINTS];
    real_t q[CHAIN_MAX_JOINTS];
    for (int i = 0; i < a->n; i++) {
        double q0 = r_to_double(a->q_sp[i]);
        lo[i] = fmin(r_to_double(m->joint[i].q_min_rad) + margin, q0) - 1e-3; /* 1e-3: Newton's noise */
        hi[i] = fmax(r_to_double(m->joint[i].q_max_rad) - margin, q0) + 1e-3;
        q[i] = a->q_sp[i];
    }
    real_t dur = traj_duration(&a->traj);
    for (int k = 1; k <= LIMIT_SAMPLES; k++) {
        traj_sample_t smp;
        if (traj_sample(&a->traj, r_mul(dur, r_from_double((double)k / LIMIT_SAMPLES)), &smp) != TRAJ_OK ||
            redundancy_solve_pose(m, gp->task_dim, gp->fixed_joint, &smp.pose, q, 20, R(1e-5), R(1e-4), q) !=
                RED_OK) {
            return true;
        }
        for (int i = 0; i < a->n; i++) {
            double qi = r_to_double(q[i]);
            if (qi < lo[i] || qi > hi[i]) {
                bool up = qi > hi[i];
                snprintf(why, len, "joint %d would run into its %s limit %.3f rad (margin %.3f) at (%.3f, %.3f, %.3f) m of "
                         "the line, joint %d held",
                         i + 1, up ? "upper" : "lower",
                         r_to_double(up ? m->joint[i].q_max_rad : m->joint[i].q_min_rad), margin,
                         r_to_double(smp.pose.p.x[0]), r_to_double(smp.pose.p.x[1]), r_to_double(smp.pose.p.x[2]),
                         gp->fixed_joint);
                return false;
            }
        }
    }
    return true;
}

static int start_goal(app_ctl_t *a, const app_goal_t *g, char *reason, size_t len)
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
    traj_error_t te;
    if (g->hold) {
        te = traj_hold(&a->traj, &from, R_ZERO);
    } else {
        if (g->has_orientation) {
            to = app_frame_from_quat(g->target_m, g->target_quat_wxyz);
        }
        for (int i = 0; i < 3; i++) {
            to.p.x[i] = r_from_double(g->target_m[i]);
        }
        te = traj_line(&a->traj, &from, &to, r_from_double(g->speed_m_s), r_from_double(a->p.line_accel_m_s2),
                       r_from_double(a->p.line_angular_speed_rad_s), r_from_double(a->p.line_angular_accel_rad_s2),
                       position_only);
    }
    if (te != TRAJ_OK) {
        char why[96];
        snprintf(why, sizeof why, "no trajectory: %s", traj_strerror(te));
        return refuse(a, g, reason, len, why);
    }
    char why[APP_REASON_LEN];
    if (!g->hold && g->policy == APP_POLICY_FIXED && !line_clears_limits(a, &gp, why, sizeof why)) {
        return refuse(a, g, reason, len, why);
    }
    snprintf(why, sizeof why, "goal %d accepted: line at %.4g m/s, %s loop, policy %d, fixed joint %d",
             (int)g->goal_id, g->speed_m_s, g->loop == APP_LOOP_OPEN ? "open" : "closed", g->policy, gp.fixed_joint);
    if (a->sup.state == SUP_HOLD) {
        if (app_ctl_event(a, SUP_EV_GOAL, APP_FAULT_NONE, why) != 0) {
            return refuse(a, g, reason, len, "the state machine refused the goal");
        }
    }
    a->gp = gp;
    a->goal = *g;
    for (int i = 0; i < 3; i++) {
        a->line_p0[i] = r_to_double(from.p.x[i]);
        a->line_p1[i] = g->hold ? a->line_p0[i] : g->target_m[i];
    }
    redundancy_reset(&a->rst, a->m, a->q_sp);
    a->moving = true;
    a->settling = false;
    a->settle_s = 0;
    snprintf(reason, len, "%s", why);
    return 0;
}

void app_ctl_refuse(app_ctl_t *a, const char *text) { push_fault(a, APP_FAULT_COMMAND_REFUSED, 0, text); }

void app_ctl_set_proximities(app_ctl_t *a, const proximity_t *p, int n)
{
    a->n_prox = n < 0 ? 0 : (n > STRATEGY_MAX_PROXIMITIES ? STRATEGY_MAX_PROXIMITIES : n);
    for (int i = 0; i < a->n_prox; i++) {
        a->prox[i] = p[i];
    }
}

bool app_ctl_idle_motion(const app_ctl_t *a)
{
    return !a->moving && !a->homing && a->queue_n == 0;
}

static void goal_done(app_ctl_t *a)
{
    a->met.goals_done++;
    a->moving = false;
    memcpy(a->q_hold, a->q_sp, sizeof a->q_hold);
    memset(a->qd_sp, 0, sizeof a->qd_sp);
    if (a->queue_n > 0) {
        app_goal_t g = a->queue[0];
        memmove(a->queue, a->queue + 1, sizeof(app_goal_t) * (size_t)(a->queue_n - 1));
        a->queue_n--;
        char reason[APP_REASON_LEN];
        if (start_goal(a, &g, reason, sizeof reason) == 0) {
            return;
        }
    }
    char why[APP_REASON_LEN];
    snprintf(why, sizeof why, "goal %d done", (int)a->goal.goal_id);
    app_ctl_event(a, SUP_EV_GOAL_DONE, APP_FAULT_NONE, why);
}

static void update_metrics(app_ctl_t *a, bool active)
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
    if (!active || !a->tm_valid) {
        return;
    }
    mt->active_cycles++;
    const redundancy_telemetry_t *tm = &a->tm;
    mt->line_cycles++;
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

void app_ctl_set_safety(app_ctl_t *a, app_safety_t s, const char *text)
{
    a->safety_in = s;
    snprintf(a->safety_text, sizeof a->safety_text, "%s", text ? text : "safety module");
}

void app_ctl_cycle(app_ctl_t *a, const real_t *q_meas, bool link_ok, app_cycle_out_t *out)
{
    char why[APP_REASON_LEN];
    int n = a->n;
    a->cycle++;
    a->t_s += a->dt_s;
    memcpy(a->q, q_meas, sizeof(real_t) * (size_t)n);
    const real_t *qd = velocity_filter_update(&a->vf, a->q);
    memcpy(a->qd, qd, sizeof(real_t) * (size_t)n);
    memcpy(a->qd_sp_prev, a->qd_sp, sizeof a->qd_sp_prev);
    a->tm_valid = false;

    kin_state_t ks;
    bool kin_ok = kinematics_compute(a->m, a->q, KIN_REF_TOOL, &ks) == KIN_OK;
    if (kin_ok) {
        dynamics_gravity_torques(a->m, &ks, a->tau_g);
        for (int i = 0; i < 3; i++) {
            a->tool_p[i] = r_to_double(ks.tool.p.x[i]);
        }
    }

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
    sup_output_t so = supervisor_output(&a->sup);
    if (so.torque_enabled) {
        for (int i = 0; i < n; i++) {
            const chain_joint_t *j = &a->m->joint[i];
            double q = r_to_double(a->q[i]);
            double lim = a->p.limit_fault_margin_rad;
            if (q < r_to_double(j->q_min_rad) - lim || q > r_to_double(j->q_max_rad) + lim) {
                snprintf(why, sizeof why, "joint %d at %.4f rad outside its limits [%.4f, %.4f]", i + 1, q,
                         r_to_double(j->q_min_rad), r_to_double(j->q_max_rad));
                app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_JOINT_LIMIT, why);
                break;
            }
            double v = fabs(r_to_double(a->qd[i]));
            double vmax = a->p.velocity_fault_frac * r_to_double(j->qd_max_rad_s);
            /* debounced: one late cycle in real time makes a one-sample spike of the estimate */
            a->vel_over[i] = v > vmax ? a->vel_over[i] + 1 : 0;
            if (a->vel_over[i] >= a->p.velocity_fault_cycles) {
                snprintf(why, sizeof why, "joint %d velocity %.3f rad/s over %.3f rad/s", i + 1, v, vmax);
                app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_VELOCITY, why);
                break;
            }
        }
    }

    so = supervisor_output(&a->sup);
    bool active_line = false;
    if (so.trajectory_enabled && a->homing) {
        a->home_t_s += a->dt_s;
        traj_sample_t smp;
        traj_sample(&a->traj, r_from_double(a->home_t_s), &smp);
        memcpy(a->q_sp, smp.q, sizeof(real_t) * (size_t)n);
        memcpy(a->qd_sp, smp.qd, sizeof(real_t) * (size_t)n);
        if (smp.done) {
            a->homing = false;
            memcpy(a->q_hold, a->q_sp, sizeof a->q_hold);
            memset(a->qd_sp, 0, sizeof a->qd_sp);
            app_ctl_event(a, SUP_EV_GOAL_DONE, APP_FAULT_NONE, "home reached");
        }
    } else if (so.trajectory_enabled && a->moving) {
        redundancy_input_t in = {
            .q_meas = a->q, .tau_ext_nm = NULL, .prox = a->n_prox > 0 ? a->prox : NULL, .n_prox = a->n_prox};
        redundancy_setpoint_t sp;
        redundancy_error_t re = redundancy_step(a->m, &a->gp, &a->traj, &a->rst, &in, &sp, &a->tm);
        a->tm_valid = true;
        if (re != RED_OK) {
            a->met.solver_stops++;
            snprintf(why, sizeof why, "redundancy resolution stopped at path time %.3f s: %s",
                     r_to_double(a->rst.path_time_s), redundancy_strerror(re));
            memset(a->qd_sp, 0, sizeof a->qd_sp);
            app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_SOLVER, why);
        } else {
            memcpy(a->q_sp, sp.q, sizeof(real_t) * (size_t)n);
            memcpy(a->qd_sp, sp.qd, sizeof(real_t) * (size_t)n);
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
            if (a->p.tracking_fault_m > 0 && a->track_err_m > a->p.tracking_fault_m) {
                snprintf(why, sizeof why, "tracking error %.1f mm over %.1f mm", a->track_err_m * 1e3,
                         a->p.tracking_fault_m * 1e3);
                app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_TRACKING, why);
                active_line = false;
            } else if (r_ge(a->rst.path_time_s, traj_duration(&a->traj))) {
                double vmax = 0;
                for (int i = 0; i < n; i++) {
                    vmax = fmax(vmax, fabs(r_to_double(a->qd_sp[i])));
                }
                if (a->settling) {
                    a->settle_s += a->dt_s;
                }
                if ((a->settling && vmax < 5e-3) || (!a->settling && vmax < 2e-2) || a->settle_s > 2.0) {
                    a->settling = false;
                    goal_done(a);
                } else if (!a->settling) {
                    /* The line is done but a joint still moves (the redundant joint under a sine, Policy 2):
                     * hold the end pose and let Policy 1 bring the redundant joint to rest within its
                     * acceleration limit instead of stepping the set-point velocities to zero. */
                    frame_t end = smp.pose;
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
        }
    } else if (so.torque_enabled) {
        if (a->ramp_t_s < a->p.torque_ramp_s && a->sup.state == SUP_HOLD) {
            /* still easing in: the hold point follows the arm (damping and gravity compensation only), so no
             * spring force builds up from the sag while the torque limit is low */
            memcpy(a->q_hold, a->q, sizeof a->q_hold);
            servo_reset(&a->servo);
        }
        memcpy(a->q_sp, a->q_hold, sizeof a->q_sp);
        memset(a->qd_sp, 0, sizeof a->qd_sp);
    }

    so = supervisor_output(&a->sup);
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
        if (a->ramp_t_s < a->p.torque_ramp_s) {
            real_t k = r_from_double(a->ramp_t_s / a->p.torque_ramp_s);
            for (int i = 0; i < n; i++) {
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
    update_metrics(a, active_line && !a->settling);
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
    fprintf(f, "  \"goals_aborted\": %llu,\n", (unsigned long long)m->goals_aborted);
    fprintf(f, "  \"solver_stops\": %llu,\n", (unsigned long long)m->solver_stops);
    fprintf(f, "  \"final_state\": \"%s\"\n", supervisor_state_name(a->sup.state));
}
