/* tests/app/test_goal_admission.c - goal admission in firmware/app/app_ctl.c (issue 15, items 1, 2,
 * 5): far targets, holds mid-motion and in the queue, denormal speeds, and a property test over
 * random goals and holds on the 7-DOF WAM against an ideal plant (the measured joints are last
 * cycle's set-points). */
#include <math.h>
#include <string.h>

#include "app_ctl.h"
#include "kinematics.h"
#include "scenario_config.h"
#include "app_fixture.h"
#include "test_support.h"

static app_fixture_t fx;

static void step1(void);

static void setup_scenario(const char *path)
{
    app_fixture_load(&fx, path);
    app_fixture_enable(&fx);
    step1();
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
}

/* One ideal-plant cycle; every set-point stays inside the joint limits. */
static void step1(void)
{
    app_cycle_out_t out;
    app_ctl_cycle(&fx.a, fx.q, true, &out);
    for (int i = 0; i < fx.m.n_joints; i++) {
        double q = r_to_double(fx.a.q_sp[i]);
        if (q < r_to_double(fx.m.joint[i].q_min_rad) || q > r_to_double(fx.m.joint[i].q_max_rad)) {
            fail_msg("cycle %u: joint %d set-point %.4f rad outside [%.4f, %.4f]", (unsigned)fx.a.cycle, i + 1, q,
                     r_to_double(fx.m.joint[i].q_min_rad), r_to_double(fx.m.joint[i].q_max_rad));
        }
    }
    memcpy(fx.q, fx.a.q_sp, sizeof(real_t) * (size_t)fx.m.n_joints);
}

static void tool_now(double p[3])
{
    frame_t t;
    assert_int_equal(kinematics_fk(&fx.m, fx.a.q_sp, &t), KIN_OK);
    for (int i = 0; i < 3; i++) {
        p[i] = r_to_double(t.p.x[i]);
    }
}

static app_goal_t goal_to(int id, double x, double y, double z, double speed)
{
    app_goal_t g;
    memset(&g, 0, sizeof g);
    g.goal_id = id;
    g.target_m[0] = x;
    g.target_m[1] = y;
    g.target_m[2] = z;
    g.speed_m_s = speed;
    g.loop = APP_LOOP_CLOSED;
    g.policy = APP_POLICY_HIERARCHY;
    return g;
}

static app_goal_t hold_goal(int id)
{
    app_goal_t g;
    memset(&g, 0, sizeof g);
    g.goal_id = id;
    g.hold = true;
    return g;
}

/* Item 1: a target far beyond the arm (LCM or scenario) is refused before any IK runs. */
static void test_far_targets_refused(void **state)
{
    (void)state;
    setup_scenario("config/scenarios/wam7_square_singular_approach.ini");
    static const double far[] = {1e8, 4.3e7, 1e12, 1e308, -1e308, 20.0};
    char why[APP_REASON_LEN];
    for (size_t k = 0; k < sizeof far / sizeof far[0]; k++) {
        double p[3];
        tool_now(p);
        app_goal_t g = goal_to(1, p[0], p[1], far[k], 0.1);
        assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
        if (strstr(why, "out of reach") == NULL && strstr(why, "workspace floor") == NULL) {
            fail_msg("%g: %s", far[k], why);
        }
        assert_true(fx.a.met.admission_ik_iterations_last == 0); /* refused before any IK */
        g = goal_to(2, far[k], far[k], far[k], 0.1);
        assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    }
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    assert_false(fx.a.moving);
}

/* Item 5: a denormal (or tiny) speed is refused, and so is a line that would take over the
 * configured goal duration. */
static void test_tiny_speeds_refused(void **state)
{
    (void)state;
    setup_scenario("config/scenarios/wam7_square_singular_approach.ini");
    double p[3];
    tool_now(p);
    char why[APP_REASON_LEN];
    static const double tiny[] = {5e-324, 1e-300, 1e-9, 0.0, -0.1};
    for (size_t k = 0; k < sizeof tiny / sizeof tiny[0]; k++) {
        app_goal_t g = goal_to(3, p[0], p[1], p[2] - 0.05, tiny[k]);
        assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
        assert_non_null(strstr(why, "speed"));
    }
    /* a legal speed whose line would take longer than a goal may */
    fx.a.p.goal.duration_max_s = 10.0;
    app_goal_t g = goal_to(4, p[0], p[1], p[2] - 0.05, 1e-3); /* 50 s */
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), -1);
    assert_non_null(strstr(why, "over the 10 s"));
    assert_false(fx.a.moving);
}

/* Item 2: a hold mid-motion stops the line in the next cycle and lasts until the next goal; queued
 * goals are cancelled and reported; the next goal is admitted from where the arm holds. */
static void test_hold_mid_motion(void **state)
{
    (void)state;
    setup_scenario("config/scenarios/wam7_square_singular_approach.ini");
    double p[3];
    tool_now(p);
    char why[APP_REASON_LEN];
    app_goal_t g1 = goal_to(10, p[0], p[1] + 0.15, p[2], 0.1);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g1, why, sizeof why), 0);
    for (int k = 0; k < 300; k++) {
        step1();
    }
    assert_true(fx.a.moving);
    app_goal_t g2 = goal_to(11, p[0], p[1] - 0.1, p[2], 0.1);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g2, why, sizeof why), 0); /* queued behind g1 */
    assert_int_equal(fx.a.queue_n, 1);
    uint64_t cancelled = fx.a.met.goals_cancelled;
    app_goal_t h = hold_goal(12);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &h, why, sizeof why), 0);
    assert_int_equal(fx.a.queue_n, 0);
    assert_int_equal(fx.a.met.goals_cancelled, cancelled + 1);
    step1();
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    assert_false(fx.a.moving);
    real_t q_held[CHAIN_MAX_JOINTS];
    memcpy(q_held, fx.a.q_sp, sizeof q_held);
    for (int i = 0; i < fx.m.n_joints; i++) {
        assert_near(r_to_double(fx.a.qd_sp[i]), 0.0, 0.0);
    }
    /* it lasts: 500 cycles later the set-point has not moved */
    for (int k = 0; k < 500; k++) {
        step1();
    }
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
    for (int i = 0; i < fx.m.n_joints; i++) {
        assert_near(r_to_double(fx.a.q_sp[i]), r_to_double(q_held[i]), 0.0);
    }
    /* the next goal starts from the held pose, not from (0, 0, 0) nor from a cancelled target */
    double ph[3];
    tool_now(ph);
    app_goal_t g3 = goal_to(13, ph[0], ph[1], ph[2] - 0.05, 0.1);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g3, why, sizeof why), 0);
    for (int i = 0; i < 3; i++) {
        assert_near(fx.a.line_p0[i], ph[i], 1e-9);
    }
}

/* Item 2, the queue: a hold behind a running line is not queued (it acts at once); a goal admitted
 * while another runs is checked again from where it really starts. */
static void test_hold_not_queued(void **state)
{
    (void)state;
    setup_scenario("config/scenarios/wam7_square_singular_approach.ini");
    double p[3];
    tool_now(p);
    char why[APP_REASON_LEN];
    app_goal_t g1 = goal_to(20, p[0], p[1] + 0.1, p[2], 0.1);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g1, why, sizeof why), 0);
    step1();
    app_goal_t h = hold_goal(21);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &h, why, sizeof why), 0);
    assert_int_equal(fx.a.queue_n, 0);
    /* a goal that is refused on its own is refused after a hold too */
    app_goal_t far = goal_to(22, 0.0, 0.0, 5.0, 0.1);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &far, why, sizeof why), -1);
    step1();
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
}

/* Issue 16: admission runs in slices of the cycle. A posted goal does not move the arm until it is
 * admitted, no cycle spends more than its work budget (a limit sample is not split: 19 over at
 * most), the verdict is the one the unbounded admission gives, and a hold cancels an admission. */
static void test_admission_in_slices(void **state)
{
    (void)state;
    setup_scenario("config/scenarios/wam7_square_singular_approach.ini");
    double p[3];
    tool_now(p);
    char why[APP_REASON_LEN];
    fx.a.p.loop.admission_work_per_cycle = 10;
    app_goal_t g = goal_to(30, p[0], p[1] + 0.2, p[2] - 0.1, 0.1);
    g.policy = APP_POLICY_FIXED;
    assert_int_equal(app_ctl_post_goal(&fx.a, &g, why, sizeof why), 0);
    assert_true(fx.a.admitting);
    assert_false(app_ctl_idle_motion(&fx.a));
    real_t q_before[CHAIN_MAX_JOINTS];
    memcpy(q_before, fx.a.q_sp, sizeof q_before);
    int cycles = 0;
    uint32_t last = 0;
    while (fx.a.admitting && cycles < 100000) {
        step1();
        cycles++;
        uint32_t used = fx.a.met.admission_ik_iterations_last - last;
        last = fx.a.met.admission_ik_iterations_last;
        if (used > 10 + ADMISSION_LIMIT_ITERATIONS - 1) {
            fail_msg("cycle %d spent %u work units, budget 10", cycles, (unsigned)used);
        }
        if (fx.a.admitting) {
            for (int i = 0; i < fx.m.n_joints; i++) {
                assert_near(r_to_double(fx.a.q_sp[i]), r_to_double(q_before[i]), 0.0);
            }
        }
    }
    assert_true(cycles > 3);
    uint32_t sliced_work = fx.a.met.admission_ik_iterations_last;
    bool sliced_moving = fx.a.moving;
    /* the same goal admitted at once gives the same verdict after the same work */
    setup_scenario("config/scenarios/wam7_square_singular_approach.ini");
    int r = app_ctl_submit_goal(&fx.a, &g, why, sizeof why);
    assert_int_equal(r == 0, sliced_moving);
    assert_int_equal(fx.a.met.admission_ik_iterations_last, sliced_work);
    /* a hold during an admission cancels it, recorded */
    setup_scenario("config/scenarios/wam7_square_singular_approach.ini");
    fx.a.p.loop.admission_work_per_cycle = 10;
    assert_int_equal(app_ctl_post_goal(&fx.a, &g, why, sizeof why), 0);
    step1();
    uint64_t refused = fx.a.met.goals_refused;
    app_goal_t h = hold_goal(31);
    assert_int_equal(app_ctl_submit_goal(&fx.a, &h, why, sizeof why), 0);
    assert_false(fx.a.admitting);
    assert_int_equal(fx.a.met.goals_refused, refused + 1);
    for (int k = 0; k < 50; k++) {
        step1();
    }
    assert_false(fx.a.moving);
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
}

/* An independent position IK (damped least squares, several seeds): is p reachable within the limits? */
static bool ik_reachable(const real_t *q_start, const double p[3])
{
    int n = fx.m.n_joints;
    for (int seed = 0; seed < 6; seed++) {
        double q[CHAIN_MAX_JOINTS];
        for (int i = 0; i < n; i++) {
            double lo = r_to_double(fx.m.joint[i].q_min_rad), hi = r_to_double(fx.m.joint[i].q_max_rad);
            double f = seed == 0 ? -1 : (double)((seed * 7 + i * 3) % 11) / 10.0;
            q[i] = f < 0 ? r_to_double(q_start[i]) : lo + f * (hi - lo);
        }
        for (int it = 0; it < 1000; it++) {
            real_t qr[CHAIN_MAX_JOINTS];
            for (int i = 0; i < n; i++) {
                qr[i] = r_from_double(q[i]);
            }
            kin_state_t ks;
            assert_int_equal(kinematics_compute(&fx.m, qr, KIN_REF_TOOL, &ks), KIN_OK);
            double e[3], en = 0;
            for (int r = 0; r < 3; r++) {
                e[r] = p[r] - r_to_double(ks.tool.p.x[r]);
                en += e[r] * e[r];
            }
            if (en < 1e-8) {
                return true;
            }
            /* damped least squares by Cramer's rule on the 3x3 JJᵀ + λ²I (not the controller's code) */
            double A[3][3];
            for (int r = 0; r < 3; r++) {
                for (int c = 0; c < 3; c++) {
                    double t = r == c ? 1e-6 : 0;
                    for (int j = 0; j < n; j++) {
                        t += r_to_double(ks.J.a[r][j]) * r_to_double(ks.J.a[c][j]);
                    }
                    A[r][c] = t;
                }
            }
            double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                         A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                         A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
            double y[3];
            for (int k = 0; k < 3; k++) {
                double B[3][3];
                memcpy(B, A, sizeof B);
                for (int r = 0; r < 3; r++) {
                    B[r][k] = e[r];
                }
                y[k] = (B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1]) - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0]) +
                        B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0])) / det;
            }
            double smax = 0, dq[CHAIN_MAX_JOINTS];
            for (int j = 0; j < n; j++) {
                dq[j] = 0;
                for (int r = 0; r < 3; r++) {
                    dq[j] += r_to_double(ks.J.a[r][j]) * y[r];
                }
                smax = fmax(smax, fabs(dq[j]));
            }
            double sc = smax > 0.1 ? 0.1 / smax : 1.0;
            for (int j = 0; j < n; j++) {
                q[j] = fmin(fmax(q[j] + sc * dq[j], r_to_double(fx.m.joint[j].q_min_rad)), r_to_double(fx.m.joint[j].q_max_rad));
            }
        }
    }
    return false;
}

static uint64_t lcg;
static double urand(void)
{
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(lcg >> 11) / 9007199254740992.0;
}

/*
 * Property: over random goals (targets from near the arm to ±1e308 m, speeds from denormal to over
 * the limit) and holds, submitted while lines run: no set-point ever leaves the joint limits, no
 * accepted target lies beyond the reach sphere, every accepted line's points are reachable by an
 * independent IK from where the line really starts, a hold stops motion in the next cycle, and no
 * single admission takes more than the bounded IK work (measured by the admission iteration count).
 */
static void test_admission_property(void **state)
{
    (void)state;
    setup_scenario("config/scenarios/wam7_square_singular_approach.ini");
    lcg = 12345;
    double reach = app_reach_radius_m(&fx.m);
    int accepted_lines = 0, refused = 0, holds = 0, checked_lines = 0, runtime_stops = 0;
    int32_t last_checked = -1;
    char why[APP_REASON_LEN];
    for (int k = 0; k < 160; k++) {
        double u = urand();
        app_goal_t g;
        if (u < 0.2) {
            g = hold_goal(1000 + k);
            holds++;
        } else {
            double p[3];
            tool_now(p);
            double t[3];
            if (u < 0.75) { /* near the arm: most of these are reachable */
                for (int i = 0; i < 3; i++) {
                    t[i] = p[i] + (urand() - 0.5) * 0.5;
                }
            } else { /* anywhere, up to 1e308 m */
                for (int i = 0; i < 3; i++) {
                    t[i] = (urand() < 0.5 ? -1 : 1) * pow(10.0, -3.0 + urand() * 311.0);
                }
            }
            double sp = urand() < 0.9 ? 0.05 + urand() * 0.4 : pow(10.0, -320.0 + urand() * 321.0);
            g = goal_to(1000 + k, t[0], t[1], t[2], sp);
            g.policy = urand() < 0.5 ? APP_POLICY_HIERARCHY : APP_POLICY_FIXED;
        }
        bool was_moving = fx.a.moving;
        int r = app_ctl_submit_goal(&fx.a, &g, why, sizeof why);
        assert_true(fx.a.met.admission_ik_iterations_last <= ADMISSION_WORK_MAX);
        if (g.hold) {
            if (r != 0) {
                fail_msg("hold %d refused: %s (state %d)", k, why, (int)fx.a.sup.state);
            }
            assert_int_equal(fx.a.queue_n, 0);
            step1();
            assert_false(fx.a.moving);
            assert_int_equal(fx.a.sup.state, SUP_HOLD);
            continue;
        }
        if (r != 0) {
            refused++;
            continue;
        }
        accepted_lines++;
        double d = sqrt(g.target_m[0] * g.target_m[0] + g.target_m[1] * g.target_m[1] +
                        (g.target_m[2] - r_to_double(fx.m.base.p.x[2])) * (g.target_m[2] - r_to_double(fx.m.base.p.x[2])));
        assert_true(d <= reach + 1e-9);
        assert_true(g.speed_m_s >= fx.a.p.goal.speed_min_m_s && g.speed_m_s <= fx.a.p.goal.speed_max_m_s);
        (void)was_moving;
        /* run a random while, checking each line once when it has started */
        int cycles = (int)(urand() * 600);
        for (int c = 0; c < cycles; c++) {
            step1();
            if (fx.a.moving && fx.a.goal.goal_id != last_checked && !fx.a.goal.hold) {
                last_checked = fx.a.goal.goal_id;
                real_t q0[CHAIN_MAX_JOINTS];
                memcpy(q0, fx.a.q_sp, sizeof q0);
                for (int s = 0; s <= 10; s++) {
                    double pt[3];
                    for (int i = 0; i < 3; i++) {
                        pt[i] = fx.a.line_p0[i] + (fx.a.line_p1[i] - fx.a.line_p0[i]) * s / 10.0;
                    }
                    if (!ik_reachable(q0, pt)) {
                        fail_msg("goal %d accepted but (%.3f, %.3f, %.3f) m of its line is out of reach",
                                 (int)fx.a.goal.goal_id, pt[0], pt[1], pt[2]);
                    }
                }
                checked_lines++;
            }
        }
        if (fx.a.sup.state == SUP_FAULT) {
            /* a runtime stop (path scaling, singularity) is allowed; the arm is reset and re-enabled (the
             * pucks confirm torque mode again, as the bus does after an enable) */
            print_message("  runtime stop after goal %d: %s\n", (int)fx.a.goal.goal_id, fx.a.state_reason);
            runtime_stops++;
            assert_int_equal(app_ctl_command(&fx.a, APP_CMD_RESET, "test"), 0);
            assert_int_equal(app_ctl_command(&fx.a, APP_CMD_ENABLE, "test"), 0);
            app_ctl_set_pucks_torque(&fx.a, APP_TORQUE_CONFIRMED, "test: pucks in torque mode");
            step1();
            assert_int_equal(fx.a.sup.state, SUP_HOLD);
        }
    }
    print_message("admission property: %d lines accepted (%d checked), %d refused, %d holds, %d runtime stops\n",
                  accepted_lines, checked_lines, refused, holds, runtime_stops);
    assert_true(accepted_lines >= 20);
    assert_true(refused >= 20);
    assert_true(checked_lines >= 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_far_targets_refused),
        cmocka_unit_test(test_tiny_speeds_refused),
        cmocka_unit_test(test_hold_mid_motion),
        cmocka_unit_test(test_hold_not_queued),
        cmocka_unit_test(test_admission_in_slices),
        cmocka_unit_test(test_admission_property),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
