/* libFuzzer target: the controller's side of the Puck bus (firmware/hal/
 * wam_bus.c) receiving arbitrary frames among the real replies.
 *
 * A loopback bus (can_loopback.h) carries the controller (wam_bus), the
 * emulated pucks + safety module (sim/pucks.c, as the idle hook) and a third
 * endpoint the fuzzer sends from. Start-up and activation run once; every
 * input starts from a copy of that ACTIVE state (so a crash reproduces from
 * its input alone) and is read as up to MAX_OPS operations:
 *   op & 3 == 0: a control cycle with (op >> 2) & 7 injected frames sent
 *                right after GET P (they race the pucks' replies);
 *   op & 3 == 1: injected frames outside a cycle (late/stray), then a cycle;
 *   op & 3 == 2: GET of a property (wam_bus_get_property's reply wait) with
 *                injected frames in the queue;
 *   op & 3 == 3: loopback fault injection: drop rate, silence or delay a node.
 * An injected frame is 11 bytes [id_hi id_lo dlc d0..d7]; a cycle's torque
 * command takes one more byte.
 *
 * Invariants (abort on violation): the link status is a valid value and
 * FAULT stays latched; joint angles are finite; stored counts are 22-bit;
 * the reply counters are consistent; once the link is in FAULT every packed
 * torque frame the controller sends carries zeros; nothing crashes. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bus_config.h"
#include "can_loopback.h"
#include "chain_model.h"
#include "pucks.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "wam_bus.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_OPS 12
#define FRAME_BYTES 11

#define CHECK(c)                                                                  \
    do {                                                                          \
        if (!(c)) {                                                               \
            fprintf(stderr, "fuzz_wam_bus: invariant failed: %s (%s:%d)\n", #c, \
                    __FILE__, __LINE__);                                          \
            abort();                                                              \
        }                                                                         \
    } while (0)

typedef struct {
    bus_config_t cfg;
    can_loopback_bus_t bus;
    can_if_t host, sim, fuzz;
    pucks_t pk;
    pucks_link_t link;
    wam_bus_t wb;
    double q[PUCK_MAX_MOTORS], qd[PUCK_MAX_MOTORS];
    real_t home[PUCK_MAX_MOTORS];
} rig_t;

/* R is the live rig; SNAP its ACTIVE state. Every pointer inside R points into R,
 * so copying SNAP back over R restores a consistent rig. */
static rig_t R, SNAP;

static void world_state(void *user, double *q, double *qd)
{
    rig_t *r = user;
    for (int j = 0; j < r->cfg.n_pucks; j++) {
        q[j] = r->q[j];
        qd[j] = r->qd[j];
    }
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    char err[256];
    chain_model_t m;
    if (bus_config_load("config/robots/wam7.ini", &R.cfg, err, sizeof err) != 0 ||
        robot_config_load("config/robots/wam7.ini", &m, err, sizeof err) != 0) {
        fprintf(stderr, "fuzz_wam_bus: %s (run from the repository root)\n", err);
        abort();
    }
    for (int j = 0; j < m.n_joints; j++) {
        R.home[j] = m.joint[j].home_rad;
        R.q[j] = r_to_double(m.joint[j].home_rad);
    }
    /* bitrate 0: no wire time. Frames arrive at once, which keeps a run cheap; late
     * replies still happen through the delay injection (op 3). */
    can_loopback_bus_init(&R.bus, 0, 1);
    if (can_loopback_open(&R.host, &R.bus, "host") != CAN_OK || can_loopback_open(&R.sim, &R.bus, "pucks") != CAN_OK ||
        can_loopback_open(&R.fuzz, &R.bus, "fuzz") != CAN_OK) {
        abort();
    }
    pucks_world_t w = {.user = &R, .joint_state = world_state, .point_speed = NULL};
    pucks_init(&R.pk, &R.cfg, w, 0);
    R.link.pk = &R.pk;
    R.link.c = &R.sim;
    can_loopback_set_idle_hook(&R.bus, pucks_loopback_hook, &R.link);
    if (wam_bus_init(&R.wb, &R.host, &R.cfg) != WAM_BUS_OK || wam_bus_startup(&R.wb, R.home) != WAM_BUS_OK ||
        !safety_module_activate(&R.pk.sm, R.bus.now_us) || wam_bus_wait_active(&R.wb) != WAM_BUS_OK) {
        fprintf(stderr, "fuzz_wam_bus: bring-up failed: %s\n", R.wb.msg);
        abort();
    }
    /* the fuzz endpoint saw all of start-up: empty its queue before the snapshot */
    can_frame_t f;
    while (can_recv(&R.fuzz, &f, 0) == CAN_OK) {
    }
    SNAP = R;
    return 0;
}

typedef struct {
    const uint8_t *p;
    size_t left;
} input_t;

static int take(input_t *in, uint8_t *b)
{
    if (in->left == 0) {
        return 0;
    }
    *b = *in->p++;
    in->left--;
    return 1;
}

/* Sends up to n frames of the input from the fuzz endpoint. */
static void inject(input_t *in, int n)
{
    for (int i = 0; i < n && in->left >= FRAME_BYTES; i++) {
        can_frame_t f;
        f.id = (((uint32_t)in->p[0] << 8) | in->p[1]) & 0x7FFu;
        f.dlc = (uint8_t)(in->p[2] % 9u);
        memset(f.data, 0, sizeof f.data);
        memcpy(f.data, in->p + 3, f.dlc);
        in->p += FRAME_BYTES;
        in->left -= FRAME_BYTES;
        (void)can_send(&R.fuzz, &f);
    }
}

/* Reads what the controller put on the bus (the fuzz endpoint sees every frame). */
static void check_host_frames(bool faulted)
{
    can_frame_t f;
    for (int guard = 0; guard < CANLB_QUEUE_LEN; guard++) {
        if (can_recv(&R.fuzz, &f, 0) != CAN_OK) {
            break;
        }
        uint32_t group;
        int32_t v[4];
        if (puck_id_from(f.id) == PUCK_HOST_ID && puck_decode_torques(&f, &group, v) == PUCK_OK && faulted) {
            for (int i = 0; i < 4; i++) {
                CHECK(v[i] == 0); /* a faulted link never commands torque */
            }
        }
    }
}

static void check_state(wam_link_status_t s, wam_link_status_t before, const real_t *jp)
{
    CHECK(s == WAM_LINK_OK || s == WAM_LINK_DEGRADED || s == WAM_LINK_FAULT);
    CHECK(s == R.wb.status);
    CHECK(before != WAM_LINK_FAULT || s == WAM_LINK_FAULT);
    CHECK(s != WAM_LINK_FAULT || (R.wb.fault_node >= 1 && R.wb.fault_node <= PUCK_MAX_NODE));
    for (int j = 0; j < R.wb.n; j++) {
        CHECK(isfinite(r_to_double(jp[j])));
        CHECK(R.wb.p[j] >= PUCK_POS_MIN && R.wb.p[j] <= PUCK_POS_MAX);
        CHECK(R.wb.miss[j] >= 0);
    }
    CHECK(R.wb.stats.replies <= R.wb.stats.cycles * (uint64_t)R.wb.n);
    CHECK(R.wb.stats.lost_replies <= R.wb.stats.cycles * (uint64_t)R.wb.n);
}

static void cycle(input_t *in, int n_inject, bool poll)
{
    wam_link_status_t before = R.wb.status;
    int64_t t0 = R.bus.now_us;
    CHECK(wam_bus_request_positions(&R.wb) == WAM_BUS_OK || R.wb.stats.cycles > 0);
    inject(in, n_inject);
    if (poll) {
        (void)wam_bus_poll_positions(&R.wb);
    }
    real_t jp[PUCK_MAX_MOTORS], jt[PUCK_MAX_MOTORS];
    wam_link_status_t s = wam_bus_collect_positions(&R.wb, jp);
    check_state(s, before, jp);
    uint8_t scale = 0;
    (void)take(in, &scale);
    for (int j = 0; j < R.wb.n; j++) {
        jt[j] = r_from_double((double)(int8_t)scale * 0.25 * (double)(j - 3));
    }
    check_host_frames(false);
    (void)wam_bus_send_torques(&R.wb, jt);
    check_host_frames(s == WAM_LINK_FAULT);
    int64_t period = (int64_t)(R.cfg.period_s * 1e6 + 0.5);
    int64_t left = t0 + period - R.bus.now_us;
    if (left > 0) {
        can_wait_us(&R.host, left);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    R = SNAP;
    input_t in = {data, size};
    uint8_t op, b;
    for (int k = 0; k < MAX_OPS && take(&in, &op); k++) {
        switch (op & 3u) {
        case 0:
            cycle(&in, (op >> 2) & 7, (op & 0x80u) != 0);
            break;
        case 1:
            inject(&in, 1 + ((op >> 2) & 7));
            cycle(&in, 0, false);
            break;
        case 2: {
            uint8_t node = 0, prop = 0;
            (void)take(&in, &node);
            (void)take(&in, &prop);
            inject(&in, (op >> 2) & 7);
            int32_t value = 0;
            wam_bus_err_t e = wam_bus_get_property(&R.wb, node % 32, (puck_prop_t)(prop % PUCK_P_COUNT), &value);
            CHECK(e == WAM_BUS_OK || e == WAM_BUS_E_TIMEOUT || e == WAM_BUS_E_STATE || e == WAM_BUS_E_CAN);
            CHECK(memchr(R.wb.msg, 0, sizeof R.wb.msg) != NULL);
            check_host_frames(false);
            break;
        }
        default:
            if (!take(&in, &b)) {
                break;
            }
            switch ((op >> 2) & 3u) {
            case 0:
                can_loopback_set_drop(&R.bus, (uint32_t)b * 4000u);
                break;
            case 1:
                can_loopback_silence(&R.bus, b % 32, (b & 0x80u) == 0);
                break;
            case 2:
                can_loopback_set_delay(&R.bus, (int)(b % 33) - 1, (int64_t)(b >> 3) * 100);
                break;
            default:
                R.q[b % R.cfg.n_pucks] += ((double)(int8_t)b) * 0.01; /* the arm moves */
                break;
            }
            break;
        }
    }
    return 0;
}
