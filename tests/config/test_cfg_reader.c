/* The INI reader every loader shares (cfg_parse.c, issue 15 item 7): what
 * libinih let through or misreported is refused on the line it is on, with
 * the file, the section and the key; physical ranges by unit. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cfg_text.h"
#include "controller_config.h"
#include "robot_config.h"
#include "scenario_config.h"
#include "test_support.h"

/* A minimal one-joint robot: lines 1..13 robot/base/tool, [joint1] on line 14, mass_kg on 23. */
#define MIN_HEAD "[robot]\nname = t\nn_joints = 1\ngravity_m_s2 = 0,0,-9.8\nwrist_center_frame = 0\n" \
                 "[base]\nxyz_m = 0,0,0\nrpy_rad = 0,0,0\n[tool]\na_m = 0\nalpha_rad = 0\nd_m = 0\ntheta_rad = 0\n"
#define J1 "[joint1]\na_m = 0\nalpha_rad = pi/2\nd_m = 0.1\nq_min_rad = -1\nq_max_rad = 1\nqd_max_rad_s = 1\n" \
           "qdd_max_rad_s2 = 1\ntau_max_nm = 1\nmass_kg = 1\ncom_m = 0,0,0\ninertia_kgm2 = 1,1,1,0,0,0\n" \
           "rotor_inertia_kgm2 = 0\nhome_rad = 0\n"

/* Writes len bytes to a temp file (path filled in). */
static void write_file(char *path, const char *data, size_t len)
{
    strcpy(path, "/tmp/armcfgrdXXXXXX");
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, data, len), (ssize_t)len);
    close(fd);
}

/* Loads len bytes as a robot file; checks it is refused with an error containing want. */
static void robot_refused(const char *data, size_t len, const char *want)
{
    char path[32];
    write_file(path, data, len);
    chain_model_t m;
    char err[512] = "";
    int rc = robot_config_load(path, &m, err, sizeof err);
    unlink(path);
    if (rc == 0 || strstr(err, want) == NULL) {
        fail_msg("expected an error containing '%s', got rc=%d '%s'", want, rc, err);
    }
    /* the error names the file */
    assert_non_null(strstr(err, path));
}

static void robot_loads(const char *text, chain_model_t *m)
{
    char err[512] = "";
    if (robot_config_parse_string(text, "t.ini", m, err, sizeof err) != 0) {
        fail_msg("refused a good robot: %s", err);
    }
}

/* A line over the reader's buffer is refused on its own line; a 300-character
 * comment (over inih's 200) no longer shifts the line of a later error. */
static void test_long_lines(void **state)
{
    (void)state;
    char text[4096];
    char comment[301];
    memset(comment, 'x', 300);
    comment[0] = ';';
    comment[300] = '\0';
    /* line 2 is the comment, the bad key is on line 3 */
    snprintf(text, sizeof text, "[robot]\n%s\nnonsense = 1\n", comment);
    robot_refused(text, strlen(text), ":3: [robot] nonsense: unknown key");
    /* a 2000-character value on line 2 */
    char big[2100];
    memset(big, '1', 2000);
    big[2000] = '\0';
    snprintf(text, sizeof text, "[robot]\nname = %s\nn_joints = 1\n", big);
    robot_refused(text, strlen(text), ":2: line longer than 1023 characters (2007)");
    /* the long comment alone is fine */
    chain_model_t m;
    snprintf(text, sizeof text, "%s\n%s", comment, MIN_HEAD J1);
    robot_loads(text, &m);
    assert_int_equal(m.n_joints, 1);
}

/* An indented key is a key of its own (there are no continuation lines), not
 * a second value of the key above it. */
static void test_indented_keys(void **state)
{
    (void)state;
    chain_model_t m;
    char text[4096];
    cfg_text_replace(text, sizeof text, MIN_HEAD J1, "mass_kg = 1\n", "    mass_kg = 2.5\n");
    robot_loads(text, &m);
    assert_real_near(m.joint[0].mass_kg, R(2.5), 1e-5);
    /* an indented line without '=' is a syntax error on its line, not part of the value above */
    cfg_text_replace(text, sizeof text, MIN_HEAD J1, "mass_kg = 1\n", "mass_kg = 1\n    7677\n");
    robot_refused(text, strlen(text), ":24: syntax error: '7677' is not 'key = value'");
}

/* "[joint2" without ']' is reported as such, on its line. */
static void test_unterminated_section(void **state)
{
    (void)state;
    char text[4096];
    snprintf(text, sizeof text, "%s[joint2\na_m = 0\n", MIN_HEAD J1);
    robot_refused(text, strlen(text), ":28: unterminated section header '[joint2' (no ']')");
}

/* A NUL inside a value: "mass_kg = 10<NUL>7677" no longer loads as 10. */
static void test_nul_in_value(void **state)
{
    (void)state;
    char text[4096];
    cfg_text_replace(text, sizeof text, MIN_HEAD J1, "mass_kg = 1\n", "mass_kg = 10#7677\n");
    size_t len = strlen(text);
    char *hash = strchr(text, '#');
    *hash = '\0';
    robot_refused(text, len, ":23: NUL byte in column 13");
}

/* A key or a section given twice, in any file: robot, controller, scenario. */
static void test_duplicates(void **state)
{
    (void)state;
    char text[4096];
    snprintf(text, sizeof text, "%s%s", MIN_HEAD J1, "[tool]\nd_m = 0.5\n");
    robot_refused(text, strlen(text), ":28: [tool] section given twice (first on line 9)");

    redundancy_params_t p;
    char err[512];
    assert_int_equal(controller_config_parse_string("[limits]\nvelocity_frac = 0.5\n[closed_loop]\ngain_pos_1_s = 5\n"
                                                    "[limits]\naccel_frac = 0.5\n",
                                                    "c.ini", &p, err, sizeof err),
                     -1);
    assert_non_null(strstr(err, "c.ini:5: [limits] section given twice (first on line 1)"));

    /* a duplicated mode turned a lockstep run real time */
    static const char *const scn = "[scenario]\nname = t\nrobot = config/robots/wam4.ini\nmode = lockstep\n"
                                   "rate_hz = 500\nmode = realtime\n[start]\nq_rad = 0, 0, 0, 1\n";
    scenario_t s;
    assert_int_equal(scenario_config_parse_string(scn, "s.ini", &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "s.ini:6: [scenario] mode: given twice (first on line 4)"));
    static const char *const scn2 = "[scenario]\nname = t\nrobot = config/robots/wam4.ini\n[start]\nq_rad = 0, 0, 0, 1\n"
                                    "[goal1]\ntarget_m = 0.5, 0, 0.5\nspeed_m_s = 0.1\n"
                                    "[goal1]\ntarget_m = 0.5, 0, 0.2\n";
    assert_int_equal(scenario_config_parse_string(scn2, "s.ini", &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "s.ini:9: [goal1] section given twice (first on line 6)"));
}

/* Values outside their physical range, by the unit in the key's name. */
static void test_physical_ranges(void **state)
{
    (void)state;
    char text[4096];
    cfg_text_set(text, sizeof text, MIN_HEAD J1, "joint1", "q_max_rad", "150");
    robot_refused(text, strlen(text), ":19: [joint1] q_max_rad: 150 outside [-6.28319, 6.28319] rad");
    cfg_text_set(text, sizeof text, MIN_HEAD J1, "tool", "d_m", "1e308");
    robot_refused(text, strlen(text), ":12: [tool] d_m: 1e+308 outside [-10, 10] m");
    cfg_text_set(text, sizeof text, MIN_HEAD J1, "joint1", "a_m", "10.5");
    robot_refused(text, strlen(text), ":15: [joint1] a_m: 10.5 outside [-10, 10] m");
    cfg_text_set(text, sizeof text, MIN_HEAD J1, "joint1", "mass_kg", "1000.5");
    robot_refused(text, strlen(text), ":23: [joint1] mass_kg: 1000.5 outside [0, 1000] kg");
    cfg_text_set(text, sizeof text, MIN_HEAD J1, "joint1", "com_m", "0, 11, 0");
    robot_refused(text, strlen(text), ":24: [joint1] com_m: value 2 (11) outside [-10, 10] m");
    /* the limits themselves are accepted */
    chain_model_t m;
    cfg_text_set(text, sizeof text, MIN_HEAD J1, "joint1", "q_max_rad", "2*pi");
    robot_loads(text, &m);
    assert_real_near(m.joint[0].q_max_rad, R(2 * M_PI), 1e-5);

    /* scenario goals beyond 10 m (issue 15 item 1: z = 1e8 m) */
    static const char *const scn = "[scenario]\nname = t\nrobot = config/robots/wam4.ini\n[start]\nq_rad = 0, 0, 0, 1\n"
                                   "[goal1]\ntarget_m = 0.5, 0, 1e8\nspeed_m_s = 0.1\n";
    scenario_t s;
    char err[512];
    assert_int_equal(scenario_config_parse_string(scn, "s.ini", &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "s.ini:7: [goal1] target_m: value 3 (1e+08) outside [-10, 10] m"));
}

/* Gains beyond their stated bounds (controller_config.h, scenario_config.h). */
static void test_gain_bounds(void **state)
{
    (void)state;
    redundancy_params_t p;
    char err[512];
    assert_int_equal(controller_config_parse_string("[closed_loop]\ngain_pos_1_s = 5000\n", "c.ini", &p, err, sizeof err),
                     -1);
    assert_non_null(strstr(err, "c.ini:2: [closed_loop] gain_pos_1_s: 5000 outside [0, 1000] 1/s"));
    assert_int_equal(controller_config_parse_string("[closed_loop]\ngain_rot_1_s = 1000\n", "c.ini", &p, err, sizeof err),
                     0);
    static const char *const scn = "[scenario]\nname = t\nrobot = config/robots/wam4.ini\n[start]\nq_rad = 0, 0, 0, 1\n"
                                   "[servo]\nkp_nm_rad = 900, 2500, 1e6, 500\n";
    scenario_t s;
    assert_int_equal(scenario_config_parse_string(scn, "s.ini", &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "s.ini:7: [servo] kp_nm_rad: gain 3 (1e+06) above 100000"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_long_lines),        cmocka_unit_test(test_indented_keys),
        cmocka_unit_test(test_unterminated_section), cmocka_unit_test(test_nul_in_value),
        cmocka_unit_test(test_duplicates),        cmocka_unit_test(test_physical_ranges),
        cmocka_unit_test(test_gain_bounds),
    };
    return cmocka_run_group_tests_name("cfg_reader_" REAL_NAME, tests, NULL, NULL);
}
