/* Shared test rig: controller (wam_bus) and emulated pucks on one loopback bus. */
#ifndef TESTS_HAL_RIG_H
#define TESTS_HAL_RIG_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bus_config.h"
#include "can_loopback.h"
#include "pucks.h"
#include "test_support.h"
#include "wam_bus.h"

typedef struct {
    bus_config_t cfg;
    chain_model_t m;
    can_loopback_bus_t bus;
    can_if_t host, sim;
    pucks_t pk;
    pucks_link_t link;
    wam_bus_t wb;
    double q[PUCK_MAX_MOTORS], qd[PUCK_MAX_MOTORS];
    real_t home[PUCK_MAX_MOTORS];
} rig_t;

static inline void rig_world_state(void *user, double *q, double *qd)
{
    rig_t *r = user;
    for (int j = 0; j < r->cfg.n_pucks; j++) {
        q[j] = r->q[j];
        qd[j] = r->qd[j];
    }
}

/* A rig for robot (wam7/wam4) with the arm resting at home; bitrate 1 Mbit/s. */
static inline rig_t *rig_new(const char *robot, uint64_t seed)
{
    rig_t *r = calloc(1, sizeof *r);
    assert_non_null(r);
    char path[128], err[256];
    snprintf(path, sizeof path, "config/robots/%s.ini", robot);
    if (bus_config_load(path, &r->cfg, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    ts_load_robot(robot, &r->m);
    for (int j = 0; j < r->m.n_joints; j++) {
        r->home[j] = r->m.joint[j].home_rad;
        r->q[j] = r_to_double(r->m.joint[j].home_rad);
    }
    can_loopback_bus_init(&r->bus, r->cfg.bitrate_bit_s, seed);
    assert_int_equal(can_loopback_open(&r->host, &r->bus, "host"), CAN_OK);
    assert_int_equal(can_loopback_open(&r->sim, &r->bus, "pucks"), CAN_OK);
    pucks_world_t w = {.user = r, .joint_state = rig_world_state, .point_speed = NULL};
    pucks_init(&r->pk, &r->cfg, w, 0);
    r->link.pk = &r->pk;
    r->link.c = &r->sim;
    can_loopback_set_idle_hook(&r->bus, pucks_loopback_hook, &r->link);
    assert_int_equal(wam_bus_init(&r->wb, &r->host, &r->cfg), WAM_BUS_OK);
    return r;
}

static inline void rig_free(rig_t *r)
{
    can_close(&r->host);
    can_close(&r->sim);
    free(r);
}

/* Start-up, operator activate, wait for ACTIVE: all must succeed. */
static inline void rig_bring_up(rig_t *r)
{
    wam_bus_err_t e = wam_bus_startup(&r->wb, r->home);
    if (e != WAM_BUS_OK) {
        fail_msg("startup: %s", r->wb.msg);
    }
    assert_true(safety_module_activate(&r->pk.sm, r->bus.now_us));
    e = wam_bus_wait_active(&r->wb);
    if (e != WAM_BUS_OK) {
        fail_msg("wait_active: %s", r->wb.msg);
    }
}

/* One control cycle at the configured period: GET P, replies, torques, wait for the next period. */
static inline wam_link_status_t rig_cycle(rig_t *r, const real_t *jt, real_t *jp)
{
    int64_t t0 = r->bus.now_us;
    assert_int_equal(wam_bus_request_positions(&r->wb), WAM_BUS_OK);
    wam_link_status_t s = wam_bus_collect_positions(&r->wb, jp);
    (void)wam_bus_send_torques(&r->wb, jt);
    int64_t period = (int64_t)(r->cfg.period_s * 1e6 + 0.5);
    int64_t left = t0 + period - r->bus.now_us;
    if (left > 0) {
        can_wait_us(&r->host, left);
    }
    return s;
}

#endif
