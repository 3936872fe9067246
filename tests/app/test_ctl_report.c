/* tests/app/test_ctl_report.c - the run report's parts (firmware/app/ctl_report.c): outside text
 * escaped, the fault log's truncation counted, the run statuses; and the operator source string on
 * its way into the controller's logs (ctl_source_text). */
#include <stdio.h>
#include <string.h>

#include "ctl_report.h"
#include "ctl_step.h"
#include "test_support.h"

static void test_escape_text(void **state)
{
    (void)state;
    char out[64];
    assert_string_equal(ctl_escape_text("armcmd", out, sizeof out), "armcmd");
    assert_string_equal(ctl_escape_text("a\nb\rc\x1b[31m\x7f\xc3\xa9\\", out, sizeof out),
                        "a\\x0Ab\\x0Dc\\x1B[31m\\x7F\\xC3\\xA9\\\\");
    /* cut at a whole escape, always terminated */
    char small[6];
    assert_string_equal(ctl_escape_text("ab\x01", small, sizeof small), "ab");
    assert_string_equal(ctl_escape_text("abcdefgh", small, sizeof small), "abcde");
    /* the source of an operator command: what the controller logs has no control byte */
    char src[128];
    ctl_source_text("armcmd\x1b]0;pwned\x07\n", src, sizeof src);
    assert_string_equal(src, "armcmd\\x1B]0;pwned\\x07\\x0A");
    for (const char *p = src; *p; p++) {
        assert_true((unsigned char)*p >= 0x20 && (unsigned char)*p < 0x7f);
    }
}

static void test_json_string(void **state)
{
    (void)state;
    char buf[128];
    FILE *f = fmemopen(buf, sizeof buf, "w");
    ctl_json_string(f, "q\"b\\c\x01\x1f");
    fclose(f);
    assert_string_equal(buf, "\"q\\\"b\\\\c\\u0001\\u001f\"");
}

static void test_fault_log_truncation_counted(void **state)
{
    (void)state;
    static ctl_fault_log_t log;
    static app_ctl_t a;
    memset(&log, 0, sizeof log);
    a.t_s = 1.5;
    a.cycle = 750;
    for (int k = 0; k < CTL_FAULT_LOG_MAX + 5; k++) {
        app_fault_event_t fe = {a.cycle, APP_FAULT_TRACKING, 2, -1, "tracking\x02"};
        ctl_fault_log_add(&log, &a, &fe);
    }
    assert_int_equal(log.n, CTL_FAULT_LOG_MAX);
    assert_int_equal(log.dropped, 5);
    assert_int_equal(log.e[0].cycle, 750);
    assert_near(log.e[0].t_s, 1.5, 0);
    assert_string_equal(log.e[0].text, "tracking\\x02");
}

static void test_status_names(void **state)
{
    (void)state;
    assert_string_equal(ctl_run_status_name(CTL_RUN_COMPLETED), "completed");
    assert_string_equal(ctl_run_status_name(CTL_RUN_TIMEOUT), "timeout");
    assert_string_equal(ctl_run_status_name(CTL_RUN_FAULT), "fault");
    assert_string_equal(ctl_run_status_name(CTL_RUN_STARTUP_FAILED), "startup_failed");
    assert_string_equal(ctl_run_status_name(CTL_RUN_INTERRUPTED), "interrupted");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_escape_text),
        cmocka_unit_test(test_json_string),
        cmocka_unit_test(test_fault_log_truncation_counted),
        cmocka_unit_test(test_status_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
