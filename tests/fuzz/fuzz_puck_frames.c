/* libFuzzer target: the Puck protocol decoders (firmware/core/puck.c) and the
 * emulated pucks + safety module (sim/pucks.c, sim/safety_module.c) on
 * arbitrary CAN frames.
 *
 * Input: up to MAX_RECS records of FRAME_REC bytes [id_hi id_lo dlc d0..d7 dt]:
 *   id = id_hi:id_lo (bit 15 set: kept as is, so IDs > 0x7FF reach the
 *   decoders; else masked to 11 bits), dlc = byte & 15, dt = virtual time
 *   to the frame in 100 µs steps (a larger gap every 8 records lets boots and
 *   watchdogs expire).
 *
 * Invariants (abort on violation):
 *   - at most one of the four decoders accepts a frame; what one accepts is
 *     in range (node 0..31, code 0..127, 22-bit positions, 14-bit torques)
 *     and re-encodes to the same bytes;
 *   - the emulation answers with valid frames (ID <= 0x7FF, DLC <= 8) from
 *     its own nodes, no more than the room it was given, position replies
 *     in 22 bits, and its joint torques stay finite;
 *   - nothing crashes or overflows (ASan/UBSan).
 *
 * FUZZ_WRITE_SEEDS=dir writes the start-up and cycle traffic as seeds. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bus_config.h"
#include "pucks.h"
#include "puck.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FRAME_REC 12
#define MAX_OUT 16
#define MAX_RECS 32

#define CHECK(c)                                                                     \
    do {                                                                             \
        if (!(c)) {                                                                  \
            fprintf(stderr, "fuzz_puck_frames: invariant failed: %s (%s:%d)\n", #c, \
                    __FILE__, __LINE__);                                             \
            abort();                                                                 \
        }                                                                            \
    } while (0)

static bus_config_t cfg_;
static double q_[PUCK_MAX_MOTORS], qd_[PUCK_MAX_MOTORS];

static void world_state(void *user, double *q, double *qd)
{
    (void)user;
    for (int j = 0; j < cfg_.n_pucks; j++) {
        q[j] = q_[j];
        qd[j] = qd_[j];
    }
}

static void put_rec(FILE *f, const can_frame_t *fr, unsigned dt)
{
    uint8_t rec[FRAME_REC] = {(uint8_t)(fr->id >> 8), (uint8_t)fr->id, fr->dlc};
    memcpy(rec + 3, fr->data, 8);
    rec[11] = (uint8_t)dt;
    fwrite(rec, 1, sizeof rec, f);
}

static int code_of(puck_table_t t, puck_prop_t p) { return puck_prop_code(t, p); }

/* Host traffic of a start-up and a few cycles, as wam_bus sends it. */
static void write_seeds(const char *dir)
{
    char path[512];
    const puck_table_t M = PUCK_TABLE_MOTOR_175, S = PUCK_TABLE_SAFETY_61;
    can_frame_t fr;
    for (int variant = 0; variant < 4; variant++) {
        snprintf(path, sizeof path, "%s/%s-%d.bin", dir, variant == 0 ? "enumerate" : "cycles", variant);
        FILE *f = fopen(path, "wb");
        if (!f) {
            return;
        }
        if (variant == 0) {
            for (int id = 1; id <= 10; id++) {
                puck_encode_get(&fr, (uint32_t)id, code_of(M, PUCK_P_STAT));
                put_rec(f, &fr, 1);
                puck_encode_get(&fr, (uint32_t)id, code_of(M, PUCK_P_ROLE));
                put_rec(f, &fr, 1);
            }
            puck_encode_set(&fr, 0, 10, code_of(S, PUCK_P_TL2), 5000);
            put_rec(f, &fr, 1);
            puck_encode_set(&fr, 0, 10, code_of(S, PUCK_P_DEF), code_of(S, PUCK_P_VL2));
            put_rec(f, &fr, 1);
            puck_encode_get(&fr, 10, code_of(S, PUCK_P_MODE));
            put_rec(f, &fr, 1);
            /* replies as the pucks send them, for the decoders */
            (void)puck_encode_position(&fr, 4, -12345);
            put_rec(f, &fr, 1);
            (void)puck_encode_reply(&fr, 5, code_of(M, PUCK_P_IPNM), 2700);
            put_rec(f, &fr, 1);
            fclose(f);
            continue;
        }
        for (int id = 1; id <= 7; id++) {
            puck_encode_set(&fr, 0, (uint32_t)id, code_of(M, PUCK_P_STAT), PUCK_STAT_READY);
            put_rec(f, &fr, 5);
        }
        puck_encode_get(&fr, 3, code_of(M, PUCK_P_CTS));
        put_rec(f, &fr, 255);
        puck_encode_set(&fr, 0, PUCK_GRP_WAM, code_of(M, PUCK_P_MODE), PUCK_MODE_IDLE);
        put_rec(f, &fr, 1);
        puck_encode_set(&fr, 0, 2, code_of(M, PUCK_P_P), 1000 * variant);
        put_rec(f, &fr, 1);
        puck_encode_set(&fr, 0, 10, code_of(S, PUCK_P_ZERO), 1);
        put_rec(f, &fr, 1);
        puck_encode_set(&fr, 0, PUCK_GRP_WAM, code_of(M, PUCK_P_MODE), PUCK_MODE_TORQUE);
        put_rec(f, &fr, 1);
        for (int c = 0; c < 4; c++) {
            puck_encode_get_position(&fr);
            put_rec(f, &fr, 20);
            int32_t v[4] = {100 * c, -200, 8191, -8191 * (variant & 1)};
            (void)puck_encode_torques(&fr, variant == 3 ? PUCK_GRP_UPPER_WAM : PUCK_GRP_LOWER_WAM, v);
            put_rec(f, &fr, 1);
        }
        fclose(f);
    }
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *seeds = getenv("FUZZ_WRITE_SEEDS");
    if (seeds) {
        write_seeds(seeds);
        exit(0);
    }
    char err[256];
    if (bus_config_load("config/robots/wam7.ini", &cfg_, err, sizeof err) != 0) {
        fprintf(stderr, "fuzz_puck_frames: %s (run from the repository root)\n", err);
        abort();
    }
    for (int j = 0; j < PUCK_MAX_MOTORS; j++) {
        q_[j] = 0.3 * j - 0.9;
        qd_[j] = 0.1 * j;
    }
    return 0;
}

static void check_decoders(const can_frame_t *f)
{
    int accepted = 0;
    int node, from, code;
    int32_t counts, value, v[4];
    uint32_t group;
    puck_request_t r;
    can_frame_t e;

    if (puck_decode_position(f, &node, &counts) == PUCK_OK) {
        accepted++;
        CHECK(f->id <= 0x7FF && node >= 0 && node <= PUCK_MAX_NODE);
        CHECK(counts >= PUCK_POS_MIN && counts <= PUCK_POS_MAX);
        if (node >= 1 && f->dlc == 3) {
            /* byte 0's bits 7-6 are not part of the value (masked as libbarrett does): the SET-style form
             * (bit 7) re-encodes to the same bytes, any other top bits to the same value */
            puck_pos_form_t form = (f->data[0] & 0x80u) ? PUCK_POS_FORM_SET : PUCK_POS_FORM_LIBBARRETT;
            CHECK(puck_encode_position_form(&e, node, counts, form) == PUCK_OK);
            CHECK(e.id == f->id && e.dlc == 3 && (e.data[0] & 0x3Fu) == (f->data[0] & 0x3Fu) &&
                  memcmp(e.data + 1, f->data + 1, 2) == 0);
            CHECK((e.data[0] & 0xC0u) == (f->data[0] & 0x80u));
        }
    }
    if (puck_decode_reply(f, &from, &code, &value) == PUCK_OK) {
        accepted++;
        CHECK(f->id <= 0x7FF && from >= 0 && from <= PUCK_MAX_NODE && code >= 0 && code <= 127);
        if (f->dlc == 6 && puck_encode_reply(&e, from, code, value) == PUCK_OK) {
            CHECK(e.id == f->id && e.dlc == 6 && memcmp(e.data, f->data, 6) == 0);
        }
    }
    if (puck_decode_torques(f, &group, v) == PUCK_OK) {
        accepted++;
        CHECK(f->id <= 0x7FF && f->dlc == 8 && (group & PUCK_GROUP_FLAG));
        int edge = 0;
        for (int i = 0; i < 4; i++) {
            CHECK(v[i] >= -8192 && v[i] <= 8191);
            edge |= v[i] == -8192;
        }
        if (!edge && puck_id_from(f->id) == 0 && (group == PUCK_GRP_LOWER_WAM || group == PUCK_GRP_UPPER_WAM)) {
            CHECK(puck_encode_torques(&e, group, v) == PUCK_OK);
            CHECK(e.id == f->id && e.dlc == 8 && memcmp(e.data, f->data, 8) == 0);
        }
    }
    if (puck_decode_request(f, &r) == PUCK_OK) {
        accepted++;
        CHECK(f->id <= 0x7FF && r.from >= 0 && r.from <= PUCK_MAX_NODE && r.code >= 0 && r.code <= 127);
        CHECK(r.is_set ? (f->dlc >= 4 && f->dlc <= 6) : f->dlc == 1);
        if (!r.is_set && r.from == 0) {
            CHECK(puck_encode_get(&e, r.to, r.code) == PUCK_OK);
            CHECK(e.id == f->id && e.dlc == 1 && e.data[0] == f->data[0]);
        }
        if (r.is_set && f->dlc == 6 && puck_encode_set(&e, r.from, r.to, r.code, r.value) == PUCK_OK) {
            CHECK(e.id == f->id && e.dlc == 6 && memcmp(e.data, f->data, 6) == 0);
        }
    }
    CHECK(accepted <= 1);
}

static int own_node(const pucks_t *pk, int node)
{
    if (pk->has_safety && node == cfg_.safety_node_id) {
        return 1;
    }
    for (int i = 0; i < pk->n; i++) {
        if (pk->p[i].node_id == node) {
            return 1;
        }
    }
    return 0;
}

static void check_out(const pucks_t *pk, const can_frame_t *out, int k, int max)
{
    CHECK(k >= 0 && k <= max);
    for (int i = 0; i < k; i++) {
        CHECK(can_frame_valid(&out[i]));
        CHECK(own_node(pk, puck_id_from(out[i].id)));
        int node;
        int32_t counts;
        if (puck_decode_position(&out[i], &node, &counts) == PUCK_OK) {
            CHECK(counts >= PUCK_POS_MIN && counts <= PUCK_POS_MAX);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > MAX_RECS * FRAME_REC) {
        size = MAX_RECS * FRAME_REC; /* longer inputs only add time per run, not new states */
    }
    static pucks_t pk;
    pucks_world_t w = {.user = NULL, .joint_state = world_state, .point_speed = NULL};
    pucks_init(&pk, &cfg_, w, 0);
    int64_t now = 0;
    can_frame_t out[MAX_OUT];
    for (size_t off = 0; off + FRAME_REC <= size; off += FRAME_REC) {
        const uint8_t *rec = data + off;
        can_frame_t f;
        uint32_t id = ((uint32_t)rec[0] << 8) | rec[1];
        f.id = (id & 0x8000u) ? id : (id & 0x7FFu);
        f.dlc = rec[2] & 15u;
        memcpy(f.data, rec + 3, 8);
        check_decoders(&f);
        /* what a CAN backend delivers: a valid frame, zero past dlc */
        f.id &= 0x7FFu;
        if (f.dlc > 8) {
            f.dlc = 8;
        }
        memset(f.data + f.dlc, 0, 8u - f.dlc);
        check_decoders(&f);
        now += (int64_t)rec[11] * ((off / FRAME_REC) % 8 == 7 ? 100000 : 100);
        int max = 1 + rec[11] % MAX_OUT;
        int k = pucks_on_frame(&pk, &f, now, out, max);
        check_out(&pk, out, k, max);
        k = pucks_update(&pk, now, out, MAX_OUT);
        check_out(&pk, out, k, MAX_OUT);
        (void)pucks_next_event_us(&pk, now);
    }
    /* once per input: the transmission math dominates the run time otherwise */
    double jt[PUCK_MAX_MOTORS];
    pucks_joint_torques(&pk, qd_, jt);
    for (int j = 0; j < pk.n; j++) {
        CHECK(isfinite(jt[j]));
    }
    return 0;
}
