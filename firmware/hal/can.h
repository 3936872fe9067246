/*
 * can.h - the one CAN contract the controller and the simulator use, in the
 * spirit of CANopenNode's CO_driver.h and Zephyr's drivers/can.h: open a
 * backend by name, send a frame, receive with a timeout, set acceptance
 * filters, read statistics and the bus state, close. No allocation after
 * open; one endpoint per can_if_t; an endpoint never receives its own frames.
 *
 * Backends, opened by a URL-like name through one registry (can_open):
 *   socketcan:IFACE - Linux SocketCAN raw socket (vcan0, can0, ...); a bare
 *                     name without ':' ("vcan0") means the same
 *   loopback:NAME   - an in-memory bus (can_loopback.h) registered under NAME
 *                     with can_loopback_bus_register, for tests; a virtual
 *                     clock and seeded fault injection
 *   inproc:         - registered at run time by the program that has it (the
 *                     in-process robot's harness, sim/main/armhil.c: a bus
 *                     between threads); a controller binary does not carry it
 * Each backend keeps its own state in the endpoint's private storage; only
 * the backend's file reads it.
 *
 * Time: every endpoint has a clock (can_now_us): CLOCK_MONOTONIC for
 * SocketCAN, the bus's virtual clock for the loopback. Timeouts and
 * can_wait_us are measured on it, so the same controller code runs in real
 * time on a socket and in lockstep on the loopback.
 *
 * Bus state (can_get_state): the controller's error state as ISO 11898
 * defines it: error-active, warning (an error counter >= 96), error-passive
 * (>= 128), bus-off (> 255). SocketCAN reports it in error frames
 * (CAN_ERR_FLAG, decoded by can_socketcan_state_from_error); the loopback's
 * is set by tests (can_loopback_set_state).
 */
#ifndef ARM_CAN_H
#define ARM_CAN_H

#include <stdbool.h>
#include <stdint.h>

#define CAN_MAX_FILTERS 8
#define CAN_MAX_BACKENDS 8     /* registry slots (built-ins included) */
#define CAN_IF_PRIV_BYTES 64   /* a backend's private state inside can_if_t */

/** A classical CAN frame: 11-bit ID, 0..8 data bytes (the core's puck.h repeats this definition). */
#ifndef ARM_CAN_FRAME_T
#define ARM_CAN_FRAME_T
typedef struct arm_can_frame {
    uint32_t id;     /* 11-bit standard identifier */
    uint8_t dlc;     /* data length, 0..8 */
    uint8_t data[8]; /* payload; bytes past dlc are zero */
} can_frame_t;
#endif

typedef enum {
    CAN_OK = 0,
    CAN_E_TIMEOUT,        /* nothing arrived within the timeout */
    CAN_E_NOT_SUPPORTED,  /* the kernel has no SocketCAN (socket(PF_CAN) gives EAFNOSUPPORT) */
    CAN_E_NO_DEVICE,      /* no such interface (e.g. vcan0 not created) */
    CAN_E_IO,             /* a read/write/bind failed (can_sys_errno gives the errno) */
    CAN_E_ARG,            /* bad frame (ID > 0x7FF, DLC > 8), bad filter count, closed endpoint, bad name */
    CAN_E_FULL,           /* transmit queue full */
    CAN_E_NO_BACKEND,     /* can_open: no backend of that scheme in this program */
} can_err_t;

/** The endpoint's error state (ISO 11898-1 fault confinement). */
typedef enum {
    CAN_STATE_ERROR_ACTIVE = 0, /* normal */
    CAN_STATE_ERROR_WARNING,    /* an error counter reached 96 */
    CAN_STATE_ERROR_PASSIVE,    /* an error counter reached 128: no active error flags */
    CAN_STATE_BUS_OFF,          /* the transmit error counter passed 255: off the bus */
} can_state_t;

const char *can_state_name(can_state_t s);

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

/**
 * An open endpoint, filled by a backend's open function. Callers use the functions below only; the
 * fields are the contract's common state (written by can.c and the backends) and priv is the
 * backend's own (each backend file defines what it holds there).
 */
struct can_if {
    const can_ops_t *ops;
    char name[32];    /* interface name, for messages */
    can_filter_t filters[CAN_MAX_FILTERS];
    int n_filters;    /* 0 = accept everything */
    can_state_t state; /* error state, kept up to date by the backend */
    int sys_errno;    /* errno of the last failing system call (0: none) */
    can_stats_t stats;
    _Alignas(8) unsigned char priv[CAN_IF_PRIV_BYTES]; /* the backend's private state */
};

/** A backend the registry can open: scheme "socketcan", "loopback", "inproc", ... */
typedef struct {
    const char *scheme;
    const char *help; /* one line: what arg means */
    /* opens c on arg (the text after "scheme:"); err (if not NULL) gets a sentence on failure */
    can_err_t (*open)(can_if_t *c, const char *arg, char *err, int errlen);
} can_backend_t;

/**
 * Adds backend b (which outlives the program's use of the registry) to the registry. CAN_E_ARG when
 * its scheme is already registered or empty, CAN_E_FULL when all CAN_MAX_BACKENDS slots are taken.
 */
can_err_t can_register_backend(const can_backend_t *b);
/**
 * Opens endpoint c by name: "scheme:arg" with a registered scheme, or a bare name: a registered
 * scheme with an empty arg ("inproc"), else a SocketCAN interface ("vcan0"). CAN_E_NO_BACKEND (with
 * the schemes this program has in err) when the scheme is not registered.
 */
can_err_t can_open(can_if_t *c, const char *name, char *err, int errlen);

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
/** The endpoint's error state (CAN_STATE_ERROR_ACTIVE for a closed endpoint). */
can_state_t can_get_state(const can_if_t *c);
/** errno of the endpoint's last failing system call (0: none). */
int can_sys_errno(const can_if_t *c);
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
/** True when the SocketCAN endpoint filters in user space (the kernel refused CAN_RAW_FILTER). */
bool can_socketcan_user_filters(const can_if_t *c);
/**
 * The error state after a SocketCAN error frame (can_id with CAN_ERR_FLAG, data its 8 bytes, as
 * linux/can/error.h defines them): bus-off on CAN_ERR_BUSOFF, error-active on CAN_ERR_RESTARTED or a
 * controller report of CAN_ERR_CRTL_ACTIVE, passive / warning on the controller's RX/TX reports;
 * otherwise prev.
 */
can_state_t can_socketcan_state_from_error(uint32_t can_id, const uint8_t data[8], can_state_t prev);

#endif
