#include "ctl_step.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "ctl_goal.h"
#include "ctl_obstacles.h"
#include "scalar_conv.h"

int ctl_init(ctl_t *c, const ctl_setup_t *S, can_if_t *can, char *err, size_t errlen)
{
    c->S = S;
    if (app_ctl_init(&c->app, &S->model, &S->P, S->q0, err, errlen) != 0) {
        return -1;
    }
    if (S->has_body) {
        /* the humanoid: the pelvis drives follow the arm's motors on the bus (docs/humanoid.md §8) */
        if (app_body_init(&c->body, &S->bp, &S->wb_body, &S->cons, S->cons_info.epsilon_m3, &S->scn, S->q0,
                          S->scn.settle_s, err, errlen) != 0) {
            return -1;
        }
    }
    wam_bus_err_t be = wam_bus_init(&c->wb, can, &S->bus);
    if (be != WAM_BUS_OK) {
        snprintf(err, errlen, "wam_bus: %s: %s", wam_bus_strerror(be), c->wb.msg);
        return -1;
    }
    snprintf(c->T.robot, sizeof c->T.robot, "%s", S->model.name);
    rt_stats_init(&c->rs, (int64_t)llround(1e9 / S->P.rate_hz));
    if (c->trace_decim < 1) {
        c->trace_decim = 1;
    }
    c->miss_start = -1;
    c->injected_goal_id = -1;
    if (ctl_obstacles_setup(c, err, errlen) != 0) {
        return -1;
    }
    c->t_done = -1;
    c->t_fault = -1;
    c->status = CTL_RUN_COMPLETED;
    return 0;
}

/* Faults to LCM and the log (and stderr unless quiet or !print). */
static void drain_faults(ctl_t *c, bool print)
{
    app_ctl_t *a = &c->app;
    for (int k = 0; k < a->faults_n; k++) {
        const app_fault_event_t *fe = &a->faults[k];
        ctl_telem_fault(&c->T, a, fe);
        ctl_fault_log_add(&c->flog, a, fe);
        if (fe->code == APP_FAULT_GOAL_REFUSED) {
            /* every refusal, at once or when its admission ends, gets its goal's REJECTED status */
            ctl_telem_traj(&c->T, a, ARMLCM_TRAJECTORY_STATUS_T_STATE_REJECTED, fe->goal_id, fe->text);
            if (fe->goal_id == c->injected_goal_id && c->seen.refused_goal_cycle < 0) {
                c->seen.refused_goal_cycle = (int64_t)a->cycle;
            }
        }
        if (print && !c->quiet) {
            fprintf(stderr, "armctl: [%s] %s\n", app_fault_name(a->faults[k].code), a->faults[k].text);
        }
    }
    a->faults_n = 0;
}

int ctl_startup(ctl_t *c)
{
    app_ctl_t *a = &c->app;
    char err[512];
    real_t home_all[PUCK_MAX_MOTORS];
    memcpy(home_all, c->S->home_all, sizeof home_all);
    if (c->S->has_body) {
        app_body_home_mount(&c->body, home_all + c->S->model.n_joints);
    }
    int rc = 0;
    wam_bus_err_t be = wam_bus_startup(&c->wb, home_all);
    if (be != WAM_BUS_OK) {
        snprintf(err, sizeof err, "start-up failed: %s: %s", wam_bus_strerror(be), c->wb.msg);
        app_ctl_event(a, SUP_EV_STARTUP_FAILED, APP_FAULT_STARTUP, err);
        fprintf(stderr, "armctl: %s\n", err);
        rc = -1;
    } else {
        app_ctl_event(a, SUP_EV_STARTUP_OK, APP_FAULT_NONE, "start-up sequence complete, pucks idle");
        if (!c->quiet) {
            fprintf(stderr, "armctl: start-up done (%s, %d pucks); waiting for the safety module's activate\n",
                    c->transport ? c->transport : c->wb.can->name, c->wb.n);
        }
        be = wam_bus_wait_active(&c->wb);
        if (be != WAM_BUS_OK) {
            snprintf(err, sizeof err, "safety module never became active: %s: %s", wam_bus_strerror(be), c->wb.msg);
            app_ctl_event(a, SUP_EV_FAULT, APP_FAULT_STARTUP, err);
            fprintf(stderr, "armctl: %s\n", err);
            rc = -1;
        } else {
            (void)app_ctl_request_enable(a, "safety module active (pendant activate): holding with gravity compensation");
        }
    }
    if (rc != 0) {
        c->status = CTL_RUN_STARTUP_FAILED;
    }
    drain_faults(c, false);
    return rc;
}

void ctl_source_text(const char *source, char *out, size_t len) { ctl_escape_text(source, out, len); }

/* The yaw (rad) of unit quaternion q = (w, x, y, z) about the world's z axis. */
static double quat_yaw(const double q[4])
{
    return atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

/*
 * ARM_PELVIS_CMD (lcm_link checked its fields) into the whole-body layer: MODE_TARGET's pose as the
 * pelvis variables (x, y, height above the nominal stance, yaw), MODE_AUTO's target position as the
 * wrist centre to bring into the shell. app_body_pelvis_command validates, limits and acts. 0, or -1
 * with the reason in why.
 */
static int pelvis_command(ctl_t *c, const armlcm_pelvis_command_t *m, char *why, size_t len)
{
    app_pelvis_cmd_t pc;
    memset(&pc, 0, sizeof pc);
    pc.command_id = m->command_id;
    pc.mode = m->mode;
    pc.target_u[0] = m->target.position_m[0];
    pc.target_u[1] = m->target.position_m[1];
    pc.target_u[2] = m->target.position_m[2] - r_to_double(whole_body_nominal_height(&c->S->wb_body));
    pc.target_u[3] = quat_yaw(m->target.quat_wxyz);
    memcpy(pc.wrist_world_m, m->target.position_m, sizeof pc.wrist_world_m);
    pc.max_speed_m_s = m->max_speed_m_s;
    pc.max_angular_speed_rad_s = m->max_angular_speed_rad_s;
    if (app_body_pelvis_command(&c->body, &c->app, &pc, why, len) != 0) {
        return -1;
    }
    if (!c->quiet) {
        fprintf(stderr, "armctl: pelvis command %d taken (mode %d)\n", (int)m->command_id, (int)m->mode);
    }
    return 0;
}

/* ARM_WHOLE_BODY_STATUS from the whole-body layer (the humanoid). */
static void telem_whole_body(ctl_t *c)
{
    app_body_status_t st;
    app_body_status(&c->body, &st);
    armlcm_whole_body_status_t w;
    memset(&w, 0, sizeof w);
    w.utime = (int64_t)llround(c->app.t_s * 1e6);
    w.command_id = st.command_id;
    w.mode = (int8_t)st.mode;
    w.optimiser_state = (int8_t)st.optimiser_state;
    double h0 = r_to_double(whole_body_nominal_height(&c->S->wb_body));
    const double *u[2] = {st.u_actual, st.u_target};
    armlcm_pose_t *pose[2] = {&w.pelvis_actual, &w.pelvis_target};
    for (int k = 0; k < 2; k++) {
        pose[k]->position_m[0] = u[k][0];
        pose[k]->position_m[1] = u[k][1];
        pose[k]->position_m[2] = h0 + u[k][2];
        pose[k]->quat_wxyz[0] = cos(u[k][3] / 2);
        pose[k]->quat_wxyz[3] = sin(u[k][3] / 2);
    }
    w.class_before = (int8_t)st.class_before;
    w.class_after = (int8_t)st.class_after;
    w.manipulability_before = st.manipulability_before;
    w.manipulability_after = st.manipulability_after;
    w.iterations = st.iterations;
    w.cost = st.cost;
    (void)lcm_link_post_whole_body(c->T.link, &w);
}

/* Operator commands and goals from LCM (validated by lcm_link), at most 8 a cycle. */
static void intake_lcm(ctl_t *c)
{
    app_ctl_t *a = &c->app;
    lcm_link_rx_msg_t msg;
    for (int k = 0; k < 8 && lcm_link_rx_pop(c->T.link, &msg); k++) {
        char why[APP_REASON_LEN];
        if (msg.channel == LCM_CH_OPERATOR_CMD) {
            char src[sizeof msg.u.op.source * 4];
            ctl_source_text(msg.u.op.source, src, sizeof src);
            app_ctl_command(a, (app_cmd_t)msg.u.op.command, src);
        } else if (msg.channel == LCM_CH_GOAL) {
            bool refused;
            ctl_goal_handle(&c->T, a, &c->flog, &msg.u.goal, &refused);
        } else if (msg.channel == LCM_CH_PELVIS_CMD) {
            if (!c->S->has_body) {
                snprintf(why, sizeof why, "pelvis command %d refused: this robot has no pelvis",
                         (int)msg.u.pelvis.command_id);
                app_ctl_refuse(a, why);
            } else if (pelvis_command(c, &msg.u.pelvis, why, sizeof why) != 0) {
                app_ctl_refuse(a, why);
            }
        } else if (msg.channel == LCM_CH_SCENE) {
            if (ctl_obstacles_stage_scene(&c->obstacles, c->obstacles_ready && !c->S->has_body, &msg.u.scene, why,
                                          sizeof why) != 0) {
                app_ctl_refuse(a, why);
            } else {
                app_ctl_set_proximity_source(a, app_obstacles_proximities, &c->obstacles);
                if (!c->quiet) {
                    fprintf(stderr, "armctl: %s\n", why);
                }
            }
        }
    }
}

/* The scenario's goals, once the arm has settled; then controller-side fault injection. */
static void intake_scenario(ctl_t *c)
{
    app_ctl_t *a = &c->app;
    const scenario_t *scn = &c->S->scn;
    if (c->S->have_scn && c->n_sched < scn->n_goals && a->sup.state == SUP_HOLD && a->t_s >= scn->settle_s) {
        for (; c->n_sched < scn->n_goals; c->n_sched++) {
            app_goal_t g;
            char why[APP_REASON_LEN];
            ctl_goal_from_scenario(&scn->goal[c->n_sched], c->n_sched + 1, &g);
            /* admitted over the next cycles; a refusal arrives as a goal_refused fault (drain_faults) */
            (void)app_ctl_post_goal(a, &g, why, sizeof why);
        }
    }
    int64_t this_cycle = c->this_cycle;
    if (c->cf.start_cycle >= 0 && this_cycle == c->cf.start_cycle && c->cf.any_ctl_key) {
        c->seen.inject_cycle = this_cycle;
        if (c->cf.estop) {
            (void)app_ctl_command(a, APP_CMD_ESTOP, "fault-injection");
        }
        if (c->cf.goal != CTL_FI_GOAL_NONE) {
            armlcm_cartesian_goal_t bg;
            bool refused;
            ctl_fault_bad_goal(c->cf.goal, a->tool_p, r_to_double(a->m->joint[0].q_max_rad), &bg);
            ctl_goal_handle(&c->T, a, &c->flog, &bg, &refused);
            c->injected_goal_id = bg.goal_id;
            if (refused) {
                c->seen.refused_goal_cycle = this_cycle;
            }
        }
    }
}

/* read -> estimate -> control -> send */
static void control(ctl_t *c)
{
    app_ctl_t *a = &c->app;
    wam_bus_t *wb = &c->wb;
    int n = c->S->model.n_joints;
    (void)wam_bus_request_positions(wb);
    real_t q[PUCK_MAX_MOTORS];
    wam_link_status_t ls = wam_bus_collect_positions(wb, q);
    /* the safety module's broadcast (E-stop, its torque/velocity/heartbeat fault): acted on in this cycle */
    if (wb->safety.seq != c->safety_seq) {
        c->safety_seq = wb->safety.seq;
        char st[APP_REASON_LEN];
        app_ctl_set_safety(a, (app_safety_t)wam_bus_safety(wb, st, sizeof st), st);
    }
    {   /* enable's torque-mode handshake (wam_bus_pucks_mode below) */
        char tt[APP_REASON_LEN];
        app_torque_t ts = (app_torque_t)wam_bus_torque(wb, tt, sizeof tt);
        app_ctl_set_pucks_torque(a, ts, tt);
    }
    /* real time: the time this cycle's measurement really spans (a stalled host: several periods) */
    if (!c->S->lockstep && c->prev_start_ns > 0 && c->cycle_start_ns > 0) {
        app_ctl_set_cycle_time(a, (double)(c->cycle_start_ns - c->prev_start_ns) * 1e-9);
    }
    c->prev_start_ns = c->cycle_start_ns;
    app_cycle_out_t out;
    app_ctl_cycle(a, q, ls != WAM_LINK_FAULT, &out);
    real_t tau_all[PUCK_MAX_MOTORS];
    memcpy(tau_all, out.tau_nm, sizeof(real_t) * (size_t)n);
    if (c->S->has_body) {
        app_body_cycle(&c->body, a, q + n, 1.0 / c->S->P.rate_hz, tau_all + n);
    }
    {   /* the pucks' MODE as the controller wants it: IDLE (safe hold) once per change, TORQUE confirmed */
        bool idled = false;
        (void)wam_bus_pucks_mode(wb, out.pucks_idle ? PUCK_MODE_IDLE : PUCK_MODE_TORQUE, a->p.loop.torque_confirm_timeout_s,
                                 &idled);
        if (idled && !c->held && a->sup.state != SUP_IDLE && a->sup.state != SUP_INIT) {
            c->held = true;
            c->seen.safe_cycle = (int64_t)a->cycle;
        }
    }
    if (ls != WAM_LINK_OK) {
        if (c->miss_start < 0) {
            c->miss_start = (int64_t)a->cycle;
        }
    } else {
        c->miss_start = -1;
    }
    if (c->seen.first_fault_cycle < 0 && (a->sup.state == SUP_FAULT || a->sup.state == SUP_ESTOP)) {
        c->seen.first_fault_cycle = (int64_t)a->cycle;
        c->seen.first_fault_state = (int)a->sup.state;
        c->seen.link_first_miss_cycle = c->miss_start;
    }
    (void)wam_bus_send_torques(wb, tau_all);
    if (c->cf.kill && c->this_cycle == c->cf.start_cycle) {
        fprintf(stderr, "armctl: fault injection: killing myself (SIGKILL) after cycle %lld\n", (long long)c->this_cycle);
        fflush(stderr);
        raise(SIGKILL);
    }
    if (c->cf.stall_s > 0 && c->this_cycle == c->cf.start_cycle) {
        /* the host takes the CPU away after this cycle's torques: the pucks hold them (as a real
         * puck holds its last torque), the next cycle measures the span (app_ctl_set_cycle_time) */
        struct timespec ts = {(time_t)c->cf.stall_s, (long)((c->cf.stall_s - floor(c->cf.stall_s)) * 1e9)};
        while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
        }
    }
}

/* Faults, transitions, status, joint state, trace (never blocks: full queues drop and count). */
static void telemetry(ctl_t *c)
{
    app_ctl_t *a = &c->app;
    drain_faults(c, true);
    bool force_status = a->trans_n > 0;
    for (int k = 0; k < a->trans_n; k++) {
        if (!c->quiet) {
            fprintf(stderr, "armctl: t=%.3f s %s -> %s (%s): %s\n", a->t_s, supervisor_state_name(a->trans[k].t.from),
                    supervisor_state_name(a->trans[k].t.to), supervisor_event_name(a->trans[k].t.event),
                    a->trans[k].reason);
        }
        if (a->trans[k].t.event == SUP_EV_GOAL_DONE) {
            ctl_telem_traj(&c->T, a, ARMLCM_TRAJECTORY_STATUS_T_STATE_DONE, a->goal.goal_id, "");
        }
    }
    a->trans_n = 0;
    if (force_status || lcm_link_status_due(c->T.link, (int64_t)a->cycle)) {
        ctl_telem_status(&c->T, a, &c->rs, &c->wb, c->bus_load ? c->bus_load() : 0.0);
        if (c->S->has_body) {
            telem_whole_body(c);
        }
        if (a->moving) {
            ctl_telem_traj(&c->T, a, ARMLCM_TRAJECTORY_STATUS_T_STATE_RUNNING, a->goal.goal_id, "");
        }
    }
    if (lcm_link_joint_state_due(c->T.link, (int64_t)a->cycle)) {
        ctl_telem_joint_state(&c->T, a);
    }
    if (c->tr.data && a->cycle % (uint32_t)c->trace_decim == 0) {
        ctl_trace_add(&c->tr, a);
    }
}

/* True when the run is over. */
static bool run_over(ctl_t *c)
{
    const app_ctl_t *a = &c->app;
    const ctl_setup_t *S = c->S;
    if (a->t_s >= S->max_s) {
        c->status = S->have_scn ? CTL_RUN_TIMEOUT : CTL_RUN_COMPLETED;
        return true;
    }
    if (!S->have_scn) {
        return false;
    }
    if (c->n_sched == S->scn.n_goals && (!S->has_body || app_body_done(&c->body)) && app_ctl_idle_motion(a) &&
        a->sup.state == SUP_HOLD) {
        if (c->t_done < 0) {
            c->t_done = a->t_s;
        }
        if (a->t_s - c->t_done >= S->scn.tail_s) {
            c->status = CTL_RUN_COMPLETED;
            return true;
        }
    }
    if (S->has_body && a->sup.state != SUP_FAULT && a->sup.state != SUP_ESTOP) {
        c->t_fault = -1; /* the whole-body sequence recovered from the fault (reset, enable, home) */
    }
    if (a->sup.state == SUP_FAULT || a->sup.state == SUP_ESTOP) {
        if (c->t_fault < 0) {
            c->t_fault = a->t_s;
        }
        /* a dead link answers nothing: 50 ms of waiting for it is enough (each cycle waits the
         * reply timeout, up to 1 s in lockstep) */
        if (a->t_s - c->t_fault >= (c->wb.status == WAM_LINK_FAULT ? 0.05 : 0.5)) {
            c->status = CTL_RUN_FAULT;
            return true;
        }
    }
    return false;
}

bool ctl_step(ctl_t *c)
{
    c->this_cycle = (int64_t)c->app.cycle + 1;
    intake_lcm(c);
    intake_scenario(c);
    control(c);
    if (c->on_sent != NULL) {
        c->on_sent(c->on_sent_user);
    }
    telemetry(c);
    return run_over(c);
}
