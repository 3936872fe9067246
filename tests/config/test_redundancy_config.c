/* The files of config/controllers load into redundancy_params_t; bad files are
 * refused naming file, line, section and key. */
#include "test_support.h"

#include <stdio.h>
#include <string.h>

#include "controller_config.h"
#include "redundancy.h"
#include "strategy/strategy.h"

static void test_default_ini_is_the_default(void **state)
{
    (void)state;
    redundancy_params_t a, b;
    char err[256] = "";
    if (controller_config_load("config/controllers/default.ini", &a, err, sizeof err) != 0) {
        print_error("%s\n", err);
        fail();
    }
    redundancy_params_default(&b);
    b.n_regions = 0;
    /* every real field, compared by hand (through the loader's key list would be circular) */
#define PAIR(f) {&a.f, &b.f}
    const real_t *pairs[][2] = {
        PAIR(period_s), PAIR(gain_pos_1_s), PAIR(gain_rot_1_s), PAIR(error_clamp_m), PAIR(error_clamp_rad),
        PAIR(det_min), PAIR(lookahead_s), PAIR(fixed_rate_frac), PAIR(fixed_accel_frac),
        PAIR(theta_pre_step_max_rad), PAIR(torque_band_nm), PAIR(proximity_margin_m), PAIR(proximity_band_m),
        PAIR(fcc_default_theta_rad), PAIR(fcc_torque_hold_s), PAIR(fcc_accel_frac), PAIR(sjvem_velocity_frac), PAIR(sjvem_velocity_band_frac),
        PAIR(sjvem_det_threshold), PAIR(sjvem_det_band), PAIR(sjvem_det_weight), PAIR(mjac_margin_rad),
        PAIR(mjac_band_rad), PAIR(ieo_kinetic_weight), PAIR(explicit_amplitude_rad), PAIR(explicit_frequency_hz),
        PAIR(escape_w_threshold), PAIR(escape_w_band), PAIR(escape_gain), PAIR(escape_fd_step_rad),
        PAIR(limit_velocity_frac), PAIR(limit_accel_frac), PAIR(limit_position_margin_rad),
        PAIR(torque_freeing_max_nm[0]), PAIR(torque_freeing_max_nm[6]),
    };
#undef PAIR
    for (unsigned i = 0; i < sizeof pairs / sizeof pairs[0]; i++) {
        assert_near(r_to_double(*pairs[i][0]), r_to_double(*pairs[i][1]), 1e-12);
    }
    assert_int_equal(a.scheme, b.scheme);
    assert_int_equal(a.fixed_joint, b.fixed_joint);
    assert_int_equal(a.task_dim, b.task_dim);
    assert_int_equal(a.candidates, b.candidates);
    assert_int_equal(a.mode, b.mode);
    assert_int_equal(a.free_strategy, b.free_strategy);
    assert_int_equal(a.default_policy, b.default_policy);
    assert_int_equal(a.escape_enable, b.escape_enable);
    assert_int_equal(a.n_regions, 0);
    chain_model_t m;
    ts_load_robot("wam7", &m);
    assert_int_equal(redundancy_params_check(&m, &a), RED_OK);
    ts_load_robot("wam4", &m);
    assert_int_equal(redundancy_params_check(&m, &a), RED_ERR_BAD_INPUT); /* 6-D task on 4 joints */
    a.task_dim = 3;
    assert_int_equal(redundancy_params_check(&m, &a), RED_OK);
}

static void test_paper_files(void **state)
{
    (void)state;
    redundancy_params_t p;
    char err[256] = "";
    chain_model_t m;
    ts_load_robot("wam7", &m);
    assert_int_equal(controller_config_load("config/controllers/lau_wai.ini", &p, err, sizeof err), 0);
    assert_int_equal(p.mode, HIER_MODE_RULE);
    assert_true(r_is_zero(p.torque_band_nm));
    assert_int_equal(redundancy_params_check(&m, &p), RED_OK);
    assert_int_equal(controller_config_load("config/controllers/lau_wai_policies.ini", &p, err, sizeof err), 0);
    assert_int_equal(p.mode, HIER_MODE_GEOMETRIC);
    assert_int_equal(p.n_regions, 1);
    assert_int_equal(p.region[0].shape, REGION_AZIMUTH);
    assert_int_equal(p.region[0].policy, strategy_find("explicit"));
    assert_near(r_to_double(p.region[0].az_min_rad), M_PI / 4, 1e-6);
    assert_int_equal(p.default_policy, strategy_find("hold"));
    assert_int_equal(redundancy_params_check(&m, &p), RED_OK);
}

static void expect_error(const char *text, const char *want)
{
    redundancy_params_t p;
    char err[256] = "";
    int rc = controller_config_parse_string(text, "t.ini", &p, err, sizeof err);
    if (rc == 0 || strstr(err, want) == NULL) {
        print_error("expected an error containing '%s', got rc=%d '%s'\n", want, rc, err);
        fail();
    }
}

static void test_bad_files_refused(void **state)
{
    (void)state;
    redundancy_params_t p;
    char err[256] = "";
    assert_int_equal(controller_config_parse_string("[sjvem]\nvelocity_frac = 0.5\n", "t.ini", &p, err, sizeof err), 0);
    assert_near(r_to_double(p.sjvem_velocity_frac), 0.5, 1e-6);
    expect_error("[sjvem]\nvelocity_frac = 0.5\nvelocity = 3\n", "t.ini:3: [sjvem] velocity: unknown key");
    expect_error("[sjvme]\nvelocity_frac = 0.5\n", "t.ini:2: [sjvme] velocity_frac: unknown section");
    expect_error("[mjac]\nmargin_rad = 0.3 rad\n", "t.ini:2: [mjac] margin_rad: '0.3 rad' is not a number");
    expect_error("[mjac]\nmargin_rad = -0.3\n", "[mjac] margin_rad: '-0.3' must be >= 0");
    expect_error("[mjac]\nmargin_rad = 0.3\nmargin_rad = 0.2\n", "t.ini:3: [mjac] margin_rad: given twice");
    expect_error("[selection]\ncandidates = 8\n", "[selection] candidates: '8' is not an odd integer");
    expect_error("[hierarchy]\nfree_strategy = ioe\n", "[hierarchy] free_strategy: 'ioe' is not a strategy");
    expect_error("[controller]\nscheme = closed\n", "[controller] scheme: 'closed' is not open_loop or closed_loop");
    expect_error("[fcc_oa]\ntorque_freeing_max_nm = 3, 0\n", "torque_freeing_max_nm: '3, 0' must be > 0");
    expect_error("[region1]\nshape = box\npolicy = hold\nmin_m = 0,0,0\n", "[region1] min_m, max_m: missing");
    expect_error("[region2]\nshape = box\n", "[region1] : missing (regions are numbered 1..n without gaps)");
    expect_error("[region1]\nshape = cube\n", "[region1] shape: 'cube' is not box, azimuth or shell");
    expect_error("[region1]\nshape = shell\nr_min_m = 0.2\nr_max_m = 0.5\n", "[region1] policy: missing");
    assert_int_equal(controller_config_load("/nonexistent.ini", &p, err, sizeof err), -1);
    assert_true(strlen(err) > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_ini_is_the_default),
        cmocka_unit_test(test_paper_files),
        cmocka_unit_test(test_bad_files_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
