/* libFuzzer target: the bus loader (firmware/config/bus_config.c) on
 * arbitrary files (it takes a path: fed through a memfd).
 * Invariants: a refusal names the file; an accepted config is within the
 * bounds the controller and the emulated pucks index by (pucks 1..7 with
 * unique node IDs 1..31 and motors 1..n, packed-torque group 0x401/0x402 and
 * slot 1..4 unique per group, CTS/IPNM > 0, positive finite timeouts). */
#define _GNU_SOURCE /* fuzz_support.h: memfd_create */
#include <math.h>

#include "bus_config.h"
#include "fuzz_support.h"
#include "scalar_conv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CHECK(c) FUZZ_CHECK("fuzz_bus_config", c)

static fuzz_file_t file_ = {.fd = -2};

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_TEXT) {
        return 0;
    }
    if (fuzz_file_write(&file_, data, size) != 0) {
        return 0;
    }
    static bus_config_t b;
    char err[512];
    if (bus_config_load(file_.path, &b, err, sizeof err) != 0) {
        CHECK(fuzz_err_names(err, sizeof err, file_.path));
        return 0;
    }
    CHECK(b.n_pucks >= 1 && b.n_pucks <= BUS_MAX_PUCKS);
    CHECK(b.n_motors == b.n_pucks && b.tx.n == b.n_pucks);
    CHECK(b.safety_node_id >= 0 && b.safety_node_id <= PUCK_MAX_NODE);
    for (int i = 0; i < b.n_pucks; i++) {
        const bus_puck_cfg_t *p = &b.puck[i];
        CHECK(p->node_id >= 1 && p->node_id <= PUCK_MAX_NODE && p->node_id != b.safety_node_id);
        CHECK(p->motor >= 1 && p->motor <= b.n_pucks);
        CHECK(p->torque_group == PUCK_GRP_LOWER_WAM || p->torque_group == PUCK_GRP_UPPER_WAM ||
              p->torque_group == PUCK_GRP_PELVIS);
        CHECK(p->pidx >= 1 && p->pidx <= 4);
        CHECK(bus_config_puck_index(&b, p->node_id) == i);
        for (int j = 0; j < i; j++) {
            CHECK(b.puck[j].node_id != p->node_id && b.puck[j].motor != p->motor);
            CHECK(b.puck[j].torque_group != p->torque_group || b.puck[j].pidx != p->pidx);
        }
        CHECK(b.cts[i] > 0 && b.ipnm[i] > 0);
    }
    const double t[] = {b.period_s, b.enumerate_timeout_s, b.property_timeout_s, b.position_timeout_s};
    for (size_t k = 0; k < sizeof t / sizeof t[0]; k++) {
        CHECK(isfinite(t[k]) && t[k] > 0);
    }
    CHECK(isfinite(b.wake_gap_s) && isfinite(b.wake_wait_s) && isfinite(b.puck_boot_s));
    CHECK(isfinite(b.wait_idle_timeout_s) && isfinite(b.wait_active_timeout_s));
    CHECK(isfinite(b.heartbeat_timeout_s) && isfinite(b.point_radius_m));
    CHECK(b.property_retries >= 0 && b.position_retries >= 0 && b.miss_cycles_fault >= 1);
    CHECK(b.bitrate_bit_s > 0);
    CHECK(memchr(b.interface, 0, sizeof b.interface) != NULL);
    for (int i = 0; i < b.n_motors; i++) {
        for (int j = 0; j < b.n_motors; j++) {
            CHECK(isfinite(b.j2mp[i][j]) && isfinite(r_to_double(b.tx.m2jp[i][j])));
        }
    }
    return 0;
}
