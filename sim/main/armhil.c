/*
 * armhil - the in-process hardware-in-the-loop harness: armctl's controller parts (ctl_program.h)
 * wired exactly as armctl's main wires them, plus the simulated robot (sim_plant.h: ODE world,
 * emulated pucks and safety module in a second thread) on the in-process CAN bus, opened by the
 * controller as "inproc:" through the can.h registry. Takes armctl's options (armctl --help);
 * armctl --can inproc runs this program. Over another bus (--can vcan0) it is armctl.
 */
#include "ctl_program.h"
#include "sim_plant.h"

int main(int argc, char **argv)
{
    static ctl_program_t P;
    int rc = ctl_program_configure(&P, argc, argv, &sim_plant);
    if (rc != 0) {
        return rc == 1 ? 0 : rc;
    }
    if ((rc = ctl_program_open_can(&P)) != 0 || (rc = ctl_program_open_lcm(&P)) != 0) {
        return rc;
    }
    int startup = ctl_startup(&P.C);
    if (startup == 0) {
        ctl_program_run(&P);
    }
    return ctl_program_finish(&P, startup);
}
