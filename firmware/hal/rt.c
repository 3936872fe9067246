/* sched_setaffinity and the CPU_* macros are GNU extensions of <sched.h> */
#define _GNU_SOURCE
#include "rt.h"

#include <errno.h>
#include <fcntl.h>
#include <sched.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

int rt_cpu_count(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (int)n;
}

/* Touches RT_STACK_PREFAULT_BYTES below the caller's frame, one write per page, so those stack pages are
 * mapped (and, after mlockall(MCL_FUTURE), locked) before the loop runs. */
static void __attribute__((noinline)) prefault_stack(void)
{
    volatile unsigned char buf[RT_STACK_PREFAULT_BYTES];
    for (size_t i = 0; i < sizeof buf; i += 4096) {
        buf[i] = 0;
    }
}

/* On Linux sched_setscheduler(0, ...) and sched_setaffinity(0, ...) act on the calling thread only. */
static int set_fifo(int priority)
{
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = priority;
    return sched_setscheduler(0, SCHED_FIFO, &sp) == 0 ? 0 : errno;
}

static int pin_cpu(int cpu)
{
    if (cpu >= CPU_SETSIZE) {
        return EINVAL;
    }
    cpu_set_t cs;
    CPU_ZERO(&cs);
    CPU_SET(cpu, &cs);
    return sched_setaffinity(0, sizeof cs, &cs) == 0 ? 0 : errno;
}

static void warn_add(rt_setup_t *out, const char *what, int err)
{
    size_t n = strlen(out->warning);
    snprintf(out->warning + n, sizeof out->warning - n, "%s%s (%s)", n ? "; " : "real-time set-up incomplete: ", what,
             strerror(err));
}

void rt_setup(int priority, int cpu, bool latency_qos, rt_setup_t *out)
{
    memset(out, 0, sizeof *out);
    out->priority = priority;
    out->cpu = cpu;
    out->qos_fd = -1;
    int e = set_fifo(priority);
    out->fifo = e == 0;
    if (e) {
        warn_add(out, "SCHED_FIFO refused, running at normal priority", e);
    }
    if (cpu >= 0) {
        e = pin_cpu(cpu);
        out->pinned = e == 0;
        if (e) {
            warn_add(out, "CPU affinity refused", e);
        }
    }
    e = mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : errno;
    out->memlocked = e == 0;
    if (e) {
        warn_add(out, "mlockall refused", e);
    }
    if (latency_qos) {
        /* PM QoS: the request holds while the file stays open */
        int fd = open("/dev/cpu_dma_latency", O_RDWR | O_CLOEXEC);
        int32_t zero_us = 0;
        if (fd >= 0 && write(fd, &zero_us, sizeof zero_us) == (ssize_t)sizeof zero_us) {
            out->latency_qos = true;
            out->qos_fd = fd;
        } else {
            warn_add(out, "no 0 us wake-up latency request (/dev/cpu_dma_latency)", errno);
            if (fd >= 0) {
                close(fd);
            }
        }
    }
    (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    prefault_stack();
}

void rt_release(rt_setup_t *s)
{
    if (s->qos_fd >= 0) {
        close(s->qos_fd);
        s->qos_fd = -1;
    }
}

int rt_thread_setup(int priority, int cpu)
{
    int got = 0;
    if (priority > 0 && set_fifo(priority) == 0) {
        got |= 1;
    }
    if (cpu >= 0 && pin_cpu(cpu) == 0) {
        got |= 2;
    }
    (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    prefault_stack();
    return got;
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

int64_t rt_stats_next_release(rt_stats_t *s, int64_t release_ns, int64_t end_ns)
{
    int64_t next = release_ns + s->period_ns;
    if (next <= end_ns && s->period_ns > 0) {
        /* closed form: a stall of seconds (debugger) costs no loop */
        int64_t skip = (end_ns - next) / s->period_ns + 1;
        s->missed_releases += (uint64_t)skip;
        next += skip * s->period_ns;
    }
    return next;
}

rt_summary_t rt_stats_summary(const rt_stats_t *s)
{
    rt_summary_t r;
    memset(&r, 0, sizeof r);
    r.cycles = s->cycles;
    r.overruns = s->overruns;
    r.missed_releases = s->missed_releases;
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
