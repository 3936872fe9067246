/* libFuzzer target: the controller (redundancy) config loader
 * (firmware/config/controller_config.c, controller_config_parse_string).
 * Invariants: a refusal names the file; accepted parameters are finite and
 * within the loader's own documented bounds (fixed joint 1..7, task 3 or 6,
 * odd candidates 3..15, regions within the array).
 *
 * Finding (docs/fuzzing.md): the loader only checks ">= 0" where
 * redundancy_params_check needs "> 0" or "(0, 1]" (period_s = 0 is accepted),
 * so such a file is refused later by armctl without line and key. The
 * stricter invariant (accepted => redundancy_params_check passes on a model
 * that fits) is kept behind FUZZ_STRICT=1 for when the loader is fixed. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "controller_config.h"
#include "fuzz_support.h"
#include "redundancy.h"
#include "robot_config.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CHECK(c) FUZZ_CHECK("fuzz_controller_config", c)

static chain_model_t wam7_, wam4_;
static int strict_;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    char err[256];
    if (robot_config_load("config/robots/wam7.ini", &wam7_, err, sizeof err) != 0 ||
        robot_config_load("config/robots/wam4.ini", &wam4_, err, sizeof err) != 0) {
        fprintf(stderr, "fuzz_controller_config: %s (run from the repository root)\n", err);
        abort();
    }
    strict_ = getenv("FUZZ_STRICT") != NULL;
    return 0;
}

static void check_finite(const real_t *v, int n)
{
    for (int i = 0; i < n; i++) {
        CHECK(r_isfinite(v[i]));
    }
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
    static redundancy_params_t p;
    char err[512];
    if (controller_config_parse_string(text, "fuzz.ini", &p, err, sizeof err) != 0) {
        CHECK(fuzz_err_names(err, sizeof err, "fuzz.ini"));
    } else {
        CHECK(p.fixed_joint >= 1 && p.fixed_joint <= CHAIN_MAX_JOINTS);
        CHECK(p.task_dim == 3 || p.task_dim == 6);
        CHECK(p.candidates >= 3 && p.candidates <= REDUNDANCY_MAX_CANDIDATES && p.candidates % 2 == 1);
        CHECK(p.n_regions >= 0 && p.n_regions <= REDUNDANCY_MAX_REGIONS);
        const real_t reals[] = {p.period_s, p.gain_pos_1_s, p.gain_rot_1_s, p.error_clamp_m, p.error_clamp_rad,
                                p.det_min, p.lookahead_s, p.fixed_rate_frac, p.theta_pre_step_max_rad,
                                p.explicit_amplitude_rad, p.explicit_frequency_hz, p.escape_gain,
                                p.limit_velocity_frac, p.limit_accel_frac, p.limit_position_margin_rad};
        check_finite(reals, (int)(sizeof reals / sizeof reals[0]));
        check_finite(p.torque_freeing_max_nm, CHAIN_MAX_JOINTS);
        for (int r = 0; r < p.n_regions; r++) {
            const region_t *g = &p.region[r];
            check_finite(g->min_m.x, 3);
            check_finite(g->max_m.x, 3);
            const real_t rr[] = {g->az_min_rad, g->az_max_rad, g->r_min_m, g->r_max_m, g->band_m};
            check_finite(rr, 5);
        }
        const chain_model_t *m = p.task_dim == 3 ? &wam4_ : &wam7_;
        if (strict_ && p.fixed_joint <= m->n_joints) {
            redundancy_error_t e = redundancy_params_check(m, &p);
            if (e != 0) {
                fprintf(stderr, "accepted parameters fail redundancy_params_check: %s\n", redundancy_strerror(e));
            }
            CHECK(e == 0);
        }
    }
    free(text);
    return 0;
}
