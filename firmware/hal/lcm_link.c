/* lcm_link.c - see lcm_link.h. */
#include "lcm_link.h"

#include <errno.h>
#include <lcm/lcm.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* ---- channels ----------------------------------------------------------- */

static const struct {
    const char *name;
    const char *type; /* armlcm type name */
} channel_table[LCM_CH_COUNT] = {
    [LCM_CH_STATUS] = {"ARM_STATUS", "controller_status_t"},
    [LCM_CH_JOINT_STATE] = {"ARM_JOINT_STATE", "joint_state_t"},
    [LCM_CH_JOINT_SETPOINT] = {"ARM_JOINT_SETPOINT", "joint_setpoint_t"},
    [LCM_CH_TRAJ_STATUS] = {"ARM_TRAJ_STATUS", "trajectory_status_t"},
    [LCM_CH_FAULT] = {"ARM_FAULT", "fault_t"},
    [LCM_CH_WHOLE_BODY] = {"ARM_WHOLE_BODY_STATUS", "whole_body_status_t"},
    [LCM_CH_GROUND_TRUTH] = {"SIM_GROUND_TRUTH", "sim_ground_truth_t"},
    [LCM_CH_GOAL] = {"ARM_GOAL", "cartesian_goal_t"},
    [LCM_CH_OPERATOR_CMD] = {"ARM_OPERATOR_CMD", "operator_command_t"},
    [LCM_CH_SCENE] = {"ARM_SCENE", "scene_t"},
    [LCM_CH_PELVIS_CMD] = {"ARM_PELVIS_CMD", "pelvis_command_t"},
};

const char *lcm_link_channel_name(lcm_link_channel_t ch)
{
    return ((int)ch >= 0 && ch < LCM_CH_COUNT) ? channel_table[ch].name : NULL;
}

lcm_link_channel_t lcm_link_channel_by_name(const char *name)
{
    int i;
    for (i = 0; name && i < LCM_CH_COUNT; i++) {
        if (strcmp(channel_table[i].name, name) == 0) {
            return (lcm_link_channel_t)i;
        }
    }
    return LCM_CH_COUNT;
}

const aw_type_t *lcm_link_channel_type(lcm_link_channel_t ch)
{
    return ((int)ch >= 0 && ch < LCM_CH_COUNT) ? aw_type_by_name(channel_table[ch].type) : NULL;
}

const char *lcm_link_strerror(lcm_link_err_t e)
{
    switch (e) {
    case LCM_LINK_OK:
        return "ok";
    case LCM_LINK_ERR_ARG:
        return "bad argument or config value";
    case LCM_LINK_ERR_NOMEM:
        return "out of memory allocating the queues";
    case LCM_LINK_ERR_LCM:
        return "lcm_create/subscribe failed (is there a multicast route? see docs/lcm.md)";
    case LCM_LINK_ERR_THREAD:
        return "could not start a thread";
    case LCM_LINK_ERR_FULL:
        return "queue full: message dropped and counted";
    case LCM_LINK_ERR_ENCODE:
        return "message does not fit a queue slot or failed to encode";
    case LCM_LINK_ERR_CHANNEL:
        return "wrong channel for this message";
    }
    return "unknown lcm_link error";
}

/* ---- config --------------------------------------------------------------- */

const char *lcm_link_default_url(void)
{
    const char *env = getenv("LCM_DEFAULT_URL");
    return (env && env[0]) ? env : LCM_LINK_DEFAULT_URL;
}

void lcm_link_config_default(lcm_link_config_t *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->url, sizeof c->url, "%s", lcm_link_default_url());
    c->tx_queue_slots = 64;
    c->rx_queue_slots = 16;
    c->control_rate_hz = 500.0;
    c->status_rate_hz = 50.0;
    c->joint_state_decimation = 1;
    c->subscribe = LCM_LINK_SUB_CONTROLLER;
    c->n_joints = 7;
    c->max_pelvis_speed_m_s = 0.5;
}

static int parse_num(const char *v, double *out)
{
    char *end;
    errno = 0;
    *out = strtod(v, &end);
    return (end != v && *end == '\0' && errno == 0 && isfinite(*out)) ? 0 : -1;
}

int lcm_link_config_key(lcm_link_config_t *c, const char *key, const char *value, char *msg, size_t msglen)
{
    double v;
    if (strcmp(key, "url") == 0) {
        if (strlen(value) >= sizeof c->url) {
            snprintf(msg, msglen, "URL longer than %d characters", LCM_LINK_URL_LEN - 1);
            return -1;
        }
        snprintf(c->url, sizeof c->url, "%s", value);
        return 0;
    }
    if (parse_num(value, &v) != 0) {
        snprintf(msg, msglen, "'%s' is not a number", value);
        return -1;
    }
    if (strcmp(key, "tx_queue_slots") == 0 || strcmp(key, "rx_queue_slots") == 0) {
        if (v < 1 || v > LCM_LINK_MAX_SLOTS || v != floor(v)) {
            snprintf(msg, msglen, "must be an integer in 1..%d", LCM_LINK_MAX_SLOTS);
            return -1;
        }
        *(key[0] == 't' ? &c->tx_queue_slots : &c->rx_queue_slots) = (int)v;
    } else if (strcmp(key, "status_rate_hz") == 0) {
        if (v <= 0 || v > 10000) {
            snprintf(msg, msglen, "must be in (0, 10000] Hz");
            return -1;
        }
        c->status_rate_hz = v;
    } else if (strcmp(key, "joint_state_decimation") == 0) {
        if (v < 1 || v > 100000 || v != floor(v)) {
            snprintf(msg, msglen, "must be an integer >= 1");
            return -1;
        }
        c->joint_state_decimation = (int)v;
    } else if (strcmp(key, "max_pelvis_speed_m_s") == 0) {
        if (v <= 0 || v > 10) {
            snprintf(msg, msglen, "must be in (0, 10] m/s");
            return -1;
        }
        c->max_pelvis_speed_m_s = v;
    } else {
        snprintf(msg, msglen, "unknown key");
        return -1;
    }
    return 0;
}

/* ---- the SPSC ring ---------------------------------------------------------- */

typedef struct {
    atomic_size_t head; /* written by the producer only */
    atomic_size_t tail; /* written by the consumer only */
    size_t capacity;    /* slots */
    size_t slot_size;   /* bytes per slot */
    unsigned char *data;
    int *len;           /* payload length per slot */
    int *channel;       /* channel per slot */
} ring_t;

static int ring_init(ring_t *r, size_t capacity, size_t slot_size)
{
    atomic_init(&r->head, 0);
    atomic_init(&r->tail, 0);
    r->capacity = capacity;
    r->slot_size = slot_size;
    r->data = calloc(capacity, slot_size);
    r->len = calloc(capacity, sizeof *r->len);
    r->channel = calloc(capacity, sizeof *r->channel);
    if (!r->data || !r->len || !r->channel) {
        return -1;
    }
    {
        /* touch every page now, so the control thread never takes a first-touch page fault */
        volatile unsigned char *p = r->data;
        size_t off, total = capacity * slot_size;
        for (off = 0; off < total; off += 4096) {
            p[off] = 0;
        }
    }
    return 0;
}

static void ring_free(ring_t *r)
{
    free(r->data);
    free(r->len);
    free(r->channel);
}

/* Producer: the slot to write, or NULL when full. */
static unsigned char *ring_reserve(ring_t *r, size_t *idx)
{
    size_t h = atomic_load_explicit(&r->head, memory_order_relaxed);
    size_t t = atomic_load_explicit(&r->tail, memory_order_acquire);
    if (h - t >= r->capacity) {
        return NULL;
    }
    *idx = h % r->capacity;
    return r->data + *idx * r->slot_size;
}

static void ring_commit(ring_t *r)
{
    size_t h = atomic_load_explicit(&r->head, memory_order_relaxed);
    atomic_store_explicit(&r->head, h + 1, memory_order_release);
}

/* Consumer: the oldest slot, or NULL when empty. */
static unsigned char *ring_front(ring_t *r, size_t *idx)
{
    size_t t = atomic_load_explicit(&r->tail, memory_order_relaxed);
    size_t h = atomic_load_explicit(&r->head, memory_order_acquire);
    if (t == h) {
        return NULL;
    }
    *idx = t % r->capacity;
    return r->data + *idx * r->slot_size;
}

static void ring_pop(ring_t *r)
{
    size_t t = atomic_load_explicit(&r->tail, memory_order_relaxed);
    atomic_store_explicit(&r->tail, t + 1, memory_order_release);
}

static size_t ring_depth(ring_t *r)
{
    return atomic_load_explicit(&r->head, memory_order_acquire) - atomic_load_explicit(&r->tail, memory_order_acquire);
}

/* ---- the link --------------------------------------------------------------- */

typedef struct {
    atomic_llong received;
    atomic_llong accepted;
    atomic_llong rejected[AW_N_REASONS];
} channel_counters_t;

struct lcm_link {
    lcm_link_config_t cfg;
    int status_decim;
    lcm_t *lcm;
    ring_t tx;
    ring_t rx;
    pthread_t pub_thread, recv_thread;
    int pub_started, recv_started;
    atomic_int stop;
    atomic_llong tx_posted, tx_published, tx_dropped_full, tx_errors;
    channel_counters_t ch[LCM_CH_COUNT];
};

static int64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void sleep_us(long us)
{
    struct timespec ts = {us / 1000000, (us % 1000000) * 1000};
    nanosleep(&ts, NULL);
}

static void *publisher_main(void *arg)
{
    lcm_link_t *L = arg;
    for (;;) {
        size_t idx;
        unsigned char *slot = ring_front(&L->tx, &idx);
        if (!slot) {
            if (atomic_load(&L->stop)) {
                break;
            }
            /* Polling keeps the producer free of wake-up system calls. */
            sleep_us(500);
            continue;
        }
        if (lcm_publish(L->lcm, channel_table[L->tx.channel[idx]].name, slot, (unsigned)L->tx.len[idx]) != 0) {
            atomic_fetch_add(&L->tx_errors, 1);
        } else {
            atomic_fetch_add(&L->tx_published, 1);
        }
        ring_pop(&L->tx);
    }
    return NULL;
}

static void on_raw(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    lcm_link_inject((lcm_link_t *)user, channel, rbuf->data, (int)rbuf->data_size);
}

static void *receiver_main(void *arg)
{
    lcm_link_t *L = arg;
    while (!atomic_load(&L->stop)) {
        if (lcm_handle_timeout(L->lcm, 50) < 0) {
            sleep_us(10000);
        }
    }
    return NULL;
}

lcm_link_err_t lcm_link_open(lcm_link_t **out, const lcm_link_config_t *cfg)
{
    lcm_link_t *L;
    size_t slot = 0, rx_slot = sizeof(lcm_link_rx_msg_t);
    int ch;
    if (!out || !cfg || cfg->tx_queue_slots < 1 || cfg->tx_queue_slots > LCM_LINK_MAX_SLOTS ||
        cfg->rx_queue_slots < 1 || cfg->rx_queue_slots > LCM_LINK_MAX_SLOTS || !(cfg->control_rate_hz > 0) ||
        !(cfg->status_rate_hz > 0) || cfg->status_rate_hz > cfg->control_rate_hz || cfg->joint_state_decimation < 1 ||
        cfg->n_joints < 1 || cfg->n_joints > ARMLCM_JOINT_STATE_T_MAX_JOINTS) {
        return LCM_LINK_ERR_ARG;
    }
    *out = NULL;
    L = calloc(1, sizeof *L);
    if (!L) {
        return LCM_LINK_ERR_NOMEM;
    }
    L->cfg = *cfg;
    L->status_decim = (int)lround(cfg->control_rate_hz / cfg->status_rate_hz);
    if (L->status_decim < 1) {
        L->status_decim = 1;
    }
    for (ch = 0; ch < LCM_CH_COUNT; ch++) {
        const aw_type_t *t = lcm_link_channel_type((lcm_link_channel_t)ch);
        if (!t) {
            free(L);
            return LCM_LINK_ERR_ARG;
        }
        if ((size_t)t->max_size > slot) {
            slot = (size_t)t->max_size;
        }
    }
    slot = (slot + 15u) & ~(size_t)15u;
    rx_slot = (rx_slot + 15u) & ~(size_t)15u;
    if (ring_init(&L->tx, (size_t)cfg->tx_queue_slots, slot) != 0 ||
        ring_init(&L->rx, (size_t)cfg->rx_queue_slots, rx_slot) != 0) {
        ring_free(&L->tx);
        ring_free(&L->rx);
        free(L);
        return LCM_LINK_ERR_NOMEM;
    }
    atomic_init(&L->stop, 0);
    /* lcm-gen caches each fingerprint in a static on first use: compute them all
     * here, before any thread starts, so the threads only ever read them. */
    for (ch = 0; ch < armlcm_n_types; ch++) {
        (void)armlcm_types[ch].get_hash();
    }
    if (cfg->url[0]) {
        L->lcm = lcm_create(cfg->url);
        if (!L->lcm) {
            lcm_link_close(L);
            return LCM_LINK_ERR_LCM;
        }
        for (ch = 0; ch < LCM_CH_COUNT; ch++) {
            lcm_subscription_t *sub;
            if (!(cfg->subscribe & LCM_LINK_SUB(ch))) {
                continue;
            }
            sub = lcm_subscribe(L->lcm, channel_table[ch].name, on_raw, L);
            if (!sub) {
                lcm_link_close(L);
                return LCM_LINK_ERR_LCM;
            }
            /* LCM drops silently past 30 queued messages; let a flood reach the counters */
            lcm_subscription_set_queue_capacity(sub, 1000);
        }
        if (pthread_create(&L->pub_thread, NULL, publisher_main, L) != 0) {
            lcm_link_close(L);
            return LCM_LINK_ERR_THREAD;
        }
        L->pub_started = 1;
        if (cfg->subscribe) {
            if (pthread_create(&L->recv_thread, NULL, receiver_main, L) != 0) {
                lcm_link_close(L);
                return LCM_LINK_ERR_THREAD;
            }
            L->recv_started = 1;
        }
    }
    *out = L;
    return LCM_LINK_OK;
}

void lcm_link_close(lcm_link_t *L)
{
    if (!L) {
        return;
    }
    atomic_store(&L->stop, 1);
    if (L->pub_started) {
        pthread_join(L->pub_thread, NULL);
    }
    if (L->recv_started) {
        pthread_join(L->recv_thread, NULL);
    }
    if (L->lcm) {
        lcm_destroy(L->lcm);
    }
    ring_free(&L->tx);
    ring_free(&L->rx);
    free(L);
}

bool lcm_link_flush(lcm_link_t *L, int timeout_ms)
{
    int waited = 0;
    while (ring_depth(&L->tx) > 0) {
        if (!L->pub_started || waited >= timeout_ms) {
            return false;
        }
        sleep_us(1000);
        waited++;
    }
    return true;
}

bool lcm_link_status_due(const lcm_link_t *L, int64_t cycle)
{
    return cycle % L->status_decim == 0;
}

bool lcm_link_joint_state_due(const lcm_link_t *L, int64_t cycle)
{
    return cycle % L->cfg.joint_state_decimation == 0;
}

int lcm_link_status_decimation(const lcm_link_t *L)
{
    return L->status_decim;
}

/* ---- outbound ------------------------------------------------------------- */

lcm_link_err_t lcm_link_post(lcm_link_t *L, lcm_link_channel_t ch, const void *msg)
{
    const aw_type_t *t;
    unsigned char *slot;
    size_t idx;
    int n;
    if (!L || !msg || (int)ch < 0 || ch >= LCM_CH_COUNT) {
        return LCM_LINK_ERR_ARG;
    }
    t = lcm_link_channel_type(ch);
    slot = ring_reserve(&L->tx, &idx);
    if (!slot) {
        atomic_fetch_add_explicit(&L->tx_dropped_full, 1, memory_order_relaxed);
        return LCM_LINK_ERR_FULL;
    }
    n = t->encoded_size(msg);
    if (n <= 0 || (size_t)n > L->tx.slot_size || t->encode(slot, 0, n, msg) != n) {
        atomic_fetch_add_explicit(&L->tx_errors, 1, memory_order_relaxed);
        return LCM_LINK_ERR_ENCODE;
    }
    L->tx.len[idx] = n;
    L->tx.channel[idx] = (int)ch;
    ring_commit(&L->tx);
    atomic_fetch_add_explicit(&L->tx_posted, 1, memory_order_relaxed);
    return LCM_LINK_OK;
}

lcm_link_err_t lcm_link_post_status(lcm_link_t *L, const armlcm_controller_status_t *m)
{
    return lcm_link_post(L, LCM_CH_STATUS, m);
}
lcm_link_err_t lcm_link_post_joint_state(lcm_link_t *L, const armlcm_joint_state_t *m)
{
    return lcm_link_post(L, LCM_CH_JOINT_STATE, m);
}
lcm_link_err_t lcm_link_post_joint_setpoint(lcm_link_t *L, const armlcm_joint_setpoint_t *m)
{
    return lcm_link_post(L, LCM_CH_JOINT_SETPOINT, m);
}
lcm_link_err_t lcm_link_post_traj_status(lcm_link_t *L, const armlcm_trajectory_status_t *m)
{
    return lcm_link_post(L, LCM_CH_TRAJ_STATUS, m);
}
lcm_link_err_t lcm_link_post_fault(lcm_link_t *L, const armlcm_fault_t *m)
{
    return lcm_link_post(L, LCM_CH_FAULT, m);
}
lcm_link_err_t lcm_link_post_whole_body(lcm_link_t *L, const armlcm_whole_body_status_t *m)
{
    return lcm_link_post(L, LCM_CH_WHOLE_BODY, m);
}
lcm_link_err_t lcm_link_post_ground_truth(lcm_link_t *L, const armlcm_sim_ground_truth_t *m)
{
    return lcm_link_post(L, LCM_CH_GROUND_TRUTH, m);
}

/* ---- inbound ---------------------------------------------------------------- */

static int unit_quat(const double q[4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    return fabs(n - 1.0) <= 1e-3;
}

aw_reason_t lcm_link_check_scene(const armlcm_scene_t *s)
{
    int i, j;
    for (i = 0; i < s->n_obstacles; i++) {
        const armlcm_obstacle_t *o = &s->obstacles[i];
        int dims = o->shape == ARMLCM_OBSTACLE_T_SHAPE_BOX ? 3 : (o->shape == ARMLCM_OBSTACLE_T_SHAPE_CYLINDER ? 2 : 1);
        for (j = 0; j < dims; j++) {
            if (!(o->size_m[j] > 0)) {
                return AW_OUT_OF_RANGE;
            }
        }
        if (!unit_quat(o->pose.quat_wxyz)) {
            return AW_OUT_OF_RANGE;
        }
        for (j = 0; j < i; j++) {
            if (s->obstacles[j].id == o->id) {
                return AW_OUT_OF_RANGE;
            }
        }
    }
    return AW_OK;
}

aw_reason_t lcm_link_check_pelvis(const lcm_link_config_t *c, const armlcm_pelvis_command_t *p)
{
    if (p->mode == ARMLCM_PELVIS_COMMAND_T_MODE_TARGET && !unit_quat(p->target.quat_wxyz)) {
        return AW_OUT_OF_RANGE;
    }
    if (p->mode != ARMLCM_PELVIS_COMMAND_T_MODE_HOLD &&
        (!(p->max_speed_m_s > 0) || p->max_speed_m_s > c->max_pelvis_speed_m_s)) {
        return AW_OUT_OF_RANGE;
    }
    return AW_OK;
}

/* Decodes a checked message into the queue entry and checks its meaning. */
static aw_reason_t convert(lcm_link_t *L, lcm_link_channel_t ch, const void *data, int len, lcm_link_rx_msg_t *m)
{
    const aw_type_t *t = lcm_link_channel_type(ch);
    aw_reason_t r;
    m->channel = ch;
    m->recv_utime = now_us();
    switch (ch) {
    case LCM_CH_GOAL:
        /* the wire checks only (lengths, finite numbers, enums): what a goal means (unit quaternion,
         * speeds, fixed joint, reach) is the controller's intake, with every other goal's limits
         * (goal_config.h, app_ctl_post_goal), so the refusal carries the limit in its reason */
        return aw_decode(t, data, len, &m->u.goal, NULL);
    case LCM_CH_PELVIS_CMD:
        r = aw_decode(t, data, len, &m->u.pelvis, NULL);
        return r != AW_OK ? r : lcm_link_check_pelvis(&L->cfg, &m->u.pelvis);
    case LCM_CH_OPERATOR_CMD: {
        armlcm_operator_command_t op;
        r = aw_decode(t, data, len, &op, NULL);
        if (r != AW_OK) {
            return r;
        }
        m->u.op.utime = op.utime;
        m->u.op.seq = op.seq;
        m->u.op.command = op.command;
        if (strlen(op.source) >= sizeof m->u.op.source) {
            r = AW_BAD_STRING;
        } else {
            snprintf(m->u.op.source, sizeof m->u.op.source, "%s", op.source);
        }
        t->decode_cleanup(&op);
        return r;
    }
    case LCM_CH_SCENE: {
        armlcm_scene_t sc;
        r = aw_decode(t, data, len, &sc, NULL);
        if (r != AW_OK) {
            return r;
        }
        r = lcm_link_check_scene(&sc);
        if (r == AW_OK) {
            m->u.scene.utime = sc.utime;
            m->u.scene.scene_id = sc.scene_id;
            m->u.scene.n_obstacles = sc.n_obstacles;
            if (sc.n_obstacles > 0) {
                memcpy(m->u.scene.obstacles, sc.obstacles, (size_t)sc.n_obstacles * sizeof sc.obstacles[0]);
            }
        }
        t->decode_cleanup(&sc);
        return r;
    }
    default:
        /* an outbound channel subscribed (e.g. by a monitor): wire check only, not queued */
        return aw_check(t, data, len, NULL);
    }
}

aw_reason_t lcm_link_inject(lcm_link_t *L, const char *channel, const void *data, int len)
{
    lcm_link_channel_t ch = lcm_link_channel_by_name(channel);
    channel_counters_t *c;
    aw_reason_t r;
    unsigned char *slot;
    size_t idx;
    if (!L || ch == LCM_CH_COUNT || !(L->cfg.subscribe & LCM_LINK_SUB(ch))) {
        return AW_OK;
    }
    c = &L->ch[ch];
    atomic_fetch_add_explicit(&c->received, 1, memory_order_relaxed);
    if (!data || len < 0) {
        r = AW_TRUNCATED;
    } else {
        slot = ring_reserve(&L->rx, &idx);
        if (!slot) {
            r = aw_check(lcm_link_channel_type(ch), data, len, NULL);
            r = r == AW_OK ? AW_QUEUE_FULL : r;
        } else {
            /* decode straight into the slot; it becomes visible only on commit */
            r = convert(L, ch, data, len, (lcm_link_rx_msg_t *)(void *)slot);
            if (r == AW_OK && ch >= LCM_CH_GOAL) {
                ring_commit(&L->rx);
                atomic_fetch_add_explicit(&c->accepted, 1, memory_order_relaxed);
                return AW_OK;
            }
            if (r == AW_OK) {
                atomic_fetch_add_explicit(&c->accepted, 1, memory_order_relaxed);
                return AW_OK;
            }
        }
    }
    atomic_fetch_add_explicit(&c->rejected[r], 1, memory_order_relaxed);
    return r;
}

bool lcm_link_rx_pop(lcm_link_t *L, lcm_link_rx_msg_t *out)
{
    size_t idx;
    unsigned char *slot = ring_front(&L->rx, &idx);
    if (!slot) {
        return false;
    }
    memcpy(out, slot, sizeof *out);
    ring_pop(&L->rx);
    return true;
}

/* ---- statistics --------------------------------------------------------------- */

void lcm_link_channel_counts(const lcm_link_t *L, lcm_link_channel_t ch, lcm_link_channel_counts_t *out)
{
    int r;
    memset(out, 0, sizeof *out);
    if ((int)ch < 0 || ch >= LCM_CH_COUNT) {
        return;
    }
    /* the counters are atomics; the const cast only drops the qualifier for atomic_load */
    channel_counters_t *c = (channel_counters_t *)(uintptr_t)&L->ch[ch];
    out->received = atomic_load_explicit(&c->received, memory_order_relaxed);
    out->accepted = atomic_load_explicit(&c->accepted, memory_order_relaxed);
    for (r = 0; r < AW_N_REASONS; r++) {
        out->rejected[r] = atomic_load_explicit(&c->rejected[r], memory_order_relaxed);
    }
}

void lcm_link_tx_counts(const lcm_link_t *L, lcm_link_tx_counts_t *out)
{
    lcm_link_t *M = (lcm_link_t *)(uintptr_t)L;
    lcm_link_channel_counts_t cc;
    int ch;
    out->tx_posted = atomic_load(&M->tx_posted);
    out->tx_published = atomic_load(&M->tx_published);
    out->tx_dropped_full = atomic_load(&M->tx_dropped_full);
    out->tx_errors = atomic_load(&M->tx_errors);
    out->rx_dropped_full = 0;
    for (ch = 0; ch < LCM_CH_COUNT; ch++) {
        lcm_link_channel_counts(L, (lcm_link_channel_t)ch, &cc);
        out->rx_dropped_full += cc.rejected[AW_QUEUE_FULL];
    }
}

void lcm_link_fill_stats(const lcm_link_t *L, armlcm_lcm_link_stats_t *out, lcm_link_stats_buf_t *buf)
{
    lcm_link_tx_counts_t tc;
    int ch, n = 0, r;
    lcm_link_tx_counts(L, &tc);
    memset(out, 0, sizeof *out);
    out->tx_posted = tc.tx_posted;
    out->tx_published = tc.tx_published;
    out->tx_dropped_full = tc.tx_dropped_full;
    out->tx_errors = tc.tx_errors;
    out->tx_queue_depth = (int32_t)ring_depth((ring_t *)(uintptr_t)&L->tx);
    out->tx_queue_capacity = (int32_t)L->tx.capacity;
    for (ch = 0; ch < LCM_CH_COUNT && n < ARMLCM_LCM_LINK_STATS_T_MAX_CHANNELS; ch++) {
        lcm_link_channel_counts_t cc;
        armlcm_lcm_channel_stats_t *s = &buf->channels[n];
        if (!(L->cfg.subscribe & LCM_LINK_SUB(ch))) {
            continue;
        }
        lcm_link_channel_counts(L, (lcm_link_channel_t)ch, &cc);
        /* the generated struct's string is char*; the name table is static and never written */
        s->channel = (char *)(uintptr_t)channel_table[ch].name;
        s->received = cc.received;
        s->accepted = cc.accepted;
        s->rejected_total = 0;
        for (r = 0; r < AW_N_REASONS; r++) {
            s->rejected[r] = cc.rejected[r];
            s->rejected_total += cc.rejected[r];
        }
        n++;
    }
    out->n_channels = (int8_t)n;
    out->channels = buf->channels;
}
