/* Regression tests of what the fuzzers found (docs/fuzzing.md). Memory-safety
 * reproducers also live in the fuzzers' seed corpora (tests/fuzz/corpus/<name>/
 * crash-*), which make test replays under ASan/UBSan; the findings about
 * meaning are checked here. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "bus_config.h"
#include "controller_config.h"
#include "pucks.h"
#include "redundancy.h"
#include "robot_config.h"
#include "test_support.h"

/* fuzz/controller_config: "period_s = 0" (the fuzzer's input had a NUL after the 0)
 * is accepted by the loader, which only checks >= 0. The controller must still never
 * run with it: redundancy_params_check refuses, and armctl exits (without line and
 * key; tests/fuzz/check_config_errors.sh lists that as a known open issue). */
static void test_controller_period_zero_never_runs(void **state)
{
    (void)state;
    static const char *const texts[] = {
        "[controller]\nperiod_s = 0\n",
        "[controller]\nperiod_s = 0\0.002\n",
        "[closed_loop]\nerror_clamp_m = 0\n",
        "[selection]\nfixed_rate_frac = 0\n",
        "[limits]\nvelocity_frac = 0\n",
    };
    chain_model_t m;
    ts_load_robot("wam7", &m);
    for (size_t i = 0; i < sizeof texts / sizeof texts[0]; i++) {
        redundancy_params_t p;
        char err[256] = "";
        int r = controller_config_parse_string(texts[i], "fuzz.ini", &p, err, sizeof err);
        if (r != 0) {
            /* the fix: the loader refuses, naming file and line */
            assert_non_null(strstr(err, "fuzz.ini:2:"));
        } else {
            assert_int_not_equal(redundancy_params_check(&m, &p), RED_OK);
        }
    }
}

/* The defaults themselves pass (so the test above is not vacuous). */
static void test_controller_defaults_pass(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    redundancy_params_t p;
    char err[256] = "";
    assert_int_equal(controller_config_parse_string("[controller]\nperiod_s = 0.002\n", "fuzz.ini", &p, err, sizeof err), 0);
    assert_int_equal(redundancy_params_check(&m, &p), RED_OK);
}

static void no_motion(void *user, double *q, double *qd)
{
    (void)user;
    for (int j = 0; j < PUCK_MAX_MOTORS; j++) {
        q[j] = 0.5 + 0.1 * j; /* non-zero counts, so value - counts can overflow */
        qd[j] = 0;
    }
}

/* fuzz/puck_frames finding F2: SET P = INT32_MIN (or MAX) to a booted puck overflowed
 * int32 in sim/pucks.c (offset = value - counts; counts + offset), undefined behaviour
 * caught by UBSan. Fixed: both are computed modulo 2^32 like the puck's counter. */
static void test_pucks_set_p_extreme(void **state)
{
    (void)state;
    static bus_config_t cfg;
    static pucks_t pk;
    char err[256];
    if (bus_config_load("config/robots/wam7.ini", &cfg, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    pucks_world_t w = {.user = NULL, .joint_state = no_motion, .point_speed = NULL};
    pucks_init(&pk, &cfg, w, 0);
    can_frame_t f, out[16];
    const int32_t values[] = {INT32_MIN, INT32_MAX, INT32_MIN + 1, -2097152, 2097151};
    assert_int_equal(puck_encode_set(&f, 0, 1, 5 /* STAT */, PUCK_STAT_READY), PUCK_OK);
    (void)pucks_on_frame(&pk, &f, 0, out, 16);
    int64_t t = 2000000; /* past puck_boot_s */
    (void)pucks_update(&pk, t, out, 16);
    for (size_t i = 0; i < sizeof values / sizeof values[0]; i++) {
        assert_int_equal(puck_encode_set(&f, 0, 1, 48 /* P */, values[i]), PUCK_OK);
        (void)pucks_on_frame(&pk, &f, t, out, 16);
        assert_int_equal(puck_encode_get(&f, 1, 48), PUCK_OK);
        assert_int_equal(pucks_on_frame(&pk, &f, t, out, 16), 1);
        int node;
        int32_t counts;
        assert_int_equal(puck_decode_position(&out[0], &node, &counts), PUCK_OK);
        assert_int_equal(node, 1);
        /* a puck reads back what it was set to, modulo its 22-bit counter */
        assert_int_equal((uint32_t)counts & 0x3FFFFFu, (uint32_t)values[i] & 0x3FFFFFu);
    }
}

/* fuzz/bus_config: "cts_counts_per_rev = 4096, 4096, 7777...7774096, 4096" (a 95-digit
 * entry) made bus_config.c:128 convert 7.8e97 to long before its range check:
 * undefined behaviour (clang -fsanitize=float-cast-overflow). Fixed by checking the
 * range first; the file must be refused naming its line and the key. The reproducer
 * is also in the fuzzer's corpus, replayed under UBSan by make test. */
static void test_bus_config_huge_integer_refused(void **state)
{
    (void)state;
    static bus_config_t b;
    char err[512] = "";
    const char *path = "tests/fuzz/corpus/bus_config/crash-cts-huge.ini";
    assert_int_equal(bus_config_load(path, &b, err, sizeof err), -1);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, "cts_counts_per_rev"));
    assert_non_null(strstr(err, "not an integer"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_controller_period_zero_never_runs),
        cmocka_unit_test(test_controller_defaults_pass),
        cmocka_unit_test(test_pucks_set_p_extreme),
        cmocka_unit_test(test_bus_config_huge_integer_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
