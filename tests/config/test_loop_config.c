/* firmware/config/loop_config.c: the control loop's parameters of the controller files (config/controllers)
 * ([estimation] [trajectory] [admission] [faults] [enable]) load with the shipped values, equal
 * loop_params_default(), and bad values are refused naming file, line, section, key and range. */
#include <stdio.h>
#include <string.h>

#include "cfg_text.h"
#include "controller_config.h"
#include "goal_config.h"
#include "loop_config.h"
#include "test_support.h"

/* default.ini's numbers, written out: what the file ships (a changed file fails here, on purpose). */
static void test_default_ini_values(void **state)
{
    (void)state;
    loop_params_t l;
    char err[256] = "";
    memset(&l, 0xa5, sizeof l); /* nothing left from before */
    if (loop_config_load("config/controllers/default.ini", &l, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_true(l.velocity_filter_omega_rad_s == 180.0);
    assert_true(l.line_accel_m_s2 == 2.0);
    assert_true(l.line_angular_accel_rad_s2 == 4.0);
    assert_true(l.home_vel_frac == 0.3);
    assert_true(l.workspace_z_min_m == -10.0);
    assert_int_equal(l.admission_work_per_cycle, 150);
    assert_true(l.tracking_fault_m == 0.05);
    assert_true(l.velocity_fault_frac == 1.5);
    assert_int_equal(l.velocity_fault_cycles, 5);
    assert_true(l.limit_fault_margin_rad == 0.01);
    assert_true(l.stall_fault_s == 0.05);
    assert_true(l.torque_ramp_s == 0.02);
    assert_true(l.torque_confirm_timeout_s == 0.05);
}

/* The defaults a controller file without these sections (lau_wai.ini) runs with are default.ini's. */
static void test_defaults_equal_default_ini(void **state)
{
    (void)state;
    loop_params_t f, d, lw;
    char err[256] = "";
    memset(&d, 0, sizeof d); /* the padding too: compared as memory below */
    memset(&lw, 0, sizeof lw);
    if (loop_config_load("config/controllers/default.ini", &f, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    loop_params_default(&d);
    /* every field by hand (through the loader's key table would be circular) */
    assert_true(f.velocity_filter_omega_rad_s == d.velocity_filter_omega_rad_s);
    assert_true(f.line_accel_m_s2 == d.line_accel_m_s2);
    assert_true(f.line_angular_accel_rad_s2 == d.line_angular_accel_rad_s2);
    assert_true(f.home_vel_frac == d.home_vel_frac);
    assert_true(f.workspace_z_min_m == d.workspace_z_min_m);
    assert_int_equal(f.admission_work_per_cycle, d.admission_work_per_cycle);
    assert_true(f.tracking_fault_m == d.tracking_fault_m);
    assert_true(f.velocity_fault_frac == d.velocity_fault_frac);
    assert_int_equal(f.velocity_fault_cycles, d.velocity_fault_cycles);
    assert_true(f.limit_fault_margin_rad == d.limit_fault_margin_rad);
    assert_true(f.stall_fault_s == d.stall_fault_s);
    assert_true(f.torque_ramp_s == d.torque_ramp_s);
    assert_true(f.torque_confirm_timeout_s == d.torque_confirm_timeout_s);
    /* a file with none of the sections: the defaults */
    assert_int_equal(loop_config_load("config/controllers/lau_wai.ini", &lw, err, sizeof err), 0);
    assert_memory_equal(&lw, &d, sizeof d);
    /* the other loaders of the same file skip these sections */
    redundancy_params_t rp;
    goal_limits_t g;
    if (controller_config_load("config/controllers/default.ini", &rp, err, sizeof err) != 0 ||
        goal_config_load("config/controllers/default.ini", &g, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

/* A changed value is the one loaded, the others keep theirs. */
static void test_changed_values(void **state)
{
    (void)state;
    loop_params_t l, d;
    char err[256] = "";
    loop_params_default(&d);
    assert_int_equal(loop_config_parse_string("[controller]\nfixed_joint = 3\n[faults]\ntracking_fault_m = 0.07\n"
                                              "velocity_fault_cycles = 9\n[enable]\ntorque_ramp_s = 0.04\n"
                                              "[admission]\nworkspace_z_min_m = 0.1\nadmission_work_per_cycle = 10\n"
                                              "[estimation]\nvelocity_filter_omega_rad_s = 90\n"
                                              "[trajectory]\nhome_vel_frac = 1\n",
                                              "t.ini", &l, err, sizeof err),
                     0);
    assert_true(l.tracking_fault_m == 0.07);
    assert_int_equal(l.velocity_fault_cycles, 9);
    assert_true(l.torque_ramp_s == 0.04);
    assert_true(l.workspace_z_min_m == 0.1);
    assert_int_equal(l.admission_work_per_cycle, 10);
    assert_true(l.velocity_filter_omega_rad_s == 90);
    assert_true(l.home_vel_frac == 1.0);
    assert_true(l.line_accel_m_s2 == d.line_accel_m_s2);
    assert_true(l.stall_fault_s == d.stall_fault_s);
    assert_true(l.torque_confirm_timeout_s == d.torque_confirm_timeout_s);
    /* the bounds themselves are taken where closed */
    assert_int_equal(loop_config_parse_string("[faults]\ntracking_fault_m = 0\nlimit_fault_margin_rad = 0\n", "t.ini",
                                              &l, err, sizeof err),
                     0);
    assert_true(l.tracking_fault_m == 0 && l.limit_fault_margin_rad == 0);
}

static void expect_error(const char *text, const char *want)
{
    loop_params_t l;
    char err[256] = "";
    int rc = loop_config_parse_string(text, "t.ini", &l, err, sizeof err);
    if (rc == 0 || strstr(err, want) == NULL) {
        fail_msg("expected an error containing '%s', got rc=%d '%s'", want, rc, err);
    }
}

/* default.ini with one key of one section set to value: refused with want. */
static void expect_default_ini_error(const char *section, const char *key, const char *value, const char *want)
{
    static char base[16384], text[16384 + 512];
    FILE *f = fopen("config/controllers/default.ini", "r");
    assert_non_null(f);
    size_t n = fread(base, 1, sizeof base - 1, f);
    fclose(f);
    base[n] = '\0';
    cfg_text_set(text, sizeof text, base, section, key, value);
    expect_error(text, want);
}

static void test_bad_values_refused(void **state)
{
    (void)state;
    /* NaN and infinities are not numbers to the reader */
    expect_default_ini_error("faults", "tracking_fault_m", "nan", "[faults] tracking_fault_m: 'nan' is not a number");
    expect_default_ini_error("enable", "torque_ramp_s", "inf", "[enable] torque_ramp_s: 'inf' is not a number");
    expect_default_ini_error("trajectory", "line_accel_m_s2", "2 m/s^2",
                             "[trajectory] line_accel_m_s2: '2 m/s^2' is not a number");
    /* out of range, every key: the message names the value and the range */
    expect_default_ini_error("estimation", "velocity_filter_omega_rad_s", "0.5",
                             "[estimation] velocity_filter_omega_rad_s: 0.5 outside [1, 10000] rad/s");
    expect_default_ini_error("trajectory", "line_accel_m_s2", "0", "[trajectory] line_accel_m_s2: 0 outside (0, 100] m/s^2");
    expect_default_ini_error("trajectory", "line_angular_accel_rad_s2", "1001",
                             "[trajectory] line_angular_accel_rad_s2: 1001 outside (0, 1000] rad/s^2");
    expect_default_ini_error("trajectory", "home_vel_frac", "1.2", "[trajectory] home_vel_frac: 1.2 outside (0, 1]");
    expect_default_ini_error("admission", "workspace_z_min_m", "-11", "workspace_z_min_m"); /* the reader's 10 m first */
    expect_default_ini_error("admission", "admission_work_per_cycle", "0",
                             "[admission] admission_work_per_cycle: '0' is not an integer in [1, 100000]");
    expect_default_ini_error("admission", "admission_work_per_cycle", "1.5",
                             "[admission] admission_work_per_cycle: '1.5' is not an integer");
    expect_default_ini_error("faults", "tracking_fault_m", "-0.01", "[faults] tracking_fault_m: -0.01 outside [0, 1] m");
    expect_default_ini_error("faults", "velocity_fault_frac", "0", "[faults] velocity_fault_frac: 0 outside (0, 10]");
    expect_default_ini_error("faults", "velocity_fault_cycles", "0",
                             "[faults] velocity_fault_cycles: '0' is not an integer in [1, 10000] cycles");
    expect_default_ini_error("faults", "limit_fault_margin_rad", "1.5",
                             "[faults] limit_fault_margin_rad: 1.5 outside [0, 1] rad");
    expect_default_ini_error("faults", "stall_fault_s", "0", "[faults] stall_fault_s: 0 outside (0, 1] s");
    expect_default_ini_error("enable", "torque_ramp_s", "6", "[enable] torque_ramp_s: 6 outside (0, 5] s");
    expect_default_ini_error("enable", "torque_confirm_timeout_s", "0",
                             "[enable] torque_confirm_timeout_s: 0 outside (0, 5] s");
    /* file and line */
    expect_error("[faults]\nstall_fault_s = 0.05\nstall_fault_s = 0.04\n", "t.ini:3: [faults] stall_fault_s: given twice");
    expect_error("[faults]\ntracking_fault = 0.05\n", "t.ini:2: [faults] tracking_fault: unknown key");
    expect_error("[enable]\nline_accel_m_s2 = 2\n", "t.ini:2: [enable] line_accel_m_s2: unknown key");
    expect_error("[controller]\nfixed_joint = 3\n\n[faults]\nvelocity_fault_frac = 20\n",
                 "t.ini:5: [faults] velocity_fault_frac: 20 outside (0, 10]");
    loop_params_t l;
    char err[256] = "";
    assert_int_equal(loop_config_load("/nonexistent.ini", &l, err, sizeof err), -1);
    assert_non_null(strstr(err, "/nonexistent.ini: cannot open file"));
    /* the controller loader still refuses a section that is nobody's */
    redundancy_params_t rp;
    assert_int_equal(controller_config_parse_string("[fault]\ntracking_fault_m = 1\n", "t.ini", &rp, err, sizeof err),
                     -1);
    assert_non_null(strstr(err, "t.ini:2: [fault] tracking_fault_m: unknown section"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_ini_values),
        cmocka_unit_test(test_defaults_equal_default_ini),
        cmocka_unit_test(test_changed_values),
        cmocka_unit_test(test_bad_values_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
