#include "can_loopback.h"

#include <stdio.h>
#include <string.h>

#include "bus_time.h"

#define MAX_EVENT_STEPS 1000000 /* bound on events processed by one wait */

static uint64_t rng_next(can_loopback_bus_t *b)
{
    uint64_t x = b->rng;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    b->rng = x;
    return x * 2685821657736338717ULL;
}

void can_loopback_bus_init(can_loopback_bus_t *bus, int32_t bitrate_bit_s, uint64_t seed)
{
    memset(bus, 0, sizeof *bus);
    bus->bitrate_bit_s = bitrate_bit_s;
    bus->rng = seed ? seed : 0x9E3779B97F4A7C15ULL;
    bus->hook_wake_us = -1;
}

void can_loopback_set_idle_hook(can_loopback_bus_t *bus, canlb_idle_hook_t hook, void *ctx)
{
    bus->hook = hook;
    bus->hook_ctx = ctx;
    bus->hook_wake_us = hook ? 0 : -1;
}

void can_loopback_set_drop(can_loopback_bus_t *bus, uint32_t ppm) { bus->drop_ppm = ppm > 1000000u ? 1000000u : ppm; }

void can_loopback_set_delay(can_loopback_bus_t *bus, int node, int64_t delay_us)
{
    for (int n = 0; n < 32; n++) {
        if (node < 0 || node == n) {
            bus->delay_us[n] = delay_us < 0 ? 0 : delay_us;
        }
    }
}

void can_loopback_silence(can_loopback_bus_t *bus, int node, bool silent)
{
    if (node < 0 || node > 31) {
        return;
    }
    if (silent) {
        bus->silenced_mask |= 1u << node;
    } else {
        bus->silenced_mask &= ~(1u << node);
    }
}

/* The loopback's private state in can_if_t.priv. */
typedef struct {
    can_loopback_bus_t *bus;
    int idx; /* endpoint index on the bus */
} lb_priv_t;
_Static_assert(sizeof(lb_priv_t) <= CAN_IF_PRIV_BYTES, "loopback state fits can_if_t.priv");

static lb_priv_t *priv_of(can_if_t *c) { return (lb_priv_t *)(void *)c->priv; }

static can_loopback_bus_t *bus_of(can_if_t *c, int *idx)
{
    lb_priv_t *p = priv_of(c);
    *idx = p->idx;
    return p->bus;
}

static can_err_t lb_send(can_if_t *c, const can_frame_t *f)
{
    int self;
    can_loopback_bus_t *b = bus_of(c, &self);
    int from = (int)((f->id >> 5) & 0x1Fu);
    int64_t t_ns = b->now_us * 1000;
    if (b->bitrate_bit_s > 0) {
        int bits = bus_time_frame_bits(f);
        int64_t start = b->wire_free_ns > t_ns ? b->wire_free_ns : t_ns;
        b->wire_free_ns = start + bus_time_bits_to_ns(bits, b->bitrate_bit_s);
        t_ns = b->wire_free_ns;
        b->stats.bits += (uint64_t)bits;
    }
    b->stats.frames++;
    if (b->silenced_mask & (1u << from)) {
        b->stats.silenced++;
        return CAN_OK;
    }
    if (b->drop_ppm > 0 && (rng_next(b) % 1000000u) < b->drop_ppm) {
        b->stats.dropped++;
        return CAN_OK; /* lost on the wire: the sender cannot tell */
    }
    int64_t t_us = (t_ns + 999) / 1000 + b->delay_us[from];
    if (b->delay_us[from] > 0) {
        b->stats.delayed++;
    }
    for (int i = 0; i < CANLB_MAX_ENDPOINTS; i++) {
        canlb_endpoint_t *e = &b->ep[i];
        if (!e->open || i == self) {
            continue;
        }
        if (!can_filters_accept(e->c->filters, e->c->n_filters, f->id)) {
            e->c->stats.rx_filtered++;
            continue;
        }
        if (e->count >= CANLB_QUEUE_LEN) {
            e->c->stats.rx_overflow++;
            b->stats.overflow++;
            continue;
        }
        e->q[e->count].f = *f;
        e->q[e->count].t_us = t_us;
        e->count++;
    }
    return CAN_OK;
}

/* Index of the earliest item of endpoint e, or -1. */
static int earliest(const canlb_endpoint_t *e)
{
    int best = -1;
    for (int i = 0; i < e->count; i++) {
        if (best < 0 || e->q[i].t_us < e->q[best].t_us) {
            best = i;
        }
    }
    return best;
}

/* Earliest pending delivery on the whole bus after now, or -1. */
static int64_t next_event(const can_loopback_bus_t *b)
{
    int64_t t = -1;
    for (int i = 0; i < CANLB_MAX_ENDPOINTS; i++) {
        const canlb_endpoint_t *e = &b->ep[i];
        if (!e->open) {
            continue;
        }
        for (int k = 0; k < e->count; k++) {
            if (e->q[k].t_us > b->now_us && (t < 0 || e->q[k].t_us < t)) {
                t = e->q[k].t_us;
            }
        }
    }
    if (b->hook_wake_us > b->now_us && (t < 0 || b->hook_wake_us < t)) {
        t = b->hook_wake_us;
    }
    return t;
}

static void run_hook(can_loopback_bus_t *b)
{
    if (b->hook == NULL || b->in_hook) {
        return;
    }
    b->in_hook = true;
    b->hook_wake_us = b->hook(b->hook_ctx, b->now_us);
    b->in_hook = false;
}

static bool pop_ready(can_loopback_bus_t *b, int idx, can_frame_t *f)
{
    canlb_endpoint_t *e = &b->ep[idx];
    int k = earliest(e);
    if (k < 0 || e->q[k].t_us > b->now_us) {
        return false;
    }
    *f = e->q[k].f;
    for (int i = k; i + 1 < e->count; i++) {
        e->q[i] = e->q[i + 1];
    }
    e->count--;
    return true;
}

static can_err_t lb_recv(can_if_t *c, can_frame_t *f, int64_t timeout_us)
{
    int self;
    can_loopback_bus_t *b = bus_of(c, &self);
    int64_t deadline = b->now_us + (timeout_us < 0 ? 1000000 : timeout_us);
    for (int step = 0; step < MAX_EVENT_STEPS; step++) {
        if (pop_ready(b, self, f)) {
            return CAN_OK;
        }
        if (b->in_hook) {
            return CAN_E_TIMEOUT; /* the hook only polls */
        }
        run_hook(b);
        if (pop_ready(b, self, f)) {
            return CAN_OK;
        }
        int64_t t = next_event(b);
        if (t < 0 || t > deadline) {
            if (b->now_us < deadline) {
                b->now_us = deadline;
                run_hook(b);
                if (pop_ready(b, self, f)) {
                    return CAN_OK;
                }
            }
            return CAN_E_TIMEOUT;
        }
        b->now_us = t;
    }
    return CAN_E_TIMEOUT;
}

void can_loopback_advance(can_loopback_bus_t *b, int64_t us)
{
    int64_t target = b->now_us + us;
    for (int step = 0; step < MAX_EVENT_STEPS; step++) {
        run_hook(b);
        int64_t t = next_event(b);
        if (t < 0 || t > target) {
            break;
        }
        b->now_us = t;
    }
    b->now_us = target;
    run_hook(b);
}

static can_err_t lb_set_filters(can_if_t *c, const can_filter_t *flt, int n)
{
    (void)c;
    (void)flt;
    (void)n;
    return CAN_OK; /* applied at delivery from c->filters */
}

static int64_t lb_now_us(can_if_t *c)
{
    int self;
    return bus_of(c, &self)->now_us;
}

static void lb_wait_us(can_if_t *c, int64_t us)
{
    int self;
    can_loopback_advance(bus_of(c, &self), us);
}

static void lb_close(can_if_t *c)
{
    int self;
    can_loopback_bus_t *b = bus_of(c, &self);
    if (self >= 0 && self < CANLB_MAX_ENDPOINTS) {
        b->ep[self].open = false;
        b->ep[self].count = 0;
        b->ep[self].c = NULL;
    }
}

static const can_ops_t lb_ops = {lb_send, lb_recv, lb_set_filters, lb_now_us, lb_wait_us, lb_close};

can_err_t can_loopback_open(can_if_t *c, can_loopback_bus_t *bus, const char *name)
{
    memset(c, 0, sizeof *c);
    for (int i = 0; i < CANLB_MAX_ENDPOINTS; i++) {
        if (!bus->ep[i].open) {
            bus->ep[i].open = true;
            bus->ep[i].count = 0;
            bus->ep[i].c = c;
            priv_of(c)->bus = bus;
            priv_of(c)->idx = i;
            c->ops = &lb_ops;
            snprintf(c->name, sizeof c->name, "%s", name ? name : "loopback");
            return CAN_OK;
        }
    }
    return CAN_E_FULL;
}

void can_loopback_set_state(can_if_t *c, can_state_t s)
{
    if (c != NULL && c->ops == &lb_ops) {
        c->state = s;
    }
}

/* ---- named buses for the registry (loopback:NAME) ---- */

#define CANLB_MAX_NAMED 4
static struct {
    char name[16];
    can_loopback_bus_t *bus;
} named[CANLB_MAX_NAMED];

int can_loopback_bus_register(can_loopback_bus_t *bus, const char *name)
{
    if (name == NULL || strlen(name) >= sizeof named[0].name) {
        return -1;
    }
    int slot = -1;
    for (int i = 0; i < CANLB_MAX_NAMED; i++) {
        if (named[i].bus != NULL && strcmp(named[i].name, name) == 0) {
            slot = i; /* re-registering a name replaces its bus */
            break;
        }
        if (named[i].bus == NULL && slot < 0) {
            slot = i;
        }
    }
    if (slot < 0) {
        return -1;
    }
    snprintf(named[slot].name, sizeof named[slot].name, "%s", name);
    named[slot].bus = bus;
    return 0;
}

can_err_t can_loopback_open_named(can_if_t *c, const char *name, char *err, int errlen)
{
    for (int i = 0; i < CANLB_MAX_NAMED; i++) {
        if (named[i].bus != NULL && strcmp(named[i].name, name) == 0) {
            can_err_t e = can_loopback_open(c, named[i].bus, name);
            if (e != CAN_OK && err != NULL) {
                snprintf(err, (size_t)errlen, "loopback:%s: %s", name, can_strerror(e));
            }
            return e;
        }
    }
    if (err != NULL) {
        snprintf(err, (size_t)errlen, "loopback:%s: no loopback bus registered under that name", name);
    }
    return CAN_E_NO_DEVICE;
}
