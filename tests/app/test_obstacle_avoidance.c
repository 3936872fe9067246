/* tests/app/test_obstacle_avoidance.c - the obstacles the controller knows, end to end in its cycle
 * (issue 17): app_obstacles (collision model + libccd proximities) as app_ctl's proximity source,
 * the 7-DOF WAM on a line against an ideal plant, a sphere staged beside the elbow's path. With the
 * hierarchy the elbow keeps further from it than with theta_3 held (policy fixed), FCC/OA's
 * proximity rule is what fires, and the tool stays on its line; a scene staged mid-run takes effect
 * in the next cycle; bad scenes are refused whole. */
#include <math.h>
#include <string.h>

#include "app_ctl.h"
#include "app_obstacles.h"
#include "kinematics.h"
#include "scenario_config.h"
#include "app_fixture.h"
#include "test_support.h"

static app_fixture_t fx;
static app_obstacles_t obs;

static void step1(void);

static void setup(void)
{
    app_fixture_load(&fx, "config/scenarios/wam7_square_singular_approach.ini");
    app_fixture_enable(&fx);
    char err[512];
    if (app_obstacles_init(&obs, "config/robots/wam7_collision.ini", &fx.m, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    app_ctl_set_proximity_source(&fx.a, app_obstacles_proximities, &obs);
    step1();
    assert_int_equal(fx.a.sup.state, SUP_HOLD);
}

static void step1(void)
{
    app_cycle_out_t out;
    app_ctl_cycle(&fx.a, fx.q, true, &out);
    memcpy(fx.q, fx.a.q_sp, sizeof(real_t) * (size_t)fx.m.n_joints);
}

/* The elbow (origin of DH frame 3, the joint-4 axis) now. */
static vec3_t elbow(void)
{
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&fx.m, fx.q, KIN_REF_TOOL, &ks), KIN_OK);
    return ks.frame[3].p;
}

static void stage_sphere(int32_t id, vec3_t c, double r)
{
    app_obstacle_spec_t sp = {2, {r_to_double(c.x[0]), r_to_double(c.x[1]), r_to_double(c.x[2])}, {1, 0, 0, 0}, {r, 0, 0}};
    char why[160];
    assert_int_equal(app_obstacles_stage(&obs, id, 1, &sp, why, sizeof why), 0);
}

typedef struct {
    double min_dist_m;
    double path_max_m;
    int fcc_cycles;
    bool done;
} run_t;

/* The line 20 cm sideways at 0.1 m/s, with a 5 cm sphere 12 cm beside the elbow (staged before
 * the goal, or at mid-line). */
static run_t run(int policy, bool stage_mid)
{
    setup();
    frame_t t;
    assert_int_equal(kinematics_fk(&fx.m, fx.q, &t), KIN_OK);
    vec3_t e = elbow();
    vec3_t c = vec3_add(e, vec3_make(R(0.0), R(0.12), R(0.0)));
    if (!stage_mid) {
        stage_sphere(1, c, 0.05);
    }
    app_goal_t g;
    memset(&g, 0, sizeof g);
    g.goal_id = 1;
    g.target_m[0] = r_to_double(t.p.x[0]);
    g.target_m[1] = r_to_double(t.p.x[1]) + 0.2;
    g.target_m[2] = r_to_double(t.p.x[2]);
    g.speed_m_s = 0.1;
    g.loop = APP_LOOP_CLOSED;
    g.policy = policy;
    char why[APP_REASON_LEN];
    assert_int_equal(app_ctl_submit_goal(&fx.a, &g, why, sizeof why), 0);
    run_t r = {1e9, 0, 0, false};
    for (int k = 0; k < 3000 && (fx.a.moving || k == 0); k++) {
        if (stage_mid && k == 300) {
            stage_sphere(2, c, 0.05);
            uint64_t applied = obs.scenes_applied;
            step1();
            assert_int_equal(obs.scenes_applied, applied + 1); /* in effect in the next cycle */
            assert_int_equal(obs.active_scene_id, 2);
            continue;
        }
        step1();
        if (obs.n_active > 0 && obs.min_distance_m < 1e8) {
            r.min_dist_m = fmin(r.min_dist_m, obs.min_distance_m);
        }
        if (fx.a.tm_valid && fx.a.tm.hier.rule == HIER_RULE_FCC_PROXIMITY) {
            r.fcc_cycles++;
        }
        r.path_max_m = fmax(r.path_max_m, fx.a.path_err_m);
    }
    r.done = fx.a.met.goals_done == 1;
    return r;
}

static void test_elbow_yields(void **state)
{
    (void)state;
    run_t fixed = run(APP_POLICY_FIXED, false);
    run_t hier = run(APP_POLICY_HIERARCHY, false);
    print_message("theta_3 held: closest %.1f mm; hierarchy: closest %.1f mm, FCC/OA proximity rule %d cycles, "
                  "path max %.3f mm\n",
                  fixed.min_dist_m * 1e3, hier.min_dist_m * 1e3, hier.fcc_cycles, hier.path_max_m * 1e3);
    assert_true(fixed.done);
    assert_true(hier.done);
    assert_true(fixed.min_dist_m < fx.a.p.rp.proximity_margin_m); /* the line does bring the elbow close */
    assert_true(hier.fcc_cycles > 10);
    assert_true(hier.min_dist_m > fixed.min_dist_m + 0.01);
    assert_true(hier.path_max_m < 1e-3);
}

/* A scene staged mid-run (as from ARM_SCENE): in effect from the next cycle, the elbow yields. */
static void test_scene_mid_run(void **state)
{
    (void)state;
    run_t r = run(APP_POLICY_HIERARCHY, true);
    assert_true(r.done);
    assert_true(r.fcc_cycles > 0);
}

static void test_bad_scenes_refused(void **state)
{
    (void)state;
    setup();
    char why[160];
    app_obstacle_spec_t sp[2] = {{2, {0.5, 0, 0.5}, {1, 0, 0, 0}, {0.05, 0, 0}}, {7, {0.5, 0.1, 0.5}, {1, 0, 0, 0}, {0.05, 0, 0}}};
    assert_int_equal(app_obstacles_stage(&obs, 5, 2, sp, why, sizeof why), -1);
    assert_non_null(strstr(why, "unknown shape"));
    assert_false(obs.have_staged);
    sp[1].shape = 2;
    sp[1].quat_wxyz[0] = 0.5;
    assert_int_equal(app_obstacles_stage(&obs, 5, 2, sp, why, sizeof why), -1);
    assert_non_null(strstr(why, "unit quaternion"));
    sp[1].quat_wxyz[0] = 1;
    sp[0].xyz_m[2] = NAN;
    assert_int_equal(app_obstacles_stage(&obs, 5, 2, sp, why, sizeof why), -1);
    sp[0].xyz_m[2] = 0.5;
    sp[0].size_m[0] = 20;
    assert_int_equal(app_obstacles_stage(&obs, 5, 2, sp, why, sizeof why), -1);
    assert_int_equal(app_obstacles_stage(&obs, 5, APP_MAX_OBSTACLES + 1, sp, why, sizeof why), -1);
    assert_false(obs.have_staged);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_elbow_yields),
        cmocka_unit_test(test_scene_mid_run),
        cmocka_unit_test(test_bad_scenes_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
