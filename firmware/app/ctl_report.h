/*
 * ctl_report.h - the run report (armctl --summary FILE.json): the run's status, loop timing, Puck
 * bus counters, LCM counters, what fault injection saw, the fault log, the in-process robot's and
 * the whole-body layer's members and the controller's metrics. And the fault log it lists: the first
 * CTL_FAULT_LOG_MAX faults, with the count of the ones that did not fit.
 *
 * Text from outside (an operator command's source, fault texts) goes through ctl_escape_text
 * before it reaches a log line, an LCM string (and so lcmlog2csv's CSV) or the report: control
 * bytes and bytes >= 0x7F become \xNN, so no raw control byte leaves the controller.
 */
#ifndef ARM_CTL_REPORT_H
#define ARM_CTL_REPORT_H

#include <stdint.h>
#include <stdio.h>

#include "app_body.h"
#include "app_ctl.h"
#include "ctl_fault.h"
#include "lcm_link.h"
#include "rt.h"
#include "wam_bus.h"

#define CTL_FAULT_LOG_MAX 32

typedef struct {
    double t_s;
    uint32_t cycle;
    app_fault_t code;
    int severity;
    char text[APP_REASON_LEN];
} ctl_fault_entry_t;

typedef struct {
    ctl_fault_entry_t e[CTL_FAULT_LOG_MAX];
    int n;            /* entries kept */
    uint64_t dropped; /* faults after the log was full */
} ctl_fault_log_t;

/** Keeps fault fe (seen at the controller's time and cycle) or counts it as dropped. */
void ctl_fault_log_add(ctl_fault_log_t *log, const app_ctl_t *a, const app_fault_event_t *fe);

/**
 * Copies in to out (len bytes, always terminated) with every byte < 0x20, 0x7F and >= 0x80 as \xNN
 * and a backslash as \\; cut at a whole escape when out is too short. Returns out.
 */
char *ctl_escape_text(const char *in, char *out, size_t len);

/** Writes s as a JSON string: quotes, backslash and control bytes escaped (\u00NN). */
void ctl_json_string(FILE *f, const char *s);

/** The run's outcome, the report's "status". */
typedef enum {
    CTL_RUN_COMPLETED = 0, /* the scenario's goals done (or --duration reached without a scenario) */
    CTL_RUN_TIMEOUT,       /* the scenario's timeout (or --duration) before its goals were done */
    CTL_RUN_FAULT,         /* ended in FAULT or ESTOP */
    CTL_RUN_STARTUP_FAILED,
    CTL_RUN_INTERRUPTED,   /* SIGINT / SIGTERM */
} ctl_run_status_t;

/** "completed", "timeout", "fault", "startup_failed", "interrupted". */
const char *ctl_run_status_name(ctl_run_status_t s);

/** What the report is written from. NULL members are left out. */
typedef struct {
    const char *name;          /* scenario (or robot) name */
    ctl_run_status_t status;
    int signal;                /* the signal that interrupted the run (0: none) */
    const char *mode;          /* "lockstep" / "realtime" */
    const char *transport;     /* the CAN name */
    const app_ctl_t *app;
    const rt_stats_t *rs;
    const rt_setup_t *rts;
    const wam_bus_t *wb;
    const lcm_link_t *link;
    const ctl_fault_seen_t *seen;
    const ctl_fault_log_t *faults;
    const app_body_t *body;
    int plant_cpu;             /* the in-process robot thread's CPU (-1: none or not pinned) */
    void (*plant_json)(FILE *f); /* the in-process robot's members (no braces), NULL: none */
} ctl_report_t;

/** Writes the report to path. 0, or -1 (errno set) when it cannot be written. */
int ctl_report_write(const char *path, const ctl_report_t *r);

#endif
