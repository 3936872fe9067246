/*
 * ctl_plant.h - the boundary between the controller program and a robot that lives in the same
 * process (the simulated robot of sim/main/sim_plant.c, linked only into the harness armhil; the
 * controller binary armctl has none and passes NULL). The plant registers its CAN backend (scheme
 * can_scheme) in the can.h registry; the controller opens it by name like any other bus, so the
 * controller's code is the same over SocketCAN and in-process. Only the harness links both sides.
 *
 * Order: fault_key (each --fault the controller does not take), prepare (configs; before the
 * controller opens CAN), start (after it has: the robot's thread begins answering), bus_load / cpu
 * (while running), stop (the thread joins), write_json (the report), close (writes the ground-truth
 * series when asked, frees everything).
 */
#ifndef ARM_CTL_PLANT_H
#define ARM_CTL_PLANT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>

#include "bus_config.h"
#include "chain.h"
#include "scenario_config.h"

/** What the controller tells the plant. Pointers stay valid until close. */
typedef struct {
    const chain_model_t *m;
    const bus_config_t *bus;   /* with the controller's timing adjustments */
    const scenario_t *scn;     /* NULL: no scenario (--robot) */
    const char *sim_config;    /* NULL: config/sim/<robot>.ini if it exists, else defaults */
    const double *q0;          /* start configuration of the arm (rad, m->n_joints) */
    double rate_hz;            /* control rate: the world steps 1/rate_hz */
    bool lockstep;
    int rt_priority;           /* > 0: the plant thread's SCHED_FIFO priority (realtime) */
    int cpu;                   /* >= 0: the plant thread's CPU (realtime) */
    const char *const *faults; /* the --fault KEY=VALUE strings (the plant takes its own keys) */
    int n_faults;
    const char *truth_trace;   /* NULL, or where close writes the per-period ground truth (CSV) */
    double max_s;              /* the run's longest control time (s): sizes that series */
} ctl_plant_env_t;

typedef struct {
    const char *can_scheme; /* the CAN backend it registers, e.g. "inproc" */
    /* 0: kv is a plant key (well-formed), 1: not a plant key, -1: a plant key with a bad value (err) */
    int (*fault_key)(const char *kv, double rate_hz, char *err, size_t errlen);
    int (*prepare)(const ctl_plant_env_t *env, char *err, size_t errlen); /* 0 or -1 */
    int (*start)(char *err, size_t errlen);                               /* 0 or -1 */
    double (*bus_load)(void);                                             /* mean bus load so far, 0..1 */
    int (*cpu)(void);                                                     /* its thread's CPU, -1: not pinned */
    void (*stop)(void);
    void (*write_json)(FILE *f); /* members, no braces */
    void (*close)(void);
} ctl_plant_t;

#endif
