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
#include "obstacle_truth.h"
#include "pucks.h"
#include "scene.h"
#include "sim_config.h"
#include "world.h"

#define SIM_NODE_MAX_SEGMENTS 8
#define SIM_FAULT_DELAY_SLOTS 256

/*
 * Fault injection on the robot's side of the bus (tools/hil [fault], docs/faults.md): acts on the
 * frames this node sends (the pucks' and the safety module's replies and broadcasts), so the
 * controller sees exactly what a real bus fault would show it. Everything starts after world step
 * start_step (in lockstep step k answers the controller's cycle k + 1). All zero = no fault.
 */
typedef struct {
    int64_t start_step;         /* injection after this many world steps; < 0: none */
    double drop_frac;           /* fraction of the sent frames dropped (seeded, reproducible) */
    int64_t delay_us;           /* sent frames leave this much wall time later (FIFO) */
    int silence_node;           /* this puck's node id sends nothing any more (0: none) */
    bool pendant_estop;         /* the safety module's E-stop (the pendant button) */
    double torque_limit_frac;   /* > 0: the safety module's TL2 becomes this fraction of its value */
    bool stop;                  /* sim_node_run returns at once and stopped is set (armsim kills itself) */
    double heartbeat_timeout_s; /* > 0: the safety module's heartbeat timeout from the first step on */
    double lockstep_stall_s;    /* > 0: lockstep with no frame for this wall time -> the world runs on the
                                 * wall clock (the real arm does not wait for a dead controller) */
    uint32_t seed;
} sim_fault_t;

/*
 * The per-period ground-truth series (sim_node_truth_alloc before the run, sim_node_truth_write
 * after): one row per world period (a control period in lockstep), preallocated so the stepping
 * never allocates. Columns: step (the period's number, 1 = the first), t_s (world time at its end),
 * contact (1: a robot link touched a scene object in one of its internal steps), contact_force_n
 * (the largest |Σ F| of those contacts on the robot over its internal steps, N), tau_ext1..n (the
 * contacts' joint torques, sim_world_tau_ext, averaged over its internal steps, N·m), q1..n (the
 * joint angles at its end, rad). In lockstep, step k's q is what the controller's cycle k + 1
 * measures (the trace's row k + 1, counting its rows from 1).
 */
typedef struct {
    double *row; /* NULL: no series */
    size_t cap, n;
    int n_joints, cols;
} sim_truth_series_t;

typedef struct sim_node {
    /* configuration (filled by the caller before sim_node_init) */
    const chain_model_t *m;
    const bus_config_t *bus;
    const sim_config_t *scfg;
    double period_s;          /* control period the world steps by */
    bool lockstep;
    bool auto_activate;       /* pendant "activate" pressed once zeroed */
    bool operator_reactivate; /* after the safety module idled: faults cleared, activate again (1 s) */
    double q0[SIM_MAX_JOINTS]; /* start configuration of the arm (rad); a pelvis starts at its home */
    const sim_scene_t *scene;  /* obstacles and debris (sim_world_load_scene), NULL = none */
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
    /* the counts at the first torque frame: start-up runs on the wall clock (its retries and
     * wait-for-idle polls depend on the host's load), the stepped run after it does not */
    uint64_t startup_frames_rx, startup_frames_tx;
    int64_t last_rx_wall_us;  /* wall time of the last frame received */

    /* robot–obstacle ground truth (contacts, distances; sim/obstacle_truth.h) */
    obstacle_truth_t ot;
    sim_truth_series_t truth;

    /* fault injection (configuration: fault, before sim_node_init; results for the report) */
    sim_fault_t fault;
    bool fault_active;
    bool stopped;             /* fault.stop reached */
    bool draining;            /* sim_node_drain: every frame already on the bus, then return (no wait) */
    bool stalled;             /* lockstep fell back to the wall clock (fault.lockstep_stall_s) */
    int64_t fault_step;       /* world step at the injection (-1: not yet) */
    int64_t idle_step;        /* first world step with the pucks out of TORQUE after the injection (-1) */
    int64_t last_getp_step;   /* world step of the last GET P received */
    int64_t stall_step;       /* world step when the lockstep stalled (-1) */
    uint64_t fault_dropped, fault_delayed, fault_silenced;
    uint32_t rng;
    can_frame_t dq[SIM_FAULT_DELAY_SLOTS];
    int64_t dq_due_us[SIM_FAULT_DELAY_SLOTS];
    int dq_head, dq_n;
} sim_node_t;

/**
 * Parses one fault key "key=value" into f (rate_hz converts start_s into world steps). Keys:
 * start_s, can_drop_pct, can_delay_ms, silence_puck, pendant_estop, torque_limit_frac, sim_stop,
 * heartbeat_timeout_s, lockstep_stall_s, seed. Returns 0 when taken, 1 when the key is not a simulator key (untouched),
 * -1 with a message when the value is bad.
 */
int sim_fault_parse(sim_fault_t *f, const char *kv, double rate_hz, char *err, size_t errlen);

/** Preallocates the ground-truth series for rows periods (before sim_node_init). 0, or -1: out of memory. */
int sim_node_truth_alloc(sim_node_t *sn, size_t rows);

/** Writes the series as CSV to path and frees it (nothing to write: 0). 0, or -1 when path cannot be written. */
int sim_node_truth_write(sim_node_t *sn, const char *path);

/** Creates the world at q0 and the pucks on endpoint c. Returns 0 or -1 with a message. */
int sim_node_init(sim_node_t *sn, can_if_t *c, char *err, size_t errlen);

/** Frees the world. */
void sim_node_close(sim_node_t *sn);

/**
 * Serves the bus for up to budget_us of wall time: handles frames, steps the
 * world as the mode says. Returns the number of world steps taken.
 */
int sim_node_run(sim_node_t *sn, int64_t budget_us);

/**
 * Serves every frame already on the bus as sim_node_run does (the world steps they complete in
 * lockstep included), without waiting for more, then returns the steps taken: called when the
 * controller has ended, so that its last frames (the safe hold) are answered in every run, not
 * only when the robot's thread happened to read them before being stopped.
 */
int sim_node_drain(sim_node_t *sn);

/** Ground truth of the current instant. */
void sim_node_snapshot(const sim_node_t *sn, sim_snapshot_t *s);

/** Writes the node's summary as JSON members (no braces). */
void sim_node_write_json(const sim_node_t *sn, FILE *f);

#endif
