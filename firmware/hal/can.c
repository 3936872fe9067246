#include "can.h"

#include <string.h>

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
