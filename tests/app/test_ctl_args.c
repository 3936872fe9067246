/* tests/app/test_ctl_args.c - armctl's command line (firmware/app/ctl_args.c): the help lists every
 * option with a description, values are parsed strictly, bad or unknown options are refused with
 * the option's help line. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctl_args.h"
#include "test_support.h"

static char out[8192];

/* Parses the NULL-terminated argument list; the refusal text in out. */
static int parse(ctl_args_t *a, const char *const *args)
{
    char *argv[64];
    int argc = 0;
    argv[argc++] = "armctl";
    for (; *args && argc < 63; args++) {
        argv[argc++] = (char *)*args;
    }
    argv[argc] = NULL;
    FILE *f = fmemopen(out, sizeof out, "w");
    assert_non_null(f);
    int r = ctl_args_parse(a, argc, argv, f);
    fclose(f);
    return r;
}

static void test_defaults_and_values(void **state)
{
    (void)state;
    ctl_args_t a;
    const char *ok[] = {"--scenario", "s.ini", "--rate", "1000", "--duration", "2.5", "--trace-decimation", "5",
                        "--rt-priority", "80", "--rt-cpu", "-1", "--fault", "estop=1", "--fault", "start_s=1",
                        "--no-lcm", "--can", "socketcan:vcan0", NULL};
    assert_int_equal(parse(&a, ok), 0);
    assert_string_equal(a.scenario, "s.ini");
    assert_near(a.rate_hz, 1000, 0);
    assert_near(a.duration_s, 2.5, 0);
    assert_int_equal(a.trace_decim, 5);
    assert_int_equal(a.rt_priority, 80);
    assert_int_equal(a.rt_cpu, -1);
    assert_int_equal(a.plant_cpu, CTL_CPU_AUTO);
    assert_int_equal(a.n_faults, 2);
    assert_string_equal(a.faults[1], "start_s=1");
    assert_true(a.no_lcm);
    assert_string_equal(a.can, "socketcan:vcan0");
    const char *dflt[] = {"--robot", "r.ini", NULL};
    assert_int_equal(parse(&a, dflt), 0);
    assert_int_equal(a.trace_decim, 1);
    assert_int_equal(a.rt_priority, 50);
    assert_near(a.rate_hz, 0, 0);
}

/* Every bad value is refused, naming the option and printing its help line. */
static void test_bad_values_refused_with_the_line(void **state)
{
    (void)state;
    static const char *const bad[][2] = {
        {"--rate", "0x10"}, {"--rate", "1e3x"}, {"--rate", "nan"}, {"--rate", "inf"}, {"--rate", ""},
        {"--rate", " 500"}, {"--rate", "0"}, {"--rate", "20000"}, {"--duration", "-1"},
        {"--trace-decimation", "2.5"}, {"--trace-decimation", "0"}, {"--trace-decimation", "x"},
        {"--rt-priority", "100"}, {"--rt-priority", "0x20"}, {"--rt-cpu", "-2"}, {"--plant-cpu", "1.0"},
        {"--mode", "fast"}, {"--fault", "estop"}, {"--summary", ""},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        ctl_args_t a;
        const char *args[] = {"--robot", "r.ini", bad[i][0], bad[i][1], NULL};
        if (parse(&a, args) != -1) {
            fail_msg("%s '%s' was accepted", bad[i][0], bad[i][1]);
        }
        /* the message names the option, and the option's help line follows */
        char line[64];
        snprintf(line, sizeof line, "\n  %s ", bad[i][0]);
        if (strstr(out, bad[i][0]) == NULL || strstr(out, line) == NULL) {
            fail_msg("%s '%s': refusal without the option's line: %s", bad[i][0], bad[i][1], out);
        }
    }
}

static void test_unknown_repeated_missing(void **state)
{
    (void)state;
    ctl_args_t a;
    const char *unknown[] = {"--robot", "r.ini", "--rat", "5", NULL};
    assert_int_equal(parse(&a, unknown), -1);
    assert_non_null(strstr(out, "unknown option '--rat'"));
    assert_non_null(strstr(out, "usage: armctl"));
    const char *twice[] = {"--robot", "r.ini", "--rate", "500", "--rate", "1000", NULL};
    assert_int_equal(parse(&a, twice), -1);
    assert_non_null(strstr(out, "--rate given twice"));
    const char *missing[] = {"--robot", "r.ini", "--rate", NULL};
    assert_int_equal(parse(&a, missing), -1);
    assert_non_null(strstr(out, "--rate needs a value"));
    const char *none[] = {"--rate", "500", NULL};
    assert_int_equal(parse(&a, none), -1);
    const char *both[] = {"--robot", "r.ini", "--scenario", "s.ini", NULL};
    assert_int_equal(parse(&a, both), -1);
    const char *contra[] = {"--robot", "r.ini", "--no-lcm", "--lcm-url", "udpm://", NULL};
    assert_int_equal(parse(&a, contra), -1);
    const char *help[] = {"--help", NULL};
    assert_int_equal(parse(&a, help), 0);
    assert_true(a.help);
    /* 16 faults at most */
    const char *many[40] = {"--robot", "r.ini"};
    int k = 2;
    for (int i = 0; i < 17; i++) {
        many[k++] = "--fault";
        many[k++] = "estop=1";
    }
    many[k] = NULL;
    assert_int_equal(parse(&a, many), -1);
    assert_non_null(strstr(out, "more than 16"));
}

/* --help: every option on its own line with a description. */
static void test_help_lists_every_option(void **state)
{
    (void)state;
    FILE *f = fmemopen(out, sizeof out, "w");
    ctl_args_help(f);
    fclose(f);
    static const char *const names[] = {"--scenario", "--robot", "--controller", "--can", "--mode", "--rate",
                                        "--duration", "--lcm-url", "--no-lcm", "--summary", "--trace",
                                        "--trace-decimation", "--rt-priority", "--rt-cpu", "--plant-cpu",
                                        "--rt-latency-qos", "--sim-config", "--truth-trace", "--fault", "--quiet", "--help"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char pat[64];
        snprintf(pat, sizeof pat, "\n  %s ", names[i]);
        const char *p = strstr(out, pat);
        if (p == NULL) {
            fail_msg("--help does not list %s", names[i]);
            return;
        }
        /* a description after the option's column */
        const char *eol = strchr(p + 1, '\n');
        assert_non_null(eol);
        assert_true(eol - p > 40);
    }
}

static void test_strict_numbers(void **state)
{
    (void)state;
    double x;
    int n;
    assert_int_equal(ctl_parse_double("1e3", 0, 1e4, &x), 0);
    assert_near(x, 1000, 0);
    assert_int_equal(ctl_parse_double("0x10", 0, 1e4, &x), -1);
    assert_int_equal(ctl_parse_double("1e999", 0, INFINITY, &x), -1);
    assert_int_equal(ctl_parse_int("16", 0, 100, &n), 0);
    assert_int_equal(n, 16);
    assert_int_equal(ctl_parse_int("0x10", 0, 100, &n), -1);
    assert_int_equal(ctl_parse_int("16 ", 0, 100, &n), -1);
    assert_int_equal(ctl_parse_int("-", -5, 100, &n), -1);
    assert_int_equal(ctl_parse_int("99999999999999999999", 0, 100, &n), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_and_values),
        cmocka_unit_test(test_bad_values_refused_with_the_line),
        cmocka_unit_test(test_unknown_repeated_missing),
        cmocka_unit_test(test_help_lists_every_option),
        cmocka_unit_test(test_strict_numbers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
