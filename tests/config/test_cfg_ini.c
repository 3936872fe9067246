/* The INI reader's own behaviour (cfg_parse.c): keys in order with their
 * sections, comments, blank lines, inline comments, CRLF; the same key in two
 * sections; text after a section header. (The refusals that libinih got wrong
 * are tested through the loaders in test_cfg_reader.c.) */
#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"
#include "test_support.h"

/* The reader itself: keys in order with their sections, comments, blanks, inline comments. */
typedef struct {
    int n;
    char seen[8][64];
} collect_t;

static int collect(void *user, const char *section, const char *key, const char *value)
{
    collect_t *c = user;
    if (c->n < 8) {
        snprintf(c->seen[c->n++], sizeof c->seen[0], "%s|%s|%s", section, key, value);
    }
    return 1;
}

static void test_reader_basics(void **state)
{
    (void)state;
    collect_t c = {0};
    cfg_error_t e;
    char err[256];
    cfg_error_init(&e, "r.ini", err, sizeof err);
    int ret = cfg_ini_parse_string("top = 1\n# c\n; c\n\n[ a ]\r\n  k = v w ; note\nj=x;y\n", collect, &c, &e);
    assert_int_equal(ret, 0);
    assert_int_equal(c.n, 3);
    assert_string_equal(c.seen[0], "|top|1");
    assert_string_equal(c.seen[1], "a|k|v w");
    assert_string_equal(c.seen[2], "a|j|x;y");
    /* the same key in two sections is not a duplicate */
    cfg_error_init(&e, "r.ini", err, sizeof err);
    c.n = 0;
    assert_int_equal(cfg_ini_parse_string("[a]\nk = 1\n[b]\nk = 2\n", collect, &c, &e), 0);
    cfg_error_init(&e, "r.ini", err, sizeof err);
    ret = cfg_ini_parse_string("[a]\nk = 1\n[b] junk\n", collect, &c, &e);
    assert_int_equal(ret, 3);
    assert_int_equal(cfg_error_finish(&e, ret), -1);
    assert_string_equal(err, "r.ini:3: text after the section header: 'junk'");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reader_basics),
    };
    return cmocka_run_group_tests_name("cfg_ini_" REAL_NAME, tests, NULL, NULL);
}
