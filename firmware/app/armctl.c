/*
 * armctl - the controller program: loads the robot, controller and scenario
 * configs, brings up CAN (libbarrett's Puck start-up sequence, wam_bus.h)
 * and LCM (lcm_link.h), and runs the control loop (app_ctl.h) at the
 * configured rate, in lockstep (the CAN traffic is the clock) or real time
 * (absolute-time waits, SCHED_FIFO + mlockall when permitted).
 *
 *   armctl --scenario config/scenarios/lau_wai_line.ini [--can vcan0|inproc]
 *          [--mode lockstep|realtime] [--rate HZ] [--duration S] [--lcm-url URL | --no-lcm]
 *          [--summary FILE.json] [--trace FILE.csv] [--trace-decimation N] [--rt-priority P]
 *   armctl --robot config/robots/wam4.ini [--controller FILE] ...   (no scenario: waits for goals on LCM)
 *
 * --can inproc runs the simulated robot (ODE world + emulated pucks + safety
 * module, sim_node.h) in a second thread of this process on an in-process
 * CAN bus (can_inproc.h): the native way to measure the real-time loop on a
 * kernel without SocketCAN.
 */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app_body.h"
#include "app_ctl.h"
#include "app_obstacles.h"
#include "scene_obstacles.h"
#include "body_config.h"
#include "bus_config.h"
#include "can.h"
#include "can_inproc.h"
#include "controller_config.h"
#include "ini_patch.h"
#include "kinematics.h"
#include "lcm_link.h"
#include "robot_config.h"
#include "rt.h"
#include "scalar_conv.h"
#include "scenario_config.h"
#include "main/sim_node.h"
#include "strategy/strategy.h"
#include "wam_bus.h"

#define ERRLEN 512

typedef struct {
    const char *scenario;
    const char *robot;
    const char *controller;
    const char *can;
    const char *mode;
    const char *lcm_url;
    bool no_lcm;
    double rate_hz;
    double duration_s;
    const char *summary;
    const char *trace;
    int trace_decim;
    int rt_priority;
    int rt_cpu;    /* --rt-cpu: the control thread's CPU (-1: not pinned, CPU_AUTO: see main) */
    int plant_cpu; /* --plant-cpu: the in-process robot thread's CPU (-1: not pinned, CPU_AUTO: see main) */
    bool rt_latency_qos; /* --rt-latency-qos: hold /dev/cpu_dma_latency at 0 us while running */
    const char *sim_config;
    bool quiet;
    const char *faults[16]; /* --fault KEY=VALUE (docs/faults.md) */
    int n_faults;
} args_t;
#define CPU_AUTO (-2) /* --rt-cpu / --plant-cpu not given */

/* Controller-side fault injection (--fault; the simulator-side keys go to sim_fault_parse). */
enum { FI_GOAL_NONE = 0, FI_GOAL_NAN, FI_GOAL_INF, FI_GOAL_OUT_OF_WORKSPACE, FI_GOAL_UNREACHABLE, FI_GOAL_JOINT_LIMIT };
typedef struct {
    int64_t start_cycle;    /* the control cycle the injection happens in (-1: none) */
    bool estop;             /* operator E-stop (the ARM_OPERATOR_CMD path) */
    int goal;               /* FI_GOAL_*: a bad goal through the ARM_GOAL handler */
    bool kill;              /* SIGKILL to this process after that cycle's torques are sent */
    double reply_timeout_s; /* > 0: lockstep position-reply timeout (default 1 s, libbarrett's) */
    bool any_ctl_key;
} ctl_fault_t;

static volatile sig_atomic_t g_stop;
/* the humanoid's whole-body layer when the scenario has a [body] (for the summary) */
static const app_body_t *g_body;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static void usage(void)
{
    fprintf(stderr,
            "usage: armctl (--scenario FILE | --robot FILE) [--controller FILE] [--can IFACE|inproc]\n"
            "              [--mode lockstep|realtime] [--rate HZ] [--duration S] [--lcm-url URL | --no-lcm]\n"
            "              [--summary FILE.json] [--trace FILE.csv] [--trace-decimation N] [--rt-priority P]\n"
            "              [--rt-cpu N] [--plant-cpu N] [--rt-latency-qos] [--sim-config FILE] [--quiet]\n"
            "              [--fault KEY=VALUE ...]\n");
}

static int parse_args(int argc, char **argv, args_t *a)
{
    memset(a, 0, sizeof *a);
    a->trace_decim = 1;
    a->rt_priority = 50; /* libbarrett's RT priority */
    a->rt_cpu = CPU_AUTO;
    a->plant_cpu = CPU_AUTO;
    for (int i = 1; i < argc; i++) {
        const char *k = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
#define ARG(name, field)                                                                                               \
    if (strcmp(k, name) == 0) {                                                                                        \
        if (v == NULL) {                                                                                               \
            fprintf(stderr, "armctl: %s needs a value\n", name);                                                       \
            return -1;                                                                                                 \
        }                                                                                                              \
        a->field = v;                                                                                                  \
        i++;                                                                                                           \
        continue;                                                                                                      \
    }
        ARG("--scenario", scenario)
        ARG("--robot", robot)
        ARG("--controller", controller)
        ARG("--can", can)
        ARG("--mode", mode)
        ARG("--lcm-url", lcm_url)
        ARG("--summary", summary)
        ARG("--trace", trace)
        ARG("--sim-config", sim_config)
#undef ARG
        if (strcmp(k, "--fault") == 0 && v != NULL) {
            if (a->n_faults >= 16) {
                fprintf(stderr, "armctl: at most 16 --fault options\n");
                return -1;
            }
            a->faults[a->n_faults++] = v;
            i++;
            continue;
        }
        if (strcmp(k, "--no-lcm") == 0) {
            a->no_lcm = true;
            continue;
        }
        if (strcmp(k, "--quiet") == 0) {
            a->quiet = true;
            continue;
        }
        if (strcmp(k, "--rt-latency-qos") == 0) {
            a->rt_latency_qos = true;
            continue;
        }
        if ((strcmp(k, "--rate") == 0 || strcmp(k, "--duration") == 0 || strcmp(k, "--trace-decimation") == 0 ||
             strcmp(k, "--rt-priority") == 0 || strcmp(k, "--rt-cpu") == 0 || strcmp(k, "--plant-cpu") == 0) &&
            v != NULL) {
            char *end;
            double x = strtod(v, &end);
            if (*end != '\0' || !isfinite(x)) {
                fprintf(stderr, "armctl: %s: '%s' is not a number\n", k, v);
                return -1;
            }
            if (strcmp(k, "--rate") == 0) {
                a->rate_hz = x;
            } else if (strcmp(k, "--duration") == 0) {
                a->duration_s = x;
            } else if (strcmp(k, "--trace-decimation") == 0) {
                a->trace_decim = x < 1 ? 1 : (int)x;
            } else if (strcmp(k, "--rt-cpu") == 0) {
                a->rt_cpu = x < 0 ? -1 : (int)x;
            } else if (strcmp(k, "--plant-cpu") == 0) {
                a->plant_cpu = x < 0 ? -1 : (int)x;
            } else {
                a->rt_priority = (int)x;
            }
            i++;
            continue;
        }
        if (strcmp(k, "--help") == 0 || strcmp(k, "-h") == 0) {
            usage();
            exit(0);
        }
        fprintf(stderr, "armctl: unknown or incomplete option '%s'\n", k);
        usage();
        return -1;
    }
    if (a->scenario == NULL && a->robot == NULL) {
        fprintf(stderr, "armctl: give --scenario or --robot\n");
        usage();
        return -1;
    }
    return 0;
}

/* ---- the in-process plant (--can inproc) ---------------------------------- */

typedef struct {
    sim_node_t node;
    int rt_priority; /* > 0: SCHED_FIFO at this priority (the real robot's pucks do not wait for the OS) */
    int cpu;         /* >= 0: pinned to this CPU (realtime) */
    atomic_int stop;
    atomic_int ready;
    int failed;
    char err[ERRLEN];
} plant_t;

static void *plant_main(void *arg)
{
    plant_t *pl = arg;
    if (!(rt_thread_setup(pl->rt_priority, pl->cpu) & 2)) { /* best effort, like rt_setup */
        pl->cpu = -1;                                         /* not pinned (the summary says so) */
    }
    atomic_store(&pl->ready, 1);
    while (!atomic_load(&pl->stop)) {
        sim_node_run(&pl->node, 20000);
        if (pl->node.stopped) {
            /* fault sim_stop: the robot's side of the bus is dead from here on */
            struct timespec ts = {0, 1000000};
            nanosleep(&ts, NULL);
        }
    }
    return NULL;
}

/* ---- the trace: preallocated, written at exit ------------------------------ */

typedef struct {
    int n;       /* joints */
    int cols;
    size_t rows, cap;
    float *data;
} trace_t;

static const char *const trace_fixed_cols[] = {
    "t_s", "state", "goal_id", "path_time_s", "pd_x", "pd_y", "pd_z", "p_x", "p_y", "p_z", "path_err_m",
    "track_err_m", "theta_pre_rad", "theta_rate_rad_s", "strategy", "rule", "manipulability", "det_square",
    "sing_class", "path_scale", "blend_max", "rot_err_rad"};
#define TRACE_FIXED 22
#define TRACE_PER_JOINT 5 /* q, qd, q_sp, qd_sp, tau */

static int trace_init(trace_t *t, int n, size_t rows)
{
    t->n = n;
    t->cols = TRACE_FIXED + TRACE_PER_JOINT * n;
    t->cap = rows;
    t->rows = 0;
    t->data = calloc(rows * (size_t)t->cols, sizeof(float));
    return t->data ? 0 : -1;
}

static void trace_add(trace_t *t, const app_ctl_t *a)
{
    if (t->data == NULL || t->rows >= t->cap) {
        return;
    }
    float *r = t->data + t->rows * (size_t)t->cols;
    const redundancy_telemetry_t *tm = &a->tm;
    bool v = a->tm_valid;
    double wmax = 0;
    if (v) {
        for (int s = 0; s < STRATEGY_MAX; s++) {
            wmax = fmax(wmax, r_to_double(tm->hier.weight[s]));
        }
    }
    double fixed[TRACE_FIXED] = {
        a->t_s,
        (double)a->sup.state,
        (double)(a->moving ? a->goal.goal_id : -1),
        v ? r_to_double(tm->path_time_s) : 0,
        a->desired_p[0],
        a->desired_p[1],
        a->desired_p[2],
        a->tool_p[0],
        a->tool_p[1],
        a->tool_p[2],
        v ? a->path_err_m : 0,
        v ? a->track_err_m : 0,
        v ? r_to_double(tm->theta_pre_rad) : 0,
        v ? r_to_double(tm->theta_pre_rate_rad_s) : 0,
        v ? (double)tm->hier.active : -1,
        v ? (double)tm->hier.rule : -1,
        v ? r_to_double(tm->manipulability) : 0,
        v ? r_to_double(tm->det_square) : 0,
        v ? (double)tm->sing_class : -1,
        v ? r_to_double(tm->path_scale) : 1,
        wmax,
        v ? r_to_double(tm->rot_error_rad) : 0,
    };
    for (int c = 0; c < TRACE_FIXED; c++) {
        r[c] = (float)fixed[c];
    }
    float *j = r + TRACE_FIXED;
    for (int i = 0; i < t->n; i++) {
        j[i] = (float)r_to_double(a->q[i]);
        j[t->n + i] = (float)r_to_double(a->qd[i]);
        j[2 * t->n + i] = (float)r_to_double(a->q_sp[i]);
        j[3 * t->n + i] = (float)r_to_double(a->qd_sp[i]);
        j[4 * t->n + i] = (float)r_to_double(a->tau[i]);
    }
    t->rows++;
}

static int trace_write(const trace_t *t, const char *path)
{
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        return -1;
    }
    for (int c = 0; c < TRACE_FIXED; c++) {
        fprintf(f, "%s%s", c ? "," : "", trace_fixed_cols[c]);
    }
    static const char *const per[TRACE_PER_JOINT] = {"q", "qd", "q_sp", "qd_sp", "tau"};
    for (int k = 0; k < TRACE_PER_JOINT; k++) {
        for (int i = 0; i < t->n; i++) {
            fprintf(f, ",%s%d", per[k], i + 1);
        }
    }
    fprintf(f, "\n");
    for (size_t r = 0; r < t->rows; r++) {
        const float *row = t->data + r * (size_t)t->cols;
        for (int c = 0; c < t->cols; c++) {
            fprintf(f, "%s%.7g", c ? "," : "", (double)row[c]);
        }
        fprintf(f, "\n");
    }
    return fclose(f);
}

/* ---- LCM telemetry ---------------------------------------------------------- */

static int8_t lcm_state(sup_state_t s)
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

/* strategy table index -> strategy_telemetry_t STRATEGY_* */
static int8_t lcm_strategy(int idx)
{
    if (idx < 0 || idx >= strategy_count) {
        return ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_NONE;
    }
    const char *n = strategy_table[idx]->name;
    if (strcmp(n, "fcc_oa") == 0) {
        return ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_FCC_OA;
    }
    if (strcmp(n, "sjvem") == 0 || strcmp(n, "escape") == 0) {
        return ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_SJVEM;
    }
    if (strcmp(n, "mjac") == 0) {
        return ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_MJAC;
    }
    if (strcmp(n, "ieo") == 0) {
        return ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_IEO;
    }
    if (strcmp(n, "explicit") == 0) {
        return ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_EXPLICIT;
    }
    return ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_FIXED;
}

static int8_t lcm_rule(hierarchy_rule_t r)
{
    switch (r) {
    case HIER_RULE_FCC_TORQUE:
        return ARMLCM_STRATEGY_TELEMETRY_T_RULE_TORQUE;
    case HIER_RULE_FCC_PROXIMITY:
        return ARMLCM_STRATEGY_TELEMETRY_T_RULE_OBSTACLE;
    case HIER_RULE_SJVEM_VELOCITY:
        return ARMLCM_STRATEGY_TELEMETRY_T_RULE_VELOCITY;
    case HIER_RULE_SJVEM_DET:
    case HIER_RULE_ESCAPE:
        return ARMLCM_STRATEGY_TELEMETRY_T_RULE_SINGULARITY;
    case HIER_RULE_MJAC_LIMIT:
        return ARMLCM_STRATEGY_TELEMETRY_T_RULE_JOINT_LIMIT;
    case HIER_RULE_REGION:
    case HIER_RULE_DEFAULT_POLICY:
        return ARMLCM_STRATEGY_TELEMETRY_T_RULE_REGION;
    default:
        return ARMLCM_STRATEGY_TELEMETRY_T_RULE_NONE;
    }
}

typedef struct {
    lcm_link_t *link;
    int64_t utime0;
    armlcm_controller_status_t st;
    double weights[ARMLCM_STRATEGY_TELEMETRY_T_MAX_STRATEGIES];
    lcm_link_stats_buf_t lbuf;
    char robot[CHAIN_NAME_LEN];
    char reason[APP_REASON_LEN];
} telem_t;

static int64_t sim_utime(const app_ctl_t *a)
{
    return (int64_t)llround(a->t_s * 1e6);
}

static void post_status(telem_t *T, const app_ctl_t *a, const rt_stats_t *rs, const wam_bus_t *wb,
                        double bus_load)
{
    armlcm_controller_status_t *s = &T->st;
    memset(s, 0, sizeof *s);
    s->utime = sim_utime(a);
    s->cycle = a->cycle;
    s->robot = T->robot;
    s->state = lcm_state(a->sup.state);
    s->previous_state = lcm_state((sup_state_t)a->prev_state);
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
            int8_t k = lcm_strategy(i);
            if (k >= 0 && k < ARMLCM_STRATEGY_TELEMETRY_T_MAX_STRATEGIES) {
                T->weights[k] += r_to_double(tm->hier.weight[i]);
            }
        }
        double sum = 0;
        for (int k = 0; k < 6; k++) {
            sum += T->weights[k];
        }
        if (sum > 0) {
            for (int k = 0; k < 6; k++) {
                T->weights[k] /= sum;
            }
        } else {
            T->weights[ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_FIXED] = 1.0;
        }
        t->n_strategies = 6;
        t->active_strategy = lcm_strategy(tm->hier.active);
        t->theta_pre_rad = r_to_double(tm->theta_pre_rad);
        t->rule_fired = lcm_rule(tm->hier.rule);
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
    s->can.bus_state = wb->status == WAM_LINK_FAULT ? ARMLCM_CAN_STATS_T_BUS_OFF
                       : wb->status == WAM_LINK_DEGRADED ? ARMLCM_CAN_STATS_T_BUS_WARNING
                                                         : ARMLCM_CAN_STATS_T_BUS_ACTIVE;
    lcm_link_fill_stats(T->link, &s->lcm, &T->lbuf);
    (void)lcm_link_post_status(T->link, s);
}

static void post_joint_state(telem_t *T, const app_ctl_t *a)
{
    double q[CHAIN_MAX_JOINTS], qd[CHAIN_MAX_JOINTS], tau[CHAIN_MAX_JOINTS];
    for (int i = 0; i < a->n; i++) {
        q[i] = r_to_double(a->q[i]);
        qd[i] = r_to_double(a->qd[i]);
        tau[i] = r_to_double(a->tau[i]);
    }
    armlcm_joint_state_t js = {.utime = sim_utime(a),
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

static void post_traj(telem_t *T, const app_ctl_t *a, int state, int32_t goal_id, const char *reason)
{
    armlcm_trajectory_status_t ts;
    memset(&ts, 0, sizeof ts);
    ts.utime = sim_utime(a);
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

static void post_fault(telem_t *T, const app_ctl_t *a, const app_fault_event_t *fe)
{
    armlcm_fault_t f;
    memset(&f, 0, sizeof f);
    f.utime = sim_utime(a);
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

/* ---- fault log for the summary ------------------------------------------------ */

#define FAULT_LOG_MAX 32
typedef struct {
    double t_s;
    uint32_t cycle;
    app_fault_t code;
    int severity;
    char text[APP_REASON_LEN];
} fault_log_t;
static fault_log_t g_faults[FAULT_LOG_MAX];
static int g_n_faults;

static void log_fault(const app_ctl_t *a, const app_fault_event_t *fe)
{
    if (g_n_faults >= FAULT_LOG_MAX) {
        return;
    }
    fault_log_t *f = &g_faults[g_n_faults++];
    f->t_s = a->t_s;
    f->cycle = a->cycle;
    f->code = fe->code;
    f->severity = fe->severity;
    snprintf(f->text, sizeof f->text, "%s", fe->text);
}

static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"' || *s == '\\') {
            fputc('\\', f);
            fputc(*s, f);
        } else if ((unsigned char)*s < 0x20) {
            fputc(' ', f);
        } else {
            fputc(*s, f);
        }
    }
    fputc('"', f);
}

/* ---- goals ----------------------------------------------------------------- */

static void goal_from_scenario(const scn_goal_t *sg, int id, app_goal_t *g)
{
    memset(g, 0, sizeof *g);
    g->goal_id = id;
    g->has_start = sg->has_start;
    memcpy(g->start_m, sg->start_m, sizeof g->start_m);
    memcpy(g->target_m, sg->target_m, sizeof g->target_m);
    g->speed_m_s = sg->speed_m_s;
    g->loop = sg->loop == SCN_LOOP_OPEN ? APP_LOOP_OPEN : APP_LOOP_CLOSED;
    g->policy = (int)sg->policy;
    g->fixed_joint = sg->fixed_joint;
    g->sine_amplitude_rad = sg->sine_amplitude_rad;
    g->sine_period_s = sg->sine_period_s;
}

static int goal_from_lcm(const armlcm_cartesian_goal_t *m, app_goal_t *g, char *why, size_t len)
{
    memset(g, 0, sizeof *g);
    g->goal_id = m->goal_id;
    if (m->frame != ARMLCM_CARTESIAN_GOAL_T_FRAME_BASE) {
        snprintf(why, len, "goal %d refused: only FRAME_BASE goals are supported", (int)m->goal_id);
        return -1;
    }
    g->hold = m->kind == ARMLCM_CARTESIAN_GOAL_T_KIND_HOLD;
    g->has_start = m->kind == ARMLCM_CARTESIAN_GOAL_T_KIND_LINE;
    for (int i = 0; i < 3; i++) {
        g->start_m[i] = m->start.position_m[i];
        g->target_m[i] = m->target.position_m[i];
    }
    g->has_orientation = true;
    for (int i = 0; i < 4; i++) {
        g->target_quat_wxyz[i] = m->target.quat_wxyz[i];
    }
    g->speed_m_s = m->speed_m_s;
    g->loop = m->loop;
    g->policy = m->policy;
    g->fixed_joint = m->fixed_joint < 0 ? 0 : m->fixed_joint + 1;
    g->sine_amplitude_rad = m->sine_amplitude_rad;
    g->sine_period_s = m->sine_period_s;
    return 0;
}

/* ---- the known obstacles ----------------------------------------------------------- */

/*
 * The robot's collision model (config/robots/<name>_collision.ini) and the static objects of the
 * scene at scene_path, staged as the controller's obstacle set (in effect from the first cycle).
 */
static int ctl_setup_obstacles(app_obstacles_t *o, const chain_model_t *m, const char *scene_path, char *err,
                               size_t errlen)
{
    char cpath[256];
    snprintf(cpath, sizeof cpath, "config/robots/%s_collision.ini", m->name);
    if (scene_path[0] == '\0') {
        snprintf(err, errlen, "obstacles_known = true but the scenario has no scene");
        return -1;
    }
    if (app_obstacles_init(o, cpath, m, err, errlen) != 0) {
        return -1;
    }
    scene_obstacle_t so[APP_MAX_OBSTACLES];
    int n = scene_obstacles_load(scene_path, so, APP_MAX_OBSTACLES, err, errlen);
    if (n < 0) {
        return -1;
    }
    app_obstacle_spec_t spec[APP_MAX_OBSTACLES];
    for (int k = 0; k < n; k++) {
        spec[k].shape = so[k].shape;
        memcpy(spec[k].xyz_m, so[k].xyz_m, sizeof spec[k].xyz_m);
        memcpy(spec[k].size_m, so[k].size_m, sizeof spec[k].size_m);
        /* R = Rz(yaw)·Ry(pitch)·Rx(roll) as a unit quaternion (w, x, y, z) */
        double cr = cos(so[k].rpy_rad[0] / 2), sr = sin(so[k].rpy_rad[0] / 2);
        double cp = cos(so[k].rpy_rad[1] / 2), sp = sin(so[k].rpy_rad[1] / 2);
        double cy = cos(so[k].rpy_rad[2] / 2), sy = sin(so[k].rpy_rad[2] / 2);
        spec[k].quat_wxyz[0] = cr * cp * cy + sr * sp * sy;
        spec[k].quat_wxyz[1] = sr * cp * cy - cr * sp * sy;
        spec[k].quat_wxyz[2] = cr * sp * cy + sr * cp * sy;
        spec[k].quat_wxyz[3] = cr * cp * sy - sr * sp * cy;
    }
    return app_obstacles_stage(o, 0, n, spec, err, errlen);
}

/*
 * An ARM_SCENE message (lcm_link validated its fields) staged as the controller's obstacle set:
 * in effect from the next cycle. Refused (-1, reason in why) without a collision model (ready),
 * or when app_obstacles_stage refuses it.
 */
static int ctl_stage_scene(app_obstacles_t *o, bool ready, const lcm_link_scene_t *sc, char *why, size_t len)
{
    if (!ready) {
        snprintf(why, len, "scene %d refused: no collision model for this robot (config/robots/<name>_collision.ini), "
                 "or the humanoid (its torso is app_body's)", (int)sc->scene_id);
        return -1;
    }
    app_obstacle_spec_t spec[APP_MAX_OBSTACLES];
    int n = sc->n_obstacles;
    if (n > APP_MAX_OBSTACLES) {
        snprintf(why, len, "scene %d refused: %d obstacles, at most %d", (int)sc->scene_id, n, APP_MAX_OBSTACLES);
        return -1;
    }
    for (int k = 0; k < n; k++) {
        const armlcm_obstacle_t *ob = &sc->obstacles[k];
        spec[k].shape = ob->shape; /* obstacle_t's SHAPE_ codes are app_obstacle_spec_t's */
        memcpy(spec[k].xyz_m, ob->pose.position_m, sizeof spec[k].xyz_m);
        memcpy(spec[k].quat_wxyz, ob->pose.quat_wxyz, sizeof spec[k].quat_wxyz);
        memcpy(spec[k].size_m, ob->size_m, sizeof spec[k].size_m);
    }
    return app_obstacles_stage(o, sc->scene_id, n, spec, why, len);
}

/* ---- fault injection (--fault, docs/faults.md) ---------------------------------- */

/* What the loop saw, for the report: cycles are app.cycle numbers (1 = the first control cycle). */
static struct {
    int64_t inject_cycle;          /* the cycle a controller-side injection happened in */
    int64_t first_fault_cycle;     /* first cycle that ended in FAULT or ESTOP */
    int first_fault_state;
    int64_t link_first_miss_cycle; /* first cycle of the run of missed replies that led to the fault */
    int64_t safe_cycle;            /* cycle the pucks were commanded IDLE (torques zero) */
    int64_t refused_goal_cycle;    /* cycle the injected goal was refused */
    int32_t injected_goal_id;      /* the injected goal's id (its refusal may come cycles later) */
} g_fi = {-1, -1, 0, -1, -1, -1, -1};

static const lcm_link_t *g_summary_link; /* for the summary's LCM counters */

static int ctl_fault_parse(ctl_fault_t *cf, const char *kv, double rate_hz, char *err, size_t errlen)
{
    const char *eq = strchr(kv, '=');
    if (eq == NULL) {
        snprintf(err, errlen, "fault '%s' is not key=value", kv);
        return -1;
    }
    size_t kl = (size_t)(eq - kv);
    const char *v = eq + 1;
    char *end;
    double x = strtod(v, &end);
    bool num = end != v && *end == '\0' && isfinite(x);
    if (kl == 7 && strncmp(kv, "start_s", kl) == 0) {
        if (!num || x < 0) {
            snprintf(err, errlen, "fault start_s = '%s': not a time >= 0 s", v);
            return -1;
        }
        cf->start_cycle = (int64_t)llround(x * rate_hz);
        if (cf->start_cycle < 1) {
            cf->start_cycle = 1;
        }
        return 2; /* shared with the simulator */
    }
    if ((kl == 5 && strncmp(kv, "estop", kl) == 0) || (kl == 8 && strncmp(kv, "ctl_kill", kl) == 0)) {
        if (!num || (x != 0 && x != 1)) {
            snprintf(err, errlen, "fault %.*s = '%s': not 0 or 1", (int)kl, kv, v);
            return -1;
        }
        if (kl == 5) {
            cf->estop = x != 0;
        } else {
            cf->kill = x != 0;
        }
        cf->any_ctl_key = true;
        return 0;
    }
    if (kl == 15 && strncmp(kv, "reply_timeout_s", kl) == 0) {
        if (!num || !(x >= 1e-4 && x <= 10)) {
            snprintf(err, errlen, "fault reply_timeout_s = '%s': not in [1e-4, 10] s", v);
            return -1;
        }
        cf->reply_timeout_s = x;
        return 0;
    }
    if (kl == 4 && strncmp(kv, "goal", kl) == 0) {
        static const char *const names[] = {"", "nan", "inf", "out_of_workspace", "unreachable", "joint_limit"};
        for (int i = 1; i < 6; i++) {
            if (strcmp(v, names[i]) == 0) {
                cf->goal = i;
                cf->any_ctl_key = true;
                return 0;
            }
        }
        snprintf(err, errlen, "fault goal = '%s': not nan, inf, out_of_workspace, unreachable or joint_limit", v);
        return -1;
    }
    return 1;
}

/* An ARM_GOAL message through the controller's own handler (what the loop does with a decoded goal). */
static void handle_goal(telem_t *T, app_ctl_t *app, const armlcm_cartesian_goal_t *m, bool *refused)
{
    char why[APP_REASON_LEN];
    app_goal_t g;
    *refused = false;
    if (goal_from_lcm(m, &g, why, sizeof why) != 0) {
        app_fault_event_t fe = {app->cycle, APP_FAULT_GOAL_REFUSED, 1, g.goal_id, ""};
        snprintf(fe.text, sizeof fe.text, "%s", why);
        post_fault(T, app, &fe);
        log_fault(app, &fe);
        post_traj(T, app, ARMLCM_TRAJECTORY_STATUS_T_STATE_REJECTED, g.goal_id, why);
        app->met.goals_refused++;
        *refused = true;
    } else if (app_ctl_post_goal(app, &g, why, sizeof why) != 0) {
        *refused = true; /* recorded as a goal_refused fault: published with its REJECTED status */
    }
}

/* The bad goals of the fault scenarios: base frame, 0.1 m/s, the controller's configured policy. */
static void bad_goal(int kind, const app_ctl_t *app, armlcm_cartesian_goal_t *m)
{
    memset(m, 0, sizeof *m);
    m->goal_id = 900 + kind;
    m->kind = ARMLCM_CARTESIAN_GOAL_T_KIND_POSE;
    m->frame = ARMLCM_CARTESIAN_GOAL_T_FRAME_BASE;
    m->speed_m_s = 0.1;
    m->loop = ARMLCM_CARTESIAN_GOAL_T_LOOP_CLOSED;
    m->fixed_joint = ARMLCM_CARTESIAN_GOAL_T_FIXED_JOINT_AUTO;
    m->policy = ARMLCM_CARTESIAN_GOAL_T_POLICY_FIXED;
    m->target.quat_wxyz[0] = 1;
    m->start.quat_wxyz[0] = 1;
    for (int i = 0; i < 3; i++) {
        m->target.position_m[i] = app->tool_p[i];
    }
    switch (kind) {
    case FI_GOAL_NAN:
        m->target.position_m[0] = NAN;
        break;
    case FI_GOAL_INF:
        m->target.position_m[2] = INFINITY;
        break;
    case FI_GOAL_OUT_OF_WORKSPACE:
        /* 3 m from the shoulder: beyond every arm's reach (the WAM's is ~1 m) */
        m->target.position_m[0] = 3.0;
        m->target.position_m[1] = 0.0;
        m->target.position_m[2] = 0.5;
        break;
    case FI_GOAL_JOINT_LIMIT: {
        /* the tool point swung about the base's z axis (joint 1, the base yaw) to 0.25 rad past joint 1's
         * upper limit, same radius and height: reachable with the other joints' help (the reach check
         * passes), but the line, with the fixed joint held (policy fixed), drives joint 1 into its limit */
        double r = hypot(app->tool_p[0], app->tool_p[1]);
        double az = r_to_double(app->m->joint[0].q_max_rad) + 0.25;
        m->target.position_m[0] = r * cos(az);
        m->target.position_m[1] = r * sin(az);
        break;
    }
    default:
        /* inside the reach sphere but through the base: no configuration within the joint limits */
        m->target.position_m[0] = 0.0;
        m->target.position_m[1] = 0.0;
        m->target.position_m[2] = 0.05;
        break;
    }
}

/* ---- main -------------------------------------------------------------------- */

static int write_summary(const char *path, const args_t *A, const app_ctl_t *a, const rt_stats_t *rs,
                         const rt_setup_t *rts, const wam_bus_t *wb, const char *transport, const char *mode,
                         const plant_t *pl, const char *scenario_name, const char *status)
{
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        return -1;
    }
    rt_summary_t sm = rt_stats_summary(rs);
    fprintf(f, "{\n");
    fprintf(f, "  \"scenario\": \"%s\",\n", scenario_name);
    fprintf(f, "  \"status\": \"%s\",\n", status);
    fprintf(f, "  \"mode\": \"%s\",\n", mode);
    fprintf(f, "  \"can_transport_controller\": \"%s\",\n", transport);
    fprintf(f, "  \"rate_hz\": %.6g,\n", a->p.rate_hz);
    fprintf(f, "  \"duration_s\": %.6f,\n", a->t_s);
    fprintf(f, "  \"overruns\": %llu,\n", (unsigned long long)sm.overruns);
    fprintf(f, "  \"period_min_us\": %.3f,\n  \"period_mean_us\": %.3f,\n  \"period_max_us\": %.3f,\n", sm.min_us,
            sm.mean_us, sm.max_us);
    fprintf(f, "  \"period_p99_us\": %.3f,\n", sm.p99_us);
    fprintf(f, "  \"jitter_p99_us\": %.3f,\n  \"jitter_max_us\": %.3f,\n  \"compute_max_us\": %.3f,\n",
            sm.jitter_p99_us, sm.jitter_max_us, sm.max_work_us);
    fprintf(f, "  \"missed_releases\": %llu,\n", (unsigned long long)sm.missed_releases);
    fprintf(f, "  \"sched_fifo\": %s,\n  \"mlockall\": %s,\n", rts->fifo ? "true" : "false",
            rts->memlocked ? "true" : "false");
    fprintf(f, "  \"rt_cpu\": %d,\n  \"plant_cpu\": %d,\n  \"latency_qos\": %s,\n", rts->pinned ? rts->cpu : -1,
            pl ? pl->cpu : -1, rts->latency_qos ? "true" : "false");
    fprintf(f, "  \"can_lost_replies\": %llu,\n  \"can_late_replies\": %llu,\n  \"can_retries\": %llu,\n",
            (unsigned long long)wb->stats.lost_replies, (unsigned long long)wb->stats.late_replies,
            (unsigned long long)wb->stats.retries);
    fprintf(f, "  \"can_resync_markers\": %llu,\n  \"can_unconfirmed_replies\": %llu,\n  \"can_safety_broadcasts\": %llu,\n",
            (unsigned long long)wb->stats.resync_markers, (unsigned long long)wb->stats.unconfirmed_replies,
            (unsigned long long)wb->stats.safety_broadcasts);
    fprintf(f, "  \"can_torque_saturations\": %llu,\n", (unsigned long long)wb->stats.saturated);
    fprintf(f, "  \"can_degraded_cycles\": %llu,\n  \"can_max_consecutive_miss\": %d,\n",
            (unsigned long long)wb->stats.degraded_cycles, wb->stats.max_consecutive_miss);
    fprintf(f, "  \"miss_cycles_fault\": %d,\n", wb->cfg ? wb->cfg->miss_cycles_fault : 0);
    if (g_summary_link != NULL) {
        /* the inbound LCM channels: what arrived, what was accepted, what lcm_link rejected */
        static const lcm_link_channel_t in_ch[] = {LCM_CH_GOAL, LCM_CH_OPERATOR_CMD, LCM_CH_SCENE, LCM_CH_PELVIS_CMD};
        static const char *const in_name[] = {"ARM_GOAL", "ARM_OPERATOR_CMD", "ARM_SCENE", "ARM_PELVIS_CMD"};
        fprintf(f, "  \"lcm_inbound\": {");
        for (int c = 0; c < 4; c++) {
            lcm_link_channel_counts_t cc;
            lcm_link_channel_counts(g_summary_link, in_ch[c], &cc);
            int64_t rej = 0;
            for (int r = 0; r < AW_N_REASONS; r++) {
                rej += cc.rejected[r];
            }
            fprintf(f, "%s\"%s\": {\"received\": %lld, \"accepted\": %lld, \"rejected\": %lld}", c ? ", " : "",
                    in_name[c], (long long)cc.received, (long long)cc.accepted, (long long)rej);
        }
        lcm_link_tx_counts_t tc;
        lcm_link_tx_counts(g_summary_link, &tc);
        fprintf(f, "},\n  \"lcm_rx_dropped_full\": %lld,\n  \"lcm_tx_dropped_full\": %lld,\n",
                (long long)tc.rx_dropped_full, (long long)tc.tx_dropped_full);
    }
    fprintf(f,
            "  \"fault_inject_cycle\": %lld,\n  \"first_fault_cycle\": %lld,\n  \"first_fault_state\": \"%s\",\n"
            "  \"link_first_miss_cycle\": %lld,\n  \"safe_cycle\": %lld,\n  \"refused_goal_cycle\": %lld,\n",
            (long long)g_fi.inject_cycle, (long long)g_fi.first_fault_cycle,
            g_fi.first_fault_cycle >= 0 ? supervisor_state_name((sup_state_t)g_fi.first_fault_state) : "",
            (long long)g_fi.link_first_miss_cycle, (long long)g_fi.safe_cycle, (long long)g_fi.refused_goal_cycle);
    (void)A;
    fprintf(f, "  \"faults\": [");
    for (int k = 0; k < g_n_faults; k++) {
        fprintf(f,
                "%s{\"t_s\": %.4f, \"cycle\": %u, \"code\": %d, \"name\": \"%s\", \"severity\": %d, \"text\": ",
                k ? ", " : "", g_faults[k].t_s, (unsigned)g_faults[k].cycle, (int)g_faults[k].code,
                app_fault_name(g_faults[k].code), g_faults[k].severity);
        json_string(f, g_faults[k].text);
        fprintf(f, "}");
    }
    fprintf(f, "],\n");
    if (pl != NULL) {
        sim_node_write_json(&pl->node, f);
        fprintf(f, ",\n");
    }
    if (g_body != NULL) {
        app_body_write_json(g_body, f);
        fprintf(f, ",\n");
    }
    app_metrics_write_json(a, f);
    fprintf(f, "}\n");
    return fclose(f);
}

int main(int argc, char **argv)
{
    args_t A;
    if (parse_args(argc, argv, &A) != 0) {
        return 2;
    }
    char err[ERRLEN];
    static scenario_t scn;
    static chain_model_t model;
    bool have_scn = A.scenario != NULL;
    if (have_scn) {
        if (scenario_config_load(A.scenario, &scn, err, sizeof err) != 0 ||
            scenario_load_robot(&scn, &model, err, sizeof err) != 0) {
            fprintf(stderr, "armctl: %s\n", err);
            return 2;
        }
    } else if (robot_config_load(A.robot, &model, err, sizeof err) != 0) {
        fprintf(stderr, "armctl: %s\n", err);
        return 2;
    }
    const char *robot_path = have_scn ? scn.robot_path : A.robot;
    static bus_config_t bus;
    if (bus_config_load(robot_path, &bus, err, sizeof err) != 0) {
        fprintf(stderr, "armctl: %s\n", err);
        return 2;
    }
    static app_params_t P;
    app_params_default(&P, &model);
    const char *ctl_path = A.controller ? A.controller : (have_scn && scn.controller_path[0] ? scn.controller_path : NULL);
    if (ctl_path != NULL) {
        /* the file as written first (the reader refuses a NUL, an overlong line, ... on the file's own
           line); then the text with the scenario's overrides, which is what runs */
        if (controller_config_load(ctl_path, &P.rp, err, sizeof err) != 0) {
            fprintf(stderr, "armctl: %s\n", err);
            return 2;
        }
        size_t cap = 0;
        char *text = ini_patch_read_file(ctl_path, 8192, &cap);
        if (text == NULL) {
            fprintf(stderr, "armctl: %s: cannot open file\n", ctl_path);
            return 2;
        }
        for (int k = 0; have_scn && k < scn.n_controller_set; k++) {
            if (ini_patch_set(text, cap, scn.ctl_section[k], scn.ctl_key[k], scn.ctl_value[k]) != 0) {
                fprintf(stderr, "armctl: %s: [controller_set] %s.%s does not fit\n", A.scenario, scn.ctl_section[k],
                        scn.ctl_key[k]);
                free(text);
                return 2;
            }
        }
        char name[SCN_PATH_LEN + 64];
        snprintf(name, sizeof name, "%s%s", ctl_path,
                 have_scn && scn.n_controller_set ? " (with the scenario's [controller_set])" : "");
        int cr = controller_config_parse_string(text, name, &P.rp, err, sizeof err);
        free(text);
        if (cr != 0) {
            fprintf(stderr, "armctl: %s\n", err);
            return 2;
        }
        if (model.n_joints < 6 && P.rp.task_dim == 6) {
            /* a 4-DOF arm cannot track a pose: the controller file's task becomes the tool position */
            P.rp.task_dim = 3;
        }
        if (redundancy_params_check(&model, &P.rp) != RED_OK) {
            fprintf(stderr, "armctl: %s: parameters do not fit robot %s (task_dim %d, fixed joint %d)\n", ctl_path,
                    model.name, P.rp.task_dim, P.rp.fixed_joint);
            return 2;
        }
    }
    for (int i = 0; have_scn && i < model.n_joints; i++) {
        if (scn.n_servo_kp) {
            P.gains.kp[i] = r_from_double(scn.servo_kp[i]);
        }
        if (scn.n_servo_ki) {
            P.gains.ki[i] = r_from_double(scn.servo_ki[i]);
        }
        if (scn.n_servo_kd) {
            P.gains.kd[i] = r_from_double(scn.servo_kd[i]);
        }
    }
    bool lockstep = have_scn ? scn.mode == SCN_MODE_LOCKSTEP : false;
    if (A.mode != NULL) {
        if (strcmp(A.mode, "lockstep") == 0) {
            lockstep = true;
        } else if (strcmp(A.mode, "realtime") == 0) {
            lockstep = false;
        } else {
            fprintf(stderr, "armctl: --mode: '%s' is not lockstep or realtime\n", A.mode);
            return 2;
        }
    }
    P.rate_hz = A.rate_hz > 0 ? A.rate_hz : (have_scn ? scn.rate_hz : 1.0 / bus.period_s);
    bus.period_s = 1.0 / P.rate_hz;
    bool inproc_can = A.can != NULL && strcmp(A.can, "inproc") == 0;
    if (lockstep || inproc_can) {
        /* the simulator is another process (a VM under TCG) or thread: give start-up replies scheduling time */
        bus.enumerate_timeout_s = fmax(bus.enumerate_timeout_s, 0.05);
        bus.property_timeout_s = fmax(bus.property_timeout_s, 0.05);
    }
    if (!lockstep) {
        /* the bus file's figures are for its own period (500 Hz): at another rate the replies must still
         * be due inside the period, and a lost puck still means the same time (not cycles) of silence */
        bus.position_timeout_s = fmin(bus.position_timeout_s, 0.75 * bus.period_s);
        int miss = (int)lround(0.01 * P.rate_hz);
        bus.miss_cycles_fault = bus.miss_cycles_fault > miss ? bus.miss_cycles_fault : miss;
    }
    static ctl_fault_t CF;
    static sim_fault_t SF;
    CF.start_cycle = -1;
    SF.start_step = -1;
    for (int k = 0; k < A.n_faults; k++) {
        int cr = ctl_fault_parse(&CF, A.faults[k], P.rate_hz, err, sizeof err);
        int sr = cr == -1 ? 1 : sim_fault_parse(&SF, A.faults[k], P.rate_hz, err, sizeof err);
        if (cr == -1 || sr == -1) {
            fprintf(stderr, "armctl: --fault %s: %s\n", A.faults[k], err);
            return 2;
        }
        if (cr == 1 && sr == 0 && !inproc_can) {
            fprintf(stderr, "armctl: --fault %s acts in the simulator: give it to armsim (or use --can inproc)\n",
                    A.faults[k]);
            return 2;
        }
        if (cr == 1 && sr == 1) {
            fprintf(stderr, "armctl: --fault %s: unknown fault key\n", A.faults[k]);
            return 2;
        }
    }
    if (lockstep) {
        /* the simulator answers when it has stepped, however slowly (a VM under TCG): libbarrett's 1 s */
        bus.position_timeout_s = 1.0;
        bus.position_retries = 0;
        bus.property_timeout_s = 0.2;
        bus.heartbeat_timeout_s = fmax(bus.heartbeat_timeout_s, 5.0);
        if (CF.reply_timeout_s > 0) {
            bus.position_timeout_s = CF.reply_timeout_s;
        }
    }

    /* the start configuration = where the (simulated) arm rests: the zeroing home */
    double q0d[CHAIN_MAX_JOINTS];
    real_t q0[CHAIN_MAX_JOINTS];
    if (have_scn) {
        if (scenario_start_configuration(&scn, &model, P.rp.fixed_joint, q0d, err, sizeof err) != 0) {
            fprintf(stderr, "armctl: %s\n", err);
            return 2;
        }
    } else {
        for (int i = 0; i < model.n_joints; i++) {
            q0d[i] = r_to_double(model.joint[i].home_rad);
        }
    }
    for (int i = 0; i < model.n_joints; i++) {
        q0[i] = r_from_double(q0d[i]);
    }

    static app_ctl_t app;
    if (app_ctl_init(&app, &model, &P, q0, err, sizeof err) != 0) {
        fprintf(stderr, "armctl: %s\n", err);
        return 2;
    }
    /* the obstacles the controller knows (FCC/OA): the scene's static objects, when the scenario says so */
    static app_obstacles_t obstacles;
    if (have_scn && scn.obstacles_known && ctl_setup_obstacles(&obstacles, &model, scn.scene_path, err, sizeof err) != 0) {
        fprintf(stderr, "armctl: %s\n", err);
        return 2;
    }
    if (have_scn && scn.obstacles_known) {
        app_ctl_set_proximity_source(&app, app_obstacles_proximities, &obstacles);
    }
    /* ARM_SCENE over LCM needs the robot's collision model: loaded now (no file I/O in the loop) */
    bool obstacles_ready = have_scn && scn.obstacles_known;
    if (!obstacles_ready) {
        char cpath[256];
        snprintf(cpath, sizeof cpath, "config/robots/%s_collision.ini", model.name);
        FILE *cf = fopen(cpath, "r");
        if (cf != NULL) {
            fclose(cf);
            if (app_obstacles_init(&obstacles, cpath, &model, err, sizeof err) != 0) {
                fprintf(stderr, "armctl: %s\n", err);
                return 2;
            }
            obstacles_ready = true;
        }
    }
    /* the humanoid: the pelvis drives follow the arm's motors on the bus (docs/humanoid.md §8) */
    static app_body_t body;
    bool has_body = have_scn && scn.has_body;
    real_t home_all[PUCK_MAX_MOTORS];
    for (int i = 0; i < model.n_joints; i++) {
        home_all[i] = q0[i];
    }
    if (has_body) {
        static wb_body_t wb_body;
        static pelvis_constraint_t cons;
        static app_body_params_t bp;
        body_constraint_info_t info;
        if (body_config_load(scn.body_path, &wb_body, err, sizeof err) != 0 ||
            body_constraint_load(scn.constraint_path, &cons, &info, err, sizeof err) != 0 ||
            app_body_params_load(scn.body_controller_path, &bp, err, sizeof err) != 0 ||
            app_body_init(&body, &bp, &wb_body, &cons, info.epsilon_m3, &scn, q0, scn.settle_s, err, sizeof err) != 0) {
            fprintf(stderr, "armctl: %s\n", err);
            return 2;
        }
        if (bus.n_motors != model.n_joints + WB_N_VARS) {
            fprintf(stderr, "armctl: %s: [body] needs %d pelvis drives after the %d arm motors on the bus; the bus has %d motors\n",
                    A.scenario, WB_N_VARS, model.n_joints, bus.n_motors);
            return 2;
        }
        app_body_home_mount(&body, home_all + model.n_joints);
        g_body = &body;
    } else if (bus.n_motors != model.n_joints) {
        fprintf(stderr, "armctl: %s: the bus has %d motors but the arm %d joints (body drives need a scenario [body])\n",
                robot_path, bus.n_motors, model.n_joints);
        return 2;
    }

    /* ---- CAN ---- */
    const char *ifname = A.can ? A.can : bus.interface;
    bool inproc = strcmp(ifname, "inproc") == 0;
    static can_if_t can, plant_can;
    static plant_t plant;
    static sim_config_t scfg;
    can_inproc_bus_t *ibus = NULL;
    pthread_t plant_thread;
    bool plant_running = false;
    const char *transport = inproc ? "inproc" : ifname;
    /* realtime: the controller and the in-process robot share the last CPU unless told otherwise
     * (measured, docs/hil.md: on two CPUs of this VM the robot thread stalls on its own, 300-640 replies a
     * minute go missing and runs end in link faults; on one CPU they stall together) */
    if (A.rt_cpu == CPU_AUTO) {
        A.rt_cpu = !lockstep && inproc ? rt_cpu_count() - 1 : -1;
    }
    if (A.plant_cpu == CPU_AUTO) {
        A.plant_cpu = A.rt_cpu;
    }
    if (inproc) {
        ibus = can_inproc_bus_create();
        if (ibus == NULL || can_inproc_open(&can, ibus, "armctl") != CAN_OK ||
            can_inproc_open(&plant_can, ibus, "plant") != CAN_OK) {
            fprintf(stderr, "armctl: cannot create the in-process CAN bus\n");
            return 3;
        }
        char scpath[300];
        if (A.sim_config) {
            snprintf(scpath, sizeof scpath, "%s", A.sim_config);
        } else {
            snprintf(scpath, sizeof scpath, "config/sim/%s.ini", model.name);
        }
        FILE *tf = fopen(scpath, "r");
        if (tf) {
            fclose(tf);
            if (sim_config_load(scpath, model.n_joints, &scfg, err, sizeof err) != 0) {
                fprintf(stderr, "armctl: %s\n", err);
                return 2;
            }
        } else {
            sim_config_defaults(&scfg, model.n_joints);
        }
        sim_node_t *sn = &plant.node;
        static sim_scene_t scene;
        if (have_scn && scn.scene_path[0]) {
            if (sim_scene_load(scn.scene_path, &scene, err, sizeof err) != 0) {
                fprintf(stderr, "armctl: %s\n", err);
                return 2;
            }
            sn->scene = &scene;
        }
        sn->m = &model;
        sn->bus = &bus;
        sn->scfg = &scfg;
        sn->period_s = 1.0 / P.rate_hz;
        sn->lockstep = lockstep;
        sn->auto_activate = have_scn ? scn.auto_activate : true;
        sn->fault = SF;
        memcpy(sn->q0, q0d, sizeof(double) * (size_t)model.n_joints);
        if (have_scn) {
            double prev[3];
            frame_t tf0;
            kinematics_fk(&model, q0, &tf0);
            for (int i = 0; i < 3; i++) {
                prev[i] = r_to_double(tf0.p.x[i]);
            }
            for (int gi = 0; gi < scn.n_goals && gi < SIM_NODE_MAX_SEGMENTS; gi++) {
                const double *a0 = scn.goal[gi].has_start ? scn.goal[gi].start_m : prev;
                memcpy(sn->seg_a[gi], a0, sizeof prev);
                memcpy(sn->seg_b[gi], scn.goal[gi].target_m, sizeof prev);
                memcpy(prev, scn.goal[gi].target_m, sizeof prev);
                sn->n_segments = gi + 1;
            }
        }
        if (sim_node_init(sn, &plant_can, err, sizeof err) != 0) {
            fprintf(stderr, "armctl: in-process plant: %s\n", err);
            return 3;
        }
        /* below the controller: on a shared CPU the robot's world step never delays the controller's
         * wake-up, and its replies to a GET P wake the controller once, not once per puck (measured,
         * docs/hil.md) */
        plant.rt_priority = lockstep ? 0 : (A.rt_priority > 1 ? A.rt_priority - 1 : 1);
        plant.cpu = lockstep ? -1 : A.plant_cpu;
        if (!lockstep) {
            can_inproc_set_batch(&plant_can, true);
        }
        if (pthread_create(&plant_thread, NULL, plant_main, &plant) != 0) {
            fprintf(stderr, "armctl: cannot start the plant thread\n");
            return 3;
        }
        plant_running = true;
        /* the start-up's first GET STAT must not wait for this thread to be scheduled */
        for (int k = 0; k < 2000 && !atomic_load(&plant.ready); k++) {
            struct timespec ts = {0, 1000000};
            nanosleep(&ts, NULL);
        }
    } else {
        can_err_t ce = can_socketcan_open(&can, ifname, err, sizeof err);
        if (ce != CAN_OK) {
            fprintf(stderr, "armctl: CAN %s: %s\n", ifname, err[0] ? err : can_strerror(ce));
            return 3;
        }
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);

    /* ---- LCM ---- */
    static telem_t T;
    lcm_link_config_t lc;
    lcm_link_config_default(&lc);
    if (A.no_lcm) {
        lc.url[0] = '\0';
    } else if (A.lcm_url) {
        snprintf(lc.url, sizeof lc.url, "%s", A.lcm_url);
    }
    lc.control_rate_hz = P.rate_hz;
    lc.status_rate_hz = have_scn ? scn.status_rate_hz : 50.0;
    lc.joint_state_decimation = have_scn ? scn.joint_state_decimation : 1;
    lc.n_joints = model.n_joints;
    lc.tx_queue_slots = 1024;
    lcm_link_err_t le = lcm_link_open(&T.link, &lc);
    if (le != LCM_LINK_OK) {
        fprintf(stderr, "armctl: LCM (%s): %s\n", lc.url[0] ? lc.url : "offline", lcm_link_strerror(le));
        return 4;
    }
    snprintf(T.robot, sizeof T.robot, "%s", model.name);
    g_summary_link = T.link;

    /* ---- start-up sequence ---- */
    static wam_bus_t wb;
    int rc = 0;
    const char *status = "completed";
    wam_bus_err_t be = wam_bus_init(&wb, &can, &bus);
    if (be == WAM_BUS_OK) {
        be = wam_bus_startup(&wb, home_all);
    }
    if (be != WAM_BUS_OK) {
        snprintf(err, sizeof err, "start-up failed: %s: %s", wam_bus_strerror(be), wb.msg);
        app_ctl_event(&app, SUP_EV_STARTUP_FAILED, APP_FAULT_STARTUP, err);
        fprintf(stderr, "armctl: %s\n", err);
        rc = 5;
        status = "startup_failed";
    } else {
        app_ctl_event(&app, SUP_EV_STARTUP_OK, APP_FAULT_NONE, "start-up sequence complete, pucks idle");
        if (!A.quiet) {
            fprintf(stderr, "armctl: start-up done (%s, %d pucks); waiting for the safety module's activate\n",
                    transport, wb.n);
        }
        be = wam_bus_wait_active(&wb);
        if (be != WAM_BUS_OK) {
            snprintf(err, sizeof err, "safety module never became active: %s: %s", wam_bus_strerror(be), wb.msg);
            app_ctl_event(&app, SUP_EV_FAULT, APP_FAULT_STARTUP, err);
            fprintf(stderr, "armctl: %s\n", err);
            rc = 5;
            status = "startup_failed";
        } else {
            (void)app_ctl_request_enable(&app,
                                         "safety module active (pendant activate): holding with gravity compensation");
        }
    }

    for (int k = 0; k < app.faults_n; k++) {
        post_fault(&T, &app, &app.faults[k]);
        log_fault(&app, &app.faults[k]);
    }
    app.faults_n = 0;

    /* ---- the loop ---- */
    static rt_stats_t rs;
    int64_t period_ns = (int64_t)llround(1e9 / P.rate_hz);
    rt_stats_init(&rs, period_ns);
    static rt_setup_t rts;
    memset(&rts, 0, sizeof rts);
    static trace_t tr;
    double max_s = A.duration_s > 0 ? A.duration_s : (have_scn ? scn.timeout_s : 1e9);
    if (A.trace) {
        size_t rows = (size_t)(fmin(max_s, 3600.0) * P.rate_hz / A.trace_decim) + 16;
        if (rows > 4000000) {
            rows = 4000000;
        }
        if (trace_init(&tr, model.n_joints, rows) != 0) {
            fprintf(stderr, "armctl: cannot allocate the trace\n");
        }
    }
    if (rc == 0) {
        if (!lockstep) {
            rt_setup(A.rt_priority, A.rt_cpu, A.rt_latency_qos, &rts);
            if (rts.warning[0] && !A.quiet) {
                fprintf(stderr, "armctl: warning: %s\n", rts.warning);
            }
        }
        int n_sched = 0;
        int64_t miss_start = -1;
        double t_done = -1;
        double t_fault = -1;
        int64_t next = rt_now_ns() + period_ns;
        int64_t prev_start_ns = -1; /* real time: the measured span of each cycle (app_ctl_set_cycle_time) */
        int64_t status_dec = lcm_link_status_decimation(T.link);
        (void)status_dec;
        while (!g_stop) {
            int64_t start = rt_now_ns();
            if (!lockstep) {
                rt_sleep_until_ns(next);
                start = rt_now_ns();
            }
            rt_stats_cycle_start(&rs, start);

            /* operator commands and goals from LCM (validated by lcm_link) */
            lcm_link_rx_msg_t msg;
            for (int k = 0; k < 8 && lcm_link_rx_pop(T.link, &msg); k++) {
                if (msg.channel == LCM_CH_OPERATOR_CMD) {
                    app_ctl_command(&app, (app_cmd_t)msg.u.op.command, msg.u.op.source);
                } else if (msg.channel == LCM_CH_GOAL) {
                    bool refused;
                    handle_goal(&T, &app, &msg.u.goal, &refused);
                } else if (msg.channel == LCM_CH_PELVIS_CMD) {
                    /* valid (lcm_link checked it) but not acted on: say so, never drop it silently */
                    char why[APP_REASON_LEN];
                    snprintf(why, sizeof why, "pelvis command %d refused: %s", (int)msg.u.pelvis.command_id,
                             has_body ? "the scenario's whole-body sequence drives the pelvis (no LCM pelvis commands)"
                                      : "this robot has no pelvis");
                    app_ctl_refuse(&app, why);
                } else if (msg.channel == LCM_CH_SCENE) {
                    char why[APP_REASON_LEN];
                    if (ctl_stage_scene(&obstacles, obstacles_ready && !has_body, &msg.u.scene, why, sizeof why) != 0) {
                        app_ctl_refuse(&app, why);
                    } else {
                        app_ctl_set_proximity_source(&app, app_obstacles_proximities, &obstacles);
                        if (!A.quiet) {
                            fprintf(stderr, "armctl: %s\n", why);
                        }
                    }
                }
            }
            /* the scenario's goals, once the arm has settled */
            if (have_scn && n_sched < scn.n_goals && app.sup.state == SUP_HOLD && app.t_s >= scn.settle_s) {
                for (; n_sched < scn.n_goals; n_sched++) {
                    app_goal_t g;
                    char why[APP_REASON_LEN];
                    goal_from_scenario(&scn.goal[n_sched], n_sched + 1, &g);
                    /* admitted over the next cycles; a refusal arrives as a goal_refused fault */
                    (void)app_ctl_post_goal(&app, &g, why, sizeof why);
                }
            }

            /* controller-side fault injection, at the start of cycle CF.start_cycle */
            int64_t this_cycle = (int64_t)app.cycle + 1;
            if (CF.start_cycle >= 0 && this_cycle == CF.start_cycle && CF.any_ctl_key) {
                g_fi.inject_cycle = this_cycle;
                if (CF.estop) {
                    (void)app_ctl_command(&app, APP_CMD_ESTOP, "fault-injection");
                }
                if (CF.goal != FI_GOAL_NONE) {
                    armlcm_cartesian_goal_t bg;
                    bool refused;
                    bad_goal(CF.goal, &app, &bg);
                    handle_goal(&T, &app, &bg, &refused);
                    g_fi.injected_goal_id = bg.goal_id;
                    if (refused) {
                        g_fi.refused_goal_cycle = this_cycle;
                    }
                }
            }

            (void)wam_bus_request_positions(&wb);
            real_t q[PUCK_MAX_MOTORS];
            wam_link_status_t ls = wam_bus_collect_positions(&wb, q);
            /* the safety module's broadcast (E-stop, its torque/velocity/heartbeat fault): acted on in this cycle */
            static uint32_t safety_seq;
            if (wb.safety.seq != safety_seq) {
                safety_seq = wb.safety.seq;
                char st[APP_REASON_LEN];
                app_ctl_set_safety(&app, (app_safety_t)wam_bus_safety(&wb, st, sizeof st), st);
            }
            {   /* enable's torque-mode handshake (wam_bus_pucks_mode below) */
                char tt[APP_REASON_LEN];
                app_torque_t ts = (app_torque_t)wam_bus_torque(&wb, tt, sizeof tt);
                app_ctl_set_pucks_torque(&app, ts, tt);
            }
            app_cycle_out_t out;
            if (!lockstep && prev_start_ns > 0) {
                app_ctl_set_cycle_time(&app, (double)(start - prev_start_ns) * 1e-9);
            }
            prev_start_ns = start;
            app_ctl_cycle(&app, q, ls != WAM_LINK_FAULT, &out);
            real_t tau_all[PUCK_MAX_MOTORS];
            memcpy(tau_all, out.tau_nm, sizeof(real_t) * (size_t)model.n_joints);
            if (has_body) {
                app_body_cycle(&body, &app, q + model.n_joints, 1.0 / P.rate_hz, tau_all + model.n_joints);
            }
            {   /* the pucks' MODE as the controller wants it: IDLE (safe hold) once per change, TORQUE confirmed */
                static bool held;
                bool idled = false;
                (void)wam_bus_pucks_mode(&wb, out.pucks_idle ? PUCK_MODE_IDLE : PUCK_MODE_TORQUE,
                                         app.p.torque_confirm_timeout_s, &idled);
                if (idled && !held && app.sup.state != SUP_IDLE && app.sup.state != SUP_INIT) {
                    held = true;
                    g_fi.safe_cycle = (int64_t)app.cycle;
                }
            }
            if (ls != WAM_LINK_OK) {
                if (miss_start < 0) {
                    miss_start = (int64_t)app.cycle;
                }
            } else {
                miss_start = -1;
            }
            if (g_fi.first_fault_cycle < 0 && (app.sup.state == SUP_FAULT || app.sup.state == SUP_ESTOP)) {
                g_fi.first_fault_cycle = (int64_t)app.cycle;
                g_fi.first_fault_state = (int)app.sup.state;
                g_fi.link_first_miss_cycle = miss_start;
            }
            (void)wam_bus_send_torques(&wb, tau_all);
            if (CF.kill && this_cycle == CF.start_cycle) {
                fprintf(stderr, "armctl: fault injection: killing myself (SIGKILL) after cycle %lld\n",
                        (long long)this_cycle);
                fflush(stderr);
                raise(SIGKILL);
            }

            int64_t end = rt_now_ns();
            rt_stats_cycle_end(&rs, start, end, lockstep ? start + (int64_t)1e12 : next + period_ns);
            /* late: skip the release times already passed (counted), no burst of catch-up cycles */
            next = lockstep ? next + period_ns : rt_stats_next_release(&rs, next, end);

            /* telemetry (never blocks: full queues drop and count) */
            for (int k = 0; k < app.faults_n; k++) {
                const app_fault_event_t *fe = &app.faults[k];
                post_fault(&T, &app, fe);
                log_fault(&app, fe);
                if (fe->code == APP_FAULT_GOAL_REFUSED) {
                    /* every refusal, at once or when its admission ends, gets its goal's REJECTED status */
                    post_traj(&T, &app, ARMLCM_TRAJECTORY_STATUS_T_STATE_REJECTED, fe->goal_id, fe->text);
                    if (fe->goal_id == g_fi.injected_goal_id && g_fi.refused_goal_cycle < 0) {
                        g_fi.refused_goal_cycle = (int64_t)app.cycle;
                    }
                }
                if (!A.quiet) {
                    fprintf(stderr, "armctl: [%s] %s\n", app_fault_name(app.faults[k].code), app.faults[k].text);
                }
            }
            app.faults_n = 0;
            bool force_status = app.trans_n > 0;
            for (int k = 0; k < app.trans_n; k++) {
                if (!A.quiet) {
                    fprintf(stderr, "armctl: t=%.3f s %s -> %s (%s): %s\n", app.t_s,
                            supervisor_state_name(app.trans[k].t.from), supervisor_state_name(app.trans[k].t.to),
                            supervisor_event_name(app.trans[k].t.event), app.trans[k].reason);
                }
                if (app.trans[k].t.event == SUP_EV_GOAL_DONE) {
                    post_traj(&T, &app, ARMLCM_TRAJECTORY_STATUS_T_STATE_DONE, app.goal.goal_id, "");
                }
            }
            app.trans_n = 0;
            double load = plant_running ? (plant.node.load_n ? plant.node.load_sum / (double)plant.node.load_n : 0)
                                        : 0.0;
            if (force_status || lcm_link_status_due(T.link, (int64_t)app.cycle)) {
                post_status(&T, &app, &rs, &wb, load);
                if (app.moving) {
                    post_traj(&T, &app, ARMLCM_TRAJECTORY_STATUS_T_STATE_RUNNING, app.goal.goal_id, "");
                }
            }
            if (lcm_link_joint_state_due(T.link, (int64_t)app.cycle)) {
                post_joint_state(&T, &app);
            }
            if (tr.data && app.cycle % (uint32_t)A.trace_decim == 0) {
                trace_add(&tr, &app);
            }

            /* end of the run */
            if (app.t_s >= max_s) {
                status = have_scn ? "timeout" : "completed";
                break;
            }
            if (have_scn && n_sched == scn.n_goals && (!has_body || app_body_done(&body)) && app_ctl_idle_motion(&app) &&
                app.sup.state == SUP_HOLD) {
                if (t_done < 0) {
                    t_done = app.t_s;
                }
                if (app.t_s - t_done >= scn.tail_s) {
                    break;
                }
            }
            if (have_scn && (app.sup.state == SUP_FAULT || app.sup.state == SUP_ESTOP)) {
                if (t_fault < 0) {
                    t_fault = app.t_s;
                }
                /* a dead link answers nothing: 50 ms of waiting for it is enough (each cycle waits the
                 * reply timeout, up to 1 s in lockstep) */
                if (app.t_s - t_fault >= (wb.status == WAM_LINK_FAULT ? 0.05 : 0.5)) {
                    status = "fault";
                    break;
                }
            }
        }
    }
    (void)wam_bus_safe_hold(&wb);
    rt_release(&rts);

    rt_summary_t sm = rt_stats_summary(&rs);
    if (!A.quiet) {
        fprintf(stderr,
                "armctl: %s after %.3f s, %llu cycles (%s, %s): period mean %.1f us p99 %.1f us, jitter p99 %.1f "
                "us, max %.1f us, overruns %llu (%llu releases skipped)\n",
                status, app.t_s, (unsigned long long)sm.cycles, lockstep ? "lockstep" : "realtime", transport,
                sm.mean_us, sm.p99_us, sm.jitter_p99_us, sm.jitter_max_us, (unsigned long long)sm.overruns,
                (unsigned long long)sm.missed_releases);
    }
    lcm_link_flush(T.link, 500);
    if (plant_running) {
        atomic_store(&plant.stop, 1);
        pthread_join(plant_thread, NULL);
    }
    if (A.summary) {
        if (write_summary(A.summary, &A, &app, &rs, &rts, &wb, transport, lockstep ? "lockstep" : "realtime",
                          plant_running ? &plant : NULL, have_scn ? scn.name : model.name, status) != 0) {
            fprintf(stderr, "armctl: cannot write %s: %s\n", A.summary, strerror(errno));
        }
    }
    if (A.trace && tr.data) {
        if (trace_write(&tr, A.trace) != 0) {
            fprintf(stderr, "armctl: cannot write %s\n", A.trace);
        }
        free(tr.data);
    }
    lcm_link_close(T.link);
    if (plant_running) {
        sim_node_close(&plant.node);
    }
    can_close(&can);
    if (inproc) {
        can_close(&plant_can);
        can_inproc_bus_destroy(ibus);
    }
    return rc;
}
