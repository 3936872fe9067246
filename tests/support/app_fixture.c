#include "app_fixture.h"

#include <string.h>

#include "scalar_conv.h"
#include "scenario_config.h"
#include "test_support.h"

void app_fixture_load(app_fixture_t *f, const char *scenario)
{
    scenario_t s;
    char err[512];
    memset(f, 0, sizeof *f);
    if (scenario_config_load(scenario, &s, err, sizeof err) != 0 || scenario_load_robot(&s, &f->m, err, sizeof err) != 0 ||
        scenario_start_configuration(&s, &f->m, 3, f->q0, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    app_params_default(&f->p, &f->m);
    for (int i = 0; i < f->m.n_joints; i++) {
        f->q[i] = r_from_double(f->q0[i]);
    }
}

void app_fixture_start(app_fixture_t *f)
{
    char err[512];
    if (app_ctl_init(&f->a, &f->m, &f->p, f->q, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(app_ctl_event(&f->a, SUP_EV_STARTUP_OK, APP_FAULT_NONE, "test start-up"), 0);
}

void app_fixture_enable(app_fixture_t *f)
{
    app_fixture_start(f);
    assert_int_equal(app_ctl_command(&f->a, APP_CMD_ENABLE, "test"), 0);
    app_ctl_set_pucks_torque(&f->a, APP_TORQUE_CONFIRMED, "test: pucks in torque mode");
}
