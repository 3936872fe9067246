/*
 * can_inproc.h - an in-process CAN bus between threads, on the wall clock.
 *
 * The loopback backend (can_loopback.h) runs on a virtual clock in one
 * thread; measuring the controller's real-time loop natively (this kernel
 * has no SocketCAN) needs the same frames between two threads in real time:
 * the controller's and the emulated robot's (armhil, the harness with the
 * in-process robot; armctl --can inproc runs it). Every
 * endpoint has a bounded queue (CAN_INPROC_QUEUE_LEN frames; a full queue
 * drops and counts, like a socket's receive buffer), filters are applied on
 * receive, an endpoint never receives its own frames, and the clock is
 * CLOCK_MONOTONIC in µs. Sending takes a mutex and signals a condition
 * variable: a few µs, no allocation.
 */
#ifndef ARM_CAN_INPROC_H
#define ARM_CAN_INPROC_H

#include "can.h"

#define CAN_INPROC_MAX_ENDPOINTS 4
#define CAN_INPROC_QUEUE_LEN 512

typedef struct can_inproc_bus can_inproc_bus_t;

/** Creates an empty bus. NULL when out of memory or the clock/condition set-up fails. */
can_inproc_bus_t *can_inproc_bus_create(void);

/** Frees the bus; every endpoint must be closed first. NULL is fine. */
void can_inproc_bus_destroy(can_inproc_bus_t *bus);

/** Opens endpoint c on bus. CAN_E_FULL when CAN_INPROC_MAX_ENDPOINTS are open. */
can_err_t can_inproc_open(can_if_t *c, can_inproc_bus_t *bus, const char *name);

/**
 * Batched sending for endpoint c (on = true): its frames are queued at once as before, but the
 * receivers are woken only when c next receives (can_recv, also a poll) or closes - one wake-up for a
 * burst instead of one per frame. For a thread that answers in bursts and then waits, like the
 * in-process robot answering GET P with one frame per puck: when the receiver runs at a higher
 * priority on the same CPU, every per-frame wake-up preempts the sender, two context switches a frame
 * (measured, docs/hil.md). A receiver already waiting sees a burst at the latest when its own timeout
 * expires, so nothing is lost if the sender never waits again. off wakes whatever is owed.
 */
void can_inproc_set_batch(can_if_t *c, bool on);

/** Frames dropped on the bus because a receiver's queue was full. */
uint64_t can_inproc_overflows(const can_inproc_bus_t *bus);

#endif
