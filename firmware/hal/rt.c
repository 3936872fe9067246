#include "rt.h"

#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

void rt_setup(int priority, rt_setup_t *out)
{
    memset(out, 0, sizeof *out);
    out->priority = priority;
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = priority;
    int e1 = 0, e2 = 0;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
        out->fifo = true;
    } else {
        e1 = errno;
    }
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        out->memlocked = true;
    } else {
        e2 = errno;
    }
    if (!out->fifo || !out->memlocked) {
        snprintf(out->warning, sizeof out->warning,
                 "real-time set-up incomplete:%s%s%s%s%s%s; running at normal priority",
                 out->fifo ? "" : " SCHED_FIFO refused (", out->fifo ? "" : strerror(e1), out->fifo ? "" : ")",
                 out->memlocked ? "" : " mlockall refused (", out->memlocked ? "" : strerror(e2),
                 out->memlocked ? "" : ")");
    }
}

int64_t rt_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

void rt_sleep_until_ns(int64_t t_ns)
{
    struct timespec ts;
    ts.tv_sec = (time_t)(t_ns / 1000000000LL);
    ts.tv_nsec = (long)(t_ns % 1000000000LL);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
    }
}

void rt_stats_init(rt_stats_t *s, int64_t period_ns)
{
    memset(s, 0, sizeof *s);
    s->period_ns = period_ns;
    s->min_ns = INT64_MAX;
}

void rt_stats_cycle_start(rt_stats_t *s, int64_t start_ns)
{
    if (s->last_start_ns != 0) {
        int64_t p = start_ns - s->last_start_ns;
        s->cycles++;
        s->sum_ns += (double)p;
        if (p < s->min_ns) {
            s->min_ns = p;
        }
        if (p > s->max_ns) {
            s->max_ns = p;
        }
        int64_t us = p / 1000;
        if (us < 0) {
            us = 0;
        }
        if (us >= RT_HIST_BINS) {
            us = RT_HIST_BINS - 1;
        }
        s->hist[us]++;
    }
    s->last_start_ns = start_ns;
}

void rt_stats_cycle_end(rt_stats_t *s, int64_t start_ns, int64_t end_ns, int64_t deadline_ns)
{
    if (end_ns - start_ns > s->max_work_ns) {
        s->max_work_ns = end_ns - start_ns;
    }
    if (end_ns > deadline_ns) {
        s->overruns++;
    }
}

rt_summary_t rt_stats_summary(const rt_stats_t *s)
{
    rt_summary_t r;
    memset(&r, 0, sizeof r);
    r.cycles = s->cycles;
    r.overruns = s->overruns;
    r.max_work_us = (double)s->max_work_ns / 1e3;
    if (s->cycles == 0) {
        return r;
    }
    r.min_us = (double)s->min_ns / 1e3;
    r.max_us = (double)s->max_ns / 1e3;
    r.mean_us = s->sum_ns / (double)s->cycles / 1e3;
    /* p99 of the period, and p99 of |period - nominal| from the same histogram */
    uint64_t need = s->cycles - s->cycles / 100;
    uint64_t acc = 0;
    for (int i = 0; i < RT_HIST_BINS; i++) {
        acc += s->hist[i];
        if (acc >= need) {
            r.p99_us = i + 0.5;
            break;
        }
    }
    int64_t nominal_us = s->period_ns / 1000;
    acc = 0;
    for (int d = 0; d < RT_HIST_BINS; d++) {
        int64_t lo = nominal_us - d, hi = nominal_us + d;
        if (lo >= 0 && lo < RT_HIST_BINS) {
            acc += s->hist[lo];
        }
        if (d > 0 && hi < RT_HIST_BINS) {
            acc += s->hist[hi];
        }
        if (acc >= need) {
            r.jitter_p99_us = d;
            break;
        }
    }
    double jmax = (double)(s->max_ns - s->period_ns);
    double jmin = (double)(s->period_ns - s->min_ns);
    r.jitter_max_us = (jmax > jmin ? jmax : jmin) / 1e3;
    return r;
}
