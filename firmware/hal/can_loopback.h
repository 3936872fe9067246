/*
 * can_loopback.h - an in-memory CAN bus for tests and in-process runs.
 *
 * Several endpoints (can_if_t) share one bus; a frame sent by one is queued
 * for every other endpoint whose filters accept it. The bus has a virtual
 * clock in µs: receives with a timeout and can_wait_us advance it to the
 * next event instead of sleeping, so a test of many seconds runs in
 * milliseconds and is exactly reproducible.
 *
 * Wire time: with a bitrate set, each frame occupies the wire for its exact
 * bit count (bus_time.h, stuffing included) after the previous frame ends,
 * and is delivered when its last bit is on the wire. Bitrate 0 delivers
 * immediately.
 *
 * Lockstep: an idle hook (e.g. the emulated pucks) runs whenever an endpoint
 * waits; it may send frames and returns the next virtual time it wants to
 * run again (or -1).
 *
 * Fault injection, seeded and deterministic: drop a fraction of frames,
 * delay the frames of one sender node (or all), silence a sender node.
 */
#ifndef ARM_CAN_LOOPBACK_H
#define ARM_CAN_LOOPBACK_H

#include <stdbool.h>
#include <stdint.h>

#include "can.h"

#define CANLB_MAX_ENDPOINTS 8
#define CANLB_QUEUE_LEN 256

typedef struct {
    can_frame_t f;
    int64_t t_us; /* delivery time */
} canlb_item_t;

typedef struct {
    bool open;
    can_if_t *c;
    int count;
    canlb_item_t q[CANLB_QUEUE_LEN];
} canlb_endpoint_t;

/** Idle hook: runs at virtual time now_us; returns the next time it wants to run, or -1. */
typedef int64_t (*canlb_idle_hook_t)(void *ctx, int64_t now_us);

typedef struct {
    uint64_t frames;       /* frames put on the wire */
    uint64_t dropped;      /* frames dropped by injection */
    uint64_t silenced;     /* frames of silenced senders dropped */
    uint64_t delayed;      /* frames delivered late by injection */
    uint64_t bits;         /* bits on the wire (with a bitrate) */
    uint64_t overflow;     /* deliveries lost to full queues */
} canlb_stats_t;

typedef struct {
    int64_t now_us;
    int32_t bitrate_bit_s;   /* 0: no wire time */
    int64_t wire_free_ns;    /* when the wire is free again */
    canlb_endpoint_t ep[CANLB_MAX_ENDPOINTS];
    canlb_idle_hook_t hook;
    void *hook_ctx;
    int64_t hook_wake_us;    /* -1: none */
    bool in_hook;
    uint64_t rng;            /* xorshift64 state */
    uint32_t drop_ppm;       /* drop probability in parts per million */
    int64_t delay_us[32];    /* extra delivery delay per sender node */
    uint32_t silenced_mask;  /* bit n: frames from node n are dropped */
    canlb_stats_t stats;
} can_loopback_bus_t;

/** Starts an empty bus at virtual time 0 with bitrate (0 = instantaneous) and RNG seed. */
void can_loopback_bus_init(can_loopback_bus_t *bus, int32_t bitrate_bit_s, uint64_t seed);
/** Opens endpoint c on bus. CAN_E_FULL when all CANLB_MAX_ENDPOINTS are in use. */
can_err_t can_loopback_open(can_if_t *c, can_loopback_bus_t *bus, const char *name);
/** Installs the idle hook (NULL removes it). */
void can_loopback_set_idle_hook(can_loopback_bus_t *bus, canlb_idle_hook_t hook, void *ctx);
/** Drops each frame with probability ppm/1e6 (0 = none, 1000000 = all). */
void can_loopback_set_drop(can_loopback_bus_t *bus, uint32_t ppm);
/** Delays frames sent by node (0..31; -1 = every node) by delay_us. */
void can_loopback_set_delay(can_loopback_bus_t *bus, int node, int64_t delay_us);
/** Silences (or un-silences) sender node (0..31): its frames never arrive. */
void can_loopback_silence(can_loopback_bus_t *bus, int node, bool silent);
/** Sets endpoint c's error state (what can_get_state reports; the bus still carries its frames). */
void can_loopback_set_state(can_if_t *c, can_state_t s);
/**
 * Registers bus under name (< 16 characters; the same name again replaces it) for can_open's
 * "loopback:NAME". Returns 0, or -1 when the name is too long or the 4 slots are taken.
 */
int can_loopback_bus_register(can_loopback_bus_t *bus, const char *name);
/** The registry's open function: an endpoint named name on the bus registered under name. */
can_err_t can_loopback_open_named(can_if_t *c, const char *name, char *err, int errlen);
/** Advances the virtual clock by us, running the hook at every event on the way. */
void can_loopback_advance(can_loopback_bus_t *bus, int64_t us);

#endif
