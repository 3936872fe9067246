/* tests/app/test_ctl_params.c - the controller's parameters as armctl assembles them (ctl_setup_load):
 * the servo gains from the robot file's [servo] (servo_config.h), the loop's parameters from the
 * controller file's [estimation] [trajectory] [admission] [faults] [enable] (loop_config.h), a
 * scenario's [servo] and [controller_set] over them; a changed value in a temporary file reaches
 * app_params_t and what the controller does with it. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "app_ctl.h"
#include "ctl_args.h"
#include "ctl_setup.h"
#include "test_support.h"

static ctl_setup_t S;

/* ctl_setup_load for scenario (and controller, or NULL): 0, or -1 with the message in err. */
static int setup(const char *scenario, const char *controller, char *err, size_t errlen)
{
    char *argv[] = {"armctl", "--scenario", (char *)scenario, "--can", "inproc", "--no-lcm", "--quiet",
                    "--controller", (char *)controller, NULL};
    ctl_args_t A;
    assert_int_equal(ctl_args_parse(&A, controller ? 9 : 7, argv, stderr), 0);
    memset(&S, 0, sizeof S);
    return ctl_setup_load(&S, &A, true, err, errlen);
}

static void setup_ok(const char *scenario, const char *controller)
{
    char err[512];
    if (setup(scenario, controller, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

static void expect_setup_error(const char *scenario, const char *want)
{
    char err[512] = "";
    int rc = setup(scenario, NULL, err, sizeof err);
    if (rc == 0 || strstr(err, want) == NULL) {
        fail_msg("expected an error containing '%s', got rc=%d '%s'", want, rc, err);
    }
}

static void expect_loop_default(const loop_params_t *l)
{
    loop_params_t d;
    memset(&d, 0, sizeof d);
    loop_params_default(&d);
    assert_memory_equal(l, &d, sizeof d);
}

/* The shipped files: the 7-DOF WAM with no scenario [servo] runs the robot file's gains; the 4-DOF
 * lau_wai_line its scenario's (the same numbers); the integrator's limit 0.2 tau_max either way. */
static void test_shipped(void **state)
{
    (void)state;
    static const double kp[7] = {900, 2500, 600, 500, 50, 50, 8}, ki[7] = {2.5, 5, 2, 0.5, 0.5, 0.5, 0.1},
                        kd[7] = {30, 40, 10, 4, 0.5, 0.5, 0.05}, ilim[7] = {5, 4, 3, 3, 1, 1, 1};
    setup_ok("config/scenarios/wam7_default_gains.ini", NULL);
    assert_int_equal(S.P.gains.n, 7);
    for (int i = 0; i < 7; i++) {
        assert_true(r_to_double(S.P.gains.kp[i]) == kp[i]);
        assert_true(r_to_double(S.P.gains.ki[i]) == ki[i]);
        assert_true(r_to_double(S.P.gains.kd[i]) == kd[i]);
        assert_true(r_to_double(S.P.gains.integral_limit_nm[i]) == ilim[i]);
        assert_true(S.P.gains.tau_max_nm[i] == S.model.joint[i].tau_max_nm);
    }
    expect_loop_default(&S.P.loop); /* default.ini's = the defaults (tests/config/test_loop_config.c) */
    setup_ok("config/scenarios/lau_wai_line.ini", NULL);
    assert_int_equal(S.P.gains.n, 4);
    for (int i = 0; i < 4; i++) {
        assert_true(r_to_double(S.P.gains.kp[i]) == kp[i]);
        assert_true(r_to_double(S.P.gains.kd[i]) == kd[i]);
        assert_true(r_to_double(S.P.gains.integral_limit_nm[i]) == ilim[i]);
    }
    expect_loop_default(&S.P.loop); /* lau_wai.ini has none of the sections */
}

/* Joint 1's torque for a 0.01 rad position error, at rest, no gravity (N*m), with the gains of S.P. */
static double tau1_for_error(void)
{
    servo_t sv;
    assert_true(servo_init(&sv, &S.P.gains, R(0.002)));
    real_t q_d[CHAIN_MAX_JOINTS] = {0}, q[CHAIN_MAX_JOINTS] = {0}, zero[CHAIN_MAX_JOINTS] = {0}, tau[CHAIN_MAX_JOINTS];
    q_d[0] = R(0.01);
    (void)servo_update(&sv, q_d, zero, q, zero, NULL, NULL, tau);
    return r_to_double(tau[0]);
}

/* A changed robot file's [servo] reaches the gains and the torque; a robot file without a key is refused. */
static void test_robot_servo_changed(void **state)
{
    (void)state;
    setup_ok("config/scenarios/wam7_default_gains.ini", NULL);
    double tau_shipped = tau1_for_error();
    char robot1[64], robot2[64], scn[64];
    ts_write_variant("config/robots/wam7.ini", "kp_nm_rad = 900, 2500", "kp_nm_rad = 1200, 2500", robot1);
    ts_write_variant(robot1, "integral_limit_frac = 0.2 ", "integral_limit_frac = 0.4 ", robot2);
    char to[96];
    snprintf(to, sizeof to, "robot = %s", robot2);
    ts_write_variant("config/scenarios/wam7_default_gains.ini", "robot = config/robots/wam7.ini", to, scn);
    setup_ok(scn, NULL);
    assert_true(r_to_double(S.P.gains.kp[0]) == 1200);
    assert_true(r_to_double(S.P.gains.kp[1]) == 2500);
    assert_near(r_to_double(S.P.gains.integral_limit_nm[0]), 10.0, 1e-12); /* 0.4 x 25 N*m */
    assert_near(r_to_double(S.P.gains.integral_limit_nm[6]), 2.0, 1e-12);  /* 0.4 x 5 N*m */
    /* the servo pushes 300 N*m/rad x 0.01 rad = 3 N*m harder (the ki and kd terms are the same) */
    assert_near(tau1_for_error() - tau_shipped, 3.0, 1e-9);
    /* the controller runs with them */
    static app_ctl_t a;
    char err[512];
    if (app_ctl_init(&a, &S.model, &S.P, S.q0, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_true(r_to_double(a.servo.g.kp[0]) == 1200);
    unlink(scn);
    unlink(robot1);
    /* a robot file without kp: refused, named */
    ts_write_variant(robot2, "kp_nm_rad = 1200, 2500, 600, 500, 50, 50, 8", "", robot1);
    snprintf(to, sizeof to, "robot = %s", robot1);
    ts_write_variant("config/scenarios/wam7_default_gains.ini", "robot = config/robots/wam7.ini", to, scn);
    char want[96];
    snprintf(want, sizeof want, "%s: [servo] kp_nm_rad: missing", robot1);
    expect_setup_error(scn, want);
    unlink(scn);
    unlink(robot1);
    unlink(robot2);
    /* without gains the controller does not start */
    app_params_t p = S.P;
    p.gains.n = 0;
    assert_int_equal(app_ctl_init(&a, &S.model, &p, S.q0, err, sizeof err), -1);
    assert_non_null(strstr(err, "servo gains for 0 joints, robot wam7 has 7"));
}

/* A changed controller file's loop sections reach S.P.loop and the controller's checks. */
static void test_controller_loop_changed(void **state)
{
    (void)state;
    char c1[64], c2[64];
    ts_write_variant("config/controllers/default.ini", "tracking_fault_m = 0.05 ", "tracking_fault_m = 0.07 ", c1);
    ts_write_variant(c1, "workspace_z_min_m = -10 ", "workspace_z_min_m = 0.65 ", c2);
    setup_ok("config/scenarios/wam7_default_gains.ini", c2);
    assert_true(S.P.loop.tracking_fault_m == 0.07);
    assert_true(S.P.loop.workspace_z_min_m == 0.65);
    assert_true(S.P.loop.stall_fault_s == 0.05); /* the others as shipped */
    static app_ctl_t a;
    char err[512];
    if (app_ctl_init(&a, &S.model, &S.P, S.q0, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(app_ctl_event(&a, SUP_EV_STARTUP_OK, APP_FAULT_NONE, "test start-up"), 0);
    assert_int_equal(app_ctl_command(&a, APP_CMD_ENABLE, "test"), 0);
    app_ctl_set_pucks_torque(&a, APP_TORQUE_CONFIRMED, "test: pucks in torque mode");
    app_cycle_out_t out;
    app_ctl_cycle(&a, S.q0, true, &out);
    assert_int_equal(a.sup.state, SUP_HOLD);
    app_goal_t g;
    memset(&g, 0, sizeof g);
    g.goal_id = 3;
    g.target_m[0] = 0.45;
    g.target_m[2] = 0.6;
    g.speed_m_s = 0.1;
    g.loop = APP_LOOP_CLOSED;
    g.policy = APP_POLICY_FIXED;
    char why[APP_REASON_LEN];
    assert_int_equal(app_ctl_post_goal(&a, &g, why, sizeof why), -1);
    assert_non_null(strstr(why, "target z = 0.6 m below the workspace floor 0.650 m"));
    unlink(c1);
    unlink(c2);
}

/* A scenario's [servo] and [controller_set] act over the files, as before. */
static void test_scenario_overrides(void **state)
{
    (void)state;
    char scn[64];
    ts_write_variant("config/scenarios/lau_wai_line.ini", "kd_nm_s_rad = 30, 40, 10, 4", "kd_nm_s_rad = 31, 40, 10, 4",
                     scn);
    setup_ok(scn, NULL);
    assert_true(r_to_double(S.P.gains.kd[0]) == 31);
    assert_true(r_to_double(S.P.gains.kp[0]) == 900);
    assert_true(r_to_double(S.P.gains.integral_limit_nm[0]) == 5); /* the robot file's 0.2 x 25 N*m */
    unlink(scn);
    /* [controller_set] reaches the new sections: in default.ini, and appended to lau_wai.ini (which has none) */
    ts_write_variant("config/scenarios/wam7_default_gains.ini", "[scenario]",
                     "[controller_set]\nfaults.velocity_fault_cycles = 7\nenable.torque_ramp_s = 0.03\n\n[scenario]", scn);
    setup_ok(scn, NULL);
    assert_int_equal(S.P.loop.velocity_fault_cycles, 7);
    assert_true(S.P.loop.torque_ramp_s == 0.03);
    assert_true(S.P.loop.velocity_fault_frac == 1.5);
    unlink(scn);
    ts_write_variant("config/scenarios/lau_wai_line.ini", "[controller_set]",
                     "[controller_set]\nadmission.workspace_z_min_m = 0.2", scn);
    setup_ok(scn, NULL);
    assert_true(S.P.loop.workspace_z_min_m == 0.2);
    assert_true(r_to_double(S.P.rp.gain_pos_1_s) == 10); /* its own [controller_set] still applies */
    unlink(scn);
    /* a bad value set by a scenario is refused with the file, the section, the key and the range */
    ts_write_variant("config/scenarios/lau_wai_line.ini", "[controller_set]",
                     "[controller_set]\nfaults.tracking_fault_m = -1", scn);
    expect_setup_error(scn, "(with the scenario's [controller_set]):");
    expect_setup_error(scn, "[faults] tracking_fault_m: -1 outside [0, 1] m");
    unlink(scn);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shipped),
        cmocka_unit_test(test_robot_servo_changed),
        cmocka_unit_test(test_controller_loop_changed),
        cmocka_unit_test(test_scenario_overrides),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
