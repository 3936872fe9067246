/*
 * ctl_trace.h - the per-cycle trace (armctl --trace FILE.csv): preallocated before the loop (no
 * allocation in it), one row of floats per kept cycle, written as CSV at exit. Columns: t_s, state,
 * goal_id, path time, desired and actual tool point (m), path/tracking error (m), the redundancy
 * telemetry, whether the momentum observer's estimate is valid, then q, qd, q_sp, qd_sp (rad, rad/s),
 * tau and the observer's tau_ext (N·m, 0 while not valid) of every joint.
 */
#ifndef ARM_CTL_TRACE_H
#define ARM_CTL_TRACE_H

#include <stddef.h>

#include "app_ctl.h"

#define CTL_TRACE_FIXED 23
#define CTL_TRACE_PER_JOINT 6 /* q, qd, q_sp, qd_sp, tau, tau_ext */

typedef struct {
    int n; /* joints */
    int cols;
    size_t rows, cap;
    float *data; /* NULL: no trace */
} ctl_trace_t;

/** Allocates rows rows for n joints. 0, or -1 when out of memory (then data is NULL). */
int ctl_trace_init(ctl_trace_t *t, int n, size_t rows);
/** Appends the cycle's row (dropped once full). */
void ctl_trace_add(ctl_trace_t *t, const app_ctl_t *a);
/** Writes the CSV to path. 0 or -1. */
int ctl_trace_write(const ctl_trace_t *t, const char *path);
/** Frees the rows. */
void ctl_trace_free(ctl_trace_t *t);

#endif
