/*
 * safety_module.h - an emulated WAM safety module (node 10, safety firmware
 * >= 61 property table). Pure logic, no I/O: the bus side feeds it every
 * frame seen on the bus and takes its replies and broadcasts.
 *
 * Behaviour (wam.md §3.2-3.3, §4.5; inferences marked):
 *   - MODE: E-stop (0), IDLE (1), ACTIVE (2). Operator calls (the pendant, to
 *     be wired to an LCM command): safety_module_estop, _idle (also resets an
 *     E-stop and clears latched faults), _activate (from IDLE, only when
 *     ZERO = 1 and no fault is latched: project rule).
 *   - On every MODE change the module broadcasts SET MODE to group 0 (bus ID
 *     0x540, the frame libbarrett discards): puck MODE TORQUE when ACTIVE,
 *     IDLE otherwise (inference: "the safety system will set the MODE").
 *   - Heartbeat: while ACTIVE, no GET P on the bus for heartbeat_timeout_s
 *     -> HEARTBEAT fault -> IDLE (the timeout is not published; config).
 *   - Torque: any packed-torque value above TL1 -> warning, above TL2 ->
 *     TORQUE fault -> IDLE.
 *   - Velocity (Q4.12 m/s): above VL1 -> warning, above VL2 -> VELOCITY
 *     fault -> IDLE; still above VL2 0.5 s after that -> E-stop. SET IFAULT = n
 *     makes the module ignore the next n velocity samples above VL2.
 *   - DEF = prop restores the factory default into EEPROM, LOAD = prop
 *     copies EEPROM into RAM, SAVE = prop copies RAM into EEPROM.
 *   - PEN packs the state: bits 27/26 = 11 (no button), 25/24 = activate/idle
 *     lights, five 3-bit one-hot fields (safe, warning, fault) in bits 0-14
 *     for VELOCITY, TORQUE, VOLTAGE, HEARTBEAT, OTHER.
 */
#ifndef ARM_SIM_SAFETY_MODULE_H
#define ARM_SIM_SAFETY_MODULE_H

#include <stdbool.h>
#include <stdint.h>

#include "bus_config.h"
#include "puck.h"

typedef enum {
    SAFETY_CH_VELOCITY = 0,
    SAFETY_CH_TORQUE = 1,
    SAFETY_CH_VOLTAGE = 2,
    SAFETY_CH_HEARTBEAT = 3,
    SAFETY_CH_OTHER = 4,
} safety_channel_t;

typedef struct {
    uint64_t heartbeat_faults, torque_faults, velocity_faults, torque_warnings, velocity_warnings, estops;
    uint64_t requests, replies;
} safety_stats_t;

typedef struct {
    int node_id;
    int32_t vers;
    safety_mode_t mode;
    int32_t ram[128];     /* properties by bus code (safety table) */
    int32_t eeprom[128];
    int32_t factory[128];
    int64_t heartbeat_timeout_us;
    int64_t last_getp_us;
    int64_t vl2_since_us;  /* -1 when below VL2 */
    double point_radius_m;
    unsigned warn_mask;    /* bit per safety_channel_t */
    unsigned fault_mask;   /* latched until safety_module_idle */
    bool broadcast_pending;
    safety_stats_t stats;
} safety_module_t;

/** Starts in IDLE (power-up after Shift-idle) with the configured limits as factory defaults. */
void safety_module_init(safety_module_t *sm, const bus_config_t *cfg, int64_t now_us);

/**
 * Feeds a frame seen on the bus at now_us. Requests addressed to the module
 * are answered into out[0..max) (returns the count); GET P and packed
 * torques are watched for the heartbeat and torque limits.
 */
int safety_module_on_frame(safety_module_t *sm, const can_frame_t *f, int64_t now_us, can_frame_t *out, int max);

/** Time passing: heartbeat watchdog and velocity limits with point_speed_m_s (monitored point). */
void safety_module_update(safety_module_t *sm, int64_t now_us, double point_speed_m_s);

/** If a MODE change is pending, writes its broadcast (ID 0x540, SET MODE for the pucks) and returns true. */
bool safety_module_take_broadcast(safety_module_t *sm, can_frame_t *out);

/** Pendant: E-stop. */
void safety_module_estop(safety_module_t *sm);
/** Pendant: Shift-idle (leaves E-stop, clears latched faults). */
void safety_module_idle(safety_module_t *sm, int64_t now_us);
/** Pendant: Shift-activate; false (and no change) unless IDLE, zeroed and fault-free. */
bool safety_module_activate(safety_module_t *sm, int64_t now_us);

/** The PEN word of the current state. */
int32_t safety_module_pendant(const safety_module_t *sm);
/** Puck MODE the module's state implies (TORQUE when ACTIVE, else IDLE). */
int safety_module_puck_mode(const safety_module_t *sm);

#endif
