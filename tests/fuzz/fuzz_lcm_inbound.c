/* libFuzzer target: every LCM message the controller (or a tool) can receive.
 *
 * Input: one selector byte, then the raw message bytes.
 *   selector % 16 < LCM_CH_COUNT: the bytes go through the controller's own
 *     receive path, lcm_link_inject on that channel (every channel
 *     subscribed, offline link). Bit 4 of the selector first fills the rx
 *     queue with the same message, so the full-queue path runs too.
 *   otherwise: the type type_of_selector(selector) through aw_decode and
 *     aw_csv_row, as lcmlog2csv and the spy decode any type.
 *
 * Invariants (abort on violation):
 *   - every message is counted: received +1, and exactly one of accepted +1
 *     or rejected[reason] +1 with a reason in [0, AW_N_REASONS);
 *   - a message the wire check accepts re-encodes to the same bytes;
 *   - a queued message is finite, its counts and enums are within bounds
 *     and it passes the semantic rules again (checked here independently);
 *   - nothing crashes, leaks or reads out of bounds (ASan/UBSan).
 *
 * FUZZ_WRITE_SEEDS=dir writes one random valid message per channel and type
 * (aw_random) plus hand-made accepted inbound messages to dir and exits:
 * that is how tests/fuzz/corpus/lcm_inbound was made. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcm_link.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define RX_SLOTS 4

static lcm_link_t *link_;
static lcm_link_config_t cfg_;
static FILE *devnull_;
static int verbose_; /* FUZZ_VERBOSE=1: print each verdict (to check the seeds) */

#define CHECK(c)                                                                     \
    do {                                                                             \
        if (!(c)) {                                                                  \
            fprintf(stderr, "fuzz_lcm_inbound: invariant failed: %s (%s:%d)\n", #c, \
                    __FILE__, __LINE__);                                             \
            abort();                                                                 \
        }                                                                            \
    } while (0)

/* Type of a selector whose low nibble is past the channels: 16 x 5 selectors over the types. */
static const aw_type_t *type_of_selector(unsigned sel)
{
    unsigned k = (sel >> 4) * (16u - LCM_CH_COUNT) + (sel % 16u - LCM_CH_COUNT);
    return &armlcm_types[k % (unsigned)armlcm_n_types];
}

static void write_seed(const char *dir, const char *name, unsigned sel, const unsigned char *msg, int n)
{
    char path[512];
    if (n < 0) {
        return;
    }
    snprintf(path, sizeof path, "%s/%s-%02x.bin", dir, name, sel);
    FILE *f = fopen(path, "wb");
    if (f) {
        unsigned char s = (unsigned char)sel;
        fwrite(&s, 1, 1, f);
        fwrite(msg, 1, (size_t)n, f);
        fclose(f);
    }
}

/* Valid inbound messages the controller accepts (random ones mostly fail the semantic rules). */
static void write_valid_seeds(const char *dir, unsigned char *buf, int max)
{
    armlcm_cartesian_goal_t g;
    memset(&g, 0, sizeof g);
    g.kind = ARMLCM_CARTESIAN_GOAL_T_KIND_LINE;
    g.start_m[0] = 0.5;
    g.target.position_m[0] = 0.5;
    g.target.position_m[2] = 0.3;
    g.target.quat_wxyz[0] = 1.0;
    g.speed_m_s = 0.1;
    g.loop = ARMLCM_CARTESIAN_GOAL_T_LOOP_CLOSED;
    g.fixed_joint = 2;
    g.policy = ARMLCM_CARTESIAN_GOAL_T_POLICY_SINE;
    g.sine_amplitude_rad = 0.5;
    g.sine_period_s = 4.0;
    write_seed(dir, "valid_goal", LCM_CH_GOAL, buf, armlcm_cartesian_goal_t_encode(buf, 0, max, &g));
    write_seed(dir, "valid_goal_fill", LCM_CH_GOAL | 16u, buf, armlcm_cartesian_goal_t_encode(buf, 0, max, &g));

    char source[] = "armcmd@host";
    armlcm_operator_command_t op = {.utime = 1, .seq = 7, .command = ARMLCM_OPERATOR_COMMAND_T_CMD_ENABLE,
                                    .source = source};
    write_seed(dir, "valid_op", LCM_CH_OPERATOR_CMD, buf, armlcm_operator_command_t_encode(buf, 0, max, &op));

    armlcm_obstacle_t ob[2];
    memset(ob, 0, sizeof ob);
    for (int i = 0; i < 2; i++) {
        ob[i].id = i + 1;
        ob[i].shape = (int8_t)i;
        ob[i].kind = (int8_t)i;
        ob[i].pose.quat_wxyz[0] = 1.0;
        ob[i].pose.position_m[1] = 0.2 * i;
        ob[i].size_m[0] = ob[i].size_m[1] = ob[i].size_m[2] = 0.1;
        ob[i].mass_kg = 0.5 * i;
    }
    armlcm_scene_t sc = {.utime = 2, .scene_id = 3, .n_obstacles = 2, .obstacles = ob};
    write_seed(dir, "valid_scene", LCM_CH_SCENE, buf, armlcm_scene_t_encode(buf, 0, max, &sc));

    armlcm_pelvis_command_t pc;
    memset(&pc, 0, sizeof pc);
    pc.mode = ARMLCM_PELVIS_COMMAND_T_MODE_TARGET;
    pc.target.quat_wxyz[0] = 1.0;
    pc.target.position_m[2] = 0.8;
    pc.max_speed_m_s = 0.2;
    pc.max_angular_speed_rad_s = 0.5;
    write_seed(dir, "valid_pelvis", LCM_CH_PELVIS_CMD, buf, armlcm_pelvis_command_t_encode(buf, 0, max, &pc));
}

static void write_seeds(const char *dir)
{
    aw_rng_t rng = {.s = 20261213u};
    static unsigned char buf[1 << 16];
    int done[64] = {0};
    for (unsigned sel = 0; sel < 256; sel++) {
        const aw_type_t *t;
        unsigned ch = sel % 16u;
        if (ch < LCM_CH_COUNT) {
            if (sel >= 16) {
                continue;
            }
            t = lcm_link_channel_type((lcm_link_channel_t)ch);
        } else {
            t = type_of_selector(sel);
            int k = (int)(t - armlcm_types);
            if (k >= 64 || done[k]) {
                continue;
            }
            done[k] = 1;
        }
        write_seed(dir, t->schema->name, sel, buf, aw_random(t, &rng, buf, (int)sizeof buf));
    }
    write_valid_seeds(dir, buf, (int)sizeof buf);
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
    lcm_link_config_default(&cfg_);
    cfg_.url[0] = '\0'; /* offline: no LCM, no threads */
    cfg_.rx_queue_slots = RX_SLOTS;
    cfg_.subscribe = (1u << LCM_CH_COUNT) - 1u;
    if (lcm_link_open(&link_, &cfg_) != LCM_LINK_OK) {
        abort();
    }
    devnull_ = fopen("/dev/null", "w");
    verbose_ = getenv("FUZZ_VERBOSE") != NULL;
    return 0;
}

static int finite_n(const double *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static int pose_ok(const armlcm_pose_t *p)
{
    if (!finite_n(p->position_m, 3) || !finite_n(p->quat_wxyz, 4)) {
        return 0;
    }
    double n = 0;
    for (int i = 0; i < 4; i++) {
        n += p->quat_wxyz[i] * p->quat_wxyz[i];
    }
    return fabs(sqrt(n) - 1.0) <= 1e-3;
}

/* The rules docs/lcm.md states for what reaches the controller, checked again here. */
static void check_queued(const lcm_link_rx_msg_t *m)
{
    switch (m->channel) {
    case LCM_CH_GOAL: {
        const armlcm_cartesian_goal_t *g = &m->u.goal;
        CHECK(g->kind >= 0 && g->kind <= 2 && g->frame >= 0 && g->frame <= 2);
        CHECK(g->loop >= 0 && g->loop <= 1 && g->policy >= 0 && g->policy <= 7);
        /* the wire rules only: what a goal means is the controller's intake (goal_config.h) */
        CHECK(finite_n(g->target.position_m, 3) && finite_n(g->target.quat_wxyz, 4));
        CHECK(finite_n(g->start_m, 3));
        CHECK(isfinite(g->speed_m_s) && isfinite(g->angular_speed_rad_s));
        CHECK(isfinite(g->sine_amplitude_rad) && isfinite(g->sine_period_s));
        CHECK(g->fixed_joint >= -1 && g->fixed_joint <= 15);
        CHECK(g->goal_id >= 0);
        break;
    }
    case LCM_CH_OPERATOR_CMD:
        CHECK(m->u.op.command >= 1 && m->u.op.command <= 5);
        CHECK(memchr(m->u.op.source, 0, sizeof m->u.op.source) != NULL);
        break;
    case LCM_CH_SCENE: {
        const lcm_link_scene_t *s = &m->u.scene;
        CHECK(s->n_obstacles >= 0 && s->n_obstacles <= ARMLCM_SCENE_T_MAX_OBSTACLES);
        for (int i = 0; i < s->n_obstacles; i++) {
            const armlcm_obstacle_t *o = &s->obstacles[i];
            CHECK(o->shape >= 0 && o->shape <= 2 && o->kind >= 0 && o->kind <= 1);
            CHECK(pose_ok(&o->pose) && finite_n(o->size_m, 3) && isfinite(o->mass_kg));
            int dims = o->shape == ARMLCM_OBSTACLE_T_SHAPE_BOX ? 3 : (o->shape == ARMLCM_OBSTACLE_T_SHAPE_CYLINDER ? 2 : 1);
            for (int j = 0; j < dims; j++) {
                CHECK(o->size_m[j] > 0 && o->size_m[j] <= 100);
            }
            CHECK(o->mass_kg >= 0 && o->id >= 0);
            for (int j = 0; j < i; j++) {
                CHECK(s->obstacles[j].id != o->id);
            }
        }
        break;
    }
    case LCM_CH_PELVIS_CMD: {
        const armlcm_pelvis_command_t *p = &m->u.pelvis;
        CHECK(p->mode >= 0 && p->mode <= 2);
        CHECK(finite_n(p->target.position_m, 3) && finite_n(p->target.quat_wxyz, 4));
        CHECK(p->mode != ARMLCM_PELVIS_COMMAND_T_MODE_TARGET || pose_ok(&p->target));
        CHECK(isfinite(p->max_speed_m_s) && isfinite(p->max_angular_speed_rad_s));
        CHECK(p->mode == ARMLCM_PELVIS_COMMAND_T_MODE_HOLD ||
              (p->max_speed_m_s > 0 && p->max_speed_m_s <= cfg_.max_pelvis_speed_m_s));
        break;
    }
    default:
        fprintf(stderr, "fuzz_lcm_inbound: a message of outbound channel %d was queued\n", (int)m->channel);
        abort();
    }
}

/* A wire-accepted message decodes and re-encodes to exactly its bytes. */
static void check_roundtrip(const aw_type_t *t, const uint8_t *buf, int len)
{
    void *msg = calloc(1, t->struct_size);
    CHECK(msg != NULL);
    CHECK(aw_decode(t, buf, len, msg, NULL) == AW_OK);
    CHECK(t->encoded_size(msg) == len);
    uint8_t *out = malloc((size_t)len);
    CHECK(out != NULL);
    CHECK(t->encode(out, 0, len, msg) == len);
    CHECK(memcmp(out, buf, (size_t)len) == 0);
    free(out);
    t->decode_cleanup(msg);
    free(msg);
}

static void inject_one(lcm_link_channel_t ch, const uint8_t *buf, int len, int expect_full)
{
    lcm_link_channel_counts_t before, after;
    lcm_link_channel_counts(link_, ch, &before);
    aw_reason_t r = lcm_link_inject(link_, lcm_link_channel_name(ch), buf, len);
    if (verbose_) {
        fprintf(stderr, "fuzz_lcm_inbound: %s: %s\n", lcm_link_channel_name(ch), aw_reason_name(r));
    }
    lcm_link_channel_counts(link_, ch, &after);
    CHECK(after.received == before.received + 1);
    if (r == AW_OK) {
        CHECK(after.accepted == before.accepted + 1);
        for (int k = 0; k < AW_N_REASONS; k++) {
            CHECK(after.rejected[k] == before.rejected[k]);
        }
        CHECK(!expect_full || ch < LCM_CH_GOAL);
    } else {
        CHECK((int)r >= 0 && r < AW_N_REASONS);
        CHECK(after.accepted == before.accepted);
        for (int k = 0; k < AW_N_REASONS; k++) {
            CHECK(after.rejected[k] == before.rejected[k] + (k == (int)r));
        }
        /* the wire check's verdict agrees with the link's */
        aw_reason_t w = aw_check(lcm_link_channel_type(ch), buf, len, NULL);
        CHECK(r == w || (w == AW_OK && (r == AW_OUT_OF_RANGE || r == AW_BAD_STRING || r == AW_QUEUE_FULL)));
        CHECK(r != AW_QUEUE_FULL || expect_full);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > (1 << 16)) {
        return 0;
    }
    unsigned sel = data[0];
    int len = (int)size - 1;
    /* a private copy of exactly len bytes, so a decoder that reads past it hits ASan's redzone */
    uint8_t *copy = malloc(len > 0 ? (size_t)len : 1);
    CHECK(copy != NULL);
    memcpy(copy, data + 1, (size_t)len);
    unsigned ch = sel % 16u;
    if (ch < LCM_CH_COUNT) {
        const aw_type_t *t = lcm_link_channel_type((lcm_link_channel_t)ch);
        if (aw_check(t, copy, len, NULL) == AW_OK) {
            check_roundtrip(t, copy, len);
        }
        if (sel & 16u) {
            for (int i = 0; i < RX_SLOTS; i++) {
                inject_one((lcm_link_channel_t)ch, copy, len, 0);
            }
        }
        inject_one((lcm_link_channel_t)ch, copy, len, (sel & 16u) != 0);
        lcm_link_rx_msg_t m;
        int popped = 0;
        while (lcm_link_rx_pop(link_, &m)) {
            CHECK((unsigned)m.channel == ch);
            check_queued(&m);
            CHECK(++popped <= RX_SLOTS);
        }
    } else {
        const aw_type_t *t = type_of_selector(sel);
        void *msg = calloc(1, t->struct_size);
        CHECK(msg != NULL);
        aw_error_t err;
        aw_reason_t r = aw_decode(t, copy, len, msg, &err);
        CHECK(r == AW_OK || ((int)r >= 0 && r < AW_N_REASONS && r != AW_QUEUE_FULL));
        CHECK(err.reason == r && memchr(err.field, 0, sizeof err.field) != NULL);
        if (r == AW_OK) {
            CHECK(len <= t->max_size);
            if (devnull_) {
                CHECK(aw_csv_row(devnull_, t, copy, len) == 0);
            }
            t->decode_cleanup(msg);
            check_roundtrip(t, copy, len);
        }
        free(msg);
    }
    free(copy);
    return 0;
}
