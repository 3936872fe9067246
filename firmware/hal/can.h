/*
 * can.h - the one CAN contract the controller and the simulator use, in the
 * spirit of CANopenNode's CO_driver.h and Zephyr's drivers/can.h: open a
 * backend, send a frame, receive with a timeout, set acceptance filters,
 * read statistics, close. No allocation after open; one endpoint per
 * can_if_t; an endpoint never receives its own frames.
 *
 * Backends:
 *   can_socketcan_open  - Linux SocketCAN raw socket (vcan0, can0, ...)
 *   can_loopback_open   - an in-memory bus (can_loopback.h) for tests, with
 *                         a virtual clock and seeded fault injection
 *
 * Time: every endpoint has a clock (can_now_us): CLOCK_MONOTONIC for
 * SocketCAN, the bus's virtual clock for the loopback. Timeouts and
 * can_wait_us are measured on it, so the same controller code runs in real
 * time on a socket and in lockstep on the loopback.
 */
#ifndef ARM_CAN_H
#define ARM_CAN_H

#include <stdbool.h>
#include <stdint.h>

#include "puck.h" /* can_frame_t */

#define CAN_MAX_FILTERS 8

typedef enum {
    CAN_OK = 0,
    CAN_E_TIMEOUT,        /* nothing arrived within the timeout */
    CAN_E_NOT_SUPPORTED,  /* the kernel has no SocketCAN (socket(PF_CAN) gives EAFNOSUPPORT) */
    CAN_E_NO_DEVICE,      /* no such interface (e.g. vcan0 not created) */
    CAN_E_IO,             /* a read/write/bind failed (errno kept in can_if_t.sys_errno) */
    CAN_E_ARG,            /* bad frame (ID > 0x7FF, DLC > 8), bad filter count, closed endpoint */
    CAN_E_FULL,           /* transmit queue full */
} can_err_t;

const char *can_strerror(can_err_t e);

/** Acceptance filter: a frame passes when (id & mask) == (filter.id & mask), or the opposite if invert. */
typedef struct {
    uint32_t id;
    uint32_t mask;
    bool invert;
} can_filter_t;

/** Per-endpoint counters. */
typedef struct {
    uint64_t tx_frames;    /* frames handed to the bus */
    uint64_t rx_frames;    /* frames delivered to the caller */
    uint64_t tx_errors;    /* sends that failed */
    uint64_t rx_filtered;  /* frames dropped by the filters (loopback; SocketCAN filters in the kernel) */
    uint64_t rx_overflow;  /* frames lost to a full receive queue */
    uint64_t timeouts;     /* receives that timed out */
} can_stats_t;

typedef struct can_if can_if_t;

/** A backend's operations (the vtable). */
typedef struct {
    can_err_t (*send)(can_if_t *c, const can_frame_t *f);
    can_err_t (*recv)(can_if_t *c, can_frame_t *f, int64_t timeout_us);
    can_err_t (*set_filters)(can_if_t *c, const can_filter_t *flt, int n);
    int64_t (*now_us)(can_if_t *c);
    void (*wait_us)(can_if_t *c, int64_t us);
    void (*close)(can_if_t *c);
} can_ops_t;

/** An open endpoint. Fill by a backend's open function; treat as opaque. */
struct can_if {
    const can_ops_t *ops;
    void *impl;       /* backend state (loopback endpoint) */
    int fd;           /* SocketCAN socket, -1 otherwise */
    int sys_errno;    /* errno of the last failing system call */
    char name[32];    /* interface name, for messages */
    can_filter_t filters[CAN_MAX_FILTERS];
    int n_filters;    /* 0 = accept everything */
    bool user_filters; /* SocketCAN: the kernel refused CAN_RAW_FILTER (ENOPROTOOPT, e.g. under qemu-user): filter here */
    can_stats_t stats;
};

/** Sends one frame (non-blocking; CAN_E_FULL when the queue is full). */
can_err_t can_send(can_if_t *c, const can_frame_t *f);
/**
 * Receives one frame that passes the filters: timeout_us 0 polls, < 0 waits
 * forever (SocketCAN only; the loopback treats it as 1 s).
 */
can_err_t can_recv(can_if_t *c, can_frame_t *f, int64_t timeout_us);
/** Replaces the filters (n = 0: accept all). Any filter passing accepts the frame. */
can_err_t can_set_filters(can_if_t *c, const can_filter_t *flt, int n);
/** The endpoint's clock in µs. */
int64_t can_now_us(can_if_t *c);
/** Lets us µs pass on the endpoint's clock (sleeps, or advances the loopback). */
void can_wait_us(can_if_t *c, int64_t us);
/** Counters so far. */
can_stats_t can_get_stats(const can_if_t *c);
/** Closes the endpoint (idempotent). */
void can_close(can_if_t *c);

/** True when filters flt[0..n) accept id (n = 0 accepts all). */
bool can_filters_accept(const can_filter_t *flt, int n, uint32_t id);
/** True when f is a valid classical frame (ID <= 0x7FF, DLC <= 8). */
bool can_frame_valid(const can_frame_t *f);

/**
 * Opens a raw SocketCAN endpoint on interface ifname ("vcan0", "can0").
 * CAN_E_NOT_SUPPORTED when the kernel lacks AF_CAN, CAN_E_NO_DEVICE when the
 * interface does not exist; err (if not NULL) gets a sentence saying which.
 */
can_err_t can_socketcan_open(can_if_t *c, const char *ifname, char *err, int errlen);
/**
 * Wraps an already open and bound raw CAN socket fd (e.g. handed over by a
 * supervising process) as a SocketCAN endpoint named name; close() closes fd.
 */
can_err_t can_socketcan_attach(can_if_t *c, int fd, const char *name);

#endif
