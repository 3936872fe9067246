/*
 * wam_bus.h - the controller's side of the Puck bus: libbarrett's start-up
 * sequence and the per-cycle exchange, over any can.h backend.
 *
 * Start-up (wam_bus_startup, then wam_bus_wait_active), as libbarrett 1.2.4
 * ProductManager / SafetyModule / LowLevelWam do it (wam.md §4.5):
 *   1. enumerate IDs 1..31 with GET STAT (enumerate_timeout_s each); GET ROLE
 *      and VERS of every node found; every configured puck and the safety
 *      module must be present with a supported firmware (puck_table_for);
 *   2. safety module: reset VL1, VL2, TL1, TL2 (SET DEF = prop, SET LOAD =
 *      prop, GET STAT), then write the configured limits;
 *   3. poll the safety module's MODE every 0.25 s until IDLE; GET ZERO;
 *   4. wake pucks in RESET: SET STAT = 2 wake_gap_s apart, wait wake_wait_s,
 *      GET STAT must read READY;
 *   5. GET CTS and IPNM of every puck (they replace the configured values);
 *   6. SET MODE = IDLE to group 0x404;
 *   7. if ZERO != 1 (libbarrett LowLevelWam::definePosition): SET IFAULT = 5 on
 *      the safety module, SET P = floor(j2pp·home) on every puck, SET ZERO = 1;
 *      then (zeroed or not) SET IFAULT = 5 again, as LowLevelWam's constructor
 *      ends; a read-back GET ZERO and GET MODE closes the sequence;
 *   8. (wam_bus_wait_active) poll MODE every 50 ms until ACTIVE.
 * GETs are idempotent and re-sent up to property_retries times; SETs are not
 * acknowledged by the protocol and are sent once.
 *
 * Each cycle: wam_bus_request_positions (drains late replies of the last
 * cycle, sends GET P to 0x404), wam_bus_collect_positions (waits until every
 * puck has answered or position_timeout_s has passed; at k/(R+1) of it,
 * k = 1..R = position_retries, it re-sends GET P to the pucks still silent,
 * or to the group when none answered), then
 * wam_bus_send_torques (packed torques to 0x401 and 0x402). A puck that
 * misses a cycle keeps its last position and makes the link DEGRADED;
 * miss_cycles_fault consecutive misses make it FAULT (latched): zero torques
 * and SET MODE = IDLE to 0x404 (the pucks brake), and every later torque
 * frame carries zeros.
 *
 * Late replies (the protocol has no sequence numbers): a puck that missed a
 * cycle may still have its reply in flight, and that reply would arrive in
 * the next cycle looking fresh. So until such a puck is back in step, every
 * GET P is followed by a GET of a marker property to it, whose code rotates
 * each cycle through WAM_BUS_MARKERS codes (the reply echoes the code: a
 * sequence number of sorts). A puck answers in order, so its position reply
 * counts as this cycle's only if this cycle's marker reply follows it (or
 * precedes a later one, a retry's); otherwise the puck missed the cycle (the
 * position is still taken as the newest heard). A link whose replies come a
 * period or more late thus misses every cycle and goes FAULT after
 * miss_cycles_fault cycles, like a silent puck. When every puck missed the
 * last cycle (a lost GET P, or the whole link late), one of them in turn
 * stands for all (markers to all would double the cycle's frames past the
 * deadline). No extra frame while every puck answers in time.
 *
 * Torque mode (wam_bus_pucks_mode): the controller says each cycle which MODE
 * it wants the pucks in. IDLE: zero torques and SET MODE = IDLE to 0x404 once
 * per change. TORQUE: SET MODE = TORQUE and a GET MODE to 0x404 at once, then
 * a GET MODE to 0x404 after every GET P until every puck has answered MODE = TORQUE
 * (WAM_TORQUE_CONFIRMED) or timeout_s has passed (WAM_TORQUE_TIMEOUT, the
 * text names the first puck not confirmed and the MODE it reported).
 *
 * The safety module's SET MODE broadcasts (0x540, libbarrett discards them)
 * are decoded: an IDLE broadcast while ACTIVE makes wam_bus ask the module
 * its MODE and PEN (no waiting: the replies are taken in the cycle's
 * receive path), and wam_bus_safety gives the verdict with its cause.
 *
 * Clocks: start-up (enumeration, safety module, wake, zeroing, wait_active)
 * and the per-cycle wait for position replies run on the CAN endpoint's clock
 * (can_now_us: CLOCK_MONOTONIC on SocketCAN and in-process). The in-run
 * timeouts that decide what the controller does, the torque-mode handshake's
 * timeout_s and the age at which an unanswered GET MODE counts as lost
 * (property_timeout_s), run on the run clock: the endpoint's clock in real
 * time; with cfg->lockstep, stats.cycles x period_s, so a host that stalls
 * the controller or the simulator between two cycles trips none of them and
 * the handshake ends in the same cycle whatever the host's load. In lockstep
 * a GET MODE is also asked again only two cycles after the last one: by then
 * its replies (sent by the pucks before the cycle's step) have been read,
 * whenever the host ran the two threads.
 */
#ifndef ARM_WAM_BUS_H
#define ARM_WAM_BUS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "can.h"
#include "puck.h"

/* the loaded bus configuration (firmware/config/bus_config.h, which wam_bus.c includes): by pointer
 * only, so that this header needs nothing from firmware/config */
typedef struct bus_config bus_config_t;

typedef enum {
    WAM_BUS_OK = 0,
    WAM_BUS_E_CAN,           /* the CAN backend failed (see msg) */
    WAM_BUS_E_MISSING_PUCK,  /* a configured puck or the safety module did not answer enumeration */
    WAM_BUS_E_FIRMWARE,      /* a node's ROLE/VERS has no supported property table */
    WAM_BUS_E_TIMEOUT,       /* a reply or a state did not come in time */
    WAM_BUS_E_WAKE,          /* a puck did not reach STAT = READY after the wake */
    WAM_BUS_E_ESTOP,         /* the safety module is in E-stop */
    WAM_BUS_E_STATE,         /* call out of order (e.g. a cycle before start-up) */
    WAM_BUS_E_FAULT,         /* the link is in FAULT (latched) */
} wam_bus_err_t;

const char *wam_bus_strerror(wam_bus_err_t e);

typedef enum {
    WAM_LINK_OK = 0,      /* every puck answered this cycle */
    WAM_LINK_DEGRADED,    /* some puck missed 1..miss_cycles_fault-1 consecutive cycles */
    WAM_LINK_FAULT,       /* a puck missed miss_cycles_fault cycles: safe hold, latched */
} wam_link_status_t;

const char *wam_link_status_name(wam_link_status_t s);

typedef enum {
    WAM_BUS_STATE_INIT = 0,
    WAM_BUS_STATE_READY,  /* start-up done, pucks IDLE */
    WAM_BUS_STATE_ACTIVE, /* safety module ACTIVE */
} wam_bus_state_t;

typedef struct {
    uint64_t cycles;            /* GET P requests sent */
    uint64_t replies;           /* position replies accepted in their cycle */
    uint64_t lost_replies;      /* puck-cycles without a reply by the deadline */
    uint64_t late_replies;      /* position replies that came after their deadline */
    uint64_t duplicate_replies; /* a second reply of one puck in one cycle */
    uint64_t retries;           /* individual GET P re-requests */
    uint64_t degraded_cycles;   /* cycles that ended DEGRADED */
    uint64_t property_retries;  /* GETs re-sent during start-up */
    uint64_t ignored_frames;    /* frames of other kinds */
    uint64_t resync_markers;    /* marker GETs sent to pucks that missed a cycle (see above) */
    uint64_t unconfirmed_replies; /* puck-cycles with a position reply but not this cycle's marker (missed) */
    uint64_t safety_broadcasts; /* the safety module's SET MODE broadcasts (0x540) */
    uint64_t bad_frames;        /* frames that break the protocol */
    uint64_t saturated;         /* motor torques clamped at ±8191 */
    int max_consecutive_miss;   /* worst run of misses of any puck (until the link FAULT) */
    int64_t last_cycle_us;      /* GET P to last reply of the last complete cycle */
} wam_bus_stats_t;

/* Marker property codes a resyncing puck is asked for, one per cycle in turn (>= miss_cycles_fault at
 * 500 Hz and 1 kHz: a stream late by a whole multiple of them is first silent for that many cycles). */
#define WAM_BUS_MARKERS 16

/** The safety module's verdict for the controller (wam_bus_safety). */
typedef enum {
    WAM_SAFETY_OK = 0, /* no IDLE broadcast while ACTIVE (or TORQUE broadcast since) */
    WAM_SAFETY_IDLED,  /* it set the pucks IDLE while ACTIVE: a torque/velocity/heartbeat fault or Shift-idle */
    WAM_SAFETY_ESTOP,  /* the same, and it reports MODE = E-stop */
} wam_safety_event_t;

/** What the safety module has told the bus: its broadcasts and the MODE/PEN replies they prompt. */
typedef struct {
    int32_t puck_mode; /* the MODE it last broadcast to the pucks (PUCK_MODE_*), -1: none yet */
    int32_t mode;      /* its own MODE (SAFETY_MODE_*) from the last reply, -1: unknown */
    int32_t pen;       /* its PEN word from the last reply, -1: unknown */
    bool idled;        /* an IDLE broadcast came while the bus was ACTIVE (until a TORQUE broadcast) */
    bool asked;        /* its MODE and PEN were asked in a cycle: that cycle waits for them too */
    uint64_t idle_cycle; /* stats.cycles when that broadcast came */
    uint32_t seq;      /* +1 at every change of the verdict or its cause (a new report) */
} wam_safety_t;

/** Where the pucks' torque mode stands (wam_bus_pucks_mode, wam_bus_torque). */
typedef enum {
    WAM_TORQUE_OFF = 0,   /* IDLE asked (or nothing yet) */
    WAM_TORQUE_PENDING,   /* SET MODE = TORQUE sent, not every puck has confirmed it yet */
    WAM_TORQUE_CONFIRMED, /* every puck answered GET MODE with TORQUE since the request */
    WAM_TORQUE_TIMEOUT,   /* some puck did not confirm within the timeout (latched until IDLE) */
} wam_torque_state_t;

/** The torque-mode handshake (see above). */
typedef struct {
    wam_torque_state_t state;
    int want;                          /* the MODE last asked by wam_bus_pucks_mode, -1: none */
    int64_t t_request_us;              /* when SET MODE = TORQUE was sent (run clock, µs) */
    int64_t timeout_us;
    bool confirmed[PUCK_MAX_MOTORS];   /* by motor */
    int32_t mode[PUCK_MAX_MOTORS];     /* MODE last read back, by motor (-1: no reply yet) */
    uint64_t mode_gets;                /* GET MODE frames sent for it */
    int replies;                       /* MODE replies to the last GET MODE so far */
    int64_t t_get_us;                  /* when the last GET MODE was sent (run clock, µs) */
} wam_torque_t;

typedef struct {
    can_if_t *can;
    const bus_config_t *cfg;
    int n;                         /* motors = pucks */
    puck_transmission_t tx;        /* with CTS/IPNM as the pucks reported */
    wam_bus_state_t state;
    wam_link_status_t status;
    int fault_node;                /* the puck that caused FAULT, 0 if none */
    int32_t p[PUCK_MAX_MOTORS];    /* last motor positions, counts (by motor) */
    int miss[PUCK_MAX_MOTORS];     /* consecutive missed cycles (by motor) */
    bool got[PUCK_MAX_MOTORS];     /* replied in the current cycle */
    bool resync[PUCK_MAX_MOTORS];  /* missed the last cycle: needs this cycle's marker (by motor; see above) */
    bool pend[PUCK_MAX_MOTORS];    /* a position reply this cycle still waiting for the marker (by motor) */
    bool marked[PUCK_MAX_MOTORS];  /* this cycle's marker reply came (by motor) */
    int marker_code;               /* property code of this cycle's marker */
    wam_safety_t safety;
    wam_torque_t torque;
    int retries_left;
    bool cycle_open;
    int64_t t_request_us;
    bool found[PUCK_MAX_NODE + 1];
    int32_t role[PUCK_MAX_NODE + 1], vers[PUCK_MAX_NODE + 1], stat[PUCK_MAX_NODE + 1];
    uint32_t enumerate_rescans; /* configured nodes the scan missed and the retries found (start-up) */
    int32_t safety_zero;
    wam_bus_stats_t stats;
    char msg[200];                 /* detail of the last error */
} wam_bus_t;

/** Binds wb to an open CAN endpoint and a loaded bus config (both outlive wb). Sets the receive filter. */
wam_bus_err_t wam_bus_init(wam_bus_t *wb, can_if_t *can, const bus_config_t *cfg);

/** Steps 1-7 above; home_jp = the joint angles (rad) the arm rests at for zeroing. Detail in wb->msg. */
wam_bus_err_t wam_bus_startup(wam_bus_t *wb, const real_t *home_jp);
/** Step 8: waits up to wait_active_timeout_s for the safety module's ACTIVE. */
wam_bus_err_t wam_bus_wait_active(wam_bus_t *wb);

/** GET property prop of node (table by its firmware) into *value, with timeout and retries. */
wam_bus_err_t wam_bus_get_property(wam_bus_t *wb, int node, puck_prop_t prop, int32_t *value);
/** SET property prop of node (or group 0x400|g) to value. */
wam_bus_err_t wam_bus_set_property(wam_bus_t *wb, uint32_t to, puck_prop_t prop, int32_t value);

/** Starts a cycle: drains late replies, sends GET P to 0x404. */
wam_bus_err_t wam_bus_request_positions(wam_bus_t *wb);
/**
 * Never waits: takes the position replies already received; true when every
 * puck has answered (then wam_bus_collect_positions returns at once). For a
 * loop that does other work between GET P and the deadline.
 */
bool wam_bus_poll_positions(wam_bus_t *wb);
/** Ends the positions phase (waits until all replies or the deadline): jp (rad, by joint) from the latest counts; returns the link status. */
wam_link_status_t wam_bus_collect_positions(wam_bus_t *wb, real_t *jp);
/** Sends jt (N·m, by joint) as packed puck torques (zeros once FAULT). */
wam_bus_err_t wam_bus_send_torques(wam_bus_t *wb, const real_t *jt);
/** Zero torques and SET MODE = IDLE to 0x404: the pucks brake. The torque handshake is OFF after it. */
wam_bus_err_t wam_bus_safe_hold(wam_bus_t *wb);

/**
 * The MODE the controller wants the pucks in, called once per cycle after the controller's step
 * (PUCK_MODE_IDLE or PUCK_MODE_TORQUE; anything else, a call before start-up or timeout_s outside
 * (0, 1e6) s is WAM_BUS_E_STATE). A change to IDLE sends zero torques and SET MODE = IDLE to 0x404
 * (wam_bus_safe_hold) and returns *idled = true (idled may be NULL); a change to TORQUE sends SET
 * MODE = TORQUE and GET MODE to 0x404 and starts the confirmation, which must complete within
 * timeout_s. Repeating the same mode sends nothing (after wam_bus_safe_hold any mode is a change).
 */
wam_bus_err_t wam_bus_pucks_mode(wam_bus_t *wb, int mode, double timeout_s, bool *idled);

/**
 * The torque-mode handshake's state; text (len bytes, may be NULL) gets "7/7 pucks confirmed MODE =
 * torque" or, for a timeout, "puck 3 did not confirm MODE = torque within 0.10 s (reports MODE 0 =
 * idle)" / "(no reply to GET MODE)". Timeouts are judged here against the run clock (see Clocks).
 */
wam_torque_state_t wam_bus_torque(wam_bus_t *wb, char *text, size_t len);

/**
 * The safety module's verdict (wb->safety; wb->safety.seq tells a new one) and, into text (len
 * bytes, may be NULL), its cause from the module's MODE and PEN: "safety module: E-stop (pendant)",
 * "safety module: E-stop (velocity fault)", "safety module idled the pucks (torque fault)", ...
 * ("cause not read yet" until the MODE reply is in).
 */
wam_safety_event_t wam_bus_safety(const wam_bus_t *wb, char *text, size_t len);

#endif
