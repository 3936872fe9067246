#include "pace.h"

#include <errno.h>

static void add_ns(struct timespec *t, int64_t ns)
{
    int64_t s = t->tv_nsec + ns;
    t->tv_sec += (time_t)(s / 1000000000);
    t->tv_nsec = (long)(s % 1000000000);
    if (t->tv_nsec < 0) {
        t->tv_nsec += 1000000000;
        t->tv_sec -= 1;
    }
}

static int64_t diff_ns(const struct timespec *a, const struct timespec *b)
{
    return (int64_t)(b->tv_sec - a->tv_sec) * 1000000000 + (b->tv_nsec - a->tv_nsec);
}

double sim_pace_elapsed(const struct timespec *a, const struct timespec *b) { return (double)diff_ns(a, b) * 1e-9; }

int sim_pace_start(sim_pace_t *p, double period_s, int max_late)
{
    if (!(period_s > 0 && period_s < 10.0)) {
        return -1;
    }
    p->period_ns = (int64_t)(period_s * 1e9 + 0.5);
    p->max_late = max_late > 0 ? max_late : 1;
    p->overruns = 0;
    p->resyncs = 0;
    if (clock_gettime(CLOCK_MONOTONIC, &p->next) != 0) {
        return -1;
    }
    add_ns(&p->next, p->period_ns);
    return 0;
}

int sim_pace_wait(sim_pace_t *p)
{
    struct timespec now;
    int late = 0;
    clock_gettime(CLOCK_MONOTONIC, &now);
    int64_t ahead = diff_ns(&now, &p->next);
    if (ahead < 0) {
        late = 1;
        p->overruns++;
        if (-ahead > p->max_late * p->period_ns) {
            p->next = now; /* give up on the missed deadlines */
            p->resyncs++;
        }
    } else {
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &p->next, NULL) == EINTR) {
        }
    }
    add_ns(&p->next, p->period_ns);
    return late;
}
