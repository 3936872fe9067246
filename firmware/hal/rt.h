/*
 * rt.h - real-time loop support: scheduling set-up (SCHED_FIFO, mlockall,
 * CPU affinity, wake-up latency request, timer slack, stack prefault),
 * absolute-time waits on CLOCK_MONOTONIC, the release-time policy after an
 * overrun, and per-cycle timing statistics (min/mean/max/p99 period, jitter,
 * overruns) like libbarrett's execution manager reports.
 *
 * All the OS glue of the real-time loop lives here (Linux). Statistics are
 * allocation-free: periods go into a fixed 1 µs histogram (0 .. RT_HIST_BINS-1
 * µs, the last bin catching everything above).
 */
#ifndef ARM_RT_H
#define ARM_RT_H

#include <stdbool.h>
#include <stdint.h>

#define RT_HIST_BINS 20000 /* 1 µs bins: periods up to 20 ms resolved */

/* Stack touched once by rt_setup / rt_thread_setup so that the loop's first deep call does not page-fault
 * (mlockall(MCL_FUTURE) locks stack pages only as they are first touched): 256 KiB, far above the
 * controller cycle's measured need, well below the 8 MiB default thread stack. */
#define RT_STACK_PREFAULT_BYTES (256 * 1024)

typedef struct {
    bool fifo;        /* SCHED_FIFO was granted */
    bool memlocked;   /* mlockall succeeded */
    int priority;     /* the FIFO priority asked for */
    int cpu;          /* the CPU asked for (-1: not pinned) */
    bool pinned;      /* sched_setaffinity to cpu succeeded */
    bool latency_qos; /* /dev/cpu_dma_latency is held at 0 µs (asked for; idle CPUs poll instead of halting) */
    int qos_fd;       /* that file while held (-1: none); rt_release closes it */
    char warning[200];
} rt_setup_t;

/** Number of online CPUs (>= 1). */
int rt_cpu_count(void);

/**
 * Real-time set-up of the calling thread and the process, best effort: SCHED_FIFO at priority (1..99),
 * pinned to cpu (>= 0; -1 leaves the affinity alone), mlockall(MCL_CURRENT|MCL_FUTURE), timer slack
 * 1 ns (matters when SCHED_FIFO is refused: a normal thread's 50 µs slack goes straight into the
 * jitter), RT_STACK_PREFAULT_BYTES of stack touched, and with latency_qos a 0 µs wake-up latency
 * request on /dev/cpu_dma_latency (PM QoS, what cyclictest does: idle CPUs poll instead of halting;
 * on a real host that removes the C-state exit from every wake-up; on this VM it halves the typical
 * wake-up and hand-off time but the host then stalls the always-busy vCPUs more often - measured,
 * docs/hil.md). Fills *out with what was granted and a warning text for what was not (the loop still
 * runs, at normal priority if FIFO was refused). Call rt_release(out) when the loop ends.
 */
void rt_setup(int priority, int cpu, bool latency_qos, rt_setup_t *out);

/** Ends what rt_setup holds open (the latency request; the flags keep saying what was granted); safe to call twice or after a failed set-up. */
void rt_release(rt_setup_t *s);

/**
 * Real-time set-up of another thread of the loop (the calling one), best effort: SCHED_FIFO at
 * priority (> 0; 0 leaves the policy alone), pinned to cpu (>= 0; -1 leaves the affinity alone),
 * timer slack 1 ns, RT_STACK_PREFAULT_BYTES of stack touched. Returns a bit set: 1 FIFO granted,
 * 2 pinned (each only when asked for).
 */
int rt_thread_setup(int priority, int cpu);

/** CLOCK_MONOTONIC now, ns. */
int64_t rt_now_ns(void);

/** Sleeps until the absolute CLOCK_MONOTONIC time t_ns (clock_nanosleep TIMER_ABSTIME, restarted on EINTR). */
void rt_sleep_until_ns(int64_t t_ns);

typedef struct {
    int64_t period_ns;         /* nominal period */
    int64_t last_start_ns;     /* start of the previous cycle (0 before the first) */
    uint64_t cycles;           /* periods measured */
    uint64_t overruns;         /* cycles whose work ended after the next release time */
    uint64_t missed_releases;  /* release times skipped after overruns (rt_stats_next_release) */
    int64_t min_ns, max_ns;    /* measured period extremes */
    double sum_ns;             /* for the mean */
    int64_t max_work_ns;       /* longest compute time in a cycle */
    uint32_t hist[RT_HIST_BINS];
} rt_stats_t;

/** Starts statistics for a loop of nominal period_ns. */
void rt_stats_init(rt_stats_t *s, int64_t period_ns);

/** Records the start of a cycle at start_ns (measured period = start - previous start). */
void rt_stats_cycle_start(rt_stats_t *s, int64_t start_ns);

/** Records the end of a cycle's work at end_ns; counts an overrun if it passed deadline_ns. */
void rt_stats_cycle_end(rt_stats_t *s, int64_t start_ns, int64_t end_ns, int64_t deadline_ns);

/**
 * The release time after release_ns (ns, CLOCK_MONOTONIC) for a cycle whose work ended at end_ns: the
 * next point of the period grid still in the future. Release points already passed are skipped and
 * counted in s->missed_releases rather than run back to back (a late cycle already read the newest
 * positions; a burst of catch-up cycles would only add near-zero periods and more overruns) - what
 * cyclictest and Xenomai's periodic timers do.
 */
int64_t rt_stats_next_release(rt_stats_t *s, int64_t release_ns, int64_t end_ns);

typedef struct {
    double min_us, mean_us, max_us, p99_us; /* measured period */
    double jitter_p99_us;                   /* p99 of |period - nominal| */
    double jitter_max_us;                   /* max |period - nominal| */
    double max_work_us;                     /* longest compute time */
    uint64_t cycles, overruns, missed_releases;
} rt_summary_t;

/** Summary of the statistics so far. */
rt_summary_t rt_stats_summary(const rt_stats_t *s);

#endif
