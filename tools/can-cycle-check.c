/*
 * can-cycle-check - the controller (wam_bus) and the emulated pucks + safety
 * module (sim/pucks) talking over a real SocketCAN interface (vcan0): two
 * raw sockets, the emulation in a child process. Runs the full start-up
 * sequence, the operator's activate (automatic here), then N control cycles
 * at the configured period with a fixed torque vector while the arm rests at
 * home, and prints, for checking against a candump capture, the frames one
 * cycle must put on the bus:
 *
 *   EXPECT 404#30
 *   EXPECT 023#xxxxxx ... (one per puck)
 *   EXPECT 401#AA..., 402#AA...
 *   COUNTS c1 .. cn      (the reply counts)
 *   TORQUES t1 .. tn     (puck torque counts by motor)
 *
 * Usage: can-cycle-check [--robot wam7] [--iface vcan0] [--cycles 5] [--time-scale 1]
 * --time-scale K multiplies the period and every timeout (a TCG VM is slower).
 * Exit 0 only when start-up succeeded and every cycle ended WAM_LINK_OK.
 */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bus_config.h"
#include "can.h"
#include "pucks.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "wam_bus.h"

static double home_q[PUCK_MAX_MOTORS];
static int n_joints;

static void world_state(void *user, double *q, double *qd)
{
    (void)user;
    for (int j = 0; j < n_joints; j++) {
        q[j] = home_q[j];
        qd[j] = 0;
    }
}

static void print_frame(const char *tag, const can_frame_t *f)
{
    printf("%s %03X#", tag, (unsigned)f->id);
    for (int i = 0; i < f->dlc; i++) {
        printf("%02X", f->data[i]);
    }
    printf("\n");
}

/* The emulation: answer frames until killed. */
static int serve(can_if_t *c, pucks_t *pk)
{
    can_frame_t in, out[16];
    for (;;) {
        int64_t now = can_now_us(c);
        int64_t next = pucks_next_event_us(pk, now);
        int64_t tmo = next < 0 ? 100000 : (next - now > 100000 ? 100000 : (next - now < 0 ? 0 : next - now));
        can_err_t e = can_recv(c, &in, tmo);
        now = can_now_us(c);
        int k = pucks_update(pk, now, out, 16);
        for (int i = 0; i < k; i++) {
            can_send(c, &out[i]);
        }
        if (e == CAN_OK) {
            k = pucks_on_frame(pk, &in, now, out, 16);
            for (int i = 0; i < k; i++) {
                if (can_send(c, &out[i]) != CAN_OK) {
                    fprintf(stderr, "can-cycle-check: emulator send failed\n");
                }
            }
        } else if (e != CAN_E_TIMEOUT) {
            fprintf(stderr, "can-cycle-check: emulator receive: %s\n", can_strerror(e));
            return 1;
        }
    }
}

int main(int argc, char **argv)
{
    const char *robot = "wam7", *iface = NULL;
    int cycles = 5;
    double scale = 1.0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--robot") == 0 && i + 1 < argc) {
            robot = argv[++i];
        } else if (strcmp(argv[i], "--iface") == 0 && i + 1 < argc) {
            iface = argv[++i];
        } else if (strcmp(argv[i], "--cycles") == 0 && i + 1 < argc) {
            cycles = atoi(argv[++i]);
        } else if (strcmp(argv[i], "--time-scale") == 0 && i + 1 < argc) {
            scale = atof(argv[++i]);
        } else {
            fprintf(stderr, "usage: can-cycle-check [--robot wam7] [--iface vcan0] [--cycles N] [--time-scale K]\n");
            return 2;
        }
    }
    char path[256], err[512];
    snprintf(path, sizeof path, "config/robots/%s.ini", robot);
    static bus_config_t cfg;
    if (bus_config_load(path, &cfg, err, sizeof err) != 0) {
        fprintf(stderr, "can-cycle-check: %s\n", err);
        return 2;
    }
    chain_model_t m;
    if (robot_config_load(path, &m, err, sizeof err) != 0) {
        fprintf(stderr, "can-cycle-check: %s\n", err);
        return 2;
    }
    if (scale < 1.0 || cycles < 1) {
        fprintf(stderr, "can-cycle-check: --time-scale must be >= 1 and --cycles >= 1\n");
        return 2;
    }
    cfg.period_s *= scale;
    cfg.enumerate_timeout_s *= scale;
    cfg.property_timeout_s *= scale;
    cfg.position_timeout_s *= scale;
    cfg.heartbeat_timeout_s *= scale;
    if (iface == NULL) {
        iface = cfg.interface;
    }
    n_joints = m.n_joints;
    real_t home[PUCK_MAX_MOTORS];
    for (int j = 0; j < n_joints; j++) {
        home[j] = m.joint[j].home_rad;
        home_q[j] = r_to_double(home[j]);
    }
    can_if_t host, sim;
    if (can_socketcan_open(&host, iface, err, sizeof err) != CAN_OK ||
        can_socketcan_open(&sim, iface, err, sizeof err) != CAN_OK) {
        fprintf(stderr, "can-cycle-check: %s\n", err);
        return 3;
    }
    fflush(stdout);
    pid_t child = fork();
    if (child < 0) {
        perror("can-cycle-check: fork");
        return 3;
    }
    if (child == 0) {
        can_close(&host);
        static pucks_t pk;
        pucks_world_t w = {.user = NULL, .joint_state = world_state, .point_speed = NULL};
        pucks_init(&pk, &cfg, w, can_now_us(&sim));
        pk.auto_activate = true; /* no operator in this check: activate once zeroed */
        _exit(serve(&sim, &pk));
    }
    can_close(&sim);
    static wam_bus_t wb;
    int rc = 0;
    if (wam_bus_init(&wb, &host, &cfg) != WAM_BUS_OK || wam_bus_startup(&wb, home) != WAM_BUS_OK ||
        wam_bus_wait_active(&wb) != WAM_BUS_OK) {
        fprintf(stderr, "can-cycle-check: start-up on %s failed: %s\n", iface, wb.msg);
        rc = 1;
    } else {
        printf("STARTUP ok on %s (%s, %d pucks)\n", iface, robot, cfg.n_pucks);
        real_t jt[PUCK_MAX_MOTORS];
        for (int j = 0; j < n_joints; j++) {
            jt[j] = r_from_double(0.5 * (j + 1) * ((j % 2) ? -1.0 : 1.0)); /* 0.5, -1.0, 1.5, ... N·m */
        }
        real_t jp[PUCK_MAX_MOTORS];
        int64_t period = (int64_t)(cfg.period_s * 1e6 + 0.5);
        int64_t t_next = can_now_us(&host);
        for (int k = 0; k < cycles; k++) {
            int64_t now = can_now_us(&host);
            if (t_next > now) {
                can_wait_us(&host, t_next - now);
            }
            t_next += period;
            wam_bus_request_positions(&wb);
            wam_link_status_t s = wam_bus_collect_positions(&wb, jp);
            wam_bus_send_torques(&wb, jt);
            if (s != WAM_LINK_OK) {
                fprintf(stderr, "can-cycle-check: cycle %d: link %s (%s)\n", k, wam_link_status_name(s), wb.msg);
                rc = 1;
            }
        }
        /* what one cycle must look like on the wire */
        can_frame_t f;
        int32_t p[PUCK_MAX_MOTORS], pt[PUCK_MAX_MOTORS];
        puck_j2pp(&wb.tx, home, p);
        puck_j2pt(&wb.tx, jt, pt);
        puck_encode_get_position(&f);
        print_frame("EXPECT", &f);
        for (int i = 0; i < cfg.n_pucks; i++) {
            puck_encode_position(&f, cfg.puck[i].node_id, p[cfg.puck[i].motor - 1]);
            print_frame("EXPECT", &f);
        }
        static const uint32_t groups[2] = {PUCK_GRP_LOWER_WAM, PUCK_GRP_UPPER_WAM};
        for (int g = 0; g < 2; g++) {
            int32_t slot[4] = {0, 0, 0, 0};
            int used = 0;
            for (int i = 0; i < cfg.n_pucks; i++) {
                if (cfg.puck[i].torque_group == groups[g]) {
                    slot[cfg.puck[i].pidx - 1] = pt[cfg.puck[i].motor - 1];
                    used = 1;
                }
            }
            if (used) {
                puck_encode_torques(&f, groups[g], slot);
                print_frame("EXPECT", &f);
            }
        }
        printf("COUNTS");
        for (int i = 0; i < cfg.n_pucks; i++) {
            printf(" %d", (int)p[cfg.puck[i].motor - 1]);
        }
        printf("\nTORQUES");
        for (int i = 0; i < cfg.n_pucks; i++) {
            printf(" %d", (int)pt[cfg.puck[i].motor - 1]);
        }
        printf("\nSTATS cycles=%llu replies=%llu lost=%llu late=%llu retries=%llu last_cycle_us=%lld\n",
               (unsigned long long)wb.stats.cycles, (unsigned long long)wb.stats.replies,
               (unsigned long long)wb.stats.lost_replies, (unsigned long long)wb.stats.late_replies,
               (unsigned long long)wb.stats.retries, (long long)wb.stats.last_cycle_us);
        for (int j = 0; j < n_joints; j++) {
            if (r_to_double(jp[j]) - home_q[j] > 2e-4 || home_q[j] - r_to_double(jp[j]) > 2e-4) {
                fprintf(stderr, "can-cycle-check: joint %d reads %.6f rad, home is %.6f\n", j + 1,
                        r_to_double(jp[j]), home_q[j]);
                rc = 1;
            }
        }
    }
    fflush(stdout);
    kill(child, SIGTERM);
    int st;
    waitpid(child, &st, 0);
    can_close(&host);
    return rc;
}
