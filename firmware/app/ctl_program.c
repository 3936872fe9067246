#include "ctl_program.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>

static volatile sig_atomic_t g_stop; /* the signal that stopped the run, 0: none */

static void on_signal(int sig) { g_stop = sig; }

/* The --fault keys: the controller's, then the plant's; -1 after printing why. */
static int take_faults(ctl_program_t *p)
{
    ctl_fault_init(&p->C.cf, &p->C.seen);
    for (int k = 0; k < p->A.n_faults; k++) {
        const char *kv = p->A.faults[k];
        int cr = ctl_fault_parse(&p->C.cf, kv, p->S.P.rate_hz, p->err, sizeof p->err);
        int sr = cr == -1 ? 1 : (p->plant ? p->plant->fault_key(kv, p->S.P.rate_hz, p->err, sizeof p->err) : 1);
        if (cr == -1 || sr == -1) {
            fprintf(stderr, "armctl: --fault %s: %s\n", kv, p->err);
            return -1;
        }
        if (cr == 1 && sr == 1) {
            fprintf(stderr, "armctl: --fault %s: unknown fault key%s\n", kv,
                    p->plant ? "" : " of the controller (the simulator's keys go to armsim, or to armhil with --can inproc)");
            return -1;
        }
    }
    return 0;
}

int ctl_program_configure(ctl_program_t *p, int argc, char **argv, const ctl_plant_t *plant)
{
    if (ctl_args_parse(&p->A, argc, argv, stderr) != 0) {
        return 2;
    }
    if (p->A.help) {
        ctl_args_help(stdout);
        return 1;
    }
    bool inproc = ctl_can_is_inproc(p->A.can);
    p->plant = inproc ? plant : NULL;
    if (p->A.truth_trace != NULL && p->plant == NULL) {
        fprintf(stderr, "armctl: --truth-trace: only the in-process robot (--can inproc) has a ground truth to write\n");
        return 2;
    }
    if (ctl_setup_load(&p->S, &p->A, inproc, p->err, sizeof p->err) != 0) {
        fprintf(stderr, "armctl: %s\n", p->err);
        return 2;
    }
    if (take_faults(p) != 0) {
        return 2;
    }
    if (p->C.cf.stall_s > 0 && p->S.lockstep) {
        fprintf(stderr, "armctl: --fault ctl_stall_s: only a realtime run can stall (in lockstep the robot waits for the controller)\n");
        return 2;
    }
    if (p->A.pace > 0 && !p->S.lockstep) {
        fprintf(stderr, "armctl: --pace: only a lockstep run can be paced (a realtime run keeps the wall clock)\n");
        return 2;
    }
    ctl_setup_lockstep_timing(&p->S, p->C.cf.reply_timeout_s);
    p->can_name = p->A.can ? p->A.can : p->S.bus.interface;
    /* realtime: the controller and the in-process robot share the last CPU unless told otherwise
     * (measured, docs/hil.md: on two CPUs of this VM the robot thread stalls on its own, 300-640 replies a
     * minute go missing and runs end in link faults; on one CPU they stall together) */
    if (p->A.rt_cpu == CTL_CPU_AUTO) {
        p->A.rt_cpu = !p->S.lockstep && inproc ? rt_cpu_count() - 1 : -1;
    }
    if (p->A.plant_cpu == CTL_CPU_AUTO) {
        p->A.plant_cpu = p->A.rt_cpu;
    }
    p->C.quiet = p->A.quiet;
    p->C.trace_decim = p->A.trace_decim;
    p->C.transport = inproc ? "inproc" : p->can_name;
    return 0;
}

int ctl_program_open_can(ctl_program_t *p)
{
    const ctl_setup_t *S = &p->S;
    if (p->plant != NULL) {
        /* below the controller: on a shared CPU the robot's world step never delays the controller's
         * wake-up, and its replies to a GET P wake the controller once, not once per puck (docs/hil.md) */
        ctl_plant_env_t env = {
            .m = &S->model, .bus = &S->bus, .scn = S->have_scn ? &S->scn : NULL, .sim_config = p->A.sim_config,
            .q0 = S->q0d, .rate_hz = S->P.rate_hz, .lockstep = S->lockstep,
            .rt_priority = S->lockstep ? 0 : (p->A.rt_priority > 1 ? p->A.rt_priority - 1 : 1),
            .cpu = S->lockstep ? -1 : p->A.plant_cpu, .faults = p->A.faults, .n_faults = p->A.n_faults,
            .truth_trace = p->A.truth_trace, .max_s = S->max_s};
        if (p->plant->prepare(&env, p->err, sizeof p->err) != 0) {
            fprintf(stderr, "armctl: %s\n", p->err);
            return 3;
        }
    }
    can_err_t ce = can_open(&p->can, p->can_name, p->err, sizeof p->err);
    if (ce != CAN_OK) {
        fprintf(stderr, "armctl: CAN %s: %s\n", p->can_name, p->err[0] ? p->err : can_strerror(ce));
        return 3;
    }
    p->can_open = true;
    if (p->plant != NULL) {
        if (p->plant->start(p->err, sizeof p->err) != 0) {
            fprintf(stderr, "armctl: in-process plant: %s\n", p->err);
            return 3;
        }
        p->plant_started = true;
        p->C.bus_load = p->plant->bus_load;
    }
    if (ctl_init(&p->C, S, &p->can, p->err, sizeof p->err) != 0) {
        fprintf(stderr, "armctl: %s\n", p->err);
        return 2;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    return 0;
}

int ctl_program_open_lcm(ctl_program_t *p)
{
    const ctl_setup_t *S = &p->S;
    lcm_link_config_t lc;
    lcm_link_config_default(&lc);
    if (p->A.no_lcm) {
        lc.url[0] = '\0';
    } else if (p->A.lcm_url) {
        snprintf(lc.url, sizeof lc.url, "%s", p->A.lcm_url);
    }
    lc.control_rate_hz = S->P.rate_hz;
    lc.status_rate_hz = S->have_scn ? S->scn.status_rate_hz : 50.0;
    lc.joint_state_decimation = S->have_scn ? S->scn.joint_state_decimation : 1;
    lc.n_joints = S->model.n_joints;
    lc.tx_queue_slots = 1024;
    lcm_link_err_t le = lcm_link_open(&p->C.T.link, &lc);
    if (le != LCM_LINK_OK) {
        fprintf(stderr, "armctl: LCM (%s): %s\n", lc.url[0] ? lc.url : "offline", lcm_link_strerror(le));
        return 4;
    }
    return 0;
}

/* The loop's clock: release times (real time) and the timing statistics. */
typedef struct {
    ctl_t *c;
    bool lockstep;
    int64_t period_ns, start, next;
} loop_clock_t;

/* After the cycle's torques: the cycle's work is done; late: skip the release times already passed
 * (counted), no burst of catch-up cycles. */
static void cycle_sent(void *user)
{
    loop_clock_t *k = user;
    int64_t end = rt_now_ns();
    rt_stats_cycle_end(&k->c->rs, k->start, end, k->lockstep ? k->start + (int64_t)1e12 : k->next + k->period_ns);
    k->next = k->lockstep ? k->next + k->period_ns : rt_stats_next_release(&k->c->rs, k->next, end);
}

void ctl_program_run(ctl_program_t *p)
{
    ctl_t *c = &p->C;
    bool lockstep = p->S.lockstep;
    loop_clock_t k = {c, lockstep, (int64_t)llround(1e9 / p->S.P.rate_hz), 0, 0};
    if (p->A.trace) {
        /* preallocated: the loop never allocates */
        size_t rows = (size_t)(fmin(p->S.max_s, 3600.0) * p->S.P.rate_hz / p->A.trace_decim) + 16;
        if (ctl_trace_init(&c->tr, p->S.model.n_joints, rows > 4000000 ? 4000000 : rows) != 0) {
            fprintf(stderr, "armctl: cannot allocate the trace\n");
        }
    }
    if (!lockstep) {
        rt_setup(p->A.rt_priority, p->A.rt_cpu, p->A.rt_latency_qos, &p->rts);
        if (p->rts.warning[0] && !p->A.quiet) {
            fprintf(stderr, "armctl: warning: %s\n", p->rts.warning);
        }
    }
    k.next = rt_now_ns() + k.period_ns;
    c->on_sent = cycle_sent;
    c->on_sent_user = &k;
    /* --pace: cycle n starts no sooner than n·period/pace after the first (in the loop itself, so
     * the pace holds whatever reaches the outside: an observer pacing from telemetry goes blind when a
     * loaded host drops messages) */
    int64_t pace_t0 = rt_now_ns(), pace_n = 0;
    double pace_ns = p->A.pace > 0 ? (double)k.period_ns / p->A.pace : 0.0;
    while (!g_stop) {
        if (pace_ns > 0) {
            rt_sleep_until_ns(pace_t0 + (int64_t)llround((double)pace_n++ * pace_ns));
        }
        k.start = rt_now_ns();
        if (!lockstep) {
            rt_sleep_until_ns(k.next);
            k.start = rt_now_ns();
        }
        rt_stats_cycle_start(&c->rs, k.start);
        c->cycle_start_ns = k.start;
        if (ctl_step(c)) {
            break;
        }
    }
    c->on_sent = NULL;
    if (g_stop) {
        c->status = CTL_RUN_INTERRUPTED;
    }
}

/* The report (--summary). */
static void write_report(ctl_program_t *p)
{
    const ctl_t *c = &p->C;
    ctl_report_t r = {
        .name = p->S.have_scn ? p->S.scn.name : p->S.model.name, .status = c->status, .signal = (int)g_stop,
        .mode = p->S.lockstep ? "lockstep" : "realtime", .transport = c->transport, .app = &c->app, .rs = &c->rs,
        .rts = &p->rts, .wb = &c->wb, .link = c->T.link, .seen = &c->seen, .faults = &c->flog,
        .body = p->S.has_body ? &c->body : NULL, .plant_cpu = p->plant_started ? p->plant->cpu() : -1,
        .plant_json = p->plant_started ? p->plant->write_json : NULL};
    if (ctl_report_write(p->A.summary, &r) != 0) {
        fprintf(stderr, "armctl: cannot write %s: %s\n", p->A.summary, strerror(errno));
    }
}

int ctl_program_finish(ctl_program_t *p, int startup_rc)
{
    ctl_t *c = &p->C;
    if (startup_rc == 0 && g_stop) {
        c->status = CTL_RUN_INTERRUPTED;
    }
    (void)wam_bus_safe_hold(&c->wb);
    rt_release(&p->rts);
    rt_summary_t sm = rt_stats_summary(&c->rs);
    if (!p->A.quiet) {
        fprintf(stderr,
                "armctl: %s after %.3f s, %llu cycles (%s, %s): period mean %.1f us p99 %.1f us, jitter p99 %.1f "
                "us, max %.1f us, overruns %llu (%llu releases skipped)\n",
                ctl_run_status_name(c->status), c->app.t_s, (unsigned long long)sm.cycles,
                p->S.lockstep ? "lockstep" : "realtime", c->transport, sm.mean_us, sm.p99_us, sm.jitter_p99_us,
                sm.jitter_max_us, (unsigned long long)sm.overruns, (unsigned long long)sm.missed_releases);
    }
    lcm_link_flush(c->T.link, 500);
    if (p->plant_started) {
        p->plant->stop();
    }
    if (p->A.summary) {
        write_report(p);
    }
    if (p->A.trace && c->tr.data) {
        if (ctl_trace_write(&c->tr, p->A.trace) != 0) {
            fprintf(stderr, "armctl: cannot write %s\n", p->A.trace);
        }
        ctl_trace_free(&c->tr);
    }
    lcm_link_close(c->T.link);
    if (p->plant != NULL) {
        p->plant->close();
    }
    can_close(&p->can);
    if (startup_rc != 0) {
        return 5;
    }
    return c->status == CTL_RUN_INTERRUPTED ? 128 + (int)g_stop : 0;
}
