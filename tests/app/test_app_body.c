/* tests/app/test_app_body.c - the humanoid's whole-body layer (firmware/app/app_body.c) on an ideal
 * plant (arm joints and pelvis drives at last cycle's set-points): its config file's errors, the
 * zeroing home, and one debris reach whose target lies outside the shell at the nominal pelvis:
 * refused for the arm alone, reached after the pelvis optimisation moved the shoulder. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app_body.h"
#include "app_ctl.h"
#include "body_config.h"
#include "kinematics.h"
#include "scenario_config.h"
#include "test_support.h"

/* reach 1 of pile 1 (seed 1) as tools/hubo_targets.py writes it: 0.795 m from the shoulder's wrist
 * reach at the nominal pelvis, beyond the shell's 0.6875 m */
static const char *const scn_text =
    "[scenario]\nname = h\nrobot = config/robots/hubo_arm.ini\nrate_hz = 200\n"
    "[start]\nq_rad = 0.6, -0.25, 0, -2.0, 0, 0.9, 0\n"
    "[body]\nbody = config/robots/hubo_body.ini\nconstraint = config/robots/hubo_constraint.ini\n"
    "controller = config/controllers/hubo_whole_body.ini\npelvis = %s\n"
    "[reach1]\ntarget_m = 0.613355, -0.537169, 0.635186\n"
    "target_quat_wxyz = 0.060831675, 0.990756608, 0.025108766, 0.118618717\nbox = 8\n";

static void run(bool optimise, app_reach_result_t *res, double *h0)
{
    char text[2048], err[512];
    snprintf(text, sizeof text, scn_text, optimise ? "optimise" : "fixed");
    static scenario_t s;
    static chain_model_t m;
    if (scenario_config_parse_string(text, "h.ini", &s, err, sizeof err) != 0 ||
        scenario_load_robot(&s, &m, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    static wb_body_t body;
    static pelvis_constraint_t cons;
    static app_body_params_t bp;
    body_constraint_info_t info;
    if (body_config_load(s.body_path, &body, err, sizeof err) != 0 ||
        body_constraint_load(s.constraint_path, &cons, &info, err, sizeof err) != 0 ||
        app_body_params_load(s.body_controller_path, &bp, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    static app_params_t p;
    app_params_default(&p, &m);
    p.rate_hz = 200;
    p.rp.gain_pos_1_s = R(10.0);
    real_t q[CHAIN_MAX_JOINTS];
    for (int i = 0; i < 7; i++) {
        q[i] = r_from_double(s.q_start_rad[i]);
    }
    static app_ctl_t a;
    static app_body_t b;
    if (app_ctl_init(&a, &m, &p, q, err, sizeof err) != 0 ||
        app_body_init(&b, &bp, &body, &cons, info.epsilon_m3, &s, q, 0.1, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    real_t mount[WB_N_VARS];
    app_body_home_mount(&b, mount);
    *h0 = r_to_double(mount[WB_Z]);
    assert_int_equal(app_ctl_event(&a, SUP_EV_STARTUP_OK, APP_FAULT_NONE, "test"), 0);
    assert_int_equal(app_ctl_request_enable(&a, "test"), 0);
    app_ctl_set_pucks_torque(&a, APP_TORQUE_CONFIRMED, "test: pucks in torque mode");
    for (int c = 0; c < 200 * 40 && !app_body_done(&b); c++) {
        app_cycle_out_t out;
        app_ctl_cycle(&a, q, true, &out);
        real_t eff[WB_N_VARS];
        app_body_cycle(&b, &a, mount, 0.005, eff);
        memcpy(q, a.q_sp, sizeof q); /* the ideal plant */
        for (int i = 0; i < WB_N_VARS; i++) {
            mount[i] = r_from_double(b.u_sp[i] + (i == WB_Z ? *h0 : 0.0));
        }
        a.faults_n = 0;
        a.trans_n = 0;
    }
    assert_true(app_body_done(&b));
    *res = b.res[0];
}

static void test_reach_needs_the_pelvis(void **state)
{
    (void)state;
    app_reach_result_t fixed, opt;
    double h0;
    run(false, &fixed, &h0);
    assert_near(h0, 0.806971, 1e-5); /* the nominal stance: the pelvis drives' zeroing home */
    assert_int_equal(fixed.outcome, BODY_REACH_FAILED);
    assert_non_null(strstr(fixed.reason, "out of reach"));
    assert_false(fixed.pelvis_moved);
    assert_near(fixed.r_target_m, 0.7948, 5e-4);
    run(true, &opt, &h0);
    if (opt.outcome != BODY_REACH_OK) {
        fail_msg("with the pelvis: %s (%s)", app_reach_outcome_name(opt.outcome), opt.reason);
    }
    assert_true(opt.pelvis_moved);
    assert_int_equal(opt.opt_status, PELVIS_OPT_OK);
    assert_true(opt.r_final_m <= 0.6875 + 1e-4 && opt.r_final_m > 0.6);
    assert_true(opt.pos_err_m < 0.005 && opt.rot_err_rad < 0.02);
    assert_int_equal(opt.singular_cycles, 0);
    assert_true(opt.min_upper_arm_m3 > 0.25 * 0.02);
    assert_true(opt.shoulder_shift_m > 0.05 && opt.shoulder_shift_m < 0.3);
}

static void expect_params_error(const char *from, const char *to, const char *needle)
{
    char path[64];
    ts_write_variant("config/controllers/hubo_whole_body.ini", from, to, path);
    app_body_params_t bp;
    char err[512];
    int rc = app_body_params_load(path, &bp, err, sizeof err);
    unlink(path);
    assert_int_equal(rc, -1);
    if (strstr(err, needle) == NULL || strstr(err, path) == NULL) {
        fail_msg("error '%s' lacks '%s' or the file name", err, needle);
    }
}

static void test_params_errors(void **state)
{
    (void)state;
    app_body_params_t bp;
    char err[512];
    if (app_body_params_load("config/controllers/hubo_whole_body.ini", &bp, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_near(bp.feedforward[WB_Z], 443.4, 1e-9);
    assert_near(bp.approach_m, 0.10, 0);
    expect_params_error("kd = 2000", "kd = soft", "[pelvis_servo] kd: 'soft, 2000, 2000, 50' is not 4 numbers");
    expect_params_error("move_min_s = 1.5", "move_min_s = -1", "[pelvis_motion] move_min_s: entry 1 (-1) outside");
    expect_params_error("tol_pos_m = 0.005", "tol_pos_mm = 5", "[reach] tol_pos_mm: unknown key");
    expect_params_error("tol_pos_m = 0.005", "", "[reach] tol_pos_m: missing");
    expect_params_error("[reach]", "[reaching]", "[reaching] speed_m_s: unknown section");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_params_errors),
        cmocka_unit_test(test_reach_needs_the_pelvis),
    };
    return cmocka_run_group_tests_name("app_body", tests, NULL, NULL);
}
