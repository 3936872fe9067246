/*
 * tests/lcm/test_lcm_link.c - armlcm_wire (bounded checker, CSV, random) and
 * lcm_link's queues and inbound validation, offline (no network: the link
 * is opened without a URL and fed through lcm_link_inject, the function the
 * LCM receive thread calls).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lcm_link.h"
#include "lcmtypes/armlcm_wire.h"

#define BUF_MAX 70000

static unsigned char buf[BUF_MAX], buf2[BUF_MAX];

/* ---- helpers ---------------------------------------------------------------- */

static void pose_identity(armlcm_pose_t *p, double x, double y, double z)
{
    p->position_m[0] = x;
    p->position_m[1] = y;
    p->position_m[2] = z;
    p->quat_wxyz[0] = 1;
    p->quat_wxyz[1] = p->quat_wxyz[2] = p->quat_wxyz[3] = 0;
}

static armlcm_cartesian_goal_t valid_goal(void)
{
    armlcm_cartesian_goal_t g;
    memset(&g, 0, sizeof g);
    g.utime = 123;
    g.goal_id = 7;
    g.kind = ARMLCM_CARTESIAN_GOAL_T_KIND_LINE;
    g.frame = ARMLCM_CARTESIAN_GOAL_T_FRAME_BASE;
    g.start_m[0] = 0.52;
    g.start_m[1] = 0.30;
    g.start_m[2] = 0.67;
    pose_identity(&g.target, -0.01, 0.25, 0.09);
    g.speed_m_s = 0.5;
    g.loop = ARMLCM_CARTESIAN_GOAL_T_LOOP_CLOSED;
    g.fixed_joint = 2;
    g.policy = ARMLCM_CARTESIAN_GOAL_T_POLICY_FIXED;
    return g;
}

static int encode_goal(const armlcm_cartesian_goal_t *g, unsigned char *out)
{
    int n = armlcm_cartesian_goal_t_encoded_size(g);
    assert_int_equal(armlcm_cartesian_goal_t_encode(out, 0, BUF_MAX, g), n);
    return n;
}

static int encode_valid(lcm_link_channel_t ch, unsigned char *out, int variant)
{
    switch (ch) {
    case LCM_CH_GOAL: {
        armlcm_cartesian_goal_t g = valid_goal();
        g.goal_id = 100 + variant;
        return encode_goal(&g, out);
    }
    case LCM_CH_OPERATOR_CMD: {
        armlcm_operator_command_t c = {.utime = 5, .seq = variant, .command = ARMLCM_OPERATOR_COMMAND_T_CMD_ENABLE,
                                       .source = (char *)(uintptr_t)"test"};
        return armlcm_operator_command_t_encode(out, 0, BUF_MAX, &c);
    }
    case LCM_CH_SCENE: {
        armlcm_obstacle_t o[2];
        armlcm_scene_t s = {.utime = 9, .scene_id = variant, .n_obstacles = 2, .obstacles = o};
        memset(o, 0, sizeof o);
        o[0].id = 1;
        o[0].shape = ARMLCM_OBSTACLE_T_SHAPE_BOX;
        pose_identity(&o[0].pose, 0.5, 0, 0.2);
        o[0].size_m[0] = o[0].size_m[1] = o[0].size_m[2] = 0.1;
        o[1].id = 2;
        o[1].kind = ARMLCM_OBSTACLE_T_KIND_DEBRIS;
        o[1].shape = ARMLCM_OBSTACLE_T_SHAPE_SPHERE;
        pose_identity(&o[1].pose, 0.4, 0.2, 0.2);
        o[1].size_m[0] = 0.05;
        o[1].mass_kg = 0.3;
        return armlcm_scene_t_encode(out, 0, BUF_MAX, &s);
    }
    case LCM_CH_PELVIS_CMD: {
        armlcm_pelvis_command_t p;
        memset(&p, 0, sizeof p);
        p.command_id = variant;
        p.mode = ARMLCM_PELVIS_COMMAND_T_MODE_TARGET;
        pose_identity(&p.target, 0, 0, 0.8);
        p.max_speed_m_s = 0.1;
        p.max_angular_speed_rad_s = 0.2;
        return armlcm_pelvis_command_t_encode(out, 0, BUF_MAX, &p);
    }
    default:
        fail_msg("not an inbound channel");
    }
    return -1;
}

/* Offset of the first double of a message (for NaN injection): found by the schema walk. */
static void put_nan_at(unsigned char *b, int off)
{
    uint64_t u;
    double d = NAN;
    int i;
    memcpy(&u, &d, sizeof u);
    for (i = 7; i >= 0; i--) {
        b[off + i] = (unsigned char)(u & 0xff);
        u >>= 8;
    }
}

/* ---- armlcm_wire ------------------------------------------------------------- */

/* Every type: random valid messages pass the check, decode, re-encode to the same bytes. */
static void test_every_type_random_roundtrip(void **state)
{
    aw_rng_t rng = {42};
    int i, k;
    (void)state;
    assert_true(armlcm_n_types >= 20);
    for (i = 0; i < armlcm_n_types; i++) {
        const aw_type_t *t = &armlcm_types[i];
        for (k = 0; k < 20; k++) {
            void *msg = calloc(1, t->struct_size);
            aw_error_t err;
            int n = aw_random(t, &rng, buf, BUF_MAX);
            assert_true(n > 8);
            assert_true(n <= t->max_size);
            if (aw_check(t, buf, n, &err) != AW_OK) {
                fail_msg("%s: random message rejected: %s at %s", t->name, aw_reason_name(err.reason), err.field);
            }
            assert_int_equal(aw_decode(t, buf, n, msg, NULL), AW_OK);
            assert_int_equal(t->encoded_size(msg), n);
            assert_int_equal(t->encode(buf2, 0, BUF_MAX, msg), n);
            assert_memory_equal(buf, buf2, (size_t)n);
            t->decode_cleanup(msg);
            free(msg);
        }
        assert_ptr_equal(aw_type_by_hash(t->get_hash()), t);
        assert_ptr_equal(aw_type_by_name(t->name), t);
    }
}

/* Every proper prefix of a valid message is truncated; a trailing byte is oversized. */
static void test_truncated_and_trailing(void **state)
{
    aw_rng_t rng = {7};
    int i, len;
    (void)state;
    for (i = 0; i < armlcm_n_types; i++) {
        const aw_type_t *t = &armlcm_types[i];
        int n = aw_random(t, &rng, buf, BUF_MAX);
        for (len = 0; len < n; len++) {
            aw_reason_t r = aw_check(t, buf, len, NULL);
            if (r != AW_TRUNCATED) {
                fail_msg("%s: prefix %d of %d gave %s", t->name, len, n, aw_reason_name(r));
            }
        }
        buf[n] = 0;
        assert_int_equal(aw_check(t, buf, n + 1, NULL), AW_OVERSIZED);
        assert_int_equal(aw_check(t, buf, t->max_size + 1, NULL), AW_OVERSIZED);
    }
}

/* Another type's message is WRONG_TYPE, random bytes FINGERPRINT; random
 * bytes behind the right fingerprint never decode unchecked (ASan watches). */
static void test_wrong_type_and_random_bytes(void **state)
{
    aw_rng_t rng = {99};
    int i, k, accepted = 0;
    (void)state;
    for (i = 0; i < armlcm_n_types; i++) {
        const aw_type_t *t = &armlcm_types[i];
        const aw_type_t *other = &armlcm_types[(i + 1) % armlcm_n_types];
        int n = aw_random(other, &rng, buf, BUF_MAX);
        assert_int_equal(aw_check(t, buf, n, NULL), AW_WRONG_TYPE);
        for (k = 0; k < 200; k++) {
            int len = 8 + (int)(rng.s % 600u), j;
            for (j = 0; j < len; j++) {
                buf[j] = (unsigned char)(((rng.s = rng.s * 6364136223846793005ull + 1442695040888963407ull) >> 56));
            }
            assert_int_equal(aw_check(t, buf, len, NULL), AW_FINGERPRINT);
            /* the right fingerprint over random bytes: checked, decoded only if it passes */
            n = aw_random(t, &rng, buf2, BUF_MAX);
            memcpy(buf, buf2, 8);
            if (aw_check(t, buf, len, NULL) == AW_OK) {
                void *msg = calloc(1, t->struct_size);
                assert_int_equal(t->decode(buf, 0, len, msg), len);
                t->decode_cleanup(msg);
                free(msg);
                accepted++;
            }
        }
    }
    (void)accepted;
}

static void test_specific_reasons(void **state)
{
    armlcm_cartesian_goal_t g = valid_goal();
    const aw_type_t *tg = aw_type_by_name("cartesian_goal_t");
    const aw_type_t *tj = aw_type_by_name("armlcm.joint_state_t");
    const aw_type_t *to = aw_type_by_name("operator_command_t");
    aw_error_t err;
    double q[16] = {0};
    armlcm_joint_state_t js = {.utime = 1, .cycle = 2, .n_joints = 16, .position_rad = q, .velocity_rad_s = q,
                               .torque_nm = q};
    armlcm_operator_command_t oc = {.utime = 1, .seq = 1, .command = ARMLCM_OPERATOR_COMMAND_T_CMD_HOME,
                                    .source = (char *)(uintptr_t)"abc"};
    int n, off_count;
    (void)state;
    assert_non_null(tg);
    assert_non_null(tj);

    /* NaN in the speed */
    g.speed_m_s = NAN;
    n = encode_goal(&g, buf);
    assert_int_equal(aw_check(tg, buf, n, &err), AW_NONFINITE);
    assert_string_equal(err.field, "speed_m_s");
    /* +inf in a nested pose */
    g = valid_goal();
    g.target.position_m[1] = INFINITY;
    n = encode_goal(&g, buf);
    assert_int_equal(aw_check(tg, buf, n, &err), AW_NONFINITE);
    assert_string_equal(err.field, "target.position_m[1]");
    /* unknown enum */
    g = valid_goal();
    g.policy = 42;
    n = encode_goal(&g, buf);
    assert_int_equal(aw_check(tg, buf, n, &err), AW_BAD_ENUM);
    assert_string_equal(err.field, "policy");
    /* documented range: fixed_joint in [-1, 15] */
    g = valid_goal();
    g.fixed_joint = 16;
    n = encode_goal(&g, buf);
    assert_int_equal(aw_check(tg, buf, n, &err), AW_OUT_OF_RANGE);

    /* counts: 16 is the maximum, 17 and -1 are bad (patched on the wire: the encoder would read past q) */
    n = armlcm_joint_state_t_encode(buf, 0, BUF_MAX, &js);
    assert_int_equal(aw_check(tj, buf, n, NULL), AW_OK);
    off_count = 8 + 8 + 8;
    buf[off_count] = 17;
    assert_int_equal(aw_check(tj, buf, n, &err), AW_BAD_COUNT);
    assert_string_equal(err.field, "n_joints");
    buf[off_count] = 0xff; /* -1 */
    assert_int_equal(aw_check(tj, buf, n, NULL), AW_BAD_COUNT);

    /* strings: no terminator, zero length, longer than AW_STRING_MAX */
    n = armlcm_operator_command_t_encode(buf, 0, BUF_MAX, &oc);
    assert_int_equal(aw_check(to, buf, n, NULL), AW_OK);
    buf[n - 1] = 'x';
    assert_int_equal(aw_check(to, buf, n, NULL), AW_BAD_STRING);
    n = armlcm_operator_command_t_encode(buf, 0, BUF_MAX, &oc);
    buf[n - 2] = 0; /* interior NUL */
    assert_int_equal(aw_check(to, buf, n, NULL), AW_BAD_STRING);
    memset(buf + n - 8, 0, 4);
    assert_int_equal(aw_check(to, buf, n, NULL), AW_BAD_STRING);
    buf[n - 8] = 0x7f; /* huge length: rejected before any allocation */
    assert_int_equal(aw_check(to, buf, n, NULL), AW_BAD_STRING);
}

/* CSV: a header with one column per leaf at the maxima, rows padded to it. */
static void test_csv_columns(void **state)
{
    const aw_type_t *tj = aw_type_by_name("joint_state_t");
    double q[3] = {0.1, -0.2, 0.30000000000000004};
    armlcm_joint_state_t js = {.utime = 11, .cycle = 12, .n_joints = 3, .position_rad = q, .velocity_rad_s = q,
                               .torque_nm = q};
    char *text = NULL;
    size_t size = 0;
    FILE *f;
    int n, commas = 0;
    (void)state;
    n = armlcm_joint_state_t_encode(buf, 0, BUF_MAX, &js);
    f = open_memstream(&text, &size);
    aw_csv_header(f, tj);
    fputc('\n', f);
    assert_int_equal(aw_csv_row(f, tj, buf, n), 0);
    fclose(f);
    assert_true(strncmp(text, "utime,cycle,n_joints,position_rad_0,", 36) == 0);
    assert_non_null(strstr(text, "\n11,12,3,0.10000000000000001,-0.20000000000000001,0.30000000000000004,,,"));
    for (char *p = strchr(text, '\n'); *p; p++) {
        commas += *p == ',';
    }
    assert_int_equal(commas, tj->schema->n_columns - 1);
    assert_int_equal(tj->schema->n_columns, 3 + 3 * 16);
    free(text);
}

/* ---- lcm_link offline ----------------------------------------------------------- */

static lcm_link_t *open_offline(int rx_slots, int tx_slots)
{
    lcm_link_config_t c;
    lcm_link_t *L = NULL;
    lcm_link_config_default(&c);
    c.url[0] = '\0';
    c.rx_queue_slots = rx_slots;
    c.tx_queue_slots = tx_slots;
    assert_int_equal(lcm_link_open(&L, &c), LCM_LINK_OK);
    return L;
}

static const lcm_link_channel_t inbound[] = {LCM_CH_GOAL, LCM_CH_OPERATOR_CMD, LCM_CH_SCENE, LCM_CH_PELVIS_CMD};

/* Malformed input on every subscribed channel is rejected, counted by reason,
 * and nothing reaches the control thread; a valid message then does. */
static void test_link_rejects_and_counts(void **state)
{
    lcm_link_t *L = open_offline(8, 8);
    aw_rng_t rng = {3};
    size_t c;
    (void)state;
    for (c = 0; c < sizeof inbound / sizeof inbound[0]; c++) {
        lcm_link_channel_t ch = inbound[c];
        const char *name = lcm_link_channel_name(ch);
        const aw_type_t *other = aw_type_by_name(ch == LCM_CH_GOAL ? "joint_state_t" : "cartesian_goal_t");
        lcm_link_channel_counts_t cc;
        lcm_link_rx_msg_t m;
        int n = encode_valid(ch, buf, 1), j, off;
        aw_error_t err;

        assert_int_equal(lcm_link_inject(L, name, buf, n / 2), AW_TRUNCATED);
        assert_int_equal(lcm_link_inject(L, name, buf, 4), AW_TRUNCATED);
        assert_int_equal(lcm_link_inject(L, name, NULL, 0), AW_TRUNCATED);
        j = aw_random(other, &rng, buf2, BUF_MAX);
        assert_int_equal(lcm_link_inject(L, name, buf2, j), AW_WRONG_TYPE);
        for (j = 0; j < 64; j++) {
            buf2[j] = (unsigned char)(j * 37 + 11);
        }
        assert_int_equal(lcm_link_inject(L, name, buf2, 64), AW_FINGERPRINT);
        memcpy(buf2, buf, (size_t)n);
        memset(buf2 + n, 0, 66000 - (size_t)n);
        assert_int_equal(lcm_link_inject(L, name, buf2, 66000), AW_OVERSIZED);
        assert_int_equal(lcm_link_inject(L, name, buf2, n + 1), AW_OVERSIZED);
        /* NaN: the first double after the fingerprint and utime (every inbound type has one) */
        memcpy(buf2, buf, (size_t)n);
        off = -1;
        for (j = 8; j + 8 <= n && off < 0; j++) {
            memcpy(buf2, buf, (size_t)n);
            put_nan_at(buf2, j);
            if (aw_check(lcm_link_channel_type(ch), buf2, n, &err) == AW_NONFINITE) {
                off = j;
            }
        }
        if (ch == LCM_CH_OPERATOR_CMD) {
            assert_true(off < 0); /* the only inbound type without a floating-point field */
        } else {
            assert_true(off > 0);
            assert_int_equal(lcm_link_inject(L, name, buf2, n), AW_NONFINITE);
        }

        assert_false(lcm_link_rx_pop(L, &m)); /* nothing else changed */
        lcm_link_channel_counts(L, ch, &cc);
        assert_int_equal(cc.received, ch == LCM_CH_OPERATOR_CMD ? 7 : 8);
        assert_int_equal(cc.accepted, 0);
        assert_int_equal(cc.rejected[AW_TRUNCATED], 3);
        assert_int_equal(cc.rejected[AW_WRONG_TYPE], 1);
        assert_int_equal(cc.rejected[AW_FINGERPRINT], 1);
        assert_int_equal(cc.rejected[AW_OVERSIZED], 2);
        assert_int_equal(cc.rejected[AW_NONFINITE], ch == LCM_CH_OPERATOR_CMD ? 0 : 1);

        assert_int_equal(lcm_link_inject(L, name, buf, n), AW_OK);
        assert_true(lcm_link_rx_pop(L, &m));
        assert_int_equal(m.channel, ch);
        assert_false(lcm_link_rx_pop(L, &m));
    }
    {
        armlcm_lcm_link_stats_t st;
        lcm_link_stats_buf_t sb;
        lcm_link_fill_stats(L, &st, &sb);
        assert_int_equal(st.n_channels, 4);
        assert_string_equal(st.channels[0].channel, "ARM_GOAL");
        assert_int_equal(st.channels[0].rejected_total, 8);
        assert_int_equal(st.channels[0].accepted, 1);
        assert_int_equal(st.channels[2].rejected[ARMLCM_LCM_CHANNEL_STATS_T_REASON_OVERSIZED], 2);
    }
    /* a channel nobody subscribed is ignored and not counted */
    assert_int_equal(lcm_link_inject(L, "SOMETHING_ELSE", buf, 3), AW_OK);
    lcm_link_close(L);
}

/* Semantic checks: what the wire check cannot know. */
static void test_link_semantic(void **state)
{
    lcm_link_t *L = open_offline(4, 4);
    lcm_link_config_t c;
    armlcm_cartesian_goal_t g;
    lcm_link_rx_msg_t m;
    lcm_link_channel_counts_t cc;
    int n;
    (void)state;
    lcm_link_config_default(&c);
    /* a goal's meaning is the controller's intake, with every goal's limits (goal_config.h,
     * tests/app/test_ctl_goal.c): the link passes a non-unit quaternion, 3 m/s, 0 m/s, fixed joint 7
     * and a sine without a period as they are, and refuses only what the wire rules refuse */
    {
        static const struct {
            double quat_w, speed_m_s, sine_period_s;
            int8_t fixed_joint, policy;
        } meaning[] = {
            {0.5, 0.5, 0, 2, ARMLCM_CARTESIAN_GOAL_T_POLICY_FIXED},
            {1, 3.0, 0, 2, ARMLCM_CARTESIAN_GOAL_T_POLICY_FIXED},
            {1, 0.0, 0, 2, ARMLCM_CARTESIAN_GOAL_T_POLICY_FIXED},
            {1, 0.5, 0, 7, ARMLCM_CARTESIAN_GOAL_T_POLICY_FIXED},
            {1, 0.5, 0, 2, ARMLCM_CARTESIAN_GOAL_T_POLICY_SINE},
        };
        for (unsigned k = 0; k < sizeof meaning / sizeof meaning[0]; k++) {
            g = valid_goal();
            g.target.quat_wxyz[0] = meaning[k].quat_w;
            g.speed_m_s = meaning[k].speed_m_s;
            g.fixed_joint = meaning[k].fixed_joint;
            g.policy = meaning[k].policy;
            n = encode_goal(&g, buf);
            assert_int_equal(lcm_link_inject(L, "ARM_GOAL", buf, n), AW_OK);
            assert_true(lcm_link_rx_pop(L, &m));
            assert_true(m.u.goal.speed_m_s == meaning[k].speed_m_s);
            assert_true(m.u.goal.target.quat_wxyz[0] == meaning[k].quat_w);
        }
    }
    g = valid_goal();
    g.speed_m_s = NAN;
    n = encode_goal(&g, buf);
    assert_int_equal(lcm_link_inject(L, "ARM_GOAL", buf, n), AW_NONFINITE);
    g = valid_goal();
    g.policy = 9; /* no such policy */
    n = encode_goal(&g, buf);
    assert_int_equal(lcm_link_inject(L, "ARM_GOAL", buf, n), AW_BAD_ENUM);
    g = valid_goal();
    g.policy = ARMLCM_CARTESIAN_GOAL_T_POLICY_SINE;
    g.sine_period_s = 4;
    g.sine_amplitude_rad = 0.3;
    n = encode_goal(&g, buf);
    assert_int_equal(lcm_link_inject(L, "ARM_GOAL", buf, n), AW_OK);
    assert_true(lcm_link_rx_pop(L, &m));
    assert_int_equal(m.u.goal.goal_id, 7);
    assert_true(fabs(m.u.goal.sine_period_s - 4) == 0);
    assert_true(fabs(m.u.goal.start_m[0] - 0.52) == 0);
    lcm_link_channel_counts(L, LCM_CH_GOAL, &cc);
    assert_int_equal(cc.rejected[AW_NONFINITE], 1);
    assert_int_equal(cc.rejected[AW_BAD_ENUM], 1);
    assert_int_equal(cc.rejected[AW_OUT_OF_RANGE], 0);
    {
        /* duplicate obstacle ids, zero size */
        armlcm_obstacle_t o[2];
        armlcm_scene_t s = {.n_obstacles = 2, .obstacles = o};
        memset(o, 0, sizeof o);
        o[0].id = o[1].id = 3;
        o[0].pose.quat_wxyz[0] = o[1].pose.quat_wxyz[0] = 1;
        o[0].size_m[0] = o[1].size_m[0] = 0.1;
        o[0].shape = o[1].shape = ARMLCM_OBSTACLE_T_SHAPE_SPHERE;
        assert_int_equal(lcm_link_check_scene(&s), AW_OUT_OF_RANGE);
        o[1].id = 4;
        assert_int_equal(lcm_link_check_scene(&s), AW_OK);
        o[1].shape = ARMLCM_OBSTACLE_T_SHAPE_BOX;
        assert_int_equal(lcm_link_check_scene(&s), AW_OUT_OF_RANGE);
    }
    {
        armlcm_pelvis_command_t p;
        memset(&p, 0, sizeof p);
        p.mode = ARMLCM_PELVIS_COMMAND_T_MODE_TARGET;
        p.target.quat_wxyz[0] = 1;
        p.max_speed_m_s = 0.6; /* over 0.5 */
        assert_int_equal(lcm_link_check_pelvis(&c, &p), AW_OUT_OF_RANGE);
        p.max_speed_m_s = 0.2;
        assert_int_equal(lcm_link_check_pelvis(&c, &p), AW_OK);
    }
    lcm_link_close(L);
}

/* Full queues drop and count, never block. */
static void test_link_queues_full(void **state)
{
    lcm_link_t *L = open_offline(2, 3);
    lcm_link_rx_msg_t m;
    lcm_link_tx_counts_t tc;
    lcm_link_channel_counts_t cc;
    double q[7] = {0};
    armlcm_joint_state_t js = {.n_joints = 7, .position_rad = q, .velocity_rad_s = q, .torque_nm = q};
    int n = encode_valid(LCM_CH_OPERATOR_CMD, buf, 1), i;
    (void)state;
    assert_int_equal(lcm_link_inject(L, "ARM_OPERATOR_CMD", buf, n), AW_OK);
    assert_int_equal(lcm_link_inject(L, "ARM_OPERATOR_CMD", buf, n), AW_OK);
    assert_int_equal(lcm_link_inject(L, "ARM_OPERATOR_CMD", buf, n), AW_QUEUE_FULL);
    lcm_link_channel_counts(L, LCM_CH_OPERATOR_CMD, &cc);
    assert_int_equal(cc.rejected[AW_QUEUE_FULL], 1);
    assert_true(lcm_link_rx_pop(L, &m));
    assert_string_equal(m.u.op.source, "test");
    assert_int_equal(m.u.op.command, ARMLCM_OPERATOR_COMMAND_T_CMD_ENABLE);
    assert_true(lcm_link_rx_pop(L, &m));
    assert_false(lcm_link_rx_pop(L, &m));
    /* offline: no publisher drains the tx ring */
    for (i = 0; i < 3; i++) {
        assert_int_equal(lcm_link_post_joint_state(L, &js), LCM_LINK_OK);
    }
    assert_int_equal(lcm_link_post_joint_state(L, &js), LCM_LINK_ERR_FULL);
    assert_int_equal(lcm_link_post_joint_state(L, &js), LCM_LINK_ERR_FULL);
    lcm_link_tx_counts(L, &tc);
    assert_int_equal(tc.tx_posted, 3);
    assert_int_equal(tc.tx_dropped_full, 2);
    assert_int_equal(tc.rx_dropped_full, 1);
    lcm_link_close(L);
}

static void test_config(void **state)
{
    lcm_link_config_t c;
    lcm_link_t *L;
    char msg[128];
    (void)state;
    setenv("LCM_DEFAULT_URL", "udpm://239.255.76.68:7668?ttl=0", 1);
    lcm_link_config_default(&c);
    assert_string_equal(c.url, "udpm://239.255.76.68:7668?ttl=0");
    unsetenv("LCM_DEFAULT_URL");
    lcm_link_config_default(&c);
    assert_string_equal(c.url, LCM_LINK_DEFAULT_URL);
    assert_int_equal(lcm_link_config_key(&c, "status_rate_hz", "100", msg, sizeof msg), 0);
    assert_true(c.status_rate_hz == 100);
    assert_int_equal(lcm_link_config_key(&c, "status_rate_hz", "fast", msg, sizeof msg), -1);
    assert_int_equal(lcm_link_config_key(&c, "tx_queue_slots", "0", msg, sizeof msg), -1);
    assert_int_equal(lcm_link_config_key(&c, "tx_queue_slots", "128", msg, sizeof msg), 0);
    assert_int_equal(c.tx_queue_slots, 128);
    assert_int_equal(lcm_link_config_key(&c, "joint_state_decimation", "2.5", msg, sizeof msg), -1);
    assert_int_equal(lcm_link_config_key(&c, "max_pelvis_speed_m_s", "0.25", msg, sizeof msg), 0);
    assert_true(c.max_pelvis_speed_m_s == 0.25);
    /* the goal's speed limit is the controller file's [goal] (goal_config.h), not the link's */
    assert_int_equal(lcm_link_config_key(&c, "max_goal_speed_m_s", "1.5", msg, sizeof msg), -1);
    assert_int_equal(lcm_link_config_key(&c, "bogus", "1", msg, sizeof msg), -1);
    assert_string_equal(msg, "unknown key");
    /* decimation: 500 Hz control, 100 Hz status -> every 5th cycle */
    c.url[0] = '\0';
    assert_int_equal(lcm_link_open(&L, &c), LCM_LINK_OK);
    assert_int_equal(lcm_link_status_decimation(L), 5);
    assert_true(lcm_link_status_due(L, 10));
    assert_false(lcm_link_status_due(L, 11));
    lcm_link_close(L);
    c.status_rate_hz = 1000; /* faster than the loop */
    assert_int_equal(lcm_link_open(&L, &c), LCM_LINK_ERR_ARG);
    assert_string_equal(lcm_link_channel_name(LCM_CH_STATUS), "ARM_STATUS");
    assert_int_equal(lcm_link_channel_by_name("ARM_SCENE"), LCM_CH_SCENE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_type_random_roundtrip),
        cmocka_unit_test(test_truncated_and_trailing),
        cmocka_unit_test(test_wrong_type_and_random_bytes),
        cmocka_unit_test(test_specific_reasons),
        cmocka_unit_test(test_csv_columns),
        cmocka_unit_test(test_link_rejects_and_counts),
        cmocka_unit_test(test_link_semantic),
        cmocka_unit_test(test_link_queues_full),
        cmocka_unit_test(test_config),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
