#include "app_fixture.h"

#include <string.h>

#include "scalar_conv.h"
#include "scenario_config.h"
#include "servo_config.h"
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
    app_fixture_servo(&f->p, &f->m, s.robot_path);
    for (int i = 0; i < f->m.n_joints; i++) {
        f->q[i] = r_from_double(f->q0[i]);
    }
}

void app_fixture_servo(app_params_t *p, const chain_model_t *m, const char *robot_path)
{
    servo_config_t c;
    char err[512];
    if (servo_config_load(robot_path, &c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    if (app_params_set_servo(p, m, &c) != 0) {
        fail_msg("%s: [servo] for %d joints, the model has %d", robot_path, c.n, m->n_joints);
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
