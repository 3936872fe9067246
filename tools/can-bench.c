/*
 * can-bench - bus time of the Puck control cycle on a 1 Mbit/s CAN bus, from
 * the exact bit count (stuffing included) of the frames the controller and
 * the emulated pucks actually exchange over the loopback backend, against
 * the period at 500 Hz and 1 kHz and Barrett's measured budget of 850 µs
 * (75 µs GET P + 7·75 µs replies + 2·125 µs packed torques, WAM manual
 * p.46). Also times the in-process exchange on the host CPU.
 *
 * Usage: can-bench WAM7_INI WAM4_INI OUT_JSON
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bus_config.h"
#include "bus_time.h"
#include "can_loopback.h"
#include "pucks.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "wam_bus.h"

typedef struct {
    bus_config_t cfg;
    chain_model_t m;
    can_loopback_bus_t bus;
    can_if_t host, sim;
    pucks_t pk;
    pucks_link_t link;
    wam_bus_t wb;
    double q[PUCK_MAX_MOTORS];
} bench_rig_t;

static void world(void *u, double *q, double *qd)
{
    bench_rig_t *r = u;
    for (int j = 0; j < r->cfg.n_pucks; j++) {
        q[j] = r->q[j];
        qd[j] = 0;
    }
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

typedef struct {
    double mean_us, max_us, min_us, nominal_us, worst_us, host_us;
    int frames;
} cycle_result_t;

static int run(const char *path, uint64_t seed, cycle_result_t *res)
{
    bench_rig_t *r = calloc(1, sizeof *r);
    char err[512];
    if (bus_config_load(path, &r->cfg, err, sizeof err) != 0 || robot_config_load(path, &r->m, err, sizeof err) != 0) {
        fprintf(stderr, "can-bench: %s\n", err);
        return -1;
    }
    real_t home[PUCK_MAX_MOTORS];
    int n = r->cfg.n_pucks;
    for (int j = 0; j < n; j++) {
        home[j] = r->m.joint[j].home_rad;
        r->q[j] = r_to_double(home[j]);
    }
    can_loopback_bus_init(&r->bus, r->cfg.bitrate_bit_s, seed);
    can_loopback_open(&r->host, &r->bus, "host");
    can_loopback_open(&r->sim, &r->bus, "pucks");
    pucks_world_t w = {.user = r, .joint_state = world, .point_speed = NULL};
    pucks_init(&r->pk, &r->cfg, w, 0);
    r->link.pk = &r->pk;
    r->link.c = &r->sim;
    can_loopback_set_idle_hook(&r->bus, pucks_loopback_hook, &r->link);
    if (wam_bus_init(&r->wb, &r->host, &r->cfg) != WAM_BUS_OK || wam_bus_startup(&r->wb, home) != WAM_BUS_OK) {
        fprintf(stderr, "can-bench: start-up: %s\n", r->wb.msg);
        return -1;
    }
    safety_module_activate(&r->pk.sm, r->bus.now_us);
    if (wam_bus_wait_active(&r->wb) != WAM_BUS_OK) {
        fprintf(stderr, "can-bench: activate: %s\n", r->wb.msg);
        return -1;
    }
    /* random poses within ±1.5 rad of home and torques up to the libbarrett PID limits */
    static const double tau_max[7] = {25, 20, 15, 15, 5, 5, 3}; /* J7 3 N·m stays under TL2 (4.4 N·m) */
    uint64_t s = seed;
    const int cycles = 2000;
    double sum = 0, mx = 0, mn = 1e9, host = 0;
    int64_t period = (int64_t)(r->cfg.period_s * 1e6 + 0.5);
    for (int k = 0; k < cycles; k++) {
        real_t jt[PUCK_MAX_MOTORS], jp[PUCK_MAX_MOTORS];
        for (int j = 0; j < n; j++) {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            double u = (double)(s >> 11) / 9007199254740992.0;
            r->q[j] = r_to_double(home[j]) + (u - 0.5) * 3.0 * (k > 0);
            jt[j] = r_from_double((u * 2 - 1) * tau_max[j]);
        }
        uint64_t bits0 = r->bus.stats.bits;
        int64_t t0 = r->bus.now_us;
        double h0 = now_s();
        wam_bus_request_positions(&r->wb);
        wam_bus_collect_positions(&r->wb, jp);
        wam_bus_send_torques(&r->wb, jt);
        host += now_s() - h0;
        double us = (double)(r->bus.stats.bits - bits0) * 1e6 / r->cfg.bitrate_bit_s;
        sum += us;
        mx = us > mx ? us : mx;
        mn = us < mn ? us : mn;
        can_wait_us(&r->host, t0 + period - r->bus.now_us);
    }
    if (r->wb.stats.lost_replies != 0 || r->wb.status != WAM_LINK_OK) {
        fprintf(stderr, "can-bench: lost replies in a fault-free run\n");
        return -1;
    }
    int ngroups = n > 4 ? 2 : 1;
    res->frames = 1 + n + ngroups;
    res->mean_us = sum / cycles;
    res->max_us = mx;
    res->min_us = mn;
    res->nominal_us = (bus_time_bits_nominal(1) + n * bus_time_bits_nominal(3) + ngroups * bus_time_bits_nominal(8)) *
                      1e6 / r->cfg.bitrate_bit_s;
    res->worst_us = (bus_time_bits_worst(1) + n * bus_time_bits_worst(3) + ngroups * bus_time_bits_worst(8)) * 1e6 /
                    r->cfg.bitrate_bit_s;
    res->host_us = host / cycles * 1e6;
    can_close(&r->host);
    can_close(&r->sim);
    free(r);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: can-bench WAM7_INI WAM4_INI OUT_JSON\n");
        return 2;
    }
    cycle_result_t r7, r4;
    if (run(argv[1], 7, &r7) != 0 || run(argv[2], 4, &r4) != 0) {
        return 1;
    }
    const double budget = 850.0; /* Barrett: 75 + 7·75 + 2·125 µs */
    /* the unpacked alternative: one 8-byte command and one 8-byte feedback frame per joint */
    double unpacked_us = 14.0 * bus_time_bits_nominal(8);
    FILE *f = fopen(argv[3], "w");
    if (!f) {
        perror(argv[3]);
        return 1;
    }
    fprintf(f, "{\n");
    fprintf(f, "  \"can_cycle_us_wam7\": %.1f,\n", r7.mean_us);
    fprintf(f, "  \"can_cycle_us_wam7_max\": %.1f,\n", r7.max_us);
    fprintf(f, "  \"can_cycle_us_wam7_min\": %.1f,\n", r7.min_us);
    fprintf(f, "  \"can_cycle_us_wam7_nominal\": %.1f,\n", r7.nominal_us);
    fprintf(f, "  \"can_cycle_us_wam7_worst\": %.1f,\n", r7.worst_us);
    fprintf(f, "  \"can_cycle_frames_wam7\": %d,\n", r7.frames);
    fprintf(f, "  \"can_barrett_budget_us_wam7\": %.1f,\n", budget);
    fprintf(f, "  \"can_load_500hz_wam7\": %.3f,\n", r7.max_us / 2000.0);
    fprintf(f, "  \"can_load_1khz_wam7\": %.3f,\n", r7.max_us / 1000.0);
    fprintf(f, "  \"can_load_1khz_wam7_worst\": %.3f,\n", r7.worst_us / 1000.0);
    fprintf(f, "  \"can_fits_500hz_wam7\": %d,\n", r7.worst_us <= 2000.0);
    fprintf(f, "  \"can_fits_1khz_wam7\": %d,\n", r7.worst_us <= 1000.0);
    fprintf(f, "  \"can_cycle_us_wam4\": %.1f,\n", r4.mean_us);
    fprintf(f, "  \"can_cycle_us_wam4_worst\": %.1f,\n", r4.worst_us);
    fprintf(f, "  \"can_cycle_us_unpacked_7x2_nominal\": %.1f,\n", unpacked_us);
    fprintf(f, "  \"can_fits_1khz_unpacked_7x2\": %d,\n", unpacked_us <= 1000.0);
    fprintf(f, "  \"can_host_cycle_us_wam7_loopback\": %.2f\n", r7.host_us);
    fprintf(f, "}\n");
    fclose(f);
    printf("can-bench: 7-DOF Puck cycle (1 GET P + 7 replies + 2 packed torques) on 1 Mbit/s:\n");
    printf("  measured %.1f us mean (%.1f..%.1f over 2000 random cycles), nominal %.0f, worst-case stuffing %.0f;"
           " Barrett budget %.0f us\n",
           r7.mean_us, r7.min_us, r7.max_us, r7.nominal_us, r7.worst_us, budget);
    printf("  bus load: 500 Hz %.1f %% (fits), 1 kHz %.1f %% (worst %.1f %%, %s)\n", r7.max_us / 20.0, r7.max_us / 10.0,
           r7.worst_us / 10.0, r7.worst_us <= 1000.0 ? "fits" : "DOES NOT FIT");
    printf("  4-DOF cycle %.1f us; unpacked 7x(cmd+feedback) 8-byte frames %.0f us: %s at 1 kHz\n", r4.mean_us,
           unpacked_us, unpacked_us <= 1000.0 ? "fits" : "does not fit");
    printf("  host CPU per in-process cycle (controller + emulator, loopback): %.2f us\n", r7.host_us);
    return 0;
}
