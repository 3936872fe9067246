/* tests/support/app_fixture.h - the controller (app_ctl) set up from a scenario file for the
 * tests/app suites: the scenario's robot and start configuration, app_params_default with the robot
 * file's [servo] gains (servo_config.h; a scenario's own [servo] is not applied), then (after
 * the caller's own parameter changes) app_ctl_init, start-up done, enable asked and the pucks'
 * torque mode confirmed: the next cycle reaches HOLD. */
#ifndef TEST_APP_FIXTURE_H
#define TEST_APP_FIXTURE_H

#include "app_ctl.h"
#include "chain.h"

typedef struct {
    chain_model_t m;
    app_params_t p;
    app_ctl_t a;
    real_t q[CHAIN_MAX_JOINTS];   /* the start configuration (rad) */
    double q0[CHAIN_MAX_JOINTS];
} app_fixture_t;

/** Loads scenario's robot and start configuration into f, the default parameters and the robot's gains into f->p. */
void app_fixture_load(app_fixture_t *f, const char *scenario);

/** The servo gains of robot file robot_path (its [servo]) into p for model m, or fails the test. */
void app_fixture_servo(app_params_t *p, const chain_model_t *m, const char *robot_path);

/** app_ctl_init with f->p at f->q and start-up done (no enable, no cycle run). */
void app_fixture_start(app_fixture_t *f);

/** app_fixture_start, then enable asked and torque mode confirmed (no cycle run). */
void app_fixture_enable(app_fixture_t *f);

#endif
