/* Loop timing statistics: min/mean/max, p99 period and jitter, overruns,
 * from a synthetic sequence of cycle start times. */
#include "test_support.h"

#include <stdlib.h>
#include <string.h>

#include "rt.h"

static void test_summary_of_known_periods(void **state)
{
    (void)state;
    rt_stats_t *s = malloc(sizeof *s);
    assert_non_null(s);
    rt_stats_init(s, 2000000); /* 2 ms */
    int64_t t = 1000000000;
    rt_stats_cycle_start(s, t);
    /* 990 periods of exactly 2 ms, 10 of 2.3 ms: p99 is still 2000 µs, jitter p99 0, max 300 µs */
    for (int k = 0; k < 1000; k++) {
        int64_t p = k % 100 == 7 ? 2300000 : 2000000;
        t += p;
        rt_stats_cycle_start(s, t);
        rt_stats_cycle_end(s, t, t + 50000, t + 2000000);
    }
    rt_summary_t r = rt_stats_summary(s);
    assert_int_equal(r.cycles, 1000);
    assert_int_equal(r.overruns, 0);
    assert_near(r.min_us, 2000.0, 1e-9);
    assert_near(r.max_us, 2300.0, 1e-9);
    assert_near(r.mean_us, 2003.0, 1e-9);
    assert_near(r.p99_us, 2000.5, 1e-9);
    assert_near(r.jitter_p99_us, 0.0, 1e-9);
    assert_near(r.jitter_max_us, 300.0, 1e-9);
    assert_near(r.max_work_us, 50.0, 1e-9);
    /* 2 % late: p99 moves to the late bin */
    rt_stats_init(s, 2000000);
    t = 0;
    rt_stats_cycle_start(s, t + 1);
    t = 1;
    for (int k = 0; k < 1000; k++) {
        int64_t p = k % 50 == 3 ? 2150000 : 2000000;
        t += p;
        rt_stats_cycle_start(s, t);
        rt_stats_cycle_end(s, t, t + (k == 10 ? 2500000 : 1000), t + 2000000);
    }
    r = rt_stats_summary(s);
    assert_near(r.p99_us, 2150.5, 1e-9);
    assert_near(r.jitter_p99_us, 150.0, 1e-9);
    assert_int_equal(r.overruns, 1);
    free(s);
}

static void test_sleep_until_is_absolute(void **state)
{
    (void)state;
    int64_t t0 = rt_now_ns();
    rt_sleep_until_ns(t0 + 3000000);
    int64_t dt = rt_now_ns() - t0;
    assert_true(dt >= 3000000);
    rt_sleep_until_ns(t0); /* a time in the past returns at once */
    assert_true(rt_now_ns() - t0 < 1000000000);
}

/* After an overrun the next release is the first grid point after the work ended; the skipped ones are
 * counted, never run back to back. */
static void test_next_release_skips_passed_releases(void **state)
{
    (void)state;
    rt_stats_t *s = malloc(sizeof *s);
    assert_non_null(s);
    rt_stats_init(s, 1000000); /* 1 ms */
    int64_t r = 5000000000LL;
    /* on time: the next grid point */
    assert_true(rt_stats_next_release(s, r, r + 300000) == r + 1000000);
    assert_int_equal(s->missed_releases, 0);
    /* work ends exactly at the next release: that one has passed, skip to the one after */
    assert_true(rt_stats_next_release(s, r, r + 1000000) == r + 2000000);
    assert_int_equal(s->missed_releases, 1);
    /* a 6.4 ms stall: releases r+1 .. r+6 ms passed, the next is r+7 ms */
    assert_true(rt_stats_next_release(s, r, r + 6400000) == r + 7000000);
    assert_int_equal(s->missed_releases, 7);
    rt_summary_t sm = rt_stats_summary(s);
    assert_int_equal(sm.missed_releases, 7);
    /* a stall of an hour costs no loop */
    assert_true(rt_stats_next_release(s, r, r + 3600000000000LL + 1) == r + 3600001000000LL);
    free(s);
}

static void test_setup_reports_what_it_got(void **state)
{
    (void)state;
    rt_setup_t su;
    int cpu = rt_cpu_count() - 1;
    assert_true(cpu >= 0);
    rt_setup(10, cpu, true, &su);
    assert_int_equal(su.priority, 10);
    assert_int_equal(su.cpu, cpu);
    if (!su.fifo || !su.memlocked || !su.pinned || !su.latency_qos) {
        assert_true(su.warning[0] != '\0');
    }
    assert_true(su.latency_qos == (su.qos_fd >= 0));
    rt_release(&su);
    assert_int_equal(su.qos_fd, -1);
    rt_release(&su); /* twice is harmless */
    /* a CPU that does not exist is refused and said */
    rt_setup(10, 100000, false, &su);
    assert_false(su.pinned);
    assert_non_null(strstr(su.warning, "CPU affinity refused"));
    rt_release(&su);
    /* another thread's set-up: nothing asked, nothing granted */
    assert_int_equal(rt_thread_setup(0, -1), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_summary_of_known_periods),
        cmocka_unit_test(test_sleep_until_is_absolute),
        cmocka_unit_test(test_next_release_skips_passed_releases),
        cmocka_unit_test(test_setup_reports_what_it_got),
    };
    return cmocka_run_group_tests_name("rt", tests, NULL, NULL);
}
