/*
 * tests/lcm/net/test_lcm_net.c - armlcm and lcm_link through real LCM
 * (udpm, TTL 0). Run inside tools/netns-run (a private namespace with a
 * multicast route on lo); mk/lcm.mk registers it that way.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <lcm/lcm.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lcm_link.h"
#include "lcmtypes/armlcm_wire.h"

#define BUF_MAX 70000

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static const char *url(void) { return lcm_link_default_url(); }

/* ---- round trip of every type --------------------------------------------------- */

typedef struct {
    unsigned char data[BUF_MAX];
    int len;
    int got;
    char channel[64];
} capture_t;

static void on_capture(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    capture_t *c = user;
    if (rbuf->data_size <= sizeof c->data) {
        memcpy(c->data, rbuf->data, rbuf->data_size);
        c->len = (int)rbuf->data_size;
        snprintf(c->channel, sizeof c->channel, "%s", channel);
        c->got++;
    }
}

static void test_roundtrip_every_type(void **state)
{
    static capture_t cap;
    static unsigned char msgbuf[BUF_MAX], re[BUF_MAX];
    lcm_t *pub = lcm_create(url()), *sub = lcm_create(url());
    aw_rng_t rng = {2024};
    int i, k;
    (void)state;
    assert_non_null(pub);
    assert_non_null(sub);
    lcm_subscribe(sub, "RT_.*", on_capture, &cap);
    for (i = 0; i < armlcm_n_types; i++) {
        const aw_type_t *t = &armlcm_types[i];
        for (k = 0; k < 3; k++) {
            char ch[64];
            void *msg = calloc(1, t->struct_size);
            int n = aw_random(t, &rng, msgbuf, BUF_MAX), tries;
            assert_true(n > 0);
            /* publish with the generated encoder from a decoded struct, the way a program would */
            assert_int_equal(t->decode(msgbuf, 0, n, msg), n);
            assert_int_equal(t->encode(re, 0, BUF_MAX, msg), n);
            snprintf(ch, sizeof ch, "RT_%s", t->schema->name);
            cap.got = 0;
            assert_int_equal(lcm_publish(pub, ch, re, (unsigned)n), 0);
            for (tries = 0; tries < 40 && !cap.got; tries++) {
                lcm_handle_timeout(sub, 50);
            }
            assert_int_equal(cap.got, 1);
            assert_string_equal(cap.channel, ch);
            assert_int_equal(cap.len, n);
            assert_int_equal(aw_check(t, cap.data, cap.len, NULL), AW_OK);
            assert_memory_equal(cap.data, msgbuf, (size_t)n);
            t->decode_cleanup(msg);
            free(msg);
        }
    }
    lcm_destroy(pub);
    lcm_destroy(sub);
}

/* ---- status publisher rate ------------------------------------------------------- */

typedef struct {
    int n_status, n_joint;
    int64_t first_us, last_us;
    int64_t first_cycle, last_cycle;
    int fields_ok;
    int64_t last_js_cycle;
    int js_in_order;
} rate_t;

static void on_status(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rate_t *r = user;
    armlcm_controller_status_t st;
    (void)channel;
    if (aw_decode(aw_type_by_name("controller_status_t"), rbuf->data, (int)rbuf->data_size, &st, NULL) != AW_OK) {
        return;
    }
    if (r->n_status == 0) {
        r->first_us = mono_us();
        r->first_cycle = st.cycle;
    }
    r->last_us = mono_us();
    r->last_cycle = st.cycle;
    r->n_status++;
    r->fields_ok += strcmp(st.robot, "wam7") == 0 && st.state == ARMLCM_CONTROLLER_STATUS_T_STATE_ACTIVE &&
                    st.strategy.n_strategies == 6 && fabs(st.strategy.blend_weight[2] - 0.25) < 1e-12 &&
                    st.strategy.active_strategy == ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_MJAC &&
                    fabs(st.timing.period_target_us - 2000) < 1e-9 && st.timing.cycles == st.cycle &&
                    st.lcm.n_channels == 4 && strcmp(st.lcm.channels[0].channel, "ARM_GOAL") == 0 &&
                    st.singularity.singularity_class == ARMLCM_SINGULARITY_T_CLASS_ESCAPABLE &&
                    fabs(st.singularity.manipulability - 0.01 * (double)(st.cycle % 7)) < 1e-12;
    armlcm_controller_status_t_decode_cleanup(&st);
}

static void on_joint(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    rate_t *r = user;
    armlcm_joint_state_t js;
    (void)channel;
    if (aw_decode(aw_type_by_name("joint_state_t"), rbuf->data, (int)rbuf->data_size, &js, NULL) != AW_OK) {
        return;
    }
    r->js_in_order += js.cycle == r->last_js_cycle + 1 && js.n_joints == 7 &&
                      js.position_rad[3] == sin(0.01 * (double)js.cycle + 3);
    r->last_js_cycle = js.cycle;
    r->n_joint++;
    armlcm_joint_state_t_decode_cleanup(&js);
}

typedef struct {
    lcm_t *lcm;
    atomic_int stop;
} handler_t;

static void *handle_main(void *arg)
{
    handler_t *h = arg;
    while (!atomic_load(&h->stop)) {
        lcm_handle_timeout(h->lcm, 20);
    }
    return NULL;
}

/* A fake 500 Hz control loop posts status when due and joint state every
 * cycle; a subscriber sees 50 Hz status with the fields filled and every
 * joint state, in order. */
static void test_status_rate(void **state)
{
    static rate_t r;
    lcm_link_config_t c;
    lcm_link_t *L;
    handler_t h;
    pthread_t th;
    lcm_link_tx_counts_t tc;
    struct timespec next;
    const int cycles = 500;
    int64_t cyc;
    double q[7], qd[7] = {0}, tau[7] = {0}, w[6] = {0.1, 0.1, 0.25, 0.45, 0.05, 0.05};
    int sent_status = 0, j;
    (void)state;
    memset(&r, 0, sizeof r);
    r.last_js_cycle = -1;
    h.lcm = lcm_create(url());
    assert_non_null(h.lcm);
    atomic_init(&h.stop, 0);
    lcm_subscribe(h.lcm, "ARM_STATUS", on_status, &r);
    lcm_subscribe(h.lcm, "ARM_JOINT_STATE", on_joint, &r);
    assert_int_equal(pthread_create(&th, NULL, handle_main, &h), 0);

    lcm_link_config_default(&c);
    c.control_rate_hz = 500;
    c.status_rate_hz = 50;
    c.tx_queue_slots = 256;
    assert_int_equal(lcm_link_open(&L, &c), LCM_LINK_OK);
    assert_int_equal(lcm_link_status_decimation(L), 10);
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (cyc = 0; cyc < cycles; cyc++) {
        armlcm_joint_state_t js = {.utime = mono_us(), .cycle = cyc, .n_joints = 7, .position_rad = q,
                                   .velocity_rad_s = qd, .torque_nm = tau};
        for (j = 0; j < 7; j++) {
            q[j] = sin(0.01 * (double)cyc + j);
        }
        if (lcm_link_joint_state_due(L, cyc)) {
            assert_int_equal(lcm_link_post_joint_state(L, &js), LCM_LINK_OK);
        }
        if (lcm_link_status_due(L, cyc)) {
            armlcm_controller_status_t st;
            lcm_link_stats_buf_t sb;
            memset(&st, 0, sizeof st);
            st.utime = mono_us();
            st.cycle = cyc;
            st.robot = (char *)(uintptr_t)"wam7";
            st.state = ARMLCM_CONTROLLER_STATUS_T_STATE_ACTIVE;
            st.previous_state = ARMLCM_CONTROLLER_STATUS_T_STATE_HOLD;
            st.state_reason = (char *)(uintptr_t)"goal 3 accepted";
            st.goal_id = 3;
            st.strategy.active_strategy = ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_MJAC;
            st.strategy.n_strategies = 6;
            st.strategy.blend_weight = w;
            st.strategy.fixed_joint = 2;
            st.strategy.theta_pre_rad = 0.3;
            st.strategy.rule_fired = ARMLCM_STRATEGY_TELEMETRY_T_RULE_JOINT_LIMIT;
            st.strategy.rule_joint = 3;
            st.strategy.candidates_evaluated = 9;
            st.strategy.path_scaling = 1;
            st.singularity.singularity_class = ARMLCM_SINGULARITY_T_CLASS_ESCAPABLE;
            st.singularity.manipulability = 0.01 * (double)(cyc % 7);
            st.timing.period_target_us = 2000;
            st.timing.cycles = cyc;
            lcm_link_fill_stats(L, &st.lcm, &sb);
            assert_int_equal(lcm_link_post_status(L, &st), LCM_LINK_OK);
            sent_status++;
        }
        next.tv_nsec += 2000000;
        if (next.tv_nsec >= 1000000000) {
            next.tv_nsec -= 1000000000;
            next.tv_sec++;
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
    }
    assert_true(lcm_link_flush(L, 2000));
    lcm_link_tx_counts(L, &tc);
    lcm_link_close(L);
    {
        struct timespec ts = {0, 200000000};
        nanosleep(&ts, NULL);
    }
    atomic_store(&h.stop, 1);
    pthread_join(th, NULL);
    lcm_destroy(h.lcm);

    printf("status: sent %d received %d; joint state received %d of %d; posted %lld published %lld dropped %lld\n",
           sent_status, r.n_status, r.n_joint, cycles, (long long)tc.tx_posted, (long long)tc.tx_published,
           (long long)tc.tx_dropped_full);
    assert_int_equal(sent_status, cycles / 10);
    assert_int_equal(r.n_status, sent_status);
    assert_int_equal(r.fields_ok, r.n_status);
    assert_int_equal(r.n_joint, cycles);
    assert_int_equal(r.js_in_order, cycles);
    assert_int_equal(tc.tx_dropped_full, 0);
    assert_int_equal(tc.tx_errors, 0);
    {
        /* the arrival rate: 49 intervals of 20 ms (the loop's own clock), a loose bound for a busy CI host */
        double rate = (double)(r.n_status - 1) / ((double)(r.last_us - r.first_us) * 1e-6);
        printf("status rate at the subscriber: %.2f Hz (configured 50)\n", rate);
        assert_true(rate > 40 && rate < 60);
        assert_int_equal(r.last_cycle - r.first_cycle, (r.n_status - 1) * 10);
    }
}

/* ---- malformed input through LCM ---------------------------------------------------- */

static int valid_payload(lcm_link_channel_t ch, unsigned char *out)
{
    armlcm_pose_t p = {{0.5, 0.1, 0.3}, {1, 0, 0, 0}};
    switch (ch) {
    case LCM_CH_GOAL: {
        armlcm_cartesian_goal_t g;
        memset(&g, 0, sizeof g);
        g.goal_id = 41;
        g.kind = ARMLCM_CARTESIAN_GOAL_T_KIND_POSE;
        g.target = p;
        memcpy(g.start_m, p.position_m, sizeof g.start_m);
        g.speed_m_s = 0.1;
        g.fixed_joint = -1;
        return armlcm_cartesian_goal_t_encode(out, 0, BUF_MAX, &g);
    }
    case LCM_CH_OPERATOR_CMD: {
        armlcm_operator_command_t c = {.seq = 42, .command = ARMLCM_OPERATOR_COMMAND_T_CMD_ESTOP,
                                       .source = (char *)(uintptr_t)"net"};
        return armlcm_operator_command_t_encode(out, 0, BUF_MAX, &c);
    }
    case LCM_CH_SCENE: {
        armlcm_obstacle_t o;
        armlcm_scene_t s = {.scene_id = 43, .n_obstacles = 1, .obstacles = &o};
        memset(&o, 0, sizeof o);
        o.shape = ARMLCM_OBSTACLE_T_SHAPE_CYLINDER;
        o.pose = p;
        o.size_m[0] = 0.05;
        o.size_m[1] = 0.4;
        return armlcm_scene_t_encode(out, 0, BUF_MAX, &s);
    }
    case LCM_CH_PELVIS_CMD: {
        armlcm_pelvis_command_t pc;
        memset(&pc, 0, sizeof pc);
        pc.command_id = 44;
        pc.mode = ARMLCM_PELVIS_COMMAND_T_MODE_AUTO;
        pc.target = p;
        pc.max_speed_m_s = 0.05;
        return armlcm_pelvis_command_t_encode(out, 0, BUF_MAX, &pc);
    }
    default:
        return -1;
    }
}

/* Paced publishing: a burst of 60 kB datagrams would overflow the socket buffer. */
static void publish_paced(lcm_t *lcm, const char *ch, const void *data, unsigned len)
{
    struct timespec ts = {0, 5000000};
    assert_int_equal(lcm_publish(lcm, ch, data, len), 0);
    nanosleep(&ts, NULL);
}

static void test_malformed_through_lcm(void **state)
{
    static unsigned char good[BUF_MAX], bad[BUF_MAX];
    static const lcm_link_channel_t chans[] = {LCM_CH_GOAL, LCM_CH_OPERATOR_CMD, LCM_CH_SCENE, LCM_CH_PELVIS_CMD};
    lcm_link_config_t c;
    lcm_link_t *L;
    lcm_t *pub = lcm_create(url());
    aw_rng_t rng = {5};
    size_t k;
    int i, waited;
    (void)state;
    assert_non_null(pub);
    lcm_link_config_default(&c);
    assert_int_equal(lcm_link_open(&L, &c), LCM_LINK_OK);
    for (k = 0; k < 4; k++) {
        const char *name = lcm_link_channel_name(chans[k]);
        int n = valid_payload(chans[k], good), m;
        assert_true(n > 0);
        /* truncated */
        publish_paced(pub, name, good, (unsigned)(n - 3));
        /* wrong fingerprint: another type's valid message */
        m = aw_random(aw_type_by_name("fault_t"), &rng, bad, BUF_MAX);
        publish_paced(pub, name, bad, (unsigned)m);
        /* random bytes */
        for (i = 0; i < 300; i++) {
            bad[i] = (unsigned char)(rng.s = rng.s * 6364136223846793005ull + 1442695040888963407ull) >> 3;
        }
        publish_paced(pub, name, bad, 300);
        /* oversized: valid start, 60 kB of padding */
        memcpy(bad, good, (size_t)n);
        memset(bad + n, 0x55, 60000);
        publish_paced(pub, name, bad, (unsigned)(n + 60000));
        /* NaN: the last 8 bytes of goal/scene/pelvis are a double */
        if (chans[k] != LCM_CH_OPERATOR_CMD) {
            memcpy(bad, good, (size_t)n);
            memset(bad + n - 8, 0xff, 8);
            publish_paced(pub, name, bad, (unsigned)n);
        }
    }
    /* then one valid message per channel */
    for (k = 0; k < 4; k++) {
        int n = valid_payload(chans[k], good);
        publish_paced(pub, lcm_link_channel_name(chans[k]), good, (unsigned)n);
    }
    for (waited = 0; waited < 300; waited++) {
        lcm_link_channel_counts_t cc;
        int done = 1;
        for (k = 0; k < 4; k++) {
            lcm_link_channel_counts(L, chans[k], &cc);
            done &= cc.received == (chans[k] == LCM_CH_OPERATOR_CMD ? 5 : 6);
        }
        if (done) {
            break;
        }
        struct timespec ts = {0, 10000000};
        nanosleep(&ts, NULL);
    }
    for (k = 0; k < 4; k++) {
        lcm_link_channel_counts_t cc;
        int nan = chans[k] != LCM_CH_OPERATOR_CMD;
        lcm_link_channel_counts(L, chans[k], &cc);
        printf("%-18s received %lld accepted %lld truncated %lld fingerprint %lld wrong_type %lld oversized %lld "
               "nonfinite %lld\n",
               lcm_link_channel_name(chans[k]), (long long)cc.received, (long long)cc.accepted,
               (long long)cc.rejected[AW_TRUNCATED], (long long)cc.rejected[AW_FINGERPRINT],
               (long long)cc.rejected[AW_WRONG_TYPE], (long long)cc.rejected[AW_OVERSIZED],
               (long long)cc.rejected[AW_NONFINITE]);
        assert_int_equal(cc.received, 5 + nan);
        assert_int_equal(cc.accepted, 1);
        assert_int_equal(cc.rejected[AW_TRUNCATED], 1);
        assert_int_equal(cc.rejected[AW_WRONG_TYPE], 1);
        assert_int_equal(cc.rejected[AW_FINGERPRINT], 1);
        assert_int_equal(cc.rejected[AW_OVERSIZED], 1);
        assert_int_equal(cc.rejected[AW_NONFINITE], nan);
    }
    /* exactly the four valid messages reached the control thread, unchanged */
    {
        lcm_link_rx_msg_t m;
        int got = 0;
        while (lcm_link_rx_pop(L, &m)) {
            switch (m.channel) {
            case LCM_CH_GOAL:
                assert_int_equal(m.u.goal.goal_id, 41);
                assert_true(m.u.goal.speed_m_s == 0.1);
                break;
            case LCM_CH_OPERATOR_CMD:
                assert_int_equal(m.u.op.seq, 42);
                assert_string_equal(m.u.op.source, "net");
                break;
            case LCM_CH_SCENE:
                assert_int_equal(m.u.scene.scene_id, 43);
                assert_int_equal(m.u.scene.n_obstacles, 1);
                assert_true(m.u.scene.obstacles[0].size_m[1] == 0.4);
                break;
            case LCM_CH_PELVIS_CMD:
                assert_int_equal(m.u.pelvis.command_id, 44);
                break;
            default:
                fail_msg("unexpected channel %d", (int)m.channel);
            }
            got++;
        }
        assert_int_equal(got, 4);
    }
    {
        armlcm_lcm_link_stats_t st;
        lcm_link_stats_buf_t sb;
        lcm_link_fill_stats(L, &st, &sb);
        assert_int_equal(st.n_channels, 4);
        assert_int_equal(st.channels[1].rejected_total, 4); /* operator: no NaN case */
        assert_int_equal(st.channels[0].rejected_total, 5);
    }
    lcm_link_close(L);
    lcm_destroy(pub);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip_every_type),
        cmocka_unit_test(test_status_rate),
        cmocka_unit_test(test_malformed_through_lcm),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
