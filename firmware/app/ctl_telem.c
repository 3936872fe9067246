#include "ctl_telem.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "scalar_conv.h"
#include "strategy/strategy.h"

int8_t ctl_telem_bus_state(wam_link_status_t link, can_state_t can)
{
    int8_t l = link == WAM_LINK_FAULT      ? ARMLCM_CAN_STATS_T_BUS_OFF
               : link == WAM_LINK_DEGRADED ? ARMLCM_CAN_STATS_T_BUS_WARNING
                                           : ARMLCM_CAN_STATS_T_BUS_ACTIVE;
    int8_t c = can == CAN_STATE_BUS_OFF         ? ARMLCM_CAN_STATS_T_BUS_OFF
               : can == CAN_STATE_ERROR_PASSIVE ? ARMLCM_CAN_STATS_T_BUS_PASSIVE
               : can == CAN_STATE_ERROR_WARNING ? ARMLCM_CAN_STATS_T_BUS_WARNING
                                                : ARMLCM_CAN_STATS_T_BUS_ACTIVE;
    return l > c ? l : c;
}

int8_t ctl_telem_state(sup_state_t s)
{
    switch (s) {
    case SUP_INIT:
        return ARMLCM_CONTROLLER_STATUS_T_STATE_INIT;
    case SUP_IDLE:
        return ARMLCM_CONTROLLER_STATUS_T_STATE_IDLE;
    case SUP_ACTIVE:
        return ARMLCM_CONTROLLER_STATUS_T_STATE_ACTIVE;
    case SUP_HOLD:
        return ARMLCM_CONTROLLER_STATUS_T_STATE_HOLD;
    case SUP_FAULT:
        return ARMLCM_CONTROLLER_STATUS_T_STATE_FAULT;
    case SUP_ESTOP:
        return ARMLCM_CONTROLLER_STATUS_T_STATE_ESTOP;
    default:
        return ARMLCM_CONTROLLER_STATUS_T_STATE_INIT;
    }
}

int8_t ctl_telem_strategy(int idx)
{
    if (idx < 0 || idx >= strategy_count) {
        return ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_NONE;
    }
    int id = strategy_table[idx]->telemetry_id; /* declared with the strategy */
    return id >= 0 && id < ARMLCM_STRATEGY_TELEMETRY_T_MAX_STRATEGIES ? (int8_t)id
                                                                       : ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_NONE;
}

int ctl_telem_n_strategies(void)
{
    int n = 0;
    for (int i = 0; i < strategy_count; i++) {
        int8_t k = ctl_telem_strategy(i);
        if (k >= n) {
            n = k + 1;
        }
    }
    return n;
}

int8_t ctl_telem_rule(hierarchy_rule_t r)
{
    switch (r) {
    case HIER_RULE_FREE:
        return ARMLCM_STRATEGY_TELEMETRY_T_RULE_NONE;
    case HIER_RULE_REGION:
    case HIER_RULE_DEFAULT_POLICY:
        return ARMLCM_STRATEGY_TELEMETRY_T_RULE_REGION;
    default:
        break;
    }
    /* a trigger's rule: the telemetry id its strategy declares */
    const strategy_rule_t *d = strategy_rule_find(r);
    return d != NULL ? (int8_t)d->telemetry_rule : ARMLCM_STRATEGY_TELEMETRY_T_RULE_NONE;
}

int8_t ctl_telem_rule_of(const hierarchy_result_t *h)
{
    return h->rule_def != NULL ? (int8_t)h->rule_def->telemetry_rule : ctl_telem_rule(h->rule);
}

static int64_t ctl_utime(const app_ctl_t *a)
{
    return (int64_t)llround(a->t_s * 1e6);
}

void ctl_telem_status(ctl_telem_t *T, const app_ctl_t *a, const rt_stats_t *rs, const wam_bus_t *wb,
                      double bus_load)
{
    armlcm_controller_status_t *s = &T->st;
    memset(s, 0, sizeof *s);
    s->utime = ctl_utime(a);
    s->cycle = a->cycle;
    s->robot = T->robot;
    s->state = ctl_telem_state(a->sup.state);
    s->previous_state = ctl_telem_state((sup_state_t)a->prev_state);
    snprintf(T->reason, sizeof T->reason, "%s", a->state_reason);
    s->state_reason = T->reason;
    s->goal_id = a->moving ? a->goal.goal_id : -1;
    s->active_fault = a->sup.state == SUP_FAULT ? a->sup.fault_code : 0;
    armlcm_strategy_telemetry_t *t = &s->strategy;
    t->n_strategies = 0;
    t->blend_weight = T->weights;
    t->active_strategy = ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_NONE;
    t->fixed_joint = (int8_t)(a->gp.fixed_joint > 0 ? a->gp.fixed_joint - 1 : a->p.rp.fixed_joint - 1);
    t->rule_joint = -1;
    t->path_scaling = 1.0;
    if (a->tm_valid) {
        const redundancy_telemetry_t *tm = &a->tm;
        memset(T->weights, 0, sizeof T->weights);
        for (int i = 0; i < strategy_count && i < STRATEGY_MAX; i++) {
            int8_t k = ctl_telem_strategy(i);
            if (k >= 0 && k < ARMLCM_STRATEGY_TELEMETRY_T_MAX_STRATEGIES) {
                T->weights[k] += r_to_double(tm->hier.weight[i]);
            }
        }
        int ns = ctl_telem_n_strategies();
        double sum = 0;
        for (int k = 0; k < ns; k++) {
            sum += T->weights[k];
        }
        if (sum > 0) {
            for (int k = 0; k < ns; k++) {
                T->weights[k] /= sum;
            }
        } else {
            T->weights[ctl_telem_strategy(strategy_find("hold"))] = 1.0;
        }
        t->n_strategies = (int8_t)ns;
        t->active_strategy = ctl_telem_strategy(tm->hier.active);
        t->theta_pre_rad = r_to_double(tm->theta_pre_rad);
        t->rule_fired = ctl_telem_rule_of(&tm->hier);
        t->rule_value = r_to_double(tm->hier.velocity_ratio);
        t->rule_threshold = r_to_double(a->gp.sjvem_velocity_frac);
        t->candidates_evaluated = (int16_t)tm->hier.solves;
        t->determinant = r_to_double(tm->det_square);
        t->manipulability = r_to_double(tm->manipulability);
        t->singularity_class = (int8_t)tm->sing_class;
        t->path_scaling = r_to_double(tm->path_scale);
        s->singularity.singularity_class = (int8_t)tm->sing_class;
        s->singularity.manipulability = t->manipulability;
        s->singularity.distance_to_singular = t->manipulability;
    }
    rt_summary_t sm = rt_stats_summary(rs);
    armlcm_loop_timing_t *lt = &s->timing;
    lt->period_target_us = (double)rs->period_ns / 1e3;
    lt->period_min_us = sm.min_us;
    lt->period_mean_us = sm.mean_us;
    lt->period_max_us = sm.max_us;
    lt->period_p99_us = sm.p99_us;
    lt->jitter_p99_us = sm.jitter_p99_us;
    lt->jitter_max_us = sm.jitter_max_us;
    lt->compute_max_us = sm.max_work_us;
    lt->overruns = (int64_t)sm.overruns;
    lt->cycles = (int64_t)sm.cycles;
    can_stats_t cs = can_get_stats(wb->can);
    s->can.frames_tx = (int64_t)cs.tx_frames;
    s->can.frames_rx = (int64_t)cs.rx_frames;
    s->can.errors_tx = (int64_t)cs.tx_errors;
    s->can.errors_rx = (int64_t)wb->stats.bad_frames;
    s->can.timeouts = (int64_t)wb->stats.lost_replies;
    s->can.bus_load = bus_load;
    s->can.bus_state = ctl_telem_bus_state(wb->status, can_get_state(wb->can));
    lcm_link_fill_stats(T->link, &s->lcm, &T->lbuf);
    (void)lcm_link_post_status(T->link, s);
}

void ctl_telem_joint_state(ctl_telem_t *T, const app_ctl_t *a)
{
    double q[CHAIN_MAX_JOINTS], qd[CHAIN_MAX_JOINTS], tau[CHAIN_MAX_JOINTS];
    for (int i = 0; i < a->n; i++) {
        q[i] = r_to_double(a->q[i]);
        qd[i] = r_to_double(a->qd[i]);
        tau[i] = r_to_double(a->tau[i]);
    }
    armlcm_joint_state_t js = {.utime = ctl_utime(a),
                               .cycle = a->cycle,
                               .n_joints = (int8_t)a->n,
                               .position_rad = q,
                               .velocity_rad_s = qd,
                               .torque_nm = tau};
    (void)lcm_link_post_joint_state(T->link, &js);
    double qs[CHAIN_MAX_JOINTS], qds[CHAIN_MAX_JOINTS];
    for (int i = 0; i < a->n; i++) {
        qs[i] = r_to_double(a->q_sp[i]);
        qds[i] = r_to_double(a->qd_sp[i]);
    }
    armlcm_joint_setpoint_t sp;
    memset(&sp, 0, sizeof sp);
    sp.utime = js.utime;
    sp.n_joints = (int8_t)a->n;
    double zero[CHAIN_MAX_JOINTS] = {0};
    sp.cycle = a->cycle;
    sp.position_rad = qs;
    sp.velocity_rad_s = qds;
    sp.acceleration_rad_s2 = zero;
    sp.torque_nm = tau;
    (void)lcm_link_post_joint_setpoint(T->link, &sp);
}

static void pose_of(const double p[3], armlcm_pose_t *o)
{
    for (int i = 0; i < 3; i++) {
        o->position_m[i] = p[i];
    }
    o->quat_wxyz[0] = 1;
    o->quat_wxyz[1] = o->quat_wxyz[2] = o->quat_wxyz[3] = 0;
}

void ctl_telem_traj(ctl_telem_t *T, const app_ctl_t *a, int state, int32_t goal_id, const char *reason)
{
    armlcm_trajectory_status_t ts;
    memset(&ts, 0, sizeof ts);
    ts.utime = ctl_utime(a);
    ts.goal_id = goal_id;
    ts.state = (int8_t)state;
    if (a->tm_valid) {
        double dur = r_to_double(traj_duration(&a->traj));
        ts.time_s = r_to_double(a->tm.path_time_s);
        ts.duration_s = dur;
        ts.progress = dur > 0 ? fmin(1.0, ts.time_s / dur) : 1.0;
        ts.position_error_m = a->track_err_m;
        ts.orientation_error_rad = r_to_double(a->tm.rot_error_rad);
    }
    ts.path_length_m = app_segment_distance(a->line_p0, a->line_p1, a->line_p1);
    pose_of(a->desired_p, &ts.desired);
    pose_of(a->tool_p, &ts.actual);
    char buf[APP_REASON_LEN];
    snprintf(buf, sizeof buf, "%s", reason ? reason : "");
    ts.reason = buf;
    (void)lcm_link_post_traj_status(T->link, &ts);
}

void ctl_telem_fault(ctl_telem_t *T, const app_ctl_t *a, const app_fault_event_t *fe)
{
    armlcm_fault_t f;
    memset(&f, 0, sizeof f);
    f.utime = ctl_utime(a);
    f.cycle = fe->cycle;
    f.code = (int32_t)fe->code;
    f.severity = (int8_t)fe->severity;
    f.active = fe->severity >= 1 ? 1 : 0;
    char src[16] = "armctl", text[APP_REASON_LEN];
    snprintf(text, sizeof text, "%s", fe->text);
    f.source = src;
    f.text = text;
    (void)lcm_link_post_fault(T->link, &f);
}

