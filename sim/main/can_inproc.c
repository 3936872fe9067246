#include "can_inproc.h"

#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct {
    bool open;
    bool batch; /* can_inproc_set_batch: receivers are woken when this endpoint next waits */
    struct can_inproc_bus *bus;
    can_if_t *c;
    int head, count;
    can_frame_t q[CAN_INPROC_QUEUE_LEN];
} inproc_ep_t;

struct can_inproc_bus {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    inproc_ep_t ep[CAN_INPROC_MAX_ENDPOINTS];
    uint64_t overflows;
    bool wake_owed; /* a batch endpoint queued frames and has not woken the receivers yet */
};

/* Wakes every waiting receiver; with the bus mutex held. */
static void wake_receivers(can_inproc_bus_t *b)
{
    pthread_cond_broadcast(&b->cv);
    b->wake_owed = false;
}

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

can_inproc_bus_t *can_inproc_bus_create(void)
{
    can_inproc_bus_t *b = calloc(1, sizeof *b);
    if (b == NULL) {
        return NULL;
    }
    pthread_condattr_t ca;
    if (pthread_condattr_init(&ca) != 0) {
        free(b);
        return NULL;
    }
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    if (pthread_mutex_init(&b->mu, NULL) != 0 || pthread_cond_init(&b->cv, &ca) != 0) {
        pthread_condattr_destroy(&ca);
        free(b);
        return NULL;
    }
    pthread_condattr_destroy(&ca);
    return b;
}

void can_inproc_bus_destroy(can_inproc_bus_t *bus)
{
    if (bus == NULL) {
        return;
    }
    pthread_cond_destroy(&bus->cv);
    pthread_mutex_destroy(&bus->mu);
    free(bus);
}

uint64_t can_inproc_overflows(const can_inproc_bus_t *bus)
{
    return bus ? bus->overflows : 0;
}

static inproc_ep_t *ep_of(can_if_t *c)
{
    inproc_ep_t *e;
    memcpy(&e, c->priv, sizeof e); /* the endpoint pointer is this backend's private state */
    return e;
}

static can_inproc_bus_t *bus_of(can_if_t *c)
{
    inproc_ep_t *e = ep_of(c);
    return e ? e->bus : NULL;
}

static can_err_t ip_send(can_if_t *c, const can_frame_t *f)
{
    can_inproc_bus_t *b = bus_of(c);
    inproc_ep_t *self = ep_of(c);
    can_frame_t fr = *f;
    for (int i = fr.dlc; i < 8; i++) {
        fr.data[i] = 0;
    }
    pthread_mutex_lock(&b->mu);
    for (int i = 0; i < CAN_INPROC_MAX_ENDPOINTS; i++) {
        inproc_ep_t *e = &b->ep[i];
        if (!e->open || e == self) {
            continue;
        }
        if (e->count >= CAN_INPROC_QUEUE_LEN) {
            b->overflows++;
            e->c->stats.rx_overflow++;
            continue;
        }
        e->q[(e->head + e->count) % CAN_INPROC_QUEUE_LEN] = fr;
        e->count++;
    }
    if (self->batch) {
        b->wake_owed = true;
    } else {
        wake_receivers(b);
    }
    pthread_mutex_unlock(&b->mu);
    return CAN_OK;
}

static can_err_t ip_recv(can_if_t *c, can_frame_t *f, int64_t timeout_us)
{
    can_inproc_bus_t *b = bus_of(c);
    inproc_ep_t *e = ep_of(c);
    struct timespec deadline;
    clock_gettime(CLOCK_MONOTONIC, &deadline);
    int64_t to = timeout_us < 0 ? 1000000 : timeout_us;
    deadline.tv_sec += (time_t)(to / 1000000);
    deadline.tv_nsec += (long)(to % 1000000) * 1000;
    if (deadline.tv_nsec >= 1000000000L) {
        deadline.tv_sec++;
        deadline.tv_nsec -= 1000000000L;
    }
    pthread_mutex_lock(&b->mu);
    if (e->batch && b->wake_owed) {
        wake_receivers(b); /* the burst this endpoint sent is complete: it is about to take or wait */
    }
    for (;;) {
        while (e->count > 0) {
            can_frame_t fr = e->q[e->head];
            e->head = (e->head + 1) % CAN_INPROC_QUEUE_LEN;
            e->count--;
            if (can_filters_accept(c->filters, c->n_filters, fr.id)) {
                pthread_mutex_unlock(&b->mu);
                *f = fr;
                return CAN_OK;
            }
            c->stats.rx_filtered++;
        }
        if (timeout_us == 0) {
            break;
        }
        int rc = pthread_cond_timedwait(&b->cv, &b->mu, &deadline);
        if (rc == ETIMEDOUT && e->count == 0) {
            break;
        }
    }
    pthread_mutex_unlock(&b->mu);
    return CAN_E_TIMEOUT;
}

static can_err_t ip_set_filters(can_if_t *c, const can_filter_t *flt, int n)
{
    for (int i = 0; i < n; i++) {
        c->filters[i] = flt[i];
    }
    c->n_filters = n;
    return CAN_OK;
}

static int64_t ip_now_us(can_if_t *c)
{
    (void)c;
    return mono_us();
}

static void ip_wait_us(can_if_t *c, int64_t us)
{
    (void)c;
    if (us <= 0) {
        return;
    }
    struct timespec ts = {(time_t)(us / 1000000), (long)(us % 1000000) * 1000};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

static void ip_close(can_if_t *c)
{
    can_inproc_bus_t *b = bus_of(c);
    if (b == NULL) {
        return;
    }
    pthread_mutex_lock(&b->mu);
    if (ep_of(c)->batch && b->wake_owed) {
        wake_receivers(b);
    }
    ep_of(c)->open = false;
    ep_of(c)->batch = false;
    pthread_mutex_unlock(&b->mu);
    memset(c->priv, 0, sizeof c->priv);
}

void can_inproc_set_batch(can_if_t *c, bool on)
{
    can_inproc_bus_t *b = bus_of(c);
    if (b == NULL) {
        return;
    }
    pthread_mutex_lock(&b->mu);
    ep_of(c)->batch = on;
    if (!on && b->wake_owed) {
        wake_receivers(b);
    }
    pthread_mutex_unlock(&b->mu);
}

static const can_ops_t inproc_ops = {ip_send, ip_recv, ip_set_filters, ip_now_us, ip_wait_us, ip_close};

can_err_t can_inproc_open(can_if_t *c, can_inproc_bus_t *bus, const char *name)
{
    if (c == NULL || bus == NULL) {
        return CAN_E_ARG;
    }
    pthread_mutex_lock(&bus->mu);
    for (int i = 0; i < CAN_INPROC_MAX_ENDPOINTS; i++) {
        inproc_ep_t *e = &bus->ep[i];
        if (!e->open) {
            memset(c, 0, sizeof *c);
            e->open = true;
            e->bus = bus;
            e->c = c;
            e->head = 0;
            e->count = 0;
            c->ops = &inproc_ops;
            memcpy(c->priv, &e, sizeof e);
            snprintf(c->name, sizeof c->name, "%s", name ? name : "inproc");
            pthread_mutex_unlock(&bus->mu);
            return CAN_OK;
        }
    }
    pthread_mutex_unlock(&bus->mu);
    return CAN_E_FULL;
}
