/*
 * test_sim_pace.c - the real-time pacer: N periods take at least N·T on the
 * monotonic clock (absolute deadlines), a long stall resynchronises instead
 * of bursting, bad periods are refused.
 */
#include <time.h>

#include "pace.h"
#include "test_support.h"

static void test_paces_absolute_deadlines(void **state)
{
    (void)state;
    sim_pace_t p;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    assert_int_equal(sim_pace_start(&p, 0.002, 5), 0);
    for (int i = 0; i < 25; i++) {
        (void)sim_pace_wait(&p);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double e = sim_pace_elapsed(&t0, &t1);
    assert_true(e >= 0.050 - 1e-4); /* 25 deadlines at 2 ms from the start can't be met earlier */
    assert_true(e < 0.5);           /* and are not wildly late (loose: a loaded CI machine) */
}

static void test_stall_resyncs(void **state)
{
    (void)state;
    sim_pace_t p;
    assert_int_equal(sim_pace_start(&p, 0.001, 3), 0);
    struct timespec d = {0, 20 * 1000 * 1000};
    nanosleep(&d, NULL); /* miss 20 deadlines */
    assert_int_equal(sim_pace_wait(&p), 1);
    assert_int_equal(p.resyncs, 1);
    assert_int_equal(sim_pace_wait(&p), 0); /* back on schedule, not bursting */
    assert_int_equal(sim_pace_start(&p, 0.0, 3), -1);
    assert_int_equal(sim_pace_start(&p, -1.0, 3), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_paces_absolute_deadlines),
        cmocka_unit_test(test_stall_resyncs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
