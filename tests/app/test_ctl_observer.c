/*
 * test_ctl_observer.c - the momentum observer's parameters as configuration (observer_config.h):
 *   - default.ini's [observer] is observer_params_default(), and the controller loader skips it;
 *   - bad values are refused with the file, line, key and range;
 *   - a changed value in a controller file reaches the running observer (armctl's setup ->
 *     app_params_t.observer -> app_ctl_init -> mobs_t / mobs_input_t), and one that does not fit the
 *     period is refused there.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app_ctl.h"
#include "controller_config.h"
#include "ctl_args.h"
#include "ctl_setup.h"
#include "observer_config.h"
#include "scalar_conv.h"
#include "test_support.h"

static void test_observer_config_file(void **state)
{
    (void)state;
    observer_params_t d, f;
    memset(&f, 0, sizeof f);
    char err[256];
    observer_params_default(&d);
    if (observer_config_load("config/controllers/default.ini", &f, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_memory_equal(&d, &f, sizeof d);
    assert_true(d.gain_1_s > 0 && d.velocity_omega_rad_s > 0);
    /* the controller loader takes the same file ([observer] is skipped there) */
    redundancy_params_t rp;
    assert_int_equal(controller_config_parse_string("[observer]\ngain_1_s = 80\n", "t.ini", &rp, err, sizeof err), 0);
    assert_int_equal(observer_config_parse_string("[observer]\ngain_1_s = 80\nvelocity_omega_rad_s = 400\n"
                                                  "difference_lag_periods = 0\n",
                                                  "t.ini", &f, err, sizeof err),
                     0);
    assert_true(f.gain_1_s == 80 && f.velocity_omega_rad_s == 400 && f.difference_lag_periods == 0);
}

static void refused(const char *text, const char *why)
{
    observer_params_t o;
    char err[256] = "";
    assert_int_equal(observer_config_parse_string(text, "t.ini", &o, err, sizeof err), -1);
    if (strstr(err, why) == NULL) {
        fail_msg("'%s' -> '%s', expected '%s'", text, err, why);
    }
}

static void test_observer_config_bad_values(void **state)
{
    (void)state;
    refused("[observer]\ngain_1_s = 0\n", "t.ini:2: [observer] gain_1_s: 0 outside (0, 5000] 1/s");
    refused("[observer]\ngain_1_s = -50\n", "gain_1_s: -50 outside (0, 5000] 1/s");
    refused("[observer]\ngain_1_s = 6000\n", "gain_1_s: 6000 outside (0, 5000] 1/s");
    refused("[observer]\ngain_1_s = fast\n", "gain_1_s: 'fast' is not a number");
    refused("[observer]\nvelocity_omega_rad_s = 0\n", "velocity_omega_rad_s: 0 outside (0, 10000] rad/s");
    refused("[observer]\nvelocity_omega_rad_s = nan\n", "velocity_omega_rad_s");
    refused("[observer]\ndifference_lag_periods = 1.5\n", "difference_lag_periods: 1.5 outside [0, 1] periods");
    refused("[observer]\ndifference_lag_periods = -0.1\n", "difference_lag_periods: -0.1 outside [0, 1] periods");
    refused("[observer]\ngain = 50\n", "t.ini:2: [observer] gain: unknown key");
    refused("[observer]\ngain_1_s = 50\ngain_1_s = 60\n", "t.ini:3: [observer] gain_1_s: given twice");
}

/* armctl's setup with --controller path on the WAM 7; the controller initialised on it. */
static int start_with(const char *ctl_text, ctl_setup_t *S, app_ctl_t *a, char *err, size_t errlen)
{
    char path[] = "/tmp/test_ctl_observer_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    assert_non_null(f);
    fputs(ctl_text, f);
    fclose(f);
    char *argv[] = {"armctl", "--robot", "config/robots/wam7.ini", "--controller", path, "--mode", "lockstep",
                    "--can", "loopback:obs", "--no-lcm", "--quiet", NULL};
    ctl_args_t A;
    assert_int_equal(ctl_args_parse(&A, 11, argv, stderr), 0);
    int rc = ctl_setup_load(S, &A, false, err, errlen);
    unlink(path);
    if (rc != 0) {
        return rc;
    }
    real_t q[CHAIN_MAX_JOINTS];
    for (int i = 0; i < S->model.n_joints; i++) {
        q[i] = r_from_double(S->q0d[i]);
    }
    return app_ctl_init(a, &S->model, &S->P, q, err, errlen);
}

static void test_changed_value_reaches_observer(void **state)
{
    (void)state;
    static ctl_setup_t S;
    static app_ctl_t a;
    char err[512];
    if (start_with("[controller]\nfixed_joint = 3\n\n[observer]\ngain_1_s = 120 ; 1/s\nvelocity_omega_rad_s = 400\n"
                   "difference_lag_periods = 0.5\n",
                   &S, &a, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_true(S.P.observer.gain_1_s == 120 && S.P.observer.velocity_omega_rad_s == 400);
    for (int i = 0; i < a.n; i++) {
        assert_near(r_to_double(a.obs.gain_1_s[i]), 120.0, 1e-9);
    }
    assert_near(r_to_double(a.obs_in.vf.omega_rad_s), 400.0, 1e-9);
    assert_near(r_to_double(a.obs_in.lag_periods), 0.5, 1e-9);
    /* Tustin at 400 rad/s, 2 ms: b = 0.8/2.8 */
    assert_near(r_to_double(a.obs_in.vf.b), 0.8 / 2.8, 1e-9);
    /* a file without [observer]: the defaults */
    if (start_with("[controller]\nfixed_joint = 3\n", &S, &a, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    observer_params_t d;
    observer_params_default(&d);
    assert_near(r_to_double(a.obs.gain_1_s[0]), d.gain_1_s, 1e-9);
    assert_near(r_to_double(a.obs_in.vf.omega_rad_s), d.velocity_omega_rad_s, 1e-9);
    /* in the loader's range but not stable at the 500 Hz period: refused at the start, with the key */
    assert_int_equal(start_with("[observer]\ngain_1_s = 600\n", &S, &a, err, sizeof err), -1);
    assert_non_null(strstr(err, "observer gain_1_s 600 1/s does not fit period 0.002 s"));
    assert_int_equal(start_with("[observer]\nvelocity_omega_rad_s = 1200\n", &S, &a, err, sizeof err), -1);
    assert_non_null(strstr(err, "observer velocity_omega_rad_s 1200 rad/s does not fit period 0.002 s"));
    /* a bad value in the controller file stops the setup with the loader's message */
    assert_int_equal(start_with("[observer]\ngain_1_s = 0\n", &S, &a, err, sizeof err), -1);
    assert_non_null(strstr(err, "[observer] gain_1_s: 0 outside (0, 5000] 1/s"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_observer_config_file),
        cmocka_unit_test(test_observer_config_bad_values),
        cmocka_unit_test(test_changed_value_reaches_observer),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
