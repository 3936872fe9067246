/*
 * sim_plant.h - the simulated robot in the controller's process (ctl_plant.h): the ODE world, the
 * emulated pucks and safety module (sim_node.h) in a second thread, on an in-process CAN bus
 * between threads (can_inproc.h) that it registers in the can.h registry as "inproc:". Linked only
 * into the harness armhil (sim/main/armhil.c); the controller binary armctl has none of it.
 */
#ifndef ARM_SIM_PLANT_H
#define ARM_SIM_PLANT_H

#include "ctl_plant.h"

/** The in-process robot (one per process). */
extern const ctl_plant_t sim_plant;

#endif
