/* tests/app/test_scenario_config.c - the scenario loader (firmware/config/scenario_config.c). */
#include <stdio.h>
#include <string.h>

#include "cfg_text.h"
#include "kinematics.h"
#include "scenario_config.h"
#include "strategy/strategy.h"
#include "test_support.h"

static const char *const base_text =
    "[scenario]\nname = t\nrobot = config/robots/wam4.ini\nmode = realtime\nrate_hz = 1000\n"
    "[mount]\nbase_xyz_m = 0, 0, 0.346\nbase_rpy_rad = 0, 0, 0\n"
    "[start]\nq_seed_rad = 0.5, -0.3, 0, 1.5\nfixed_joint_rad = 0\n"
    "[goal1]\nkind = line\nstart_m = 0.52, 0.30, 0.67\ntarget_m = -0.01, 0.25, 0.09\n"
    "speed_m_s = 0.5\nloop = open\npolicy = sine\nsine_amplitude_rad = 0.2\nsine_period_s = 2\nfixed_joint = 3\n";

static void test_loads_every_field(void **state)
{
    (void)state;
    scenario_t s;
    char err[512];
    int rc = scenario_config_parse_string(base_text, "t.ini", &s, err, sizeof err);
    if (rc != 0) {
        fail_msg("%s", err);
    }
    assert_string_equal(s.name, "t");
    assert_int_equal(s.mode, SCN_MODE_REALTIME);
    assert_near(s.rate_hz, 1000.0, 0);
    assert_true(s.has_mount);
    assert_near(s.base_xyz_m[2], 0.346, 0);
    assert_int_equal(s.n_goals, 1);
    assert_int_equal(s.goal[0].loop, SCN_LOOP_OPEN);
    assert_int_equal(s.goal[0].policy, strategy_policy_find("sine"));
    assert_int_equal(s.goal[0].policy, 2); /* cartesian_goal_t POLICY_SINE: the wire id stays */
    assert_near(s.goal[0].sine_period_s, 2.0, 0);
    assert_int_equal(s.goal[0].fixed_joint, 3);
    assert_int_equal(s.n_q, 4);
    /* defaults */
    assert_near(s.status_rate_hz, 50.0, 0);
    assert_int_equal(s.joint_state_decimation, 1);
    assert_true(s.auto_activate);
}

/* Each bad file names its line, section and key. */
static void expect_error(const char *text, const char *needle)
{
    scenario_t s;
    char err[512];
    int rc = scenario_config_parse_string(text, "bad.ini", &s, err, sizeof err);
    if (rc == 0) {
        fail_msg("accepted a bad scenario, expected '%s'", needle);
    }
    if (strstr(err, needle) == NULL) {
        fail_msg("error '%s' does not contain '%s'", err, needle);
    }
}

static void test_rejects_bad_files(void **state)
{
    (void)state;
    char buf[2048];
    cfg_text_set(buf, sizeof buf, base_text, "goal1", "speed_m_s", "fast");
    expect_error(buf, "bad.ini:16: [goal1] speed_m_s: 'fast' is not a number");
    cfg_text_set(buf, sizeof buf, base_text, "scenario", "mode", "sometimes");
    expect_error(buf, "[scenario] mode: 'sometimes' is not lockstep or realtime");
    cfg_text_set(buf, sizeof buf, base_text, "goal1", "colour", "red");
    expect_error(buf, "[goal1] colour: unknown key");
    snprintf(buf, sizeof buf, "%s[weather]\nrain = 1\n", base_text);
    expect_error(buf, "[weather] rain: unknown section");
    cfg_text_set(buf, sizeof buf, base_text, "goal1", "speed_m_s", "-1");
    expect_error(buf, "[goal1] speed_m_s: -1 is not a positive speed");
    {
        /* no second set of goal limits here (the loader had [1e-6, 10] m/s): 50 m/s loads, the
         * controller's intake refuses it by [goal] */
        scenario_t s5;
        char e5[256];
        cfg_text_set(buf, sizeof buf, base_text, "goal1", "speed_m_s", "50");
        assert_int_equal(scenario_config_parse_string(buf, "v.ini", &s5, e5, sizeof e5), 0);
        assert_true(s5.goal[0].speed_m_s == 50.0);
    }
    cfg_text_set(buf, sizeof buf, base_text, "goal1", "policy", "random");
    expect_error(buf, "[goal1] policy: 'random' is not hierarchy");
    snprintf(buf, sizeof buf, "%s[goal2]\nspeed_m_s = 0.1\n", base_text);
    expect_error(buf, "[goal2] target_m: missing");
    cfg_text_set(buf, sizeof buf, base_text, "start", "q_rad", "0, 0, 0, 1");
    expect_error(buf, "give either q_rad or q_seed_rad");
    expect_error("[scenario]\nname = x\n", "[scenario] robot: missing");
    expect_error("[scenario]\nrobot = config/robots/wam4.ini\n", "[scenario] name: missing");
    snprintf(buf, sizeof buf, "%s[servo]\nkd_nm_s_rad = 1, -2, 3, 4\n", base_text);
    expect_error(buf, "[servo] kd_nm_s_rad: gain 2 is negative");
    snprintf(buf, sizeof buf, "%s[controller_set]\nnodot = 1\n", base_text);
    expect_error(buf, "[controller_set] nodot: expected section.key = value");
    cfg_text_set(buf, sizeof buf, base_text, "goal1", "start_m", "1, 2");
    expect_error(buf, "[goal1] start_m: '1, 2' is not 3 numbers");
    /* variant sections belong to tools/hil and are skipped */
    snprintf(buf, sizeof buf, "%s[variant.fast]\ngoal1.speed_m_s = 0.5\n", base_text);
    scenario_t s;
    char err[512];
    assert_int_equal(scenario_config_parse_string(buf, "v.ini", &s, err, sizeof err), 0);
}

static void test_missing_file_is_named(void **state)
{
    (void)state;
    scenario_t s;
    char err[512];
    assert_int_equal(scenario_config_load("config/scenarios/no_such.ini", &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "config/scenarios/no_such.ini: cannot open file"));
}

/* The start configuration puts the tool point on goal1's start (mount applied) with joint 3 at 0. */
static void test_start_configuration_reaches_line_start(void **state)
{
    (void)state;
    scenario_t s;
    chain_model_t m;
    char err[512];
    assert_int_equal(scenario_config_load("config/scenarios/lau_wai_line.ini", &s, err, sizeof err), 0);
    if (scenario_load_robot(&s, &m, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_near(r_to_double(m.base.p.x[2]), 0.346, 1e-6);
    /* the scenario's servo gains and controller overrides */
    assert_int_equal(s.n_servo_kd, 4);
    assert_near(s.servo_kd[0], 30.0, 0);
    assert_near(s.servo_kp[1], 2500.0, 0);
    assert_true(s.n_controller_set >= 2);
    assert_string_equal(s.ctl_section[0], "closed_loop");
    assert_string_equal(s.ctl_key[0], "gain_pos_1_s");
    assert_string_equal(s.ctl_value[0], "10");
    double q[CHAIN_MAX_JOINTS];
    if (scenario_start_configuration(&s, &m, 3, q, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_near(q[2], 0.0, 0);
    real_t qr[CHAIN_MAX_JOINTS];
    for (int i = 0; i < m.n_joints; i++) {
        qr[i] = r_from_double(q[i]);
        assert_true(q[i] >= r_to_double(m.joint[i].q_min_rad) && q[i] <= r_to_double(m.joint[i].q_max_rad));
    }
    frame_t tool;
    assert_int_equal(kinematics_fk(&m, qr, &tool), KIN_OK);
    for (int k = 0; k < 3; k++) {
        assert_near(r_to_double(tool.p.x[k]), s.goal[0].start_m[k], 1e-4);
    }
}

/* An unreachable start (2 m from the shoulder) is refused with the residual. */
static void test_unreachable_start_refused(void **state)
{
    (void)state;
    scenario_t s;
    chain_model_t m;
    char err[512];
    char buf[2048];
    cfg_text_set(buf, sizeof buf, base_text, "goal1", "start_m", "2, 0, 0.3");
    assert_int_equal(scenario_config_parse_string(buf, "far.ini", &s, err, sizeof err), 0);
    assert_int_equal(scenario_load_robot(&s, &m, err, sizeof err), 0);
    double q[CHAIN_MAX_JOINTS];
    assert_int_equal(scenario_start_configuration(&s, &m, 3, q, err, sizeof err), -1);
    assert_non_null(strstr(err, "not reachable"));
}

/* Every shipped scenario loads, and its robot and start configuration resolve. */
static void test_shipped_scenarios_load(void **state)
{
    (void)state;
    static const char *const names[] = {"lau_wai_line", "lau_wai_sine", "lau_wai_policies", "wam7_square_singular_approach"};
    for (unsigned i = 0; i < sizeof names / sizeof names[0]; i++) {
        char path[128];
        snprintf(path, sizeof path, "config/scenarios/%s.ini", names[i]);
        FILE *f = fopen(path, "r");
        if (f == NULL) {
            continue; /* not written yet */
        }
        fclose(f);
        scenario_t s;
        chain_model_t m;
        char err[512];
        if (scenario_config_load(path, &s, err, sizeof err) != 0 || scenario_load_robot(&s, &m, err, sizeof err) != 0) {
            fail_msg("%s", err);
        }
        double q[CHAIN_MAX_JOINTS];
        if (scenario_start_configuration(&s, &m, 3, q, err, sizeof err) != 0) {
            fail_msg("%s", err);
        }
    }
}

/* The humanoid's whole-body reaches ([body], [reachN]), as tools/hil writes them (without [experiment]). */
static const char *const body_text =
    "[scenario]\nname = h\nrobot = config/robots/hubo_arm.ini\n"
    "[start]\nq_rad = 0.6, -0.25, 0, -2.0, 0, 0.9, 0\n"
    "[body]\nbody = config/robots/hubo_body.ini\nconstraint = config/robots/hubo_constraint.ini\n"
    "controller = config/controllers/hubo_whole_body.ini\npelvis = fixed\n"
    "[reach1]\ntarget_m = 0.5, -0.3, 0.6\ntarget_quat_wxyz = 0, 1, 0, 0\nbox = 3\n"
    "[reach2]\ntarget_m = 0.4, -0.2, 0.7\ntarget_quat_wxyz = 0.6, 0.8, 0, 0\n";

static void test_body_reaches(void **state)
{
    (void)state;
    scenario_t s;
    char err[512], buf[2048];
    if (scenario_config_parse_string(body_text, "h.ini", &s, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_true(s.has_body);
    assert_false(s.pelvis_optimise);
    assert_string_equal(s.body_controller_path, "config/controllers/hubo_whole_body.ini");
    assert_int_equal(s.n_reaches, 2);
    assert_near(s.reach[0].target_m[2], 0.6, 0);
    assert_near(s.reach[1].target_quat_wxyz[1], 0.8, 0);
    assert_int_equal(s.reach[0].box, 3);
    assert_int_equal(s.reach[1].box, -1);
    snprintf(buf, sizeof buf, "%s[reach3]\ntarget_m = 1, 2, 3\ntarget_quat_wxyz = 1, 1, 0, 0\n", body_text);
    expect_error(buf, "[reach3] target_quat_wxyz: not a unit quaternion");
    snprintf(buf, sizeof buf, "%s[reach4]\ntarget_m = 1, 2, 3\ntarget_quat_wxyz = 1, 0, 0, 0\n", body_text);
    expect_error(buf, "[reach3] target_m: missing (reaches must be numbered");
    cfg_text_replace(buf, sizeof buf, body_text, "pelvis = fixed\n", "pelvis = fixed\npelvis = sometimes\n");
    expect_error(buf, "[body] pelvis: given twice");
    snprintf(buf, sizeof buf, "%s", body_text);
    char *p = strstr(buf, "pelvis = fixed");
    memcpy(p, "pelvis = waved", 14);
    expect_error(buf, "[body] pelvis: 'waved' is not optimise or fixed");
    snprintf(buf, sizeof buf, "%s", body_text);
    p = strstr(buf, "constraint = ");
    memcpy(p, "constrain_ = ", 13);
    expect_error(buf, "[body] constrain_: unknown key");
    expect_error("[scenario]\nname = h\nrobot = config/robots/hubo_arm.ini\n[start]\nq_rad = 0,0,0,-1,0,1,0\n"
                 "[reach1]\ntarget_m = 0.5, -0.3, 0.6\ntarget_quat_wxyz = 1, 0, 0, 0\n",
                 "[reach1] target_m: reaches need a [body] section");
    snprintf(buf, sizeof buf, "%s[goal1]\nkind = line\ntarget_m = 0, 0, 0\nspeed_m_s = 0.1\n", body_text);
    expect_error(buf, "[goal1] kind: a [body] scenario runs [reachN] sections, not lines");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_loads_every_field),
        cmocka_unit_test(test_rejects_bad_files),
        cmocka_unit_test(test_missing_file_is_named),
        cmocka_unit_test(test_start_configuration_reaches_line_start),
        cmocka_unit_test(test_unreachable_start_refused),
        cmocka_unit_test(test_shipped_scenarios_load),
        cmocka_unit_test(test_body_reaches),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
