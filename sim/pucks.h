/*
 * pucks.h - emulated WAM motor pucks (motor firmware >= 175 property table)
 * and the safety module on one bus. Pure logic with no ODE dependency: the
 * world (sim/world.* or a test) is asked for joint positions and velocities
 * through pucks_world_t and takes back joint torques from
 * pucks_joint_torques.
 *
 * One puck per motor:
 *   - STAT: starts in RESET (monitor) answering only STAT, VERS and ROLE;
 *     SET STAT = 2 boots it to READY after puck_boot_s, silent meanwhile.
 *   - Groups GRPA 0, GRPB 1 (motors 1-4) or 2 (5-7), GRPC 4 (libbarrett 3.0
 *     setup); PIDX from the config.
 *   - GET P (to the puck or a group it is in): position reply on
 *     (id<<5)|0x403, counts = floor(j2mp·q·CTS/2π) + offset, 22-bit wrap;
 *     SET P = v sets the offset so the puck reads v now (zeroing).
 *   - Packed torques to its GRPB: slot PIDX is the torque command in counts;
 *     in MODE TORQUE the motor applies pt/IPNM N·m (saturated at ±8191
 *     counts), in IDLE it ignores the command and brakes (viscous,
 *     brake_nm_s_rad per joint), joint torques through j2mpᵀ.
 *   - Position replies in libbarrett's form [00MMMMMM] by default, or in the
 *     SET-style form with bit 7 of byte 0 set (pos_form, puck.h).
 *   - SET MODE = TORQUE from the host is taken only while the safety module is
 *     ACTIVE (it powers the motors; project model of the safety module's gate),
 *     else the puck stays in its mode (a GET MODE then tells the host).
 *   - Any other GET answers the property's value on (id<<5)|0x406; SETs write
 *     it (unknown codes are ignored, as the firmware does).
 *   - rx_log (optional, caller's buffer): every frame the emulation receives, in
 *     order (the pucks' view of the bus, for tests of the host's sequences).
 */
#ifndef ARM_SIM_PUCKS_H
#define ARM_SIM_PUCKS_H

#include <stdbool.h>
#include <stdint.h>

#include "bus_config.h"
#include "can.h"
#include "puck.h"
#include "safety_module.h"

/** The world the pucks measure: joint angles q (rad) and velocities qd (rad/s), n joints. */
typedef struct {
    void *user;
    void (*joint_state)(void *user, double *q, double *qd);
    /** Optional: speed (m/s) of the safety module's monitored point; NULL = bound from qd. */
    double (*point_speed)(void *user);
} pucks_world_t;

typedef struct {
    int node_id;
    int motor;            /* index 0..n-1 */
    int32_t props[128];   /* by bus code (motor table) */
    int32_t offset;       /* counts added to the encoder (SET P) */
    int32_t torque_cmd;   /* last packed-torque slot value, counts */
    int64_t boot_done_us; /* -1: not booting */
    bool silent;          /* emulate a dead puck (no answers at all) */
} puck_emu_t;

typedef struct {
    uint64_t frames_in, replies, position_replies, torque_frames, ignored;
} pucks_stats_t;

typedef struct {
    int n;
    puck_emu_t p[PUCK_MAX_MOTORS];
    puck_transmission_t tx;
    bool has_safety;
    safety_module_t sm;
    pucks_world_t world;
    int64_t boot_us;
    double brake_nm_s_rad;       /* IDLE braking, joint N·m per rad/s */
    bool auto_activate;          /* press activate by itself once zeroed (HIL without an operator) */
    int64_t auto_activate_at_us; /* -1 until ZERO = 1 was seen */
    bool operator_reactivate;    /* after the first activation: an idled module is cleared and activated again */
    int64_t reactivate_at_us;    /* -1: not scheduled */
    puck_pos_form_t pos_form;    /* form of the position replies (default PUCK_POS_FORM_LIBBARRETT) */
    can_frame_t *rx_log;         /* NULL, or room for rx_log_cap frames the emulation receives */
    int rx_log_cap;
    int rx_log_n;                /* frames logged (stops at rx_log_cap) */
    pucks_stats_t stats;
} pucks_t;

/** Emulates the pucks and safety module of cfg; all in RESET, safety IDLE. */
void pucks_init(pucks_t *pk, const bus_config_t *cfg, pucks_world_t world, int64_t now_us);

/** Processes one frame seen on the bus; replies go to out[0..max); returns their count. */
int pucks_on_frame(pucks_t *pk, const can_frame_t *f, int64_t now_us, can_frame_t *out, int max);

/** Time passing: boots, safety watchdog/limits, auto-activate; broadcasts to out; returns count. */
int pucks_update(pucks_t *pk, int64_t now_us, can_frame_t *out, int max);

/** Next time (µs) pucks_update wants to run (a boot finishing, a watchdog deadline), or -1. */
int64_t pucks_next_event_us(const pucks_t *pk, int64_t now_us);

/** Joint torques (N·m) the motors apply now, given joint velocities qd (rad/s). */
void pucks_joint_torques(const pucks_t *pk, const double *qd, double *jt);

/** Encoder reading (counts, before the 22-bit wrap) puck i reports for joint angles q. */
int32_t pucks_counts(const pucks_t *pk, int i, const double *q);

/**
 * Serves the emulation on endpoint c: handles every frame ready on c, sends
 * the replies, runs pucks_update. Returns pucks_next_event_us. Usable as the
 * body of a loopback idle hook or of a SocketCAN server loop.
 */
int64_t pucks_service(pucks_t *pk, can_if_t *c);

/** can_loopback idle hook: ctx is a pucks_link_t. */
typedef struct {
    pucks_t *pk;
    can_if_t *c;
} pucks_link_t;
int64_t pucks_loopback_hook(void *ctx, int64_t now_us);

#endif
