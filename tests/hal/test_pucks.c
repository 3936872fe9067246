/* The emulated pucks and safety module (sim/pucks.c, sim/safety_module.c), frame by frame. */
#include "rig.h"

#define C_STAT 5
#define C_MODE 8

typedef struct {
    can_frame_t out[16];
    int n;
} sink_t;

/* Feed one frame to the emulation at time t, collect its answers. */
static int feed(rig_t *r, const can_frame_t *f, int64_t t, sink_t *s)
{
    s->n = pucks_on_frame(&r->pk, f, t, s->out, 16);
    return s->n;
}

static void wake_all(rig_t *r)
{
    sink_t s;
    can_frame_t f;
    for (int i = 0; i < r->pk.n; i++) {
        puck_encode_set(&f, 0, (uint32_t)r->pk.p[i].node_id, C_STAT, PUCK_STAT_READY);
        feed(r, &f, 0, &s);
    }
    assert_int_equal(pucks_update(&r->pk, r->pk.boot_us, s.out, 16), 0);
}

static void test_monitor_and_wake(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 1);
    sink_t s;
    can_frame_t f;
    int from, code;
    int32_t v;
    /* RESET: STAT, VERS, ROLE answered; CTS and GET P not */
    puck_encode_get(&f, 2, C_STAT);
    assert_int_equal(feed(r, &f, 0, &s), 1);
    assert_int_equal(puck_decode_reply(&s.out[0], &from, &code, &v), PUCK_OK);
    assert_int_equal(from, 2);
    assert_int_equal(s.out[0].id, 0x446);
    assert_int_equal(v, PUCK_STAT_RESET);
    puck_encode_get(&f, 2, 0);
    assert_int_equal(feed(r, &f, 0, &s), 1);
    puck_encode_get(&f, 2, 68);
    assert_int_equal(feed(r, &f, 0, &s), 0);
    puck_encode_get_position(&f);
    assert_int_equal(feed(r, &f, 0, &s), 0);
    /* SET STAT=2: silent while booting, READY after puck_boot_s */
    puck_encode_set(&f, 0, 2, C_STAT, 2);
    feed(r, &f, 1000, &s);
    puck_encode_get(&f, 2, C_STAT);
    assert_int_equal(feed(r, &f, 2000, &s), 0);
    assert_int_equal(pucks_next_event_us(&r->pk, 2000), 1000 + r->pk.boot_us);
    pucks_update(&r->pk, 1000 + r->pk.boot_us, s.out, 16);
    assert_int_equal(feed(r, &f, 1000 + r->pk.boot_us, &s), 1);
    puck_decode_reply(&s.out[0], &from, &code, &v);
    assert_int_equal(v, PUCK_STAT_READY);
    puck_encode_get(&f, 2, 86);
    feed(r, &f, 0, &s);
    puck_decode_reply(&s.out[0], &from, &code, &v);
    assert_int_equal(code, 86);
    assert_int_equal(v, 2700);
    rig_free(r);
}

static void test_positions_through_transmissions(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 2);
    wake_all(r);
    sink_t s;
    can_frame_t f;
    double q[7] = {0.3, -1.2, 0.4, 2.0, -0.7, 0.5, 1.1};
    memcpy(r->q, q, sizeof q);
    puck_encode_get_position(&f);
    assert_int_equal(feed(r, &f, 0, &s), 7); /* every WAM puck is in group 4 */
    for (int i = 0; i < 7; i++) {
        int node;
        int32_t c;
        assert_int_equal(puck_decode_position(&s.out[i], &node, &c), PUCK_OK);
        assert_int_equal(node, i + 1);
        assert_int_equal(s.out[i].id, (uint32_t)((i + 1) << 5) | 0x403u);
        /* the motor angle the transmission gives, in counts */
        double mp = 0;
        for (int j = 0; j < 7; j++) {
            mp += r->cfg.j2mp[i][j] * q[j];
        }
        assert_true(fabs(c - floor(mp * 4096 / (2 * M_PI))) <= 1);
    }
    /* the differentials: J2 alone turns motors 2 and 3; J5 alone turns motors 5 and 6 */
    assert_int_equal(pucks_counts(&r->pk, 1, (double[7]){0, 1, 0, 0, 0, 0, 0}), (int32_t)floor(28.25 * 4096 / (2 * M_PI)));
    assert_int_equal(pucks_counts(&r->pk, 2, (double[7]){0, 1, 0, 0, 0, 0, 0}), (int32_t)floor(-28.25 * 4096 / (2 * M_PI)));
    assert_int_equal(pucks_counts(&r->pk, 4, (double[7]){0, 0, 0, 0, 1, 0, 0}), (int32_t)floor(9.7 * 4096 / (2 * M_PI)));
    assert_int_equal(pucks_counts(&r->pk, 5, (double[7]){0, 0, 0, 0, 1, 0, 0}), (int32_t)floor(9.7 * 4096 / (2 * M_PI)));
    /* SET P zeroes: the puck reads the set value at the current pose */
    puck_encode_set(&f, 0, 4, 48, 12345);
    feed(r, &f, 0, &s);
    assert_int_equal(pucks_counts(&r->pk, 3, q), 12345);
    /* GET P to one puck: one reply */
    puck_encode_get(&f, 4, 48);
    assert_int_equal(feed(r, &f, 0, &s), 1);
    rig_free(r);
}

static void test_torques_modes_and_brake(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 3);
    wake_all(r);
    sink_t s;
    can_frame_t f;
    int32_t lower[4] = {2700, -2700, 0, 100000}, upper[4] = {650, 0, 17474, 5000};
    double qd[7] = {0}, jt[7];
    /* IDLE: torque commands ignored */
    puck_encode_torques(&f, PUCK_GRP_LOWER_WAM, lower);
    feed(r, &f, 0, &s);
    pucks_joint_torques(&r->pk, qd, jt);
    for (int j = 0; j < 7; j++) {
        assert_near(jt[j], 0, 1e-12);
    }
    /* TORQUE via the group SET MODE: refused while the safety module is not ACTIVE (no motor power) */
    puck_encode_set(&f, 0, PUCK_GRP_WAM, C_MODE, PUCK_MODE_TORQUE);
    feed(r, &f, 0, &s);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_IDLE);
    }
    r->pk.sm.mode = SAFETY_MODE_ACTIVE;
    feed(r, &f, 0, &s);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_TORQUE);
    }
    puck_encode_torques(&f, PUCK_GRP_LOWER_WAM, lower);
    feed(r, &f, 0, &s);
    puck_encode_torques(&f, PUCK_GRP_UPPER_WAM, upper);
    feed(r, &f, 0, &s);
    assert_int_equal(r->pk.p[3].torque_cmd, 8191); /* saturated in the frame */
    assert_int_equal(r->pk.p[6].torque_cmd, 17474 > 8191 ? 8191 : 17474);
    pucks_joint_torques(&r->pk, qd, jt);
    /* motor torques: m1 = 1, m2 = -1, m3 = 0, m4 = 8191/2700, m5 = 0.1, m6 = 0, m7 = 8191/17474 N·m; jt = j2mpᵀ·mt */
    double mt[7] = {1.0, -1.0, 0.0, 8191.0 / 2700, 0.1, 0.0, 8191.0 / 17474};
    for (int j = 0; j < 7; j++) {
        double want = 0;
        for (int m = 0; m < 7; m++) {
            want += r->cfg.j2mp[m][j] * mt[m];
        }
        assert_near(jt[j], want, 1e-6);
    }
    assert_near(jt[0], -42.0, 1e-9);
    assert_near(jt[1], -28.25, 1e-9); /* shoulder differential: 28.25·m2 - 28.25·m3 */
    assert_near(jt[2], -16.8155 * -1.0, 1e-9); /* -16.8155·(m2 + m3) */
    /* back to IDLE: commands cleared, brake opposes joint velocity */
    puck_encode_set(&f, 0, PUCK_GRP_WAM, C_MODE, PUCK_MODE_IDLE);
    feed(r, &f, 0, &s);
    for (int j = 0; j < 7; j++) {
        qd[j] = (j % 2) ? 0.5 : -0.5;
    }
    pucks_joint_torques(&r->pk, qd, jt);
    for (int j = 0; j < 7; j++) {
        assert_near(jt[j], -r->pk.brake_nm_s_rad * qd[j], 1e-12);
    }
    rig_free(r);
}

static void test_safety_module_properties(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 4);
    sink_t s;
    can_frame_t f;
    int from, code;
    int32_t v;
    /* SET TL1 = 4000, SAVE, then DEF + LOAD restore the factory 4731 */
    puck_encode_set(&f, 0, 10, 47, 4000);
    feed(r, &f, 0, &s);
    assert_int_equal(r->pk.sm.ram[47], 4000);
    puck_encode_set(&f, 0, 10, 30, 47); /* SAVE */
    feed(r, &f, 0, &s);
    assert_int_equal(r->pk.sm.eeprom[47], 4000);
    puck_encode_set(&f, 0, 10, 31, 47); /* LOAD: EEPROM -> RAM still 4000 */
    feed(r, &f, 0, &s);
    assert_int_equal(r->pk.sm.ram[47], 4000);
    puck_encode_set(&f, 0, 10, 32, 47); /* DEF */
    feed(r, &f, 0, &s);
    puck_encode_set(&f, 0, 10, 31, 47);
    feed(r, &f, 0, &s);
    assert_int_equal(r->pk.sm.ram[47], 4731);
    /* GET MODE, GET PEN */
    puck_encode_get(&f, 10, C_MODE);
    assert_int_equal(feed(r, &f, 0, &s), 1);
    assert_int_equal(puck_decode_reply(&s.out[0], &from, &code, &v), PUCK_OK);
    assert_int_equal(from, 10);
    assert_int_equal(v, SAFETY_MODE_IDLE);
    puck_encode_get(&f, 10, 43);
    feed(r, &f, 0, &s);
    puck_decode_reply(&s.out[0], &from, &code, &v);
    assert_int_equal((v >> 26) & 3, 3);        /* no button */
    assert_int_equal((v >> 24) & 3, 1);        /* idle light */
    assert_int_equal(v & 0x7FFF, 011111); /* all five channels "safe" (bit 0 of each 3-bit field) */
    /* a property the safety firmware lacks (IPNM = 86): no answer */
    puck_encode_get(&f, 10, 86);
    assert_int_equal(feed(r, &f, 0, &s), 0);
    rig_free(r);
}

static void test_safety_activate_estop_and_broadcast(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 5);
    wake_all(r);
    sink_t s;
    can_frame_t f;
    /* not zeroed: activate refused */
    assert_false(safety_module_activate(&r->pk.sm, 0));
    puck_encode_set(&f, 0, 10, 42, 1);
    feed(r, &f, 0, &s);
    assert_true(safety_module_activate(&r->pk.sm, 0));
    int n = pucks_update(&r->pk, 0, s.out, 16);
    assert_int_equal(n, 1);
    assert_int_equal(s.out[0].id, 0x540); /* from 10 to group 0 */
    puck_request_t req;
    assert_int_equal(puck_decode_request(&s.out[0], &req), PUCK_OK);
    assert_int_equal(req.code, C_MODE);
    assert_int_equal(req.value, PUCK_MODE_TORQUE);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_TORQUE);
    }
    safety_module_estop(&r->pk.sm);
    assert_int_equal(pucks_update(&r->pk, 10, s.out, 16), 1);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_IDLE);
    }
    assert_false(safety_module_activate(&r->pk.sm, 20)); /* from E-stop: idle first */
    safety_module_idle(&r->pk.sm, 20);
    assert_true(safety_module_activate(&r->pk.sm, 30));
    rig_free(r);
}

static void test_safety_heartbeat_and_limits(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 6);
    wake_all(r);
    sink_t s;
    can_frame_t f, getp;
    puck_encode_get_position(&getp);
    puck_encode_set(&f, 0, 10, 42, 1);
    feed(r, &f, 0, &s);
    int64_t hb = (int64_t)(r->cfg.heartbeat_timeout_s * 1e6);
    /* heartbeat: GET P every 2 ms keeps it ACTIVE; silence for > heartbeat_timeout faults */
    assert_true(safety_module_activate(&r->pk.sm, 0));
    for (int64_t t = 0; t < 500000; t += 2000) {
        feed(r, &getp, t, &s);
        pucks_update(&r->pk, t, s.out, 16);
    }
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_ACTIVE);
    pucks_update(&r->pk, 498000 + hb, s.out, 16);
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_ACTIVE); /* exactly at the limit: still fine */
    assert_int_equal(pucks_next_event_us(&r->pk, 498000 + hb), 498000 + hb + 1);
    assert_int_equal(pucks_update(&r->pk, 498000 + hb + 1, s.out, 16), 1);
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_IDLE);
    assert_true(r->pk.sm.fault_mask & (1u << SAFETY_CH_HEARTBEAT));
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_IDLE);
    }
    assert_false(safety_module_activate(&r->pk.sm, 600000)); /* latched until Shift-idle */
    safety_module_idle(&r->pk.sm, 600000);
    assert_true(safety_module_activate(&r->pk.sm, 600000));
    pucks_update(&r->pk, 600000, s.out, 16);
    /* torque: above TL1 warns, above TL2 faults */
    int32_t warn[4] = {4800, 0, 0, 0}, trip[4] = {0, 0, -5300, 0};
    puck_encode_torques(&f, PUCK_GRP_LOWER_WAM, warn);
    feed(r, &f, 600100, &s);
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_ACTIVE);
    assert_true(r->pk.sm.warn_mask & (1u << SAFETY_CH_TORQUE));
    puck_encode_torques(&f, PUCK_GRP_LOWER_WAM, trip);
    feed(r, &f, 600200, &s);
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_IDLE);
    assert_int_equal(r->pk.sm.stats.torque_faults, 1);
    /* velocity: IFAULT = 5 ignores five samples above VL2, then a fault; 0.5 s above VL2 -> E-stop */
    safety_module_idle(&r->pk.sm, 700000);
    assert_true(safety_module_activate(&r->pk.sm, 700000));
    puck_encode_set(&f, 0, 10, 55, 5);
    feed(r, &f, 700000, &s);
    for (int j = 0; j < 7; j++) {
        r->qd[j] = 0;
    }
    r->qd[0] = 0.6 / r->cfg.point_radius_m; /* 0.6 m/s: above VL1 (0.5), below VL2 (1.0) */
    feed(r, &getp, 701000, &s);
    pucks_update(&r->pk, 701000, s.out, 16);
    assert_true(r->pk.sm.warn_mask & (1u << SAFETY_CH_VELOCITY));
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_ACTIVE);
    r->qd[0] = 1.5 / r->cfg.point_radius_m; /* 1.5 m/s */
    for (int k = 0; k < 5; k++) {
        feed(r, &getp, 702000 + k * 2000, &s);
        pucks_update(&r->pk, 702000 + k * 2000, s.out, 16);
        assert_int_equal(r->pk.sm.mode, SAFETY_MODE_ACTIVE);
    }
    pucks_update(&r->pk, 712000, s.out, 16);
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_IDLE);
    assert_true(r->pk.sm.fault_mask & (1u << SAFETY_CH_VELOCITY));
    pucks_update(&r->pk, 712000 + 400000, s.out, 16);
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_IDLE);
    pucks_update(&r->pk, 712000 + 501000, s.out, 16);
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_ESTOP);
    rig_free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_monitor_and_wake),
        cmocka_unit_test(test_positions_through_transmissions),
        cmocka_unit_test(test_torques_modes_and_brake),
        cmocka_unit_test(test_safety_module_properties),
        cmocka_unit_test(test_safety_activate_estop_and_broadcast),
        cmocka_unit_test(test_safety_heartbeat_and_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
