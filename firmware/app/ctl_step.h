/*
 * ctl_step.h - the control loop's step: one cycle of the controller, as a function over any CAN
 * backend (the loop in ctl_program.c only adds the clock: real-time waits or lockstep).
 *
 * ctl_step, in order:
 *   intake     operator commands, goals (and refused scene / pelvis messages) from LCM; the
 *              scenario's goals once the arm has settled; controller-side fault injection
 *   read       GET P to the pucks, wait for the replies (wam_bus): joint positions, link status
 *   estimate   the safety module's verdict (its broadcasts) into the controller
 *   control    app_ctl_cycle: state machine, redundancy resolution (core), servo -> arm torques;
 *              the humanoid's pelvis drives (app_body_cycle)
 *   send       the packed torques (zeros and the pucks' brake once the controller says so)
 *   telemetry  faults, transitions, ARM_STATUS / ARM_TRAJ_STATUS / joint state when due, the trace
 *   end        the run is over: goals done plus the tail, fault or E-stop, or the time limit
 * Never allocates; the LCM link never blocks.
 */
#ifndef ARM_CTL_STEP_H
#define ARM_CTL_STEP_H

#include <stdbool.h>
#include <stdint.h>

#include "app_body.h"
#include "app_ctl.h"
#include "ctl_fault.h"
#include "ctl_report.h"
#include "ctl_setup.h"
#include "ctl_telem.h"
#include "ctl_trace.h"
#include "app_obstacles.h"
#include "rt.h"
#include "wam_bus.h"

typedef struct {
    /* wiring (ctl_init; the caller then sets T.link, cf, trace and the hooks) */
    const ctl_setup_t *S;
    app_ctl_t app;
    app_body_t body;
    wam_bus_t wb;
    ctl_telem_t T;
    ctl_fault_t cf;
    ctl_fault_seen_t seen;
    ctl_fault_log_t flog;
    ctl_trace_t tr;          /* tr.data NULL: no trace */
    int trace_decim;         /* every trace_decim-th cycle (>= 1) */
    rt_stats_t rs;           /* the loop's timing (ARM_STATUS), kept by the caller */
    bool quiet;              /* no log lines on stderr */
    const char *transport;   /* the CAN name, for messages (NULL: the endpoint's) */
    double (*bus_load)(void);          /* the in-process robot's bus load 0..1, NULL: 0 */
    void (*on_sent)(void *user);       /* called right after the cycle's torques are sent (timing) */
    void *on_sent_user;
    /* the run so far */
    int64_t this_cycle;      /* the cycle ctl_step is running (app.cycle + 1 at its start) */
    int n_sched;             /* scenario goals submitted */
    int64_t miss_start;      /* first cycle of the current run of missed replies (-1) */
    double t_done, t_fault;  /* control time the goals were done / the fault came (-1) */
    uint32_t safety_seq;     /* the safety module's last verdict taken */
    bool held;               /* the pucks were told to brake */
    int64_t cycle_start_ns;  /* real time: when this cycle started (set by the loop before ctl_step), 0 = unknown */
    int64_t prev_start_ns;   /* the previous cycle's (app_ctl_set_cycle_time gets the difference) */
    int32_t injected_goal_id; /* the injected bad goal's id (its refusal may come cycles later) */
    app_obstacles_t obstacles; /* the obstacles the controller knows (FCC/OA), ctl_obstacles_setup */
    bool obstacles_ready;    /* a collision model is loaded: ARM_SCENE can be staged */
    ctl_run_status_t status; /* how the run ended (ctl_step returned true) */
} ctl_t;

/**
 * Initialises c for the assembled setup S (which outlives c) on CAN endpoint can: the controller,
 * the humanoid's body layer, wam_bus. 0, or -1 with the reason in err.
 */
int ctl_init(ctl_t *c, const ctl_setup_t *S, can_if_t *can, char *err, size_t errlen);

/**
 * The Puck start-up sequence and the safety module's activate (wam_bus_startup, wam_bus_wait_active),
 * with the controller's state machine told; faults published and logged. 0, or -1 (c->status =
 * CTL_RUN_STARTUP_FAILED, the reason printed unless quiet).
 */
int ctl_startup(ctl_t *c);

/** One control cycle (above). Returns true when the run is over (c->status says how). */
bool ctl_step(ctl_t *c);

/**
 * Copies an operator command's source string for the controller's logs: control and non-ASCII
 * bytes as \xNN (ctl_escape_text), at most len - 1 bytes.
 */
void ctl_source_text(const char *source, char *out, size_t len);

#endif
