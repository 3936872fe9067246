#include "can.h"

#include <stdio.h>
#include <string.h>

#include "can_loopback.h"

const char *can_strerror(can_err_t e)
{
    switch (e) {
    case CAN_OK:
        return "ok";
    case CAN_E_TIMEOUT:
        return "timeout";
    case CAN_E_NOT_SUPPORTED:
        return "kernel has no SocketCAN (EAFNOSUPPORT)";
    case CAN_E_NO_DEVICE:
        return "no such CAN interface";
    case CAN_E_IO:
        return "CAN I/O error";
    case CAN_E_ARG:
        return "invalid CAN frame, filter or endpoint";
    case CAN_E_FULL:
        return "CAN transmit queue full";
    case CAN_E_NO_BACKEND:
        return "no CAN backend of that name in this program";
    }
    return "unknown CAN error";
}

const char *can_state_name(can_state_t s)
{
    switch (s) {
    case CAN_STATE_ERROR_ACTIVE:
        return "error-active";
    case CAN_STATE_ERROR_WARNING:
        return "error-warning";
    case CAN_STATE_ERROR_PASSIVE:
        return "error-passive";
    case CAN_STATE_BUS_OFF:
        return "bus-off";
    }
    return "unknown";
}

/* ---- the registry ---- */

static can_err_t open_socketcan(can_if_t *c, const char *arg, char *err, int errlen)
{
    return can_socketcan_open(c, arg, err, errlen);
}

static const can_backend_t socketcan_backend = {"socketcan", "IFACE: a SocketCAN interface (vcan0, can0)",
                                                open_socketcan};
static const can_backend_t loopback_backend = {"loopback", "NAME: an in-memory bus registered under NAME (tests)",
                                               can_loopback_open_named};
/* slot 0 and 1: the built-ins; the rest: can_register_backend (process-wide, set up before the loop) */
static const can_backend_t *registry[CAN_MAX_BACKENDS] = {&socketcan_backend, &loopback_backend};

static const can_backend_t *find_backend(const char *scheme, size_t len)
{
    for (int i = 0; i < CAN_MAX_BACKENDS; i++) {
        const can_backend_t *b = registry[i];
        if (b != NULL && strlen(b->scheme) == len && strncmp(b->scheme, scheme, len) == 0) {
            return b;
        }
    }
    return NULL;
}

can_err_t can_register_backend(const can_backend_t *b)
{
    if (b == NULL || b->scheme == NULL || b->scheme[0] == '\0' || b->open == NULL ||
        find_backend(b->scheme, strlen(b->scheme)) != NULL) {
        return CAN_E_ARG;
    }
    for (int i = 0; i < CAN_MAX_BACKENDS; i++) {
        if (registry[i] == NULL) {
            registry[i] = b;
            return CAN_OK;
        }
    }
    return CAN_E_FULL;
}

can_err_t can_open(can_if_t *c, const char *name, char *err, int errlen)
{
    if (err != NULL && errlen > 0) {
        err[0] = '\0';
    }
    if (c == NULL || name == NULL || name[0] == '\0') {
        if (err != NULL) {
            snprintf(err, (size_t)errlen, "no CAN interface named");
        }
        return CAN_E_ARG;
    }
    const char *colon = strchr(name, ':');
    size_t len = colon ? (size_t)(colon - name) : strlen(name);
    const char *arg = colon ? colon + 1 : "";
    const can_backend_t *b = find_backend(name, len);
    if (b == NULL && colon == NULL) {
        b = &socketcan_backend; /* a bare interface name */
        arg = name;
    }
    if (b == NULL) {
        if (err != NULL) {
            int w = snprintf(err, (size_t)errlen, "CAN '%s': no backend '%.*s' in this program (it has:", name,
                             (int)len, name);
            for (int i = 0; i < CAN_MAX_BACKENDS && w > 0 && w < errlen; i++) {
                if (registry[i] != NULL) {
                    w += snprintf(err + w, (size_t)(errlen - w), " %s:", registry[i]->scheme);
                }
            }
            if (w > 0 && w < errlen) {
                snprintf(err + w, (size_t)(errlen - w), ")");
            }
        }
        return CAN_E_NO_BACKEND;
    }
    return b->open(c, arg, err, errlen);
}

bool can_frame_valid(const can_frame_t *f)
{
    return f != NULL && f->id <= 0x7FFu && f->dlc <= 8;
}

bool can_filters_accept(const can_filter_t *flt, int n, uint32_t id)
{
    if (n <= 0) {
        return true;
    }
    for (int i = 0; i < n; i++) {
        bool match = (id & flt[i].mask) == (flt[i].id & flt[i].mask);
        if (match != flt[i].invert) {
            return true;
        }
    }
    return false;
}

can_err_t can_send(can_if_t *c, const can_frame_t *f)
{
    if (c == NULL || c->ops == NULL || !can_frame_valid(f)) {
        if (c != NULL) {
            c->stats.tx_errors++;
        }
        return CAN_E_ARG;
    }
    can_err_t e = c->ops->send(c, f);
    if (e == CAN_OK) {
        c->stats.tx_frames++;
    } else {
        c->stats.tx_errors++;
    }
    return e;
}

can_err_t can_recv(can_if_t *c, can_frame_t *f, int64_t timeout_us)
{
    if (c == NULL || c->ops == NULL || f == NULL) {
        return CAN_E_ARG;
    }
    can_err_t e = c->ops->recv(c, f, timeout_us);
    if (e == CAN_OK) {
        c->stats.rx_frames++;
    } else if (e == CAN_E_TIMEOUT) {
        c->stats.timeouts++;
    }
    return e;
}

can_err_t can_set_filters(can_if_t *c, const can_filter_t *flt, int n)
{
    if (c == NULL || c->ops == NULL || n < 0 || n > CAN_MAX_FILTERS || (n > 0 && flt == NULL)) {
        return CAN_E_ARG;
    }
    for (int i = 0; i < n; i++) {
        c->filters[i] = flt[i];
    }
    c->n_filters = n;
    return c->ops->set_filters ? c->ops->set_filters(c, flt, n) : CAN_OK;
}

int64_t can_now_us(can_if_t *c) { return c->ops->now_us(c); }

void can_wait_us(can_if_t *c, int64_t us)
{
    if (us > 0) {
        c->ops->wait_us(c, us);
    }
}

can_stats_t can_get_stats(const can_if_t *c) { return c->stats; }

can_state_t can_get_state(const can_if_t *c)
{
    return c != NULL && c->ops != NULL ? c->state : CAN_STATE_ERROR_ACTIVE;
}

int can_sys_errno(const can_if_t *c) { return c != NULL ? c->sys_errno : 0; }

void can_close(can_if_t *c)
{
    if (c != NULL && c->ops != NULL) {
        c->ops->close(c);
        c->ops = NULL;
    }
}
