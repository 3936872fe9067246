/* libFuzzer target: the humanoid's body and pelvis-constraint loaders
 * (firmware/config/body_config.c) on arbitrary files (they take a path: fed
 * through a memfd). The first byte picks: even = body_config_load, odd =
 * body_constraint_load.
 * Invariants: a refusal names the file; an accepted body passes
 * whole_body_validate; an accepted constraint has
 * 0 < r_min < r_max <= r_stretch_max (its documented check), finite. */
#define _GNU_SOURCE /* fuzz_support.h: memfd_create */
#include <math.h>

#include "body_config.h"
#include "fuzz_support.h"
#include "scalar_conv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CHECK(c) FUZZ_CHECK("fuzz_body_config", c)

static fuzz_file_t file_ = {.fd = -2};

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > FUZZ_MAX_TEXT) {
        return 0;
    }
    if (fuzz_file_write(&file_, data + 1, size - 1) != 0) {
        return 0;
    }
    char err[512];
    if ((data[0] & 1u) == 0) {
        static wb_body_t b;
        if (body_config_load(file_.path, &b, err, sizeof err) != 0) {
            CHECK(fuzz_err_names(err, sizeof err, file_.path));
        } else {
            CHECK(whole_body_validate(&b) == WB_OK);
        }
    } else {
        static pelvis_constraint_t c;
        static body_constraint_info_t info;
        if (body_constraint_load(file_.path, &c, &info, err, sizeof err) != 0) {
            CHECK(fuzz_err_names(err, sizeof err, file_.path));
        } else {
            double lo = r_to_double(c.r_min_m), hi = r_to_double(c.r_max_m);
            CHECK(isfinite(lo) && isfinite(hi) && lo > 0 && lo < hi);
            CHECK(isfinite(info.r_stretch_max_m) && hi <= info.r_stretch_max_m);
        }
    }
    return 0;
}
