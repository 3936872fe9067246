/*
 * ctl_fault.h - the controller's side of fault injection (armctl --fault KEY=VALUE, docs/faults.md):
 * an operator E-stop, a bad goal through the ARM_GOAL handler, the controller killing itself
 * (SIGKILL after a cycle's torques), a stalled control thread (real time), the lockstep reply timeout; and what the loop saw of a fault,
 * for the run report. The simulator's keys (CAN drop/delay/silence, pendant E-stop, ...) belong to
 * the in-process robot (ctl_plant.h) or armsim.
 */
#ifndef ARM_CTL_FAULT_H
#define ARM_CTL_FAULT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "app_ctl.h"
#include "lcm_link.h"

typedef enum {
    CTL_FI_GOAL_NONE = 0,
    CTL_FI_GOAL_NAN,
    CTL_FI_GOAL_INF,
    CTL_FI_GOAL_OUT_OF_WORKSPACE,
    CTL_FI_GOAL_UNREACHABLE,
    CTL_FI_GOAL_JOINT_LIMIT,
} ctl_fi_goal_t;

typedef struct {
    int64_t start_cycle;    /* the control cycle the injection happens in (-1: none) */
    bool estop;             /* operator E-stop (the ARM_OPERATOR_CMD path) */
    ctl_fi_goal_t goal;     /* a bad goal through the ARM_GOAL handler */
    bool kill;              /* SIGKILL to this process after that cycle's torques are sent */
    double stall_s;         /* > 0: the control thread sleeps this long after that cycle's torques (real time
                             * only): a host stall, the pucks holding the last torques meanwhile */
    double reply_timeout_s; /* > 0: lockstep position-reply timeout (default 1 s, libbarrett's) */
    bool any_ctl_key;       /* a key that acts in the controller's cycle was given */
} ctl_fault_t;

/** What the loop saw, for the report: cycles are app.cycle numbers (1 = the first control cycle), -1 = never. */
typedef struct {
    int64_t inject_cycle;          /* the cycle a controller-side injection happened in */
    int64_t first_fault_cycle;     /* first cycle that ended in FAULT or ESTOP */
    int first_fault_state;         /* its sup_state_t */
    int64_t link_first_miss_cycle; /* first cycle of the run of missed replies that led to the fault */
    int64_t safe_cycle;            /* cycle the pucks were commanded IDLE (torques zero) */
    int64_t refused_goal_cycle;    /* cycle the injected goal was refused */
} ctl_fault_seen_t;

/** No injection, nothing seen. */
void ctl_fault_init(ctl_fault_t *cf, ctl_fault_seen_t *seen);

/**
 * Parses one "key=value" (rate_hz turns start_s into a cycle). Returns 0 when the key is the
 * controller's, 2 for start_s (shared with the simulator), 1 when it is not the controller's
 * (untouched), -1 with a message in err when the value is bad.
 */
int ctl_fault_parse(ctl_fault_t *cf, const char *kv, double rate_hz, char *err, size_t errlen);

/**
 * The bad goal of kind (base frame, 0.1 m/s, policy fixed) relative to the tool point tool_p (m) and
 * joint 1's upper limit q1_max_rad: NaN / infinite coordinates, 3 m away, through the base, or swung
 * 0.25 rad past joint 1's limit. goal_id = 900 + kind.
 */
void ctl_fault_bad_goal(ctl_fi_goal_t kind, const double tool_p[3], double q1_max_rad, armlcm_cartesian_goal_t *m);

#endif
