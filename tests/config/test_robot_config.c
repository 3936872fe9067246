/* Robot config files load into the model, and bad files are refused with
 * file, line, section and key. */
#include "test_support.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "robot_config.h"

static void test_wam7_loads(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    assert_string_equal(m.name, "wam7");
    assert_int_equal(m.n_joints, 7);
    assert_real_near(m.joint[2].d_m, R(0.55), 1e-6);
    assert_real_near(m.joint[1].alpha_rad, R(M_PI / 2), 1e-6);
    assert_real_near(m.joint[3].home_rad, R(3.13), 1e-6);
    assert_real_near(m.gravity_m_s2.x[2], R(-9.805), 1e-5);
    assert_int_equal(m.wrist_center_frame, 5);
}

static void test_wam4_tool(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam4", &m);
    assert_int_equal(m.n_joints, 4);
    assert_real_near(m.tool.p.x[2], R(0.36), 1e-6);
    assert_real_near(m.joint[3].mass_kg, R(1.0651), 1e-5);
}

/* Writes text to a temp file, loads it, and checks the error mentions want. */
static void expect_error(const char *text, const char *want)
{
    char path[] = "/tmp/armcfgXXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    fputs(text, f);
    fclose(f);
    chain_model_t m;
    char err[256] = "";
    int rc = robot_config_load(path, &m, err, sizeof err);
    unlink(path);
    if (rc == 0 || strstr(err, want) == NULL) {
        print_error("expected an error containing '%s', got rc=%d '%s'\n", want, rc, err);
        fail();
    }
}

#define MIN_HEAD "[robot]\nname = t\nn_joints = 1\ngravity_m_s2 = 0,0,-9.8\nwrist_center_frame = 0\n" \
                 "[base]\nxyz_m = 0,0,0\nrpy_rad = 0,0,0\n[tool]\na_m = 0\nalpha_rad = 0\nd_m = 0\ntheta_rad = 0\n"
#define J1 "[joint1]\na_m = 0\nalpha_rad = pi/2\nd_m = 0.1\nq_min_rad = -1\nq_max_rad = 1\nqd_max_rad_s = 1\n" \
           "qdd_max_rad_s2 = 1\ntau_max_nm = 1\nmass_kg = 1\ncom_m = 0,0,0\ninertia_kgm2 = 1,1,1,0,0,0\n" \
           "rotor_inertia_kgm2 = 0\nhome_rad = 0\n"

static void test_bad_files_refused(void **state)
{
    (void)state;
    chain_model_t m;
    char err[256];
    char path[] = "/tmp/armcfgXXXXXX";
    int fd = mkstemp(path);
    FILE *f = fdopen(fd, "w");
    fputs(MIN_HEAD J1, f);
    fclose(f);
    assert_int_equal(robot_config_load(path, &m, err, sizeof err), 0);
    unlink(path);

    expect_error(MIN_HEAD J1 "bogus_key = 3\n", ":28: [joint1] bogus_key: unknown key");
    expect_error(MIN_HEAD "[joint1]\na_m = 0.1 m\n", ":15: [joint1] a_m: '0.1 m' is not a number");
    expect_error(MIN_HEAD "[joint1]\nd_m = nan\n", "[joint1] d_m: 'nan' is not a number");
    expect_error(MIN_HEAD "[jiont1]\na_m = 0\n", "[jiont1] a_m: unknown section");
    expect_error(MIN_HEAD "[joint1]\na_m = 0\n", "[joint1] alpha_rad: missing");
    expect_error("[robot]\nname = t\n", "[robot] n_joints: missing");
    expect_error(MIN_HEAD J1 "mass_kg = 2\n", ":28: [joint1] mass_kg: given twice (first on line 23)");
    /* inverted limits: caught by chain_validate, named by field */
    expect_error(MIN_HEAD "[joint1]\na_m = 0\nalpha_rad = 0\nd_m = 0\nq_min_rad = 1\nq_max_rad = -1\nqd_max_rad_s = 1\n"
                          "qdd_max_rad_s2 = 1\ntau_max_nm = 1\nmass_kg = 1\ncom_m = 0,0,0\ninertia_kgm2 = 1,1,1,0,0,0\n"
                          "rotor_inertia_kgm2 = 0\nhome_rad = 0\n",
                 "[joint1] q_min_rad: lower limit is not below the upper limit");
    expect_error("not an ini line\n", ":1: syntax error");
    assert_int_equal(robot_config_load("/nonexistent/robot.ini", &m, err, sizeof err), -1);
    assert_non_null(strstr(err, "cannot open"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wam7_loads),
        cmocka_unit_test(test_wam4_tool),
        cmocka_unit_test(test_bad_files_refused),
    };
    return cmocka_run_group_tests_name("robot_config_" REAL_NAME, tests, NULL, NULL);
}
