/*
 * rt.h - real-time loop support: scheduling set-up, absolute-time waits on
 * CLOCK_MONOTONIC, and per-cycle timing statistics (min/mean/max/p99 period,
 * jitter, overruns) like libbarrett's execution manager reports.
 *
 * Statistics are allocation-free: periods go into a fixed 1 µs histogram
 * (0 .. RT_HIST_BINS-1 µs, the last bin catching everything above).
 */
#ifndef ARM_RT_H
#define ARM_RT_H

#include <stdbool.h>
#include <stdint.h>

#define RT_HIST_BINS 20000 /* 1 µs bins: periods up to 20 ms resolved */

typedef struct {
    bool fifo;      /* SCHED_FIFO was granted */
    bool memlocked; /* mlockall succeeded */
    int priority;   /* the FIFO priority asked for */
    char warning[160];
} rt_setup_t;

/** Tries SCHED_FIFO at priority (1..99) and mlockall(MCL_CURRENT|MCL_FUTURE); fills *out with what was granted and a warning text for what was not (the loop then runs at normal priority). */
void rt_setup(int priority, rt_setup_t *out);

/** CLOCK_MONOTONIC now, ns. */
int64_t rt_now_ns(void);

/** Sleeps until the absolute CLOCK_MONOTONIC time t_ns (clock_nanosleep TIMER_ABSTIME, restarted on EINTR). */
void rt_sleep_until_ns(int64_t t_ns);

typedef struct {
    int64_t period_ns;      /* nominal period */
    int64_t last_start_ns;  /* start of the previous cycle (0 before the first) */
    uint64_t cycles;        /* periods measured */
    uint64_t overruns;      /* cycles whose work ended after the next release time */
    int64_t min_ns, max_ns; /* measured period extremes */
    double sum_ns;          /* for the mean */
    int64_t max_work_ns;    /* longest compute time in a cycle */
    uint32_t hist[RT_HIST_BINS];
} rt_stats_t;

/** Starts statistics for a loop of nominal period_ns. */
void rt_stats_init(rt_stats_t *s, int64_t period_ns);

/** Records the start of a cycle at start_ns (measured period = start - previous start). */
void rt_stats_cycle_start(rt_stats_t *s, int64_t start_ns);

/** Records the end of a cycle's work at end_ns; counts an overrun if it passed deadline_ns. */
void rt_stats_cycle_end(rt_stats_t *s, int64_t start_ns, int64_t end_ns, int64_t deadline_ns);

typedef struct {
    double min_us, mean_us, max_us, p99_us; /* measured period */
    double jitter_p99_us;                   /* p99 of |period - nominal| */
    double jitter_max_us;                   /* max |period - nominal| */
    double max_work_us;                     /* longest compute time */
    uint64_t cycles, overruns;
} rt_summary_t;

/** Summary of the statistics so far. */
rt_summary_t rt_stats_summary(const rt_stats_t *s);

#endif
