/* firmware/config/servo_config.c: the robots' [servo] (joint PID gains, the integrator's limit) load with
 * the shipped values; bad values, wrong counts and missing keys are refused naming file, section and key. */
#include <stdio.h>
#include <string.h>

#include "cfg_text.h"
#include "robot_config.h"
#include "servo_config.h"
#include "test_support.h"

/* libbarrett wam7w.conf's joint-position PID, kd raised on joints 1-4 (the robot files' [servo]). */
static const double wam_kp[7] = {900, 2500, 600, 500, 50, 50, 8};
static const double wam_ki[7] = {2.5, 5, 2, 0.5, 0.5, 0.5, 0.1};
static const double wam_kd[7] = {30, 40, 10, 4, 0.5, 0.5, 0.05};

static void expect_gains(const char *path, int n)
{
    servo_config_t c;
    char err[256] = "";
    if (servo_config_load(path, &c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(c.n, n);
    for (int i = 0; i < n; i++) {
        assert_true(c.kp_nm_rad[i] == wam_kp[i]);
        assert_true(c.ki_nm_rad_s[i] == wam_ki[i]);
        assert_true(c.kd_nm_s_rad[i] == wam_kd[i]);
    }
    assert_true(c.integral_limit_frac == 0.2);
    /* the robot loader skips the section */
    chain_model_t m;
    if (robot_config_load(path, &m, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(m.n_joints, n);
}

/* The shipped robots: the 4-DOF WAM takes joints 1-4 of the 7-DOF's gains; the humanoid's arm the WAM's. */
static void test_shipped_robots(void **state)
{
    (void)state;
    expect_gains("config/robots/wam7.ini", 7);
    expect_gains("config/robots/wam4.ini", 4);
    expect_gains("config/robots/hubo_arm.ini", 7);
}

static char wam4_text[16384];
#define TEXT_CAP (16384 + 512)

static void load_wam4_text(void)
{
    FILE *f = fopen("config/robots/wam4.ini", "r");
    assert_non_null(f);
    size_t n = fread(wam4_text, 1, sizeof wam4_text - 1, f);
    fclose(f);
    wam4_text[n] = '\0';
}

/* wam4.ini with [servo] key = value: loads, into *c. */
static void parse_wam4_with(const char *key, const char *value, servo_config_t *c)
{
    static char text[TEXT_CAP];
    char err[256] = "";
    cfg_text_set(text, sizeof text, wam4_text, "servo", key, value);
    if (servo_config_parse_string(text, "w.ini", c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

static void expect_wam4_error(const char *key, const char *value, const char *want)
{
    static char text[TEXT_CAP];
    servo_config_t c;
    char err[256] = "";
    cfg_text_set(text, sizeof text, wam4_text, "servo", key, value);
    int rc = servo_config_parse_string(text, "w.ini", &c, err, sizeof err);
    if (rc == 0 || strstr(err, want) == NULL) {
        fail_msg("expected an error containing '%s', got rc=%d '%s'", want, rc, err);
    }
}

static void test_changed_values(void **state)
{
    (void)state;
    load_wam4_text();
    servo_config_t c;
    parse_wam4_with("kp_nm_rad", "1000, 2000, 300, 0", &c);
    assert_true(c.kp_nm_rad[0] == 1000 && c.kp_nm_rad[1] == 2000 && c.kp_nm_rad[2] == 300 && c.kp_nm_rad[3] == 0);
    assert_true(c.kd_nm_s_rad[0] == 30); /* the others as shipped */
    parse_wam4_with("integral_limit_frac", "1", &c);
    assert_true(c.integral_limit_frac == 1.0);
    parse_wam4_with("kd_nm_s_rad", "1e4, 0, 0, 0", &c); /* the bound itself */
    assert_true(c.kd_nm_s_rad[0] == 1e4);
}

static void test_bad_values_refused(void **state)
{
    (void)state;
    load_wam4_text();
    /* a line of wam4.ini's [servo]: file and line in the message */
    expect_wam4_error("kp_nm_rad", "900, 2500, 600", "[servo] kp_nm_rad: 3 values, the robot has 4 joints ([robot] n_joints)");
    expect_wam4_error("kp_nm_rad", "900, 2500, 600, 500, 50", "[servo] kp_nm_rad: 5 values, the robot has 4 joints");
    expect_wam4_error("ki_nm_rad_s", "1, 2, 3, 4, 5, 6, 7, 8", "[servo] ki_nm_rad_s: 8 values, the robot has 4 joints");
    expect_wam4_error("kd_nm_s_rad", "30, nan, 10, 4", "[servo] kd_nm_s_rad: '30, nan, 10, 4' is not a list of numbers");
    expect_wam4_error("kd_nm_s_rad", "30, 40, -1, 4", "[servo] kd_nm_s_rad: gain 3 (-1) outside [0, 10000]");
    expect_wam4_error("kp_nm_rad", "900, 2500, 600, 2e5", "[servo] kp_nm_rad: gain 4 (200000) outside [0, 100000]");
    expect_wam4_error("ki_nm_rad_s", "2.5, 5, 2, 1e6", "[servo] ki_nm_rad_s: gain 4 (1e+06) outside [0, 100000]");
    expect_wam4_error("integral_limit_frac", "0", "[servo] integral_limit_frac: 0 outside (0, 1]");
    expect_wam4_error("integral_limit_frac", "1.5", "[servo] integral_limit_frac: 1.5 outside (0, 1]");
    expect_wam4_error("integral_limit_frac", "inf", "[servo] integral_limit_frac: 'inf' is not a number");
    expect_wam4_error("kp", "1, 2, 3, 4", "[servo] kp: unknown key");
    /* the message carries the file's line of the key */
    int line = 1;
    for (const char *p = wam4_text; p < strstr(wam4_text, "\nintegral_limit_frac") + 1; p++) {
        line += *p == '\n';
    }
    char want[96];
    snprintf(want, sizeof want, "w.ini:%d: [servo] integral_limit_frac: 2 outside (0, 1]", line);
    expect_wam4_error("integral_limit_frac", "2", want);
    /* missing keys, a missing section, a misspelt one */
    servo_config_t c;
    char err[256] = "";
    static const char head[] = "[robot]\nn_joints = 2\n";
    assert_int_equal(servo_config_parse_string("[robot]\nn_joints = 2\n[servo]\nkp_nm_rad = 1, 2\nki_nm_rad_s = 0, 0\n"
                                               "kd_nm_s_rad = 1, 1\nintegral_limit_frac = 0.5\n",
                                               "t.ini", &c, err, sizeof err),
                     0);
    assert_int_equal(c.n, 2);
    assert_int_equal(servo_config_parse_string("[robot]\nn_joints = 2\n[servo]\nkp_nm_rad = 1, 2\nki_nm_rad_s = 0, 0\n"
                                               "integral_limit_frac = 0.5\n",
                                               "t.ini", &c, err, sizeof err),
                     -1);
    assert_string_equal(err, "t.ini: [servo] kd_nm_s_rad: missing");
    assert_int_equal(servo_config_parse_string("[robot]\nn_joints = 2\n[servo]\nkp_nm_rad = 1, 2\nki_nm_rad_s = 0, 0\n"
                                               "kd_nm_s_rad = 1, 1\n",
                                               "t.ini", &c, err, sizeof err),
                     -1);
    assert_string_equal(err, "t.ini: [servo] integral_limit_frac: missing");
    assert_int_equal(servo_config_parse_string(head, "t.ini", &c, err, sizeof err), -1);
    assert_string_equal(err, "t.ini: [servo] kp_nm_rad: missing");
    assert_int_equal(servo_config_parse_string("[robot]\nn_joints = 2\n[servos]\nkp_nm_rad = 1, 2\n", "t.ini", &c, err,
                                               sizeof err),
                     -1);
    assert_string_equal(err, "t.ini:4: [servos] kp_nm_rad: unknown section");
    assert_int_equal(servo_config_parse_string("[servo]\nkp_nm_rad = 1, 2\n[robot]\nn_joints = 2\n", "t.ini", &c, err,
                                               sizeof err),
                     -1);
    assert_string_equal(err, "t.ini:2: [servo] kp_nm_rad: [robot] n_joints must come first");
    assert_int_equal(servo_config_load("/nonexistent.ini", &c, err, sizeof err), -1);
    assert_non_null(strstr(err, "cannot open file"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shipped_robots),
        cmocka_unit_test(test_changed_values),
        cmocka_unit_test(test_bad_values_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
