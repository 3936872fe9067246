/*
 * ctl_program.h - the controller program's parts, wired by armctl's main (firmware/app/armctl.c)
 * and by the in-process harness armhil (sim/main/armhil.c, which adds the simulated robot through
 * ctl_plant.h). In order:
 *   ctl_program_configure  command line -> configs, fault keys, bus timing
 *   ctl_program_open_can   the CAN endpoint by name through the can.h registry (the plant first)
 *   ctl_program_open_lcm   the LCM link (offline with --no-lcm)
 *   ctl_startup            the Puck start-up (ctl_step.h)
 *   ctl_program_run        the loop: ctl_step at the rate (real time) or as fast as the bus answers
 *   ctl_program_finish     safe hold, the report and the trace, close everything; the exit code
 * Exit codes: 0 done, 2 bad command line or config, 3 CAN, 4 LCM, 5 start-up failed,
 * 128 + signal number when SIGINT / SIGTERM ended the run (report status "interrupted").
 */
#ifndef ARM_CTL_PROGRAM_H
#define ARM_CTL_PROGRAM_H

#include "ctl_args.h"
#include "ctl_plant.h"
#include "ctl_setup.h"
#include "ctl_step.h"
#include "rt.h"

typedef struct {
    ctl_args_t A;
    ctl_setup_t S;
    ctl_t C;
    can_if_t can;
    bool can_open;
    const ctl_plant_t *plant; /* NULL: no in-process robot (or the CAN is not its bus) */
    bool plant_started;
    const char *can_name;     /* the CAN name opened */
    rt_setup_t rts;
    char err[512];
} ctl_program_t;

/**
 * Parses argv and assembles the configuration; plant is the harness's robot (NULL in armctl). Returns
 * 0, 1 when --help was printed (exit 0), or the exit code 2 after printing why.
 */
int ctl_program_configure(ctl_program_t *p, int argc, char **argv, const ctl_plant_t *plant);
/** Opens the CAN endpoint (and the plant on its bus) and installs the SIGINT / SIGTERM handlers. 0 or 3. */
int ctl_program_open_can(ctl_program_t *p);
/** Opens the LCM link. 0 or 4. */
int ctl_program_open_lcm(ctl_program_t *p);
/** Runs the loop until the run is over or a signal stops it. */
void ctl_program_run(ctl_program_t *p);
/** Ends the run (safe hold, report, trace, close); returns the exit code given the start-up's rc. */
int ctl_program_finish(ctl_program_t *p, int startup_rc);

#endif
