/*
 * armctl - the controller program: loads the robot, controller and scenario
 * configs, brings up CAN (libbarrett's Puck start-up sequence, wam_bus.h)
 * and LCM (lcm_link.h), and runs the control loop (ctl_step.h) at the
 * configured rate, in lockstep (the CAN traffic is the clock) or real time
 * (absolute-time waits, SCHED_FIFO + mlockall when permitted).
 *
 *   armctl --scenario config/scenarios/lau_wai_line.ini [--can socketcan:vcan0] [--summary FILE.json] ...
 *   armctl --robot config/robots/wam4.ini [--controller FILE] ...   (no scenario: waits for goals on LCM)
 *   armctl --help                                                    (every option, one line each)
 *
 * This binary carries no simulator: its CAN backends are the hal's (SocketCAN,
 * loopback). --can inproc asks for the simulated robot in this process, which
 * is the harness armhil (sim/main/armhil.c: the same controller parts plus the
 * ODE world and emulated pucks on an in-process bus); armctl hands the whole
 * command line over to the armhil next to it (execv), so scripts keep calling
 * armctl --can inproc.
 */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "ctl_program.h"

/* --can inproc: run the harness armhil from this program's directory with the same arguments. */
static int exec_harness(char **argv)
{
    char self[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 8);
    if (n <= 0) {
        fprintf(stderr, "armctl: --can inproc: cannot find this program's directory: %s\n", strerror(errno));
        return 3;
    }
    self[n] = '\0';
    char *slash = strrchr(self, '/');
    snprintf(slash ? slash + 1 : self, sizeof self - (size_t)(slash ? slash + 1 - self : 0), "armhil");
    argv[0] = self;
    execv(self, argv);
    fprintf(stderr, "armctl: --can inproc runs the in-process robot's harness %s, which failed to start: %s "
            "(armctl itself carries no simulator; build it: make %s)\n", self, strerror(errno), "build/bin/armhil");
    return 3;
}

int main(int argc, char **argv)
{
    for (int i = 1; i + 1 < argc; i++) {
        if (strcmp(argv[i], "--can") == 0 && ctl_can_is_inproc(argv[i + 1])) {
            return exec_harness(argv);
        }
    }
    static ctl_program_t P;
    int rc = ctl_program_configure(&P, argc, argv, NULL);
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
