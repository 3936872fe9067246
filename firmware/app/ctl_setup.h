/*
 * ctl_setup.h - the controller program's configuration, assembled once before anything runs: the
 * scenario (or a robot file alone), the robot's chain model, its bus file, the controller file with
 * the scenario's [controller_set] patches and servo gains, the mode and rate, the bus timing the
 * mode needs, the start configuration and the humanoid's body files. Every error names the file.
 */
#ifndef ARM_CTL_SETUP_H
#define ARM_CTL_SETUP_H

#include <stdbool.h>
#include <stddef.h>

#include "app_body.h"
#include "app_ctl.h"
#include "body_config.h"
#include "bus_config.h"
#include "chain.h"
#include "ctl_args.h"
#include "scenario_config.h"

typedef struct {
    bool have_scn;
    scenario_t scn;
    chain_model_t model;
    bus_config_t bus;
    const char *robot_path;
    app_params_t P;
    bool lockstep;
    double q0d[CHAIN_MAX_JOINTS]; /* start configuration (rad): where the arm rests, the zeroing home */
    real_t q0[CHAIN_MAX_JOINTS];
    real_t home_all[PUCK_MAX_MOTORS]; /* every motor's home: the arm's q0, then the pelvis drives' */
    bool has_body;                    /* the scenario has a [body] (the humanoid) */
    wb_body_t wb_body;
    pelvis_constraint_t cons;
    app_body_params_t bp;
    body_constraint_info_t cons_info;
    double max_s;                     /* run length: --duration, the scenario's timeout, or 1e9 s */
} ctl_setup_t;

/** True when CAN name names the in-process bus ("inproc" or "inproc:..."). */
bool ctl_can_is_inproc(const char *name);

/**
 * Loads and assembles everything (A's options over the scenario's). inproc: the robot is a thread
 * of this process (start-up replies get scheduling time). 0, or -1 with the file and reason in err.
 */
int ctl_setup_load(ctl_setup_t *S, const ctl_args_t *A, bool inproc, char *err, size_t errlen);

/**
 * Lockstep bus timing (the simulator answers when it has stepped, however slowly: libbarrett's 1 s
 * position timeout, no retries, a 5 s heartbeat); reply_timeout_s > 0 replaces the 1 s. And the bus's
 * run clock (bus.lockstep): the torque-mode handshake's timeout and a lost GET MODE count control
 * cycles, not wall time (wam_bus.h, "Clocks"). No-op in real time.
 */
void ctl_setup_lockstep_timing(ctl_setup_t *S, double reply_timeout_s);

#endif
