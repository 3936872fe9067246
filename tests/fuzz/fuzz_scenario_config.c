/* libFuzzer target: the scenario loader (firmware/config/scenario_config.c,
 * scenario_config_parse_string). The files a scenario names (robot,
 * controller, scene) are not opened here.
 * Invariants: a refusal names the file; an accepted scenario has its counts
 * within the arrays, terminated strings, finite numbers and positive rates. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_support.h"
#include "scenario_config.h"
#include "strategy/strategy.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CHECK(c) FUZZ_CHECK("fuzz_scenario_config", c)

static int finite_n(const double *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_TEXT) {
        return 0;
    }
    char *text = malloc(size + 1);
    if (!text) {
        return 0;
    }
    memcpy(text, data, size);
    text[size] = '\0';
    static scenario_t s;
    char err[512];
    if (scenario_config_parse_string(text, "fuzz.ini", &s, err, sizeof err) != 0) {
        CHECK(fuzz_err_names(err, sizeof err, "fuzz.ini"));
    } else {
        CHECK(memchr(s.name, 0, sizeof s.name) && memchr(s.paper, 0, sizeof s.paper));
        CHECK(memchr(s.robot_path, 0, sizeof s.robot_path) && memchr(s.controller_path, 0, sizeof s.controller_path));
        CHECK(memchr(s.scene_path, 0, sizeof s.scene_path));
        CHECK(s.mode == SCN_MODE_LOCKSTEP || s.mode == SCN_MODE_REALTIME);
        CHECK(isfinite(s.rate_hz) && s.rate_hz > 0);
        CHECK(isfinite(s.settle_s) && isfinite(s.tail_s) && isfinite(s.timeout_s));
        CHECK(finite_n(s.base_xyz_m, 3) && finite_n(s.base_rpy_rad, 3));
        CHECK(s.n_q >= 0 && s.n_q <= CHAIN_MAX_JOINTS);
        CHECK(finite_n(s.q_start_rad, CHAIN_MAX_JOINTS) && finite_n(s.q_seed_rad, CHAIN_MAX_JOINTS));
        CHECK(isfinite(s.fixed_joint_rad));
        CHECK(s.n_goals >= 0 && s.n_goals <= SCN_MAX_GOALS);
        for (int i = 0; i < s.n_goals; i++) {
            const scn_goal_t *g = &s.goal[i];
            CHECK(finite_n(g->start_m, 3) && finite_n(g->target_m, 3));
            CHECK(isfinite(g->speed_m_s) && g->speed_m_s > 0);
            CHECK(g->loop == SCN_LOOP_OPEN || g->loop == SCN_LOOP_CLOSED);
            CHECK(strategy_policy_name(g->policy) != NULL);
            CHECK(g->fixed_joint >= 0 && g->fixed_joint <= CHAIN_MAX_JOINTS);
            CHECK(isfinite(g->sine_amplitude_rad) && isfinite(g->sine_period_s));
        }
        CHECK(s.n_servo_kp >= 0 && s.n_servo_kp <= CHAIN_MAX_JOINTS);
        CHECK(s.n_servo_ki >= 0 && s.n_servo_ki <= CHAIN_MAX_JOINTS);
        CHECK(s.n_servo_kd >= 0 && s.n_servo_kd <= CHAIN_MAX_JOINTS);
        CHECK(s.n_controller_set >= 0 && s.n_controller_set <= SCN_MAX_CONTROLLER_SET);
        CHECK(isfinite(s.pendant_delay_s));
    }
    free(text);
    return 0;
}
