/* lcmlog2csv's conversion on damaged logs (issue 15 item 6): a message of
 * another type on a channel, garbage mid-log, a bad event header, a log cut
 * mid-event and mid-header. Every real message is still converted, the damage
 * is reported with byte offsets and event numbers, and the exit status says
 * the log could not be read in full. The logs are kept in
 * build/lcmlog2csv-test/ (BUILD overrides). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../../tools/lcmlog2csv/lcmlog_read.h"
#include "lcmtypes/armlcm_wire.h"

#define BUF_MAX 65536

static char dir[200];
static aw_rng_t rng = {12345};

static void put_be(FILE *f, uint64_t v, int n)
{
    for (int i = n - 1; i >= 0; i--) {
        fputc((int)((v >> (8 * i)) & 0xFF), f);
    }
}

/* One event: the header lcm-logger writes, the channel, the payload. Returns its length in bytes. */
static long put_event(FILE *f, int64_t num, const char *channel, const void *data, int len)
{
    put_be(f, LCMLOG_SYNC, 4);
    put_be(f, (uint64_t)num, 8);
    put_be(f, (uint64_t)(1000000 + num * 2000), 8);
    put_be(f, strlen(channel), 4);
    put_be(f, (uint64_t)len, 4);
    fwrite(channel, 1, strlen(channel), f);
    fwrite(data, 1, (size_t)len, f);
    return 28 + (long)strlen(channel) + len;
}

/* A random valid message of the named type in buf; returns its length. */
static int message(const char *type, uint8_t *buf)
{
    const aw_type_t *t = aw_type_by_name(type);
    assert_non_null(t);
    int n = aw_random(t, &rng, buf, BUF_MAX);
    assert_true(n > 8);
    return n;
}

static void path_of(char *out, size_t len, const char *name) { snprintf(out, len, "%s/%s", dir, name); }

typedef struct {
    int rc;
    char out[4096], err[4096];
} result_t;

/* Converts dir/<name>.lcmlog into dir/<name>.csv/, capturing what it prints. */
static void convert(const char *name, result_t *r)
{
    char log[320], out[320];
    snprintf(log, sizeof log, "%s/%s.lcmlog", dir, name);
    snprintf(out, sizeof out, "%s/%s.csv", dir, name);
    FILE *fo = tmpfile(), *fe = tmpfile();
    assert_non_null(fo);
    assert_non_null(fe);
    r->rc = lcmlog_to_csv(log, out, NULL, 0, fo, fe);
    rewind(fo);
    rewind(fe);
    size_t n = fread(r->out, 1, sizeof r->out - 1, fo);
    r->out[n] = '\0';
    n = fread(r->err, 1, sizeof r->err - 1, fe);
    r->err[n] = '\0';
    fclose(fo);
    fclose(fe);
}

/* Rows written to dir/<name>.csv/<channel>.csv (lines minus the header; -1 if absent). */
static int csv_rows(const char *name, const char *channel)
{
    char p[400];
    snprintf(p, sizeof p, "%s/%s.csv/%s.csv", dir, name, channel);
    FILE *f = fopen(p, "r");
    if (f == NULL) {
        return -1;
    }
    int lines = 0, c;
    while ((c = getc(f)) != EOF) {
        lines += c == '\n';
    }
    fclose(f);
    return lines - 1;
}

static void expect(const char *text, const char *needle)
{
    if (strstr(text, needle) == NULL) {
        fail_msg("'%s' not in:\n%s", needle, text);
    }
}

static FILE *create(const char *name)
{
    char full[400];
    snprintf(full, sizeof full, "%s/%s.lcmlog", dir, name);
    FILE *f = fopen(full, "wb");
    assert_non_null(f);
    return f;
}

/* n events on ARM_STATUS (controller_status_t) numbered from *num. Returns bytes written. */
static long status_events(FILE *f, int n, int64_t *num)
{
    uint8_t buf[BUF_MAX];
    long bytes = 0;
    for (int i = 0; i < n; i++) {
        int len = message("controller_status_t", buf);
        bytes += put_event(f, (*num)++, "ARM_STATUS", buf, len);
    }
    return bytes;
}

static void test_clean_log(void **state)
{
    (void)state;
    FILE *f = create("clean");
    int64_t num = 0;
    status_events(f, 20, &num);
    fclose(f);
    result_t r;
    convert("clean", &r);
    assert_int_equal(r.rc, 0);
    expect(r.out, "rows     20  unknown type 0  rejected 0");
    assert_null(strstr(r.out, "damaged"));
    assert_int_equal(csv_rows("clean", "ARM_STATUS"), 20);
}

/* One joint_state_t published first on ARM_STATUS used to fix the channel's
 * type: every real status was then dropped. */
static void test_other_type_first(void **state)
{
    (void)state;
    uint8_t buf[BUF_MAX];
    FILE *f = create("other_type");
    int64_t num = 0;
    int len = message("joint_state_t", buf);
    put_event(f, num++, "ARM_STATUS", buf, len);
    status_events(f, 10, &num);
    fclose(f);
    result_t r;
    convert("other_type", &r);
    assert_int_equal(r.rc, 0); /* the log itself reads to its end */
    expect(r.out, "ARM_STATUS               armlcm.controller_status_t   rows     10  unknown type 0  rejected 1");
    expect(r.err, "ARM_STATUS event 0 (byte 0): an event of type armlcm.joint_state_t on a channel of armlcm.controller_status_t: rejected");
    assert_int_equal(csv_rows("other_type", "ARM_STATUS"), 10);
}

/* 50 kB of garbage between events: skipped to the next event, counted, reported with offsets, exit 1. */
static void test_garbage_mid_log(void **state)
{
    (void)state;
    FILE *f = create("garbage");
    int64_t num = 0;
    long at = status_events(f, 5, &num);
    for (int i = 0; i < 50000; i++) {
        fputc((int)((rng.s = rng.s * 6364136223846793005ull + 1442695040888963407ull) >> 56) & 0x7F, f); /* no 0xED: no sync */
    }
    status_events(f, 5, &num);
    fclose(f);
    result_t r;
    convert("garbage", &r);
    assert_int_equal(r.rc, 1);
    expect(r.out, "rows     10  unknown type 0  rejected 0");
    char want[200];
    snprintf(want, sizeof want, "garbage (no sync word) at bytes %ld..%ld (50000 bytes, after event 4): skipped to the next event",
             at, at + 49999);
    expect(r.err, want);
    expect(r.out, "log damaged: 1 places, 50000 bytes not read as events (10 events read)");
    assert_int_equal(csv_rows("garbage", "ARM_STATUS"), 10);
}

/* A sync word inside the garbage followed by an impossible header: counted as garbage, reading goes on. */
static void test_bad_header(void **state)
{
    (void)state;
    FILE *f = create("bad_header");
    int64_t num = 0;
    long at = status_events(f, 3, &num);
    put_be(f, LCMLOG_SYNC, 4);
    put_be(f, 99, 8);
    put_be(f, 0, 8);
    put_be(f, 5000, 4); /* channel length beyond liblcm's 1000 */
    put_be(f, 10, 4);
    fputs("0123456789", f);
    status_events(f, 3, &num);
    fclose(f);
    result_t r;
    convert("bad_header", &r);
    assert_int_equal(r.rc, 1);
    expect(r.out, "rows      6  unknown type 0  rejected 0");
    char want[160];
    snprintf(want, sizeof want, "bad header (channel length) at bytes %ld..%ld (38 bytes, after event 2)", at, at + 37);
    expect(r.err, want);
}

/* A log cut mid-payload and one cut mid-header: the cut event is reported, exit 1. */
static void test_cut_event(void **state)
{
    (void)state;
    uint8_t buf[BUF_MAX];
    FILE *f = create("cut_payload");
    int64_t num = 0;
    long at = status_events(f, 5, &num);
    int len = message("controller_status_t", buf);
    put_event(f, num, "ARM_STATUS", buf, len);
    fclose(f);
    char p[400];
    path_of(p, sizeof p, "cut_payload.lcmlog");
    long full = at + 28 + 10 + len;
    assert_int_equal(truncate(p, full - 7), 0);
    result_t r;
    convert("cut_payload", &r);
    assert_int_equal(r.rc, 1);
    expect(r.out, "rows      5  unknown type 0  rejected 0");
    char want[200];
    snprintf(want, sizeof want, "the event at byte %ld (after event 4) is cut mid-payload: %ld of %ld bytes", at,
             full - 7 - at, full - at);
    expect(r.err, want);

    f = create("cut_header");
    num = 0;
    at = status_events(f, 2, &num);
    put_be(f, LCMLOG_SYNC, 4);
    put_be(f, 2, 8);
    fclose(f);
    convert("cut_header", &r);
    assert_int_equal(r.rc, 1);
    expect(r.out, "rows      2  unknown type 0  rejected 0");
    snprintf(want, sizeof want, "the event at byte %ld (after event 1) is cut mid-header: 12 of 28 bytes", at);
    expect(r.err, want);
}

int main(void)
{
    const char *b = getenv("BUILD");
    snprintf(dir, sizeof dir, "%s/lcmlog2csv-test", b && *b ? b : "build");
    mkdir(b && *b ? b : "build", 0777);
    mkdir(dir, 0777);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clean_log),     cmocka_unit_test(test_other_type_first),
        cmocka_unit_test(test_garbage_mid_log), cmocka_unit_test(test_bad_header),
        cmocka_unit_test(test_cut_event),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
