/*
 * bus_config.h - the CAN bus, safety module, pucks and transmissions of a
 * robot, loaded from the [bus], [bus_safety], [puckN] and [transmission]
 * sections of config/robots/<robot>.ini (robot_config.c skips them; this
 * loader skips every other section but reads [robot] n_joints). Unknown keys
 * or sections with these prefixes are errors "file:line: [section] key: ...".
 * Host-side only.
 */
#ifndef ARM_BUS_CONFIG_H
#define ARM_BUS_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "puck.h"

#define BUS_MAX_PUCKS PUCK_MAX_MOTORS

/** One motor puck. */
typedef struct {
    int node_id;           /* CAN node ID, 1..31 (WAM: 1..7) */
    int motor;             /* motor index 1..n it drives (libbarrett JIDX) */
    uint32_t torque_group; /* packed-torque group 0x401 or 0x402 (GRPB 1 or 2) */
    int pidx;              /* slot 1..4 in that packed-torque frame */
    int32_t vers;          /* firmware version the emulator reports */
    int32_t role;          /* ROLE the emulator reports (256 = TATER | MagEncOnSerial) */
} bus_puck_cfg_t;

typedef struct bus_config {
    /* [bus] */
    char interface[16];          /* SocketCAN interface, e.g. vcan0 */
    int32_t bitrate_bit_s;       /* 1000000 */
    double period_s;             /* control period (0.002 = 500 Hz) */
    double enumerate_timeout_s;  /* per-ID GET STAT timeout while enumerating */
    double property_timeout_s;   /* GET reply timeout */
    int property_retries;        /* extra GET attempts after a timeout */
    double wake_gap_s;           /* between SET STAT=2 to successive pucks */
    double wake_wait_s;          /* after the last wake, before GET STAT */
    double wait_idle_timeout_s;  /* limit on waiting for the safety module's IDLE */
    double wait_active_timeout_s;/* limit on waiting for ACTIVE (operator activate) */
    double position_timeout_s;   /* per-cycle deadline for all position replies */
    int position_retries;        /* per-cycle re-requests to pucks that did not answer */
    int miss_cycles_fault;       /* consecutive missed cycles of one puck -> fault + safe hold */
    double puck_boot_s;          /* emulator: time a puck takes from SET STAT=2 to READY */
    /* [bus_safety] */
    int safety_node_id;          /* 10; 0 = no safety module */
    int32_t safety_vers;         /* firmware version the emulator reports */
    int32_t tl1_counts, tl2_counts; /* motor torque warning / fault, puck counts */
    int32_t vl1_q12, vl2_q12;    /* velocity warning / fault, m/s · 4096 */
    double heartbeat_timeout_s;  /* emulator: no GET P for this long while ACTIVE -> fault */
    double point_radius_m;       /* emulator: lever arm for the velocity estimate */
    /* not a file key: set by armctl for a lockstep run (ctl_setup_lockstep_timing) */
    bool lockstep;               /* the in-run timeouts of wam_bus count control cycles x period_s (the run's
                                    own time), not the CAN endpoint's wall clock (wam_bus.h, "Clocks") */
    /* [puckN] */
    int n_pucks;
    bus_puck_cfg_t puck[BUS_MAX_PUCKS];
    /* [transmission] */
    int n_motors;
    double j2mp[PUCK_MAX_MOTORS][PUCK_MAX_MOTORS]; /* motor rad per joint rad */
    int32_t cts[PUCK_MAX_MOTORS];                  /* encoder counts per motor rev */
    int32_t ipnm[PUCK_MAX_MOTORS];                 /* puck torque counts per motor N·m */
    puck_transmission_t tx;                        /* built from the three above */
} bus_config_t;

/** Loads path into *b; 0 on success, -1 with err = "file:line: [section] key: message". */
int bus_config_load(const char *path, bus_config_t *b, char *err, size_t errlen);

/** Index into b->puck of node_id, or -1. */
int bus_config_puck_index(const bus_config_t *b, int node_id);

#endif
