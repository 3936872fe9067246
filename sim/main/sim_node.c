#include "sim_node.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "kinematics.h"
#include "scalar_conv.h"

#define SN_MAX_OUT 32

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void world_joint_state(void *user, double *q, double *qd)
{
    const sim_node_t *sn = user;
    sim_world_get_state(sn->w, q, qd);
    if (!sn->lockstep && sn->stepping) {
        /* real time: a puck samples its encoder when asked, and the world steps whole control periods, so
         * the state its last step left is carried on at its rate to the request's instant. Without it a
         * request read a position up to a period old: the controller, timing its cycles by its own clock,
         * read a period's motion twice or not at all whenever its requests drifted across the world's
         * step (a ±15 % rate spike through its filter, several N·m in the momentum observer: a false
         * contact). Lockstep needs none: every request comes right after its step. */
        double ahead = (double)(wall_us() - sn->next_step_wall_us) * 1e-6 + sn->period_s;
        ahead = fmin(fmax(ahead, 0.0), 1.5 * sn->period_s); /* a step waits up to half a period (step_wait_us) */
        int n = sim_world_n_joints(sn->w);
        for (int j = 0; j < n && j < SIM_MAX_JOINTS; j++) {
            q[j] += qd[j] * ahead;
        }
    }
}

static double world_point_speed(void *user)
{
    const sim_node_t *sn = user;
    return sn->tool_speed_m_s;
}

static double seg_dist(const double p[3], const double a[3], const double b[3])
{
    double ab[3], l2 = 0, t = 0;
    for (int i = 0; i < 3; i++) {
        ab[i] = b[i] - a[i];
        l2 += ab[i] * ab[i];
        t += (p[i] - a[i]) * ab[i];
    }
    t = l2 > 0 ? t / l2 : 0;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    double d2 = 0;
    for (int i = 0; i < 3; i++) {
        double e = p[i] - a[i] - t * ab[i];
        d2 += e * e;
    }
    return sqrt(d2);
}

static void tool_point(const sim_node_t *sn, const double *q, double p[3])
{
    real_t qr[CHAIN_MAX_JOINTS];
    for (int i = 0; i < sn->m->n_joints; i++) {
        qr[i] = r_from_double(q[i]);
    }
    frame_t f;
    if (kinematics_fk(sn->m, qr, &f) == KIN_OK) {
        for (int i = 0; i < 3; i++) {
            p[i] = r_to_double(f.p.x[i]);
        }
    }
}

static int fault_number(const char *v, double lo, double hi, double *x)
{
    char *end;
    *x = strtod(v, &end);
    return (end != v && *end == '\0' && isfinite(*x) && *x >= lo && *x <= hi) ? 0 : -1;
}

int sim_fault_parse(sim_fault_t *f, const char *kv, double rate_hz, char *err, size_t errlen)
{
    const char *eq = strchr(kv, '=');
    if (eq == NULL) {
        snprintf(err, errlen, "fault '%s' is not key=value", kv);
        return -1;
    }
    char key[48];
    snprintf(key, sizeof key, "%.*s", (int)(eq - kv) < 47 ? (int)(eq - kv) : 47, kv);
    const char *v = eq + 1;
    double x = 0;
    static const struct {
        const char *key;
        double lo, hi;
    } keys[] = {{"start_s", 0, 1e6},          {"can_drop_pct", 0, 100},      {"can_delay_ms", 0, 1000},
                {"silence_puck", 1, 31},      {"pendant_estop", 0, 1},       {"sim_stop", 0, 1},
                {"heartbeat_timeout_s", 1e-4, 60}, {"lockstep_stall_s", 1e-3, 60}, {"seed", 0, 4294967295.0},
                {"torque_limit_frac", 1e-3, 1}};
    int k = -1;
    for (int i = 0; i < (int)(sizeof keys / sizeof keys[0]); i++) {
        if (strcmp(key, keys[i].key) == 0) {
            k = i;
        }
    }
    if (k < 0) {
        return 1;
    }
    if (fault_number(v, keys[k].lo, keys[k].hi, &x) != 0) {
        snprintf(err, errlen, "fault %s = '%s': not a number in [%g, %g]", key, v, keys[k].lo, keys[k].hi);
        return -1;
    }
    switch (k) {
    case 0:
        f->start_step = (int64_t)llround(x * rate_hz);
        break;
    case 1:
        f->drop_frac = x / 100.0;
        break;
    case 2:
        f->delay_us = (int64_t)llround(x * 1e3);
        break;
    case 3:
        f->silence_node = (int)x;
        break;
    case 4:
        f->pendant_estop = x != 0;
        break;
    case 5:
        f->stop = x != 0;
        break;
    case 6:
        f->heartbeat_timeout_s = x;
        break;
    case 7:
        f->lockstep_stall_s = x;
        break;
    case 8:
        f->seed = (uint32_t)x;
        break;
    default:
        f->torque_limit_frac = x;
        break;
    }
    return 0;
}

int sim_node_truth_alloc(sim_node_t *sn, size_t rows)
{
    sim_truth_series_t *ts = &sn->truth;
    ts->n_joints = sn->m->n_joints;
    ts->cols = 4 + 2 * ts->n_joints;
    ts->n = 0;
    ts->cap = rows;
    ts->row = calloc(rows * (size_t)ts->cols, sizeof(double));
    return ts->row != NULL ? 0 : -1;
}

int sim_node_truth_write(sim_node_t *sn, const char *path)
{
    sim_truth_series_t *ts = &sn->truth;
    if (ts->row == NULL) {
        return 0;
    }
    FILE *f = fopen(path, "w");
    int rc = -1;
    if (f != NULL) {
        fprintf(f, "step,t_s,contact,contact_force_n");
        for (int j = 0; j < ts->n_joints; j++) {
            fprintf(f, ",tau_ext%d", j + 1);
        }
        for (int j = 0; j < ts->n_joints; j++) {
            fprintf(f, ",q%d", j + 1);
        }
        fprintf(f, "\n");
        for (size_t k = 0; k < ts->n; k++) {
            const double *r = ts->row + k * (size_t)ts->cols;
            fprintf(f, "%.0f,%.6f,%.0f,%.6g", r[0], r[1], r[2], r[3]);
            for (int c = 4; c < ts->cols; c++) {
                fprintf(f, ",%.9g", r[c]);
            }
            fprintf(f, "\n");
        }
        rc = fclose(f) == 0 ? 0 : -1;
    }
    free(ts->row);
    ts->row = NULL;
    ts->n = ts->cap = 0;
    return rc;
}

int sim_node_init(sim_node_t *sn, can_if_t *c, char *err, size_t errlen)
{
    sn->can = c;
    sn->w = sim_world_create(sn->m, sn->scfg, err, errlen);
    if (sn->w == NULL) {
        return -1;
    }
    if (sn->scfg->pelvis.enabled) {
        for (int k = 0; k < SIM_PELVIS_DOF; k++) {
            sn->q0[sn->m->n_joints + k] = sn->scfg->pelvis.home[k];
        }
    }
    if (sim_world_set_q(sn->w, sn->q0) != 0) {
        snprintf(err, errlen, "simulator: start configuration outside the joint limits");
        sim_world_destroy(sn->w);
        sn->w = NULL;
        return -1;
    }
    if (sn->scene != NULL && sim_world_load_scene(sn->w, sn->scene, err, errlen) != 0) {
        sim_world_destroy(sn->w);
        sn->w = NULL;
        return -1;
    }
    /* the robot's collision shapes (config/robots/<name>_collision.ini, when there is one) against the
     * scene's static objects: the ground-truth distances and contacts of the report */
    char cpath[256];
    snprintf(cpath, sizeof cpath, "config/robots/%s_collision.ini", sn->m->name);
    if (obstacle_truth_init(&sn->ot, sn->m, sn->scene, cpath, err, errlen) != 0) {
        sim_world_destroy(sn->w);
        sn->w = NULL;
        return -1;
    }
    sn->wall0_us = wall_us();
    sn->last_rx_wall_us = sn->wall0_us;
    sn->t_us = 0;
    pucks_world_t pw = {.user = sn, .joint_state = world_joint_state, .point_speed = world_point_speed};
    pucks_init(&sn->pk, sn->bus, pw, sn->t_us);
    sn->pk.auto_activate = sn->auto_activate;
    sn->pk.operator_reactivate = sn->operator_reactivate;
    sn->torque_groups = 0;
    for (int i = 0; i < sn->bus->n_pucks; i++) {
        sn->torque_groups |= 1u << (sn->bus->puck[i].torque_group & 0xFu);
    }
    bus_time_cycle_init(&sn->cyc, sn->bus->bitrate_bit_s, (int64_t)llround(sn->period_s * 1e9));
    tool_point(sn, sn->q0, sn->prev_tool);
    sn->gt_limit_margin_min_rad = 1e9;
    sn->fault_active = false;
    sn->stopped = false;
    sn->stalled = false;
    sn->fault_step = -1;
    sn->idle_step = -1;
    sn->last_getp_step = -1;
    sn->stall_step = -1;
    sn->rng = sn->fault.seed ? sn->fault.seed : 0x2545F491u;
    sn->dq_head = sn->dq_n = 0;
    return 0;
}

void sim_node_close(sim_node_t *sn)
{
    sim_world_destroy(sn->w);
    sn->w = NULL;
}

static void send_now(sim_node_t *sn, const can_frame_t *f)
{
    if (can_send(sn->can, f) == CAN_OK) {
        sn->frames_tx++;
    }
    (void)bus_time_cycle_add(&sn->cyc, f);
}

/* xorshift32: a reproducible drop pattern (the seed is in the scenario) */
static double fault_uniform(sim_node_t *sn)
{
    uint32_t x = sn->rng;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    sn->rng = x;
    return (double)x / 4294967296.0;
}

static void send_all(sim_node_t *sn, const can_frame_t *out, int k)
{
    for (int i = 0; i < k; i++) {
        const can_frame_t *f = &out[i];
        if (sn->fault_active) {
            if (sn->fault.silence_node > 0 && puck_id_from(f->id) == sn->fault.silence_node) {
                sn->fault_silenced++;
                continue;
            }
            if (sn->fault.drop_frac > 0 && fault_uniform(sn) < sn->fault.drop_frac) {
                sn->fault_dropped++;
                continue;
            }
            if (sn->fault.delay_us > 0) {
                if (sn->dq_n >= SIM_FAULT_DELAY_SLOTS) {
                    sn->fault_dropped++; /* the delay line is full: the frame is lost */
                    continue;
                }
                int slot = (sn->dq_head + sn->dq_n) % SIM_FAULT_DELAY_SLOTS;
                sn->dq[slot] = *f;
                sn->dq_due_us[slot] = wall_us() + sn->fault.delay_us;
                sn->dq_n++;
                sn->fault_delayed++;
                continue;
            }
        }
        send_now(sn, f);
    }
}

/* Sends the delayed frames that are due; returns the wall time (µs) until the next one (-1: none). */
static int64_t flush_delayed(sim_node_t *sn)
{
    int64_t now = wall_us();
    while (sn->dq_n > 0 && sn->dq_due_us[sn->dq_head] <= now) {
        send_now(sn, &sn->dq[sn->dq_head]);
        sn->dq_head = (sn->dq_head + 1) % SIM_FAULT_DELAY_SLOTS;
        sn->dq_n--;
    }
    return sn->dq_n > 0 ? sn->dq_due_us[sn->dq_head] - now : -1;
}

/* After the injection: the first step at which some puck left TORQUE (the arm brakes: the safe state). */
static void note_idle(sim_node_t *sn)
{
    if (!sn->fault_active || sn->idle_step >= 0) {
        return;
    }
    int mode_code = puck_prop_code(PUCK_TABLE_MOTOR_175, PUCK_P_MODE);
    for (int i = 0; i < sn->pk.n && mode_code >= 0; i++) {
        if (sn->pk.p[i].props[mode_code] != PUCK_MODE_TORQUE) {
            sn->idle_step = (int64_t)sn->steps;
            return;
        }
    }
}

static void fault_start(sim_node_t *sn)
{
    sn->fault_active = true;
    sn->fault_step = (int64_t)sn->steps;
    if (sn->fault.pendant_estop) {
        safety_module_estop(&sn->pk.sm);
    }
    if (sn->fault.torque_limit_frac > 0) {
        /* a torque limit the arm's motion exceeds: the safety module's TL2 (puck torque counts) lowered */
        int tl2 = puck_prop_code(PUCK_TABLE_SAFETY_61, PUCK_P_TL2);
        if (tl2 >= 0 && tl2 < 128) {
            sn->pk.sm.ram[tl2] = (int32_t)llround(sn->fault.torque_limit_frac * (double)sn->pk.sm.ram[tl2]);
        }
    }
    if (sn->fault.stop) {
        sn->stopped = true;
    }
}

/* One control period of the world with the pucks' current torques. */
static void step_world(sim_node_t *sn)
{
    int n = sim_world_n_joints(sn->w);
    double q[SIM_MAX_JOINTS], qd[SIM_MAX_JOINTS], jt[SIM_MAX_JOINTS] = {0};
    sim_world_get_state(sn->w, q, qd);
    /* Pucks in IDLE brake: an ODE motor holding zero velocity (a stiff viscous torque computed once
     * per period would be unstable on the light wrist links), torque commands ignored. */
    int mode_code = puck_prop_code(PUCK_TABLE_MOTOR_175, PUCK_P_MODE);
    bool braking = false;
    for (int i = 0; i < sn->pk.n; i++) {
        if (mode_code >= 0 && sn->pk.p[i].props[mode_code] != PUCK_MODE_TORQUE) {
            braking = true;
        }
    }
    if (braking != sn->braking) {
        for (int j = 0; j < sn->m->n_joints; j++) {
            sim_world_set_brake(sn->w, j, braking ? r_to_double(sn->m->joint[j].tau_max_nm) : 0.0);
        }
        /* the pelvis drives brake too (a humanoid in IDLE holds its stance; their effort limit) */
        for (int j = sn->m->n_joints; j < n; j++) {
            sim_world_set_brake(sn->w, j, braking ? sn->scfg->pelvis.effort_max[j - sn->m->n_joints] : 0.0);
        }
        sn->braking = braking;
    }
    if (!braking) {
        pucks_joint_torques(&sn->pk, qd, jt);
    }
    sim_world_set_torque(sn->w, jt);
    /* the period's internal steps one by one: the contact force and the external torques of each
     * (a contact's peak may last one internal step), for the report and the ground-truth series */
    const bool watch = sn->ot.n_obstacles > 0 || sn->scene != NULL || sn->truth.row != NULL;
    const double dt = sn->scfg->dt_s;
    long n_sub = dt > 0 ? lround(sn->period_s / dt) : 1;
    bool touched = false;
    double force_max = 0, tau_ext_sum[SIM_MAX_JOINTS] = {0};
    if (n_sub < 1 || fabs((double)n_sub * dt - sn->period_s) > 1e-9) {
        n_sub = 1; /* not a whole number of internal steps: sim_world_step refuses it as before */
    }
    for (long i = 0; i < n_sub; i++) {
        (void)sim_world_step(sn->w, n_sub == 1 ? sn->period_s : dt);
        if (watch) {
            const sim_contact_t *ct;
            int nc = sim_world_contacts(sn->w, &ct);
            double f = obstacle_truth_contacts(&sn->ot, ct, nc);
            touched |= f >= 0;
            force_max = fmax(force_max, f);
        }
        if (sn->truth.row != NULL) {
            double te[SIM_MAX_JOINTS];
            sim_world_tau_ext(sn->w, te);
            for (int j = 0; j < n; j++) {
                tau_ext_sum[j] += te[j];
            }
        }
    }
    sn->steps++;
    sn->t_us += (int64_t)llround(sn->period_s * 1e6);
    if (sn->steps == 1 && sn->fault.heartbeat_timeout_s > 0) {
        sn->pk.sm.heartbeat_timeout_us = (int64_t)llround(sn->fault.heartbeat_timeout_s * 1e6);
    }
    /* start_s alone injects nothing here but marks the instant a controller-side fault is injected
     * at, so the step the pucks leave TORQUE is recorded for every fault */
    if (!sn->fault_active && sn->fault.start_step >= 0 && (int64_t)sn->steps >= sn->fault.start_step) {
        fault_start(sn);
    }
    sim_world_get_state(sn->w, q, qd);
    double p[3] = {0, 0, 0};
    tool_point(sn, q, p);
    double d2 = 0;
    for (int i = 0; i < 3; i++) {
        d2 += (p[i] - sn->prev_tool[i]) * (p[i] - sn->prev_tool[i]);
        sn->prev_tool[i] = p[i];
    }
    sn->tool_speed_m_s = sqrt(d2) / sn->period_s;
    /* ground truth against the commanded polyline and the limits, while the controller drives the arm */
    if (!braking) {
        if (sn->n_segments > 0) {
            double d = 1e9;
            for (int s = 0; s < sn->n_segments; s++) {
                d = fmin(d, seg_dist(p, sn->seg_a[s], sn->seg_b[s]));
            }
            if (d > sn->gt_path_max_m) {
                sn->gt_path_max_m = d;
                sn->gt_path_max_t_s = sim_world_time(sn->w); /* the physics clock: t_us counts start-up's wall time too */
            }
            sn->gt_path_sq_sum += d * d;
        }
        sn->gt_n++;
        for (int i = 0; i < n && i < sn->m->n_joints; i++) {
            const chain_joint_t *j = &sn->m->joint[i];
            sn->gt_qd_ratio_max = fmax(sn->gt_qd_ratio_max, fabs(qd[i]) / r_to_double(j->qd_max_rad_s));
            double mg = fmin(q[i] - r_to_double(j->q_min_rad), r_to_double(j->q_max_rad) - q[i]);
            sn->gt_limit_margin_min_rad = fmin(sn->gt_limit_margin_min_rad, mg);
        }
    }
    if (watch) {
        obstacle_truth_step(&sn->ot, sn->m, q, touched, sim_world_time(sn->w));
    }
    sim_truth_series_t *ts = &sn->truth;
    if (ts->row != NULL && ts->n < ts->cap) {
        double *r = ts->row + ts->n * (size_t)ts->cols;
        r[0] = (double)sn->steps;
        r[1] = sim_world_time(sn->w);
        r[2] = touched ? 1 : 0;
        r[3] = touched ? force_max : 0;
        for (int j = 0; j < ts->n_joints; j++) {
            r[4 + j] = tau_ext_sum[j] / (double)n_sub;
            r[4 + ts->n_joints + j] = q[j];
        }
        ts->n++;
    }
    /* bus time of the cycle just ended */
    double load = (double)bus_time_cycle_load_ppm(&sn->cyc) / 1e6;
    sn->load_sum += load;
    sn->load_n++;
    sn->load_max = fmax(sn->load_max, load);
    if (sn->cyc.bits > sn->cycle_bits_max) {
        sn->cycle_bits_max = sn->cyc.bits;
    }
    if (sn->cyc.frames > sn->cycle_frames_max) {
        sn->cycle_frames_max = sn->cyc.frames;
    }
    if (!bus_time_cycle_fits(&sn->cyc)) {
        sn->cycles_not_fitting++;
    }
    bus_time_cycle_init(&sn->cyc, sn->bus->bitrate_bit_s, (int64_t)llround(sn->period_s * 1e9));
    can_frame_t out[SN_MAX_OUT];
    int k = pucks_update(&sn->pk, sn->t_us, out, SN_MAX_OUT);
    send_all(sn, out, k);
    note_idle(sn);
    if (sn->on_step) {
        sn->on_step(sn->on_step_user, sn);
    }
}

/* Real time: how long past its scheduled instant a world step waits for the controller's torques (µs).
 * A puck applies a torque when it receives it; the world steps whole periods, so it steps when a cycle's
 * torques have all arrived (sim_node_run) and re-anchors its schedule there, and a step only falls due
 * on the wall clock alone this long after its instant (the controller late or stalled: the pucks' last
 * torques). Without the wait the world stepped on its own grid and a cycle's torques, arriving within
 * the jitter of a step, were applied now at once and now a period late: the momentum observer, told
 * the last command was applied over the last period, read each torque change of a late one as an
 * external torque (3 N·m at the corners of wam7_default_gains' lines in real time). */
static int64_t step_wait_us(const sim_node_t *sn)
{
    return (int64_t)llround(0.5 * sn->period_s * 1e6);
}

/* Real time: the world steps it owes at wall time now (µs), one period each, at once; far behind (a
 * debugger, an overload) it resynchronises instead of racing. Returns the steps taken. */
static int catch_up(sim_node_t *sn, int64_t now)
{
    int n = 0;
    const int64_t period_us = (int64_t)llround(sn->period_s * 1e6);
    while (sn->next_step_wall_us + step_wait_us(sn) <= now && !sn->stopped) {
        step_world(sn);
        n++;
        sn->next_step_wall_us += period_us;
        if (sn->next_step_wall_us < now - 100000) {
            sn->next_step_wall_us = now + period_us; /* far behind: do not race */
            break;
        }
    }
    return n;
}

int sim_node_run(sim_node_t *sn, int64_t budget_us)
{
    int64_t end = wall_us() + budget_us;
    int steps = 0;
    can_frame_t in, out[SN_MAX_OUT];
    for (;;) {
        if (sn->stopped) {
            break;
        }
        int64_t due = flush_delayed(sn);
        int64_t now = wall_us();
        if (now >= end) {
            break;
        }
        if (sn->lockstep && sn->stepping && sn->fault.lockstep_stall_s > 0 &&
            (double)(now - sn->last_rx_wall_us) * 1e-6 > sn->fault.lockstep_stall_s) {
            /* the controller stopped stepping the world: from here the arm lives on the wall clock with
             * the pucks' last torques, and the safety module's heartbeat watches the silence */
            sn->lockstep = false;
            sn->stalled = true;
            sn->stall_step = (int64_t)sn->steps;
            sn->next_step_wall_us = now;
            if (!sn->fault_active) {
                sn->fault_active = true;
                sn->fault_step = sn->last_getp_step >= 0 ? sn->last_getp_step : (int64_t)sn->steps;
            }
        }
        if (!sn->stepping) {
            sn->t_us = now - sn->wall0_us; /* start-up: the wall clock */
        }
        int64_t timeout = end - now;
        if (!sn->lockstep && sn->stepping) {
            int64_t to_step = sn->next_step_wall_us + step_wait_us(sn) - now;
            if (to_step <= 0) {
                steps += catch_up(sn, now);
                continue;
            }
            timeout = to_step < timeout ? to_step : timeout;
        } else if (!sn->stepping) {
            int64_t ev = pucks_next_event_us(&sn->pk, sn->t_us);
            if (ev >= 0 && ev - sn->t_us < timeout) {
                timeout = ev - sn->t_us > 0 ? ev - sn->t_us : 0;
            }
            if (timeout > 10000) {
                timeout = 10000;
            }
        }
        if (due >= 0 && due < timeout) {
            timeout = due;
        }
        if (sn->lockstep && sn->stepping && sn->fault.lockstep_stall_s > 0 && timeout > 10000) {
            timeout = 10000;
        }
        can_err_t ce = can_recv(sn->can, &in, sn->draining ? 0 : timeout);
        if (sn->draining && ce != CAN_OK) {
            break; /* nothing left on the bus */
        }
        if (!sn->stepping) {
            sn->t_us = wall_us() - sn->wall0_us;
            int k = pucks_update(&sn->pk, sn->t_us, out, SN_MAX_OUT);
            send_all(sn, out, k);
        }
        if (ce != CAN_OK) {
            continue;
        }
        if (!sn->lockstep && sn->stepping) {
            /* the world at the frame's arrival: after a pause of the whole host (its hypervisor stole the
             * CPU from both threads) the steps it owes come first, so a GET P is answered with the arm's
             * position now, as a puck samples its encoder on the request, not with the one from before
             * the pause (the controller, told the pause's span, would read the arm as stopped) */
            steps += catch_up(sn, wall_us());
        }
        sn->frames_rx++;
        sn->last_rx_wall_us = wall_us();
        (void)bus_time_cycle_add(&sn->cyc, &in);
        if (in.id == PUCK_GRP_WAM && in.dlc == 1 && in.data[0] == 48) {
            sn->last_getp_step = (int64_t)sn->steps;
        }
        int k = pucks_on_frame(&sn->pk, &in, sn->t_us, out, SN_MAX_OUT);
        send_all(sn, out, k);
        note_idle(sn);
        bool torque = in.dlc == 8 && in.data[0] == 0xAA &&
                      (in.id == PUCK_GRP_LOWER_WAM || in.id == PUCK_GRP_UPPER_WAM || in.id == PUCK_GRP_PELVIS);
        if (!torque) {
            continue;
        }
        if (!sn->stepping) {
            sn->stepping = true;
            sn->next_step_wall_us = wall_us() + (int64_t)llround(sn->period_s * 1e6);
            /* the bus figures are the stepped run's: start-up's frames (wall-clock paced) stay out of
             * the first cycle's load and are counted apart */
            sn->startup_frames_rx = sn->frames_rx - 1;
            sn->startup_frames_tx = sn->frames_tx;
            bus_time_cycle_init(&sn->cyc, sn->bus->bitrate_bit_s, (int64_t)llround(sn->period_s * 1e9));
            (void)bus_time_cycle_add(&sn->cyc, &in);
        }
        sn->got_groups |= 1u << (in.id & 0xFu);
        if ((sn->got_groups & sn->torque_groups) == sn->torque_groups) {
            sn->got_groups = 0;
            if (sn->lockstep) {
                step_world(sn);
                steps++;
            } else {
                /* real time: the cycle's torques are in; a step due within the next 3/4 period (or
                 * waiting for them, step_wait_us) is taken now with them, and the schedule follows */
                const int64_t period_us = (int64_t)llround(sn->period_s * 1e6);
                int64_t t_in = wall_us();
                if (sn->next_step_wall_us - t_in <= period_us * 3 / 4 && !sn->stopped) {
                    step_world(sn);
                    steps++;
                    sn->next_step_wall_us = t_in + period_us;
                }
            }
        }
    }
    return steps;
}

int sim_node_drain(sim_node_t *sn)
{
    sn->draining = true;
    int steps = sim_node_run(sn, 1000000); /* bounded: 1 s of wall time at most */
    sn->draining = false;
    return steps;
}

void sim_node_snapshot(const sim_node_t *sn, sim_snapshot_t *s)
{
    sim_world_snapshot(sn->w, s);
}

void sim_node_write_json(const sim_node_t *sn, FILE *f)
{
    fprintf(f, "  \"sim_steps\": %llu,\n", (unsigned long long)sn->steps);
    fprintf(f, "  \"sim_time_s\": %.6f,\n", sim_world_time(sn->w));
    fprintf(f, "  \"can_bus_load\": %.6f,\n", sn->load_n ? sn->load_sum / (double)sn->load_n : 0.0);
    fprintf(f, "  \"can_bus_load_max\": %.6f,\n", sn->load_max);
    fprintf(f, "  \"can_cycle_bits_max\": %lld,\n", (long long)sn->cycle_bits_max);
    fprintf(f, "  \"can_cycle_frames_max\": %d,\n", sn->cycle_frames_max);
    fprintf(f, "  \"can_cycles_not_fitting\": %llu,\n", (unsigned long long)sn->cycles_not_fitting);
    /* a run that never reached torque has no stepped part: all its frames are start-up's */
    uint64_t su_rx = sn->stepping ? sn->startup_frames_rx : sn->frames_rx;
    uint64_t su_tx = sn->stepping ? sn->startup_frames_tx : sn->frames_tx;
    fprintf(f, "  \"sim_frames_rx\": %llu,\n", (unsigned long long)(sn->frames_rx - su_rx));
    fprintf(f, "  \"sim_frames_tx\": %llu,\n", (unsigned long long)(sn->frames_tx - su_tx));
    fprintf(f, "  \"sim_startup_frames_rx\": %llu,\n", (unsigned long long)su_rx);
    fprintf(f, "  \"sim_startup_frames_tx\": %llu,\n", (unsigned long long)su_tx);
    fprintf(f, "  \"gt_path_max_mm\": %.6f,\n", sn->gt_path_max_m * 1e3);
    fprintf(f, "  \"gt_path_max_t_s\": %.4f,\n", sn->gt_path_max_t_s);
    fprintf(f, "  \"gt_max_joint_velocity_ratio\": %.6f,\n", sn->gt_qd_ratio_max);
    fprintf(f, "  \"gt_min_joint_limit_margin_rad\": %.6f,\n",
            sn->gt_limit_margin_min_rad < 1e8 ? sn->gt_limit_margin_min_rad : 0.0);
    const safety_stats_t *ss = &sn->pk.sm.stats;
    fprintf(f, "  \"safety_faults\": {\"heartbeat\": %llu, \"torque\": %llu, \"velocity\": %llu, \"estops\": %llu},\n",
            (unsigned long long)ss->heartbeat_faults, (unsigned long long)ss->torque_faults,
            (unsigned long long)ss->velocity_faults, (unsigned long long)ss->estops);
    fprintf(f, "  \"safety_warnings\": {\"torque\": %llu, \"velocity\": %llu},\n",
            (unsigned long long)ss->torque_warnings, (unsigned long long)ss->velocity_warnings);
    fprintf(f, "  \"sim_fault_inject_step\": %lld,\n", (long long)sn->fault_step);
    fprintf(f, "  \"sim_pucks_idle_step\": %lld,\n", (long long)sn->idle_step);
    fprintf(f, "  \"sim_last_getp_step\": %lld,\n", (long long)sn->last_getp_step);
    fprintf(f, "  \"sim_stall_step\": %lld,\n", (long long)sn->stall_step);
    fprintf(f, "  \"sim_fault_frames\": {\"dropped\": %llu, \"delayed\": %llu, \"silenced\": %llu},\n",
            (unsigned long long)sn->fault_dropped, (unsigned long long)sn->fault_delayed,
            (unsigned long long)sn->fault_silenced);
    obstacle_truth_write_json(&sn->ot, sn->period_s, f);
    fprintf(f, "  \"safety_mode\": %d\n", (int)sn->pk.sm.mode);
}
