/* tests/app/test_ctl_goal.c - one goal path (issue 16): an ARM_GOAL and a scenario goal meet the
 * same limits, those of the controller file's [goal] (goal_config.h), in the controller's intake
 * (app_ctl_post_goal), with the same reason; the goal's angular speed sets the line's orientation
 * rate (a rotation-only goal runs); the whole-body layer's verdict query (app_ctl_goal_verdict). */
#include <math.h>
#include <string.h>

#include "app_ctl.h"
#include "controller_config.h"
#include "ctl_goal.h"
#include "goal_config.h"
#include "kinematics.h"
#include "lcm_link.h"
#include "app_fixture.h"
#include "test_support.h"

#define SCENARIO "config/scenarios/wam7_square_singular_approach.ini"

static app_fixture_t fx;

/* One ideal-plant cycle (the measured joints are the set-points). */
static void step1(void)
{
    app_cycle_out_t out;
    app_ctl_cycle(&fx.a, fx.q, true, &out);
    memcpy(fx.q, fx.a.q_sp, sizeof(real_t) * (size_t)fx.m.n_joints);
}

static void enable(void)
{
    app_fixture_enable(&fx);
    step1();
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
}

static frame_t tool_now(void)
{
    frame_t t;
    assert_int_equal(kinematics_fk(&fx.m, fx.a.q_sp, &t), KIN_OK);
    return t;
}

/* The unit quaternion (w, x, y, z) of rotation matrix R (Shepperd's method). */
static void quat_of(const mat3_t *R, double q[4])
{
    double m[3][3];
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            m[r][c] = r_to_double(R->m[r][c]);
        }
    }
    double tr = m[0][0] + m[1][1] + m[2][2];
    if (tr > 0) {
        double s = 2 * sqrt(1 + tr);
        q[0] = s / 4;
        q[1] = (m[2][1] - m[1][2]) / s;
        q[2] = (m[0][2] - m[2][0]) / s;
        q[3] = (m[1][0] - m[0][1]) / s;
    } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
        double s = 2 * sqrt(1 + m[0][0] - m[1][1] - m[2][2]);
        q[0] = (m[2][1] - m[1][2]) / s;
        q[1] = s / 4;
        q[2] = (m[0][1] + m[1][0]) / s;
        q[3] = (m[0][2] + m[2][0]) / s;
    } else if (m[1][1] > m[2][2]) {
        double s = 2 * sqrt(1 + m[1][1] - m[0][0] - m[2][2]);
        q[0] = (m[0][2] - m[2][0]) / s;
        q[1] = (m[0][1] + m[1][0]) / s;
        q[2] = s / 4;
        q[3] = (m[1][2] + m[2][1]) / s;
    } else {
        double s = 2 * sqrt(1 + m[2][2] - m[0][0] - m[1][1]);
        q[0] = (m[1][0] - m[0][1]) / s;
        q[1] = (m[0][2] + m[2][0]) / s;
        q[2] = (m[1][2] + m[2][1]) / s;
        q[3] = s / 4;
    }
}

/* The tool frame now, moved by dp (m, base frame) and turned by angle_rad about its own z axis. */
static void target_from_tool(double dp_x, double angle_rad, double p[3], double q[4])
{
    frame_t t = tool_now();
    mat3_t R;
    double c = cos(angle_rad), s = sin(angle_rad);
    for (int r = 0; r < 3; r++) {
        double x = r_to_double(t.R.m[r][0]), y = r_to_double(t.R.m[r][1]);
        R.m[r][0] = r_from_double(c * x + s * y);
        R.m[r][1] = r_from_double(-s * x + c * y);
        R.m[r][2] = t.R.m[r][2];
        p[r] = r_to_double(t.p.x[r]);
    }
    p[0] += dp_x;
    quat_of(&R, q);
}

/* An ARM_GOAL through the link's receive path (wire checks) into an app_goal_t. */
static void lcm_goal_through_link(const armlcm_cartesian_goal_t *m, app_goal_t *g)
{
    lcm_link_config_t c;
    lcm_link_t *L = NULL;
    lcm_link_config_default(&c);
    c.url[0] = '\0'; /* offline */
    assert_int_equal(lcm_link_open(&L, &c), LCM_LINK_OK);
    unsigned char buf[1024];
    int n = armlcm_cartesian_goal_t_encode(buf, 0, sizeof buf, m);
    assert_true(n > 0);
    assert_int_equal(lcm_link_inject(L, "ARM_GOAL", buf, n), AW_OK);
    lcm_link_rx_msg_t rx;
    assert_true(lcm_link_rx_pop(L, &rx));
    assert_int_equal(rx.channel, LCM_CH_GOAL);
    char why[APP_REASON_LEN];
    assert_int_equal(ctl_goal_from_lcm(&rx.u.goal, g, why, sizeof why), 0);
    lcm_link_close(L);
}

static armlcm_cartesian_goal_t lcm_goal(int id, const double p[3], const double q[4], double speed_m_s)
{
    armlcm_cartesian_goal_t m;
    memset(&m, 0, sizeof m);
    m.goal_id = id;
    m.kind = ARMLCM_CARTESIAN_GOAL_T_KIND_POSE;
    m.frame = ARMLCM_CARTESIAN_GOAL_T_FRAME_BASE;
    memcpy(m.target.position_m, p, sizeof m.target.position_m);
    memcpy(m.target.quat_wxyz, q, sizeof m.target.quat_wxyz);
    m.speed_m_s = speed_m_s;
    m.loop = ARMLCM_CARTESIAN_GOAL_T_LOOP_CLOSED;
    m.fixed_joint = ARMLCM_CARTESIAN_GOAL_T_FIXED_JOINT_AUTO;
    m.policy = ARMLCM_CARTESIAN_GOAL_T_POLICY_HIERARCHY;
    return m;
}

/* The text after "goal N refused: ". */
static const char *after_id(const char *reason)
{
    const char *s = strstr(reason, "refused: ");
    assert_non_null(s);
    return s + strlen("refused: ");
}

/* A goal faster than the controller file's speed_max_m_s is refused with that number, over LCM and
 * from a scenario alike; with the default limit (2 m/s) the same goal is taken. */
static void test_speed_limit_from_config(void **state)
{
    (void)state;
    app_fixture_load(&fx, SCENARIO);
    char err[256];
    if (goal_config_parse_string("[controller]\nfixed_joint = 3\n\n[goal]\nspeed_max_m_s = 0.3 ; m/s\n", "test.ini",
                                 &fx.p.goal, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_true(fx.p.goal.speed_max_m_s == 0.3);
    assert_true(fx.p.goal.speed_min_m_s == 1e-4); /* the others keep their defaults */
    enable();
    double p[3], q[4];
    target_from_tool(0.0, 0.0, p, q);
    p[2] -= 0.05;

    app_goal_t gl;
    armlcm_cartesian_goal_t m = lcm_goal(5, p, q, 0.5);
    lcm_goal_through_link(&m, &gl); /* 0.5 m/s passes the link: its limit is not the link's */
    char why_lcm[APP_REASON_LEN], why_scn[APP_REASON_LEN];
    assert_int_equal(app_ctl_post_goal(&fx.a, &gl, why_lcm, sizeof why_lcm), -1);
    assert_string_equal(why_lcm, "goal 5 refused: speed 0.5 m/s outside [0.0001, 0.3]");
    /* the refusal the loop publishes (ARM_FAULT goal_refused, ARM_TRAJ_STATUS REJECTED) */
    assert_int_equal(fx.a.faults[fx.a.faults_n - 1].code, APP_FAULT_GOAL_REFUSED);
    assert_string_equal(fx.a.faults[fx.a.faults_n - 1].text, why_lcm);

    scn_goal_t sg;
    memset(&sg, 0, sizeof sg);
    memcpy(sg.target_m, p, sizeof sg.target_m);
    sg.speed_m_s = 0.5;
    sg.loop = SCN_LOOP_CLOSED;
    sg.policy = STRATEGY_POLICY_HIERARCHY;
    app_goal_t gs;
    ctl_goal_from_scenario(&sg, 6, &gs);
    assert_int_equal(app_ctl_post_goal(&fx.a, &gs, why_scn, sizeof why_scn), -1);
    assert_string_equal(after_id(why_scn), after_id(why_lcm));
    assert_false(fx.a.moving || fx.a.admitting);

    /* at the limit: taken */
    gs.speed_m_s = 0.3;
    assert_int_equal(app_ctl_post_goal(&fx.a, &gs, why_scn, sizeof why_scn), 0);

    /* the default limits (default.ini): 0.5 m/s is a goal like any other */
    app_fixture_load(&fx, SCENARIO);
    enable();
    lcm_goal_through_link(&m, &gl);
    assert_int_equal(app_ctl_post_goal(&fx.a, &gl, why_lcm, sizeof why_lcm), 0);
}

/* default.ini's [goal] is goal_limits_default(), and the loader names a bad key. */
static void test_goal_config_file(void **state)
{
    (void)state;
    goal_limits_t d, f = {0};
    char err[256];
    goal_limits_default(&d);
    if (goal_config_load("config/controllers/default.ini", &f, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_memory_equal(&d, &f, sizeof d);
    assert_int_equal(goal_config_parse_string("[goal]\nspeed_max_m_s = 20\n", "t.ini", &f, err, sizeof err), -1);
    assert_non_null(strstr(err, "t.ini:2: [goal] speed_max_m_s: 20 outside (0, 10] m/s"));
    assert_int_equal(goal_config_parse_string("[goal]\nline_length_max_m = 11\n", "t.ini", &f, err, sizeof err), -1);
    assert_int_equal(goal_config_parse_string("[goal]\nspeed_min_m_s = 0.5\nspeed_max_m_s = 0.2\n", "t.ini", &f, err,
                                              sizeof err),
                     -1);
    assert_non_null(strstr(err, "below speed_min_m_s"));
    assert_int_equal(goal_config_parse_string("[goal]\nspeed = 1\n", "t.ini", &f, err, sizeof err), -1);
    assert_non_null(strstr(err, "unknown key"));
    /* the controller loader takes the same file ([goal] is skipped there) */
    redundancy_params_t rp;
    assert_int_equal(controller_config_parse_string("[goal]\nspeed_max_m_s = 1\n", "t.ini", &rp, err, sizeof err), 0);
}

/* The goal's angular speed sets the orientation's rate on a 6-D line: the line takes the longer of
 * length/speed and angle/angular speed (trapezoid: 1/sd + sd/sdd); 0 = the configured default. */
static void test_angular_speed_sets_duration(void **state)
{
    (void)state;
    app_fixture_load(&fx, SCENARIO);
    enable();
    assert_int_equal(fx.a.p.rp.task_dim, 6);
    double p[3], q[4];
    const double len = 0.01, ang = 0.6, v = 0.1, alpha = fx.a.p.loop.line_angular_accel_rad_s2;
    target_from_tool(len, ang, p, q);
    static const double w_goal[] = {0.1, 0.0, 0.3};
    for (int k = 0; k < 3; k++) {
        armlcm_cartesian_goal_t m = lcm_goal(20 + k, p, q, v);
        m.angular_speed_rad_s = w_goal[k];
        app_goal_t g;
        lcm_goal_through_link(&m, &g);
        char why[APP_REASON_LEN];
        if (app_ctl_submit_goal(&fx.a, &g, why, sizeof why) != 0) {
            fail_msg("%s", why);
        }
        double w = w_goal[k] > 0 ? w_goal[k] : fx.a.p.goal.angular_speed_default_rad_s;
        double sd = fmin(v / len, w / ang), sdd = fmin(fx.a.p.loop.line_accel_m_s2 / len, alpha / ang);
        double want = 1.0 / sd + sd / sdd; /* the rotation decides: 6.025 s, 0.85 s, 2.075 s */
        assert_near(r_to_double(traj_duration(&fx.a.traj)), want, 1e-9);
        /* hold: the next goal starts from the same pose */
        app_goal_t h;
        memset(&h, 0, sizeof h);
        h.goal_id = 30 + k;
        h.hold = true;
        assert_int_equal(app_ctl_post_goal(&fx.a, &h, why, sizeof why), 0);
    }
    /* over the configured maximum: refused with it */
    armlcm_cartesian_goal_t m = lcm_goal(40, p, q, v);
    m.angular_speed_rad_s = 5.0;
    app_goal_t g;
    lcm_goal_through_link(&m, &g);
    char why[APP_REASON_LEN];
    assert_int_equal(app_ctl_post_goal(&fx.a, &g, why, sizeof why), -1);
    assert_string_equal(why, "goal 40 refused: angular speed 5 rad/s outside (0, 4.1888] (0 = the default 1)");
}

/* A rotation-only goal (the target at the tool's position, turned 0.3 rad about its z) runs at its
 * angular speed through the sliced admission (app_ctl_goal_verdict) and ends at the orientation. */
static void test_rotation_only_goal(void **state)
{
    (void)state;
    app_fixture_load(&fx, SCENARIO);
    enable();
    double p[3], q[4];
    target_from_tool(0.0, 0.3, p, q);
    armlcm_cartesian_goal_t m = lcm_goal(50, p, q, 0.1);
    m.angular_speed_rad_s = 0.2;
    app_goal_t g;
    lcm_goal_through_link(&m, &g);
    char why[APP_REASON_LEN];
    assert_int_equal(app_ctl_post_goal(&fx.a, &g, why, sizeof why), 0);
    assert_int_equal(app_ctl_goal_verdict(&fx.a, 50, why, sizeof why), APP_VERDICT_PENDING);
    assert_int_equal(app_ctl_goal_verdict(&fx.a, 51, why, sizeof why), APP_VERDICT_UNKNOWN);
    int k = 0;
    while (app_ctl_goal_verdict(&fx.a, 50, why, sizeof why) == APP_VERDICT_PENDING && k++ < 100) {
        step1();
    }
    assert_int_equal(app_ctl_goal_verdict(&fx.a, 50, why, sizeof why), APP_VERDICT_ACCEPTED);
    assert_non_null(strstr(why, "goal 50 accepted"));
    /* 0.3 rad at 0.2 rad/s, 4 rad/s²: 1.5 + 0.05 s */
    assert_near(r_to_double(traj_duration(&fx.a.traj)), 1.55, 1e-9);
    frame_t t0 = tool_now();
    for (k = 0; k < 2000 && !app_ctl_idle_motion(&fx.a); k++) {
        step1();
    }
    assert_true(app_ctl_idle_motion(&fx.a));
    assert_int_equal(fx.a.met.goals_done, 1);
    frame_t t1 = tool_now();
    double dp = 0, qe[4];
    for (int i = 0; i < 3; i++) {
        dp = fmax(dp, fabs(r_to_double(t1.p.x[i]) - r_to_double(t0.p.x[i])));
    }
    quat_of(&t1.R, qe);
    double dot = fabs(qe[0] * q[0] + qe[1] * q[1] + qe[2] * q[2] + qe[3] * q[3]);
    print_message("rotation-only goal: tool point moved %.3g mm, orientation %.3g rad from the target, %llu cycles\n",
                  dp * 1e3, 2 * acos(fmin(1.0, dot)), (unsigned long long)fx.a.cycle);
    assert_true(dp < 1e-3);                   /* the tool point stayed */
    assert_true(2 * acos(fmin(1.0, dot)) < 0.01); /* and turned to the target orientation */
    /* a refused goal's verdict carries the reason */
    target_from_tool(0.0, 0.0, p, q);
    p[2] = 5.0;
    m = lcm_goal(52, p, q, 0.1);
    lcm_goal_through_link(&m, &g);
    assert_int_equal(app_ctl_post_goal(&fx.a, &g, why, sizeof why), -1);
    char v[APP_REASON_LEN];
    assert_int_equal(app_ctl_goal_verdict(&fx.a, 52, v, sizeof v), APP_VERDICT_REFUSED);
    assert_string_equal(v, why);
}

/* The ARM_GOAL handler does no admission work in the call (issue 16: admission out of the cycle's
 * unbounded path): a reachable 0.25 m line and an unreachable target inside the reach sphere both
 * leave the handler pending, with the admission then run in slices (its work per cycle bounded by
 * admission_work_per_cycle); the reachable one starts, the unreachable one is refused with the
 * goal_refused fault (which the loop publishes as ARM_FAULT and REJECTED). */
static void test_lcm_goal_admitted_in_slices(void **state)
{
    (void)state;
    app_fixture_load(&fx, SCENARIO);
    enable();
    ctl_telem_t T;
    memset(&T, 0, sizeof T); /* no link: the handler's publications go nowhere */
    static ctl_fault_log_t log;
    memset(&log, 0, sizeof log);
    double p[3], q[4];
    target_from_tool(-0.25, 0.0, p, q);
    armlcm_cartesian_goal_t m = lcm_goal(60, p, q, 0.1);
    bool refused = true;
    ctl_goal_handle(&T, &fx.a, &log, &m, &refused);
    assert_false(refused);
    char why[APP_REASON_LEN];
    assert_int_equal(app_ctl_goal_verdict(&fx.a, 60, why, sizeof why), APP_VERDICT_PENDING);
    assert_true(fx.a.admitting);
    assert_int_equal(fx.a.adm.work, 0); /* no IK iteration in the handler's call */
    int k = 0;
    while (app_ctl_goal_verdict(&fx.a, 60, why, sizeof why) == APP_VERDICT_PENDING && k++ < 200) {
        step1();
    }
    assert_int_equal(app_ctl_goal_verdict(&fx.a, 60, why, sizeof why), APP_VERDICT_ACCEPTED);
    print_message("reachable 0.25 m line over LCM: admitted after %d cycles\n", k);

    /* through the base (fault_goal_unreachable's target): refused by the admission, not in the call */
    app_fixture_load(&fx, SCENARIO);
    enable();
    double pu[3] = {0.0, 0.0, 0.05};
    m = lcm_goal(61, pu, q, 0.1);
    ctl_goal_handle(&T, &fx.a, &log, &m, &refused);
    assert_false(refused);
    assert_int_equal(app_ctl_goal_verdict(&fx.a, 61, why, sizeof why), APP_VERDICT_PENDING);
    k = 0;
    while (app_ctl_goal_verdict(&fx.a, 61, why, sizeof why) == APP_VERDICT_PENDING && k++ < 400) {
        step1();
    }
    assert_int_equal(app_ctl_goal_verdict(&fx.a, 61, why, sizeof why), APP_VERDICT_REFUSED);
    assert_int_equal(fx.a.faults[fx.a.faults_n - 1].code, APP_FAULT_GOAL_REFUSED);
    assert_int_equal(fx.a.faults[fx.a.faults_n - 1].goal_id, 61);
    assert_false(fx.a.moving);
    assert_true(k >= 2); /* more work than one cycle's slice: the verdict took several cycles */
    print_message("unreachable target over LCM: refused after %d cycles: %s\n", k, why);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_speed_limit_from_config),
        cmocka_unit_test(test_goal_config_file),
        cmocka_unit_test(test_angular_speed_sets_duration),
        cmocka_unit_test(test_rotation_only_goal),
        cmocka_unit_test(test_lcm_goal_admitted_in_slices),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
