/* tests/app/test_app_ctl.c - the controller's per-cycle logic (firmware/app/app_ctl.c) against an
 * ideal plant (the measured joints are last cycle's set-points): state machine with reasons, goal
 * checks, line tracking, E-stop, metrics. */
#include <math.h>
#include <string.h>

#include "app_ctl.h"
#include "app_fixture.h"
#include "kinematics.h"
#include "scenario_config.h"
#include "test_support.h"

typedef struct {
    chain_model_t m;
    app_params_t p;
    app_ctl_t a;
    real_t q[CHAIN_MAX_JOINTS];
} fx_t;

static fx_t fx;

static void setup_wam4(void)
{
    scenario_t s;
    char err[512];
    if (scenario_config_load("config/scenarios/lau_wai_line.ini", &s, err, sizeof err) != 0 ||
        scenario_load_robot(&s, &fx.m, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    double q0[CHAIN_MAX_JOINTS];
    if (scenario_start_configuration(&s, &fx.m, 3, q0, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    app_params_default(&fx.p, &fx.m);
    app_fixture_servo(&fx.p, &fx.m, s.robot_path);
    fx.p.rp.gain_pos_1_s = R(10.0);
    for (int i = 0; i < fx.m.n_joints; i++) {
        fx.q[i] = r_from_double(q0[i]);
    }
    if (app_ctl_init(&fx.a, &fx.m, &fx.p, fx.q, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

/* One cycle of the ideal plant: the arm is where it was commanded. */
static void step(int cycles)
{
    for (int k = 0; k < cycles; k++) {
        app_cycle_out_t out;
        app_ctl_cycle(&fx.a, fx.q, true, &out);
        memcpy(fx.q, fx.a.q_sp, sizeof(real_t) * (size_t)fx.m.n_joints);
    }
}

static void bring_to_hold(void)
{
    assert_int_equal(app_ctl_event(&fx.a, SUP_EV_STARTUP_OK, APP_FAULT_NONE, "test start-up"), 0);
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_ENABLE, "test"), 0);
    app_ctl_set_pucks_torque(&fx.a, APP_TORQUE_CONFIRMED, "test: pucks in torque mode");
    step(1);
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    step(5);
}

static app_goal_t line_goal(double speed)
{
    app_goal_t g;
    memset(&g, 0, sizeof g);
    g.goal_id = 7;
    g.has_start = true;
    g.start_m[0] = 0.52;
    g.start_m[1] = 0.30;
    g.start_m[2] = 0.67;
    g.target_m[0] = 0.48634;
    g.target_m[1] = 0.29682;
    g.target_m[2] = 0.63316;
    g.speed_m_s = speed;
    g.loop = APP_LOOP_CLOSED;
    g.policy = APP_POLICY_FIXED;
    g.fixed_joint = 3;
    return g;
}

/* Every transition is recorded with its event and reason. */
static void test_transitions_carry_reasons(void **state)
{
    (void)state;
    setup_wam4();
    bring_to_hold();
    assert_int_equal(fx.a.trans_n, 2);
    assert_int_equal(fx.a.trans[0].t.from, SUP_INIT);
    assert_int_equal(fx.a.trans[0].t.to, SUP_IDLE);
    assert_string_equal(fx.a.trans[0].reason, "test start-up");
    assert_int_equal(fx.a.trans[1].t.to, SUP_HOLD);
    assert_non_null(strstr(fx.a.trans[1].reason, "enable"));
    /* an event the state does not take is refused and recorded as a refusal, nothing changes */
    fx.a.faults_n = 0;
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_RESET, "test"), -1);
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    assert_int_equal(fx.a.faults_n, 1);
    assert_int_equal(fx.a.faults[0].code, APP_FAULT_COMMAND_REFUSED);
}

/* Bad goals are refused with a reason and nothing moves. */
static void test_bad_goals_refused(void **state)
{
    (void)state;
    setup_wam4();
    char why[APP_REASON_LEN];
    app_goal_t g = line_goal(0.5);
    /* not enabled yet */
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    assert_non_null(strstr(why, "enable first"));
    bring_to_hold();
    real_t q_before[CHAIN_MAX_JOINTS];
    memcpy(q_before, fx.q, sizeof q_before);
    g.target_m[1] = NAN;
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    assert_non_null(strstr(why, "NaN"));
    g = line_goal(0.5);
    g.target_m[0] = 2.0; /* 2 m from the shoulder: out of reach */
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    assert_non_null(strstr(why, "out of reach"));
    g = line_goal(0.5);
    g.start_m[2] = 0.60; /* 7 cm from where the arm is */
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    assert_non_null(strstr(why, "from the current set-point"));
    g = line_goal(-1.0);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    g = line_goal(0.5);
    g.policy = 42;
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    fx.a.p.loop.workspace_z_min_m = 0.65;
    g = line_goal(0.5);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    assert_non_null(strstr(why, "workspace floor"));
    assert_int_equal(fx.a.met.goals_refused, 7);
    step(50);
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    for (int i = 0; i < fx.m.n_joints; i++) {
        assert_near(r_to_double(fx.q[i]), r_to_double(q_before[i]), 1e-9);
    }
}

/* With an ideal plant the closed loop tracks the line to well under a millimetre and ends in HOLD at the target. */
static void test_line_tracked(void **state)
{
    (void)state;
    setup_wam4();
    bring_to_hold();
    char why[APP_REASON_LEN];
    app_goal_t g = line_goal(0.5);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), 0);
    assert_int_equal(fx.a.sup.state, SUP_ACTIVE);
    for (int k = 0; k < 2000 && fx.a.sup.state == SUP_ACTIVE; k++) {
        step(1);
    }
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    assert_int_equal(fx.a.met.goals_done, 1);
    assert_true(fx.a.met.line_cycles > 50);
    /* the plant reports last cycle's set-point: one period of lag, 1 mm along the path at 0.5 m/s,
     * leaves 0.13 mm across it (measured); a lost closed loop would leave several mm */
    assert_near(fx.a.met.path_max_m, 0.0, 2e-4);
    frame_t tool;
    assert_int_equal(kinematics_fk(&fx.m, fx.q, &tool), KIN_OK);
    for (int i = 0; i < 3; i++) {
        assert_near(r_to_double(tool.p.x[i]), g.target_m[i], 2e-4);
    }
    /* joint 3 was held (Policy 1) */
    assert_near(fx.a.met.max_theta_pre_rate_rad_s, 0.0, 1e-6);
    assert_true(fx.a.met.max_qd_cmd_ratio <= 1.0 + 1e-9);
}

/* E-stop during a line: torque off at once, the goal aborted, goals refused until reset. */
static void test_estop_stops_motion(void **state)
{
    (void)state;
    setup_wam4();
    bring_to_hold();
    char why[APP_REASON_LEN];
    app_goal_t g = line_goal(0.5);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), 0);
    step(30);
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_ESTOP, "test"), 0);
    app_cycle_out_t out;
    app_ctl_cycle(&fx.a, fx.q, true, &out);
    assert_int_equal(fx.a.sup.state, SUP_ESTOP);
    assert_false(out.torque_enabled);
    for (int i = 0; i < fx.m.n_joints; i++) {
        assert_near(r_to_double(out.tau_nm[i]), 0.0, 0);
    }
    assert_int_equal(fx.a.met.goals_aborted, 1);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_RESET, "test"), 0);
    assert_int_equal(fx.a.sup.state, SUP_IDLE);
}

/* A lost CAN link faults the controller with the link's reason. */
static void test_link_fault(void **state)
{
    (void)state;
    setup_wam4();
    bring_to_hold();
    app_cycle_out_t out;
    app_ctl_cycle(&fx.a, fx.q, false, &out);
    assert_int_equal(fx.a.sup.state, SUP_FAULT);
    assert_int_equal(fx.a.sup.fault_code, APP_FAULT_CAN_LINK);
    assert_false(out.torque_enabled);
    assert_non_null(strstr(fx.a.state_reason, "CAN link"));
}

/* A measured joint beyond its limit faults before anything is commanded. */
static void test_joint_limit_fault(void **state)
{
    (void)state;
    setup_wam4();
    bring_to_hold();
    real_t q[CHAIN_MAX_JOINTS];
    memcpy(q, fx.q, sizeof q);
    q[3] = r_add(fx.m.joint[3].q_max_rad, R(0.05));
    app_cycle_out_t out;
    app_ctl_cycle(&fx.a, q, true, &out);
    assert_int_equal(fx.a.sup.state, SUP_FAULT);
    assert_int_equal(fx.a.sup.fault_code, APP_FAULT_JOINT_LIMIT);
    assert_non_null(strstr(fx.a.state_reason, "joint 4"));
}

/* The safety module's reports (wam_bus decodes its 0x540 broadcast): acted on in the next cycle, once. */
static void test_safety_module_reports(void **state)
{
    (void)state;
    setup_wam4();
    bring_to_hold();
    char why[APP_REASON_LEN];
    app_goal_t g = line_goal(0.5);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), 0);
    step(20);
    fx.a.faults_n = 0;
    /* the module idled the pucks mid-line: FAULT safety_idle in that cycle, torque off, the line aborted */
    app_ctl_set_safety(&fx.a, APP_SAFETY_IDLED, "safety module idled the pucks (torque fault)");
    app_cycle_out_t out;
    app_ctl_cycle(&fx.a, fx.q, true, &out);
    assert_int_equal(fx.a.sup.state, SUP_FAULT);
    assert_int_equal(fx.a.sup.fault_code, APP_FAULT_SAFETY_IDLE);
    assert_false(out.torque_enabled);
    assert_true(out.pucks_idle);
    assert_int_equal(fx.a.met.goals_aborted, 1);
    assert_int_equal(fx.a.faults_n, 1);
    assert_int_equal(fx.a.faults[0].severity, 2);
    assert_string_equal(fx.a.faults[0].text, "safety module idled the pucks (torque fault)");
    assert_string_equal(app_fault_name(APP_FAULT_SAFETY_IDLE), "safety_idle");
    /* its MODE then reads E-stop: escalated to ESTOP (severity 3) */
    app_ctl_set_safety(&fx.a, APP_SAFETY_ESTOP, "safety module: E-stop (pendant)");
    step(1);
    assert_int_equal(fx.a.sup.state, SUP_ESTOP);
    assert_int_equal(fx.a.faults_n, 2);
    assert_int_equal(fx.a.faults[1].code, APP_FAULT_SAFETY_ESTOP);
    assert_int_equal(fx.a.faults[1].severity, 3);
    /* a report is acted on once: after the operator's reset the controller stays IDLE */
    assert_int_equal(app_ctl_command(&fx.a, APP_CMD_RESET, "test"), 0);
    step(3);
    assert_int_equal(fx.a.sup.state, SUP_IDLE);
    /* torque off: an IDLED report (Shift-idle) changes nothing; an E-stop one does */
    app_ctl_set_safety(&fx.a, APP_SAFETY_IDLED, "safety module idled the pucks (Shift-idle)");
    step(1);
    assert_int_equal(fx.a.sup.state, SUP_IDLE);
    app_ctl_set_safety(&fx.a, APP_SAFETY_ESTOP, "safety module: E-stop (pendant)");
    step(1);
    assert_int_equal(fx.a.sup.state, SUP_ESTOP);
    assert_non_null(strstr(fx.a.state_reason, "E-stop (pendant)"));
}

/* The tool point turned about the base axis to 0.25 rad past joint 1's upper limit (same radius and height). */
static app_goal_t yaw_past_limit_goal(int policy)
{
    app_goal_t g;
    memset(&g, 0, sizeof g);
    g.goal_id = 9;
    double r = hypot(fx.a.tool_p[0], fx.a.tool_p[1]), az = r_to_double(fx.m.joint[0].q_max_rad) + 0.25;
    g.target_m[0] = r * cos(az);
    g.target_m[1] = r * sin(az);
    g.target_m[2] = fx.a.tool_p[2];
    g.speed_m_s = 0.5;
    g.loop = APP_LOOP_CLOSED;
    g.policy = policy;
    g.fixed_joint = 3;
    g.sine_period_s = 1.0; /* amplitude 0: the explicit strategy holds joint 3 too, but is not predicted */
    return g;
}

/* A line that drives joint 1 into its limit with joint 3 held: refused up front (policy fixed, the joint
 * path is the IK with joint 3 held); under a policy the check cannot predict, the path scaling stops the
 * arm at the limit margin (safe, but the goal never ends: its supervisor's timeout must end it). */
static void test_goal_into_joint_limit(void **state)
{
    (void)state;
    setup_wam4();
    bring_to_hold();
    char why[APP_REASON_LEN];
    real_t q_before[CHAIN_MAX_JOINTS];
    memcpy(q_before, fx.q, sizeof q_before);
    app_goal_t g = yaw_past_limit_goal(APP_POLICY_FIXED);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    assert_non_null(strstr(why, "goal 9 refused: joint 1 would run into its upper limit 2.600 rad"));
    step(50);
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    for (int i = 0; i < fx.m.n_joints; i++) {
        assert_near(r_to_double(fx.q[i]), r_to_double(q_before[i]), 1e-9);
    }
    /* the target itself is reachable (the reach check passed): the same line to a point 0.5 rad short of
     * the limit is accepted */
    g = yaw_past_limit_goal(APP_POLICY_FIXED);
    double r = hypot(g.target_m[0], g.target_m[1]), az = r_to_double(fx.m.joint[0].q_max_rad) - 0.5;
    g.target_m[0] = r * cos(az);
    g.target_m[1] = r * sin(az);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), 0);
    for (int k = 0; k < 5000 && fx.a.sup.state == SUP_ACTIVE; k++) {
        step(1);
    }
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    assert_int_equal(fx.a.met.goals_done, 1);
    /* sine with amplitude 0: the same joint path, not predicted: accepted; the arm stops at the margin */
    g = yaw_past_limit_goal(APP_POLICY_SINE);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), 0);
    step(1500);
    assert_int_equal(fx.a.sup.state, SUP_ACTIVE);
    double margin = r_to_double(fx.a.gp.limit_position_margin_rad);
    assert_near(r_to_double(fx.q[0]), r_to_double(fx.m.joint[0].q_max_rad) - margin, 1e-3);
    assert_true(r_to_double(fx.a.tm.path_scale) < 1e-6);
    assert_int_equal(fx.a.tm.scale_joint, 1);
    assert_true(fx.a.met.min_joint_limit_margin_rad >= margin - 1e-3); /* never inside the margin */
    print_message("unpredicted policy: stopped at q1 = %.4f rad (limit %.3f, margin %.3f), path scale %.1e\n",
                  r_to_double(fx.q[0]), r_to_double(fx.m.joint[0].q_max_rad), margin,
                  r_to_double(fx.a.tm.path_scale));
}

/* Holding: the servo outputs the gravity torques when the arm is at its set-point at rest. */
static void test_hold_is_gravity_compensation(void **state)
{
    (void)state;
    setup_wam4();
    bring_to_hold();
    step(20);
    for (int i = 0; i < fx.m.n_joints; i++) {
        assert_near(r_to_double(fx.a.tau[i]), r_to_double(fx.a.tau_g[i]), 1e-6);
    }
    assert_true(fabs(r_to_double(fx.a.tau_g[1])) > 1.0); /* the shoulder carries the arm */
}

static void test_segment_distance(void **state)
{
    (void)state;
    double a[3] = {0, 0, 0}, b[3] = {1, 0, 0};
    double p1[3] = {0.5, 0.3, 0.4}, p2[3] = {2, 0, 0}, p3[3] = {-1, 1, 0};
    assert_near(app_segment_distance(p1, a, b), 0.5, 1e-12);
    assert_near(app_segment_distance(p2, a, b), 1.0, 1e-12);
    assert_near(app_segment_distance(p3, a, b), sqrt(2.0), 1e-12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_transitions_carry_reasons),
        cmocka_unit_test(test_bad_goals_refused),
        cmocka_unit_test(test_line_tracked),
        cmocka_unit_test(test_estop_stops_motion),
        cmocka_unit_test(test_link_fault),
        cmocka_unit_test(test_joint_limit_fault),
        cmocka_unit_test(test_safety_module_reports),
        cmocka_unit_test(test_goal_into_joint_limit),
        cmocka_unit_test(test_hold_is_gravity_compensation),
        cmocka_unit_test(test_segment_distance),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
