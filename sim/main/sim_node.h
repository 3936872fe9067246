/*
 * sim_node.h - the simulated robot as one CAN node set: the ODE world
 * (sim/world.h) driven by the emulated pucks and safety module
 * (sim/pucks.h) on a CAN endpoint, with the bus-time model charging every
 * frame (bus_time.h). Used by armsim (SocketCAN, vcan0) and by armctl's
 * in-process plant (--can inproc, a second thread).
 *
 * Clocks. Until the first packed-torque frame (the controller's start-up)
 * the node's clock follows the wall clock, so the pucks boot and the
 * pendant's activate happens as on the real arm. Then:
 *   lockstep: the CAN traffic is the clock; when the cycle's torque frames
 *     (one per torque group) have arrived, the world steps exactly one
 *     control period and the clock advances by it; the next GET P is
 *     answered from the new state. Deterministic, as fast as possible.
 *   realtime: the world steps one period every period of wall time with the
 *     latest torques (absolute-time deadlines), whatever the controller does;
 *     the safety module's heartbeat watches the controller.
 *
 * Units: SI (m, rad, s, N·m); times in µs on the node clock.
 */
#ifndef ARM_SIM_NODE_H
#define ARM_SIM_NODE_H

#include <stdbool.h>
#include <stdint.h>

#include "bus_config.h"
#include "bus_time.h"
#include "can.h"
#include "chain.h"
#include "pucks.h"
#include "sim_config.h"
#include "world.h"

#define SIM_NODE_MAX_SEGMENTS 8

typedef struct sim_node {
    /* configuration (filled by the caller before sim_node_init) */
    const chain_model_t *m;
    const bus_config_t *bus;
    const sim_config_t *scfg;
    double period_s;          /* control period the world steps by */
    bool lockstep;
    bool auto_activate;       /* pendant "activate" pressed once zeroed */
    double q0[SIM_MAX_JOINTS]; /* start configuration (rad) */
    /* the commanded line (polyline of goals), for the ground-truth path error */
    int n_segments;
    double seg_a[SIM_NODE_MAX_SEGMENTS][3], seg_b[SIM_NODE_MAX_SEGMENTS][3];
    /* called after every world step (ground truth publishing), may be NULL */
    void (*on_step)(void *user, struct sim_node *sn);
    void *on_step_user;

    /* state */
    sim_world_t *w;
    pucks_t pk;
    can_if_t *can;
    int64_t t_us;             /* node clock */
    int64_t wall0_us;
    bool stepping;            /* the first torque frame was seen */
    bool braking;             /* the pucks are not in TORQUE mode: joints braked */
    unsigned torque_groups;   /* bit per group (0x401 → bit 1, 0x402 → bit 2) the robot uses */
    unsigned got_groups;
    int64_t next_step_wall_us;
    uint64_t steps;
    double prev_tool[3];
    double tool_speed_m_s;

    /* bus-time model */
    bus_time_cycle_t cyc;
    int64_t cycle_bits_max;
    int cycle_frames_max;
    uint64_t cycles_not_fitting;
    double load_sum;
    uint64_t load_n;
    double load_max;

    /* ground-truth metrics (after the first step) */
    double gt_path_max_m, gt_path_max_t_s, gt_path_sq_sum, gt_qd_ratio_max;
    uint64_t gt_n;
    double gt_limit_margin_min_rad;
    uint64_t frames_rx, frames_tx;
    int64_t last_rx_wall_us;  /* wall time of the last frame received */
} sim_node_t;

/** Creates the world at q0 and the pucks on endpoint c. Returns 0 or -1 with a message. */
int sim_node_init(sim_node_t *sn, can_if_t *c, char *err, size_t errlen);

/** Frees the world. */
void sim_node_close(sim_node_t *sn);

/**
 * Serves the bus for up to budget_us of wall time: handles frames, steps the
 * world as the mode says. Returns the number of world steps taken.
 */
int sim_node_run(sim_node_t *sn, int64_t budget_us);

/** Ground truth of the current instant. */
void sim_node_snapshot(const sim_node_t *sn, sim_snapshot_t *s);

/** Writes the node's summary as JSON members (no braces). */
void sim_node_write_json(const sim_node_t *sn, FILE *f);

#endif
