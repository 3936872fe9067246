/* tests/support/app_fixture.h - the controller (app_ctl) set up from a scenario file for the
 * tests/app suites: the scenario's robot and start configuration, app_params_default, then (after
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

/** Loads scenario's robot and start configuration into f, the default parameters into f->p. */
void app_fixture_load(app_fixture_t *f, const char *scenario);

/** app_ctl_init with f->p at f->q and start-up done (no enable, no cycle run). */
void app_fixture_start(app_fixture_t *f);

/** app_fixture_start, then enable asked and torque mode confirmed (no cycle run). */
void app_fixture_enable(app_fixture_t *f);

#endif
