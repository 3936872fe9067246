/*
 * pace.h - real-time pacing of the simulator's steps on CLOCK_MONOTONIC:
 * each sim_pace_wait() sleeps (clock_nanosleep, TIMER_ABSTIME) until the
 * next period boundary, so steps do not drift with the time they take.
 * A step that overruns by more than max_late periods resynchronises the
 * schedule to now instead of bursting to catch up, and is counted.
 */
#ifndef SIM_PACE_H
#define SIM_PACE_H

#include <stdint.h>
#include <time.h>

typedef struct {
    struct timespec next; /* the next deadline (absolute, CLOCK_MONOTONIC) */
    int64_t period_ns;
    int max_late;        /* periods of lateness tolerated before resynchronising */
    long overruns;       /* deadlines already past when waited for */
    long resyncs;
} sim_pace_t;

/** Starts a schedule of period_s (> 0) from now. Returns 0 or -1 (bad period or no clock). */
int sim_pace_start(sim_pace_t *p, double period_s, int max_late);

/** Sleeps until the next deadline and advances it. Returns 0 on time, 1 if it was already late. */
int sim_pace_wait(sim_pace_t *p);

/** Seconds from a to b (b − a). */
double sim_pace_elapsed(const struct timespec *a, const struct timespec *b);

#endif
