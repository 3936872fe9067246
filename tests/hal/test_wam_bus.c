/* The controller's start-up sequence and per-cycle exchange against the
 * emulated pucks over the loopback backend, with its failure modes. */
#include "rig.h"

#define C_MODE 8
#define C_STAT 5

static void assert_msg_has(const wam_bus_t *wb, const char *needle)
{
    if (strstr(wb->msg, needle) == NULL) {
        fail_msg("message '%s' lacks '%s'", wb->msg, needle);
    }
}

static void test_startup_and_cycles(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 1);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_STAT], PUCK_STAT_RESET);
    }
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_OK);
    /* enumeration found exactly the seven pucks and the safety module */
    for (int id = 1; id <= 31; id++) {
        assert_int_equal(r->wb.found[id], (id <= 7 || id == 10));
    }
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_STAT], PUCK_STAT_READY);
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_IDLE);
        assert_int_equal(r->wb.tx.ipnm[i], r->cfg.ipnm[i]);
        assert_int_equal(r->wb.tx.cts[i], 4096);
    }
    assert_int_equal(r->pk.sm.ram[42], 1);                  /* ZERO */
    assert_int_equal(r->pk.sm.ram[55], PUCK_IFAULT_DEFAULT); /* IFAULT */
    assert_int_equal(r->pk.sm.ram[47], 4731);                /* TL1 */
    assert_int_equal(r->pk.sm.ram[48], 5204);                /* TL2 */
    /* the wake wait (1 s) dominates the virtual start-up time */
    assert_true(r->bus.now_us > 1000000 && r->bus.now_us < 1500000);
    /* zeroed at home: the pucks report floor(j2pp·home) */
    int32_t p[7];
    puck_j2pp(&r->wb.tx, r->home, p);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(pucks_counts(&r->pk, i, r->q), p[i]);
    }
    /* not ACTIVE yet: a wait times out, then the operator activates */
    r->cfg.wait_active_timeout_s = 0.2;
    assert_int_equal(wam_bus_wait_active(&r->wb), WAM_BUS_E_TIMEOUT);
    assert_msg_has(&r->wb, "not ACTIVE");
    assert_true(safety_module_activate(&r->pk.sm, r->bus.now_us));
    assert_int_equal(wam_bus_wait_active(&r->wb), WAM_BUS_OK);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_TORQUE);
    }
    /* cycles: positions back at home, torques through IPNM and j2mt */
    real_t jt[7] = {R(1.0), R(-2.0), R(0.5), R(1.5), R(0.2), R(-0.3), R(0.1)};
    real_t jp[7];
    can_stats_t s0 = can_get_stats(&r->host);
    for (int k = 0; k < 200; k++) {
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    }
    for (int j = 0; j < 7; j++) {
        assert_near(r_to_double(jp[j]), r->q[j], 2e-4); /* within about one count at the joint */
    }
    double applied[7], zero[7] = {0};
    pucks_joint_torques(&r->pk, zero, applied);
    for (int j = 0; j < 7; j++) {
        assert_near(applied[j], r_to_double(jt[j]), 0.02); /* 0.5 count of the coarsest motor */
    }
    can_stats_t s1 = can_get_stats(&r->host);
    assert_int_equal(s1.tx_frames - s0.tx_frames, 200 * 3); /* GET P + 0x401 + 0x402 */
    assert_int_equal(s1.rx_frames - s0.rx_frames, 200 * 7);
    assert_int_equal(r->wb.stats.lost_replies, 0);
    assert_int_equal(r->wb.stats.late_replies, 0);
    /* GET P (58 bits) then 7 replies of 71 + stuffing bits on a 1 Mbit/s wire */
    assert_true(r->wb.stats.last_cycle_us >= 58 + 7 * 71 && r->wb.stats.last_cycle_us <= 58 + 7 * 71 + 60);
    /* non-blocking use: nothing is in right after GET P; 0.8 ms later (7 replies on the wire) all are */
    assert_int_equal(wam_bus_request_positions(&r->wb), WAM_BUS_OK);
    assert_false(wam_bus_poll_positions(&r->wb));
    can_wait_us(&r->host, 800);
    assert_true(wam_bus_poll_positions(&r->wb));
    int64_t t_before = r->bus.now_us;
    assert_int_equal(wam_bus_collect_positions(&r->wb, jp), WAM_LINK_OK);
    assert_int_equal(r->bus.now_us, t_before); /* returned at once */
    assert_int_equal(wam_bus_send_torques(&r->wb, jt), WAM_BUS_OK);
    /* the safety module saw every GET P: no heartbeat fault */
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_ACTIVE);
    assert_int_equal(r->pk.sm.stats.heartbeat_faults, 0);
    rig_free(r);
}

static void test_startup_wam4(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam4", 2);
    rig_bring_up(r);
    real_t jt[4] = {R(0), R(0), R(0), R(0)}, jp[4];
    can_stats_t s0 = can_get_stats(&r->host);
    for (int k = 0; k < 10; k++) {
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    }
    assert_int_equal(can_get_stats(&r->host).tx_frames - s0.tx_frames, 10 * 2); /* only 0x401 */
    rig_free(r);
}

static void test_missing_puck(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 3);
    r->pk.p[3].silent = true; /* puck 4 */
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_E_MISSING_PUCK);
    assert_msg_has(&r->wb, "puck 4");
    rig_free(r);
    r = rig_new("wam7", 3);
    r->pk.has_safety = false; /* no safety module on the bus */
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_E_MISSING_PUCK);
    assert_msg_has(&r->wb, "safety module (node 10)");
    rig_free(r);
}

/* A configured puck that answers the scan's GET STAT later than its 1 ms (a loaded host, a busy
 * bus) is asked again with the property timeout before it is called missing. */
static void test_slow_puck_found_on_rescan(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 3);
    can_loopback_set_delay(&r->bus, 4, 2000); /* 2 ms: over enumerate_timeout_s, under property_timeout_s */
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_OK);
    assert_int_equal(r->wb.enumerate_rescans, 1);
    rig_free(r);
}

static void test_wrong_firmware(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 4);
    r->pk.p[2].props[0] = 150; /* puck 3 VERS */
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_E_FIRMWARE);
    assert_msg_has(&r->wb, "puck 3");
    assert_msg_has(&r->wb, "VERS 150");
    rig_free(r);
    r = rig_new("wam7", 4);
    r->pk.sm.ram[0] = 40; /* safety VERS */
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_E_FIRMWARE);
    assert_msg_has(&r->wb, "safety module");
    rig_free(r);
    r = rig_new("wam7", 4);
    r->pk.p[6].props[1] = PUCK_ROLE_FORCE; /* puck 7 claims to be the F/T sensor: not a motor puck */
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_E_FIRMWARE);
    assert_msg_has(&r->wb, "puck 7");
    rig_free(r);
    r = rig_new("wam7", 4);
    r->pk.p[6].props[1] = PUCK_ROLE_GIMBALS; /* libbarrett: PT_Unknown */
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_E_FIRMWARE);
    rig_free(r);
    /* BHAND and WRAPTOR roles are motor pucks for libbarrett (Puck::updateRole): accepted */
    r = rig_new("wam7", 4);
    r->pk.p[6].props[1] = PUCK_ROLE_BHAND;
    r->pk.p[5].props[1] = PUCK_ROLE_WRAPTOR | PUCK_ROLE_MAG_ENC_ON_SERIAL;
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_OK);
    rig_free(r);
}

/* Index of the first logged frame from k on that is a host SET of prop (motor or safety table) to `to`, or -1. */
static int find_set(const rig_t *r, int k, uint32_t to, puck_prop_t prop, int32_t *value)
{
    for (; k < r->pk.rx_log_n; k++) {
        puck_request_t q;
        if (puck_decode_request(&r->pk.rx_log[k], &q) != PUCK_OK || !q.is_set || q.from != PUCK_HOST_ID || q.to != to) {
            continue;
        }
        puck_table_t t = (to == 10) ? PUCK_TABLE_SAFETY_61 : PUCK_TABLE_MOTOR_175;
        if (q.code == puck_prop_code(t, prop)) {
            if (value != NULL) {
                *value = q.value;
            }
            return k;
        }
    }
    return -1;
}

/* The zeroing order as libbarrett's LowLevelWam (definePosition inside the constructor), seen from the
 * emulated pucks' side of the bus: SET MODE = IDLE to 0x404, SET IFAULT = 5, SET P on pucks 1..7,
 * SET ZERO = 1, SET IFAULT = 5 again; nothing of these out of order. */
static void test_startup_order_on_the_bus(void **state)
{
    (void)state;
    static can_frame_t log[4096];
    rig_t *r = rig_new("wam7", 8);
    r->pk.rx_log = log;
    r->pk.rx_log_cap = (int)(sizeof log / sizeof log[0]);
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_OK);
    assert_true(r->pk.rx_log_n > 100 && r->pk.rx_log_n < r->pk.rx_log_cap);
    int32_t v = -1;
    int k_mode = find_set(r, 0, PUCK_GRP_WAM, PUCK_P_MODE, &v);
    assert_true(k_mode >= 0);
    assert_int_equal(v, PUCK_MODE_IDLE);
    int k_if1 = find_set(r, k_mode, 10, PUCK_P_IFAULT, &v);
    assert_true(k_if1 > k_mode);
    assert_int_equal(v, PUCK_IFAULT_DEFAULT);
    int32_t p[7];
    puck_j2pp(&r->wb.tx, r->home, p);
    int k_prev = k_if1;
    for (int id = 1; id <= 7; id++) {
        int k = find_set(r, 0, (uint32_t)id, PUCK_P_P, &v);
        assert_true(k > k_prev); /* after the first IFAULT, pucks in order */
        assert_int_equal(v, p[id - 1]);
        assert_int_equal(find_set(r, k + 1, (uint32_t)id, PUCK_P_P, NULL), -1); /* once */
        k_prev = k;
    }
    int k_zero = find_set(r, 0, 10, PUCK_P_ZERO, &v);
    assert_true(k_zero > k_prev);
    assert_int_equal(v, 1);
    int k_if2 = find_set(r, k_if1 + 1, 10, PUCK_P_IFAULT, &v);
    assert_true(k_if2 > k_zero);
    assert_int_equal(v, PUCK_IFAULT_DEFAULT);
    assert_int_equal(find_set(r, k_if2 + 1, 10, PUCK_P_IFAULT, NULL), -1);
    assert_int_equal(find_set(r, k_zero + 1, 10, PUCK_P_ZERO, NULL), -1);
    rig_free(r);
    /* already zeroed (ZERO = 1 kept by the safety module): no IFAULT/P/ZERO before, one IFAULT after */
    r = rig_new("wam7", 8);
    r->pk.sm.ram[42] = 1;
    r->pk.rx_log = log;
    r->pk.rx_log_cap = (int)(sizeof log / sizeof log[0]);
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_OK);
    assert_int_equal(find_set(r, 0, 1, PUCK_P_P, NULL), -1);
    assert_int_equal(find_set(r, 0, 10, PUCK_P_ZERO, NULL), -1);
    k_if1 = find_set(r, 0, 10, PUCK_P_IFAULT, NULL);
    assert_true(k_if1 > find_set(r, 0, PUCK_GRP_WAM, PUCK_P_MODE, NULL));
    assert_int_equal(find_set(r, k_if1 + 1, 10, PUCK_P_IFAULT, NULL), -1);
    rig_free(r);
}

/* Position replies in the SET-style form (bit 7 of byte 0 set) run the link as libbarrett's form does. */
static void test_set_form_position_replies(void **state)
{
    (void)state;
    for (int form = 0; form < 2; form++) {
        rig_t *r = rig_new("wam7", 9);
        r->pk.pos_form = (puck_pos_form_t)form;
        rig_bring_up(r);
        real_t jt[7] = {R(0)}, jp[7];
        r->q[1] = r->q[1] - 0.25; /* the arm moves away from home: counts with bits above 16 */
        r->q[3] = r->q[3] + 1.0;
        for (int k = 0; k < 20; k++) {
            assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
        }
        for (int j = 0; j < 7; j++) {
            assert_float_equal(r_to_double(jp[j]), r->q[j], 2e-3); /* 4096 counts/rev: within a count or two */
        }
        assert_int_equal(r->wb.stats.bad_frames, 0);
        assert_int_equal(r->wb.stats.lost_replies, 0);
        assert_int_equal(r->wb.stats.replies, 20 * 7);
        rig_free(r);
    }
}

/* wam_bus_pucks_mode: TORQUE is confirmed by every puck's MODE reply; IDLE brakes; a puck that cannot
 * switch (safety module not ACTIVE: no motor power) times out naming the puck and its MODE. */
static void test_torque_mode_handshake(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 10);
    rig_bring_up(r);
    real_t jt[7] = {R(0)}, jp[7];
    char text[160];
    assert_int_equal(wam_bus_torque(&r->wb, text, sizeof text), WAM_TORQUE_OFF);
    /* the controller idles the arm */
    bool idled = false;
    assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_IDLE, 0.05, &idled), WAM_BUS_OK);
    assert_true(idled);
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_IDLE);
    }
    assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_IDLE, 0.05, &idled), WAM_BUS_OK);
    assert_false(idled); /* once per change */
    /* enable: SET MODE = TORQUE and a GET MODE at once (armctl: after the cycle's controller step, the
     * replies come in the rest of the period), then GET MODE after GET P until all seven confirm */
    assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_TORQUE, 0.05, &idled), WAM_BUS_OK);
    assert_int_equal(wam_bus_torque(&r->wb, text, sizeof text), WAM_TORQUE_PENDING);
    assert_int_equal(r->wb.torque.mode_gets, 1);
    can_wait_us(&r->host, 1000);
    int k = 0;
    for (; k < 10 && wam_bus_torque(&r->wb, text, sizeof text) != WAM_TORQUE_CONFIRMED; k++) {
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    }
    assert_int_equal(k, 1); /* confirmed by the first cycle's drain of the replies */
    assert_string_equal(text, "7/7 pucks confirmed MODE = torque");
    assert_int_equal(r->wb.torque.mode_gets, 1);
    uint64_t gets = r->wb.torque.mode_gets;
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    assert_int_equal(r->wb.torque.mode_gets, gets); /* no more GET MODE once confirmed */
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_TORQUE);
    }
    /* idle again, then the safety module is idled (Shift-idle): the pucks cannot take TORQUE */
    assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_IDLE, 0.05, &idled), WAM_BUS_OK);
    safety_module_idle(&r->pk.sm, r->bus.now_us);
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_TORQUE, 0.05, &idled), WAM_BUS_OK);
    can_wait_us(&r->host, 1000);
    for (k = 0; k < 100 && wam_bus_torque(&r->wb, text, sizeof text) == WAM_TORQUE_PENDING; k++) {
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    }
    assert_int_equal(wam_bus_torque(&r->wb, text, sizeof text), WAM_TORQUE_TIMEOUT);
    assert_true(k >= 24 && k <= 27); /* 0.05 s at 2 ms */
    if (strstr(text, "puck 1 did not confirm MODE = torque within 0.050 s (reports MODE 0 = idle); 0/7") == NULL) {
        fail_msg("timeout text: %s", text);
    }
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_IDLE);
    }
    /* a puck that does not answer its MODE: named, "no reply" */
    assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_IDLE, 0.05, &idled), WAM_BUS_OK);
    assert_true(safety_module_activate(&r->pk.sm, r->bus.now_us));
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    r->pk.p[4].silent = true; /* puck 5; the link faults after miss_cycles_fault (5) cycles, so a short timeout */
    assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_TORQUE, 0.005, &idled), WAM_BUS_OK);
    (void)rig_cycle(r, jt, jp);
    assert_int_equal(wam_bus_torque(&r->wb, text, sizeof text), WAM_TORQUE_PENDING);
    for (k = 0; k < 2; k++) {
        (void)rig_cycle(r, jt, jp);
    }
    assert_int_equal(wam_bus_torque(&r->wb, text, sizeof text), WAM_TORQUE_TIMEOUT);
    if (strstr(text, "puck 5 did not confirm MODE = torque within 0.005 s (no reply to GET MODE); 6/7") == NULL) {
        fail_msg("timeout text: %s", text);
    }
    /* bad calls */
    assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_PID, 0.05, NULL), WAM_BUS_E_STATE);
    assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_TORQUE, 0.0, NULL), WAM_BUS_E_STATE);
    rig_free(r);
}

/* A host that stalls between cycles (here 0.2 s of the endpoint's clock before each, 4x the handshake's
 * timeout): in lockstep the handshake's timeout counts cycles, so it ends after the same cycles as on a
 * host that does not stall, and its GET MODE is asked every second cycle; in real time the stall is
 * real time and trips it at the first cycle. */
static void test_torque_mode_lockstep_clock(void **state)
{
    (void)state;
    for (int lockstep = 1; lockstep >= 0; lockstep--) {
        rig_t *r = rig_new("wam7", 10);
        rig_bring_up(r);
        r->cfg.lockstep = lockstep != 0;
        real_t jt[7] = {R(0)}, jp[7];
        char text[160];
        bool idled = false;
        safety_module_idle(&r->pk.sm, r->bus.now_us); /* Shift-idle: the pucks cannot take TORQUE */
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
        assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_TORQUE, 0.05, &idled), WAM_BUS_OK);
        int k = 0;
        for (; k < 100 && wam_bus_torque(&r->wb, text, sizeof text) == WAM_TORQUE_PENDING; k++) {
            can_wait_us(&r->host, 200000);
            assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
        }
        assert_int_equal(wam_bus_torque(&r->wb, text, sizeof text), WAM_TORQUE_TIMEOUT);
        if (lockstep) {
            assert_int_equal(k, 26); /* 0.05 s = 25 periods of 2 ms passed: the 26th cycle */
            assert_int_equal(r->wb.torque.mode_gets, 1 + 13); /* the enable's, then at cycles 2, 4, ... 26 after it */
        } else {
            assert_int_equal(k, 1);
        }
        /* the operator activates while an enable waits: confirmed in lockstep despite the stalls */
        assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_IDLE, 0.05, &idled), WAM_BUS_OK);
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
        assert_int_equal(wam_bus_pucks_mode(&r->wb, PUCK_MODE_TORQUE, 0.05, &idled), WAM_BUS_OK);
        for (k = 0; k < 3; k++) {
            can_wait_us(&r->host, 200000);
            assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
        }
        r->pk.sm.heartbeat_timeout_us = 10000000; /* the stalls are no dead controller */
        assert_true(safety_module_activate(&r->pk.sm, r->bus.now_us));
        for (k = 0; k < 10 && wam_bus_torque(&r->wb, text, sizeof text) == WAM_TORQUE_PENDING; k++) {
            can_wait_us(&r->host, 200000);
            assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
        }
        assert_int_equal(wam_bus_torque(&r->wb, text, sizeof text),
                         lockstep ? WAM_TORQUE_CONFIRMED : WAM_TORQUE_TIMEOUT);
        rig_free(r);
    }
}

static void test_startup_timeouts(void **state)
{
    (void)state;
    /* safety module left in E-stop: waitForWam gives up after wait_idle_timeout_s */
    rig_t *r = rig_new("wam7", 5);
    r->cfg.wait_idle_timeout_s = 1.0;
    safety_module_estop(&r->pk.sm);
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_E_TIMEOUT);
    assert_msg_has(&r->wb, "E-stop");
    rig_free(r);
    /* a puck that never finishes booting after SET STAT=2 */
    r = rig_new("wam7", 5);
    r->pk.boot_us = 5000000;
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_E_WAKE);
    assert_msg_has(&r->wb, "puck 1");
    rig_free(r);
    /* a puck that answers enumeration, then goes quiet for property reads (timeout after retries) */
    r = rig_new("wam7", 5);
    can_loopback_set_drop(&r->bus, 0);
    assert_int_equal(wam_bus_startup(&r->wb, r->home), WAM_BUS_OK);
    r->pk.p[4].silent = true;
    int32_t v;
    assert_int_equal(wam_bus_get_property(&r->wb, 5, PUCK_P_IPNM, &v), WAM_BUS_E_TIMEOUT);
    assert_msg_has(&r->wb, "GET IPNM of node 5");
    assert_int_equal(r->wb.stats.property_retries, (uint64_t)r->cfg.property_retries);
    r->pk.p[4].silent = false;
    assert_int_equal(wam_bus_get_property(&r->wb, 5, PUCK_P_IPNM, &v), WAM_BUS_OK);
    assert_int_equal(v, 6500);
    /* cycles before start-up are refused */
    wam_bus_t fresh;
    assert_int_equal(wam_bus_init(&fresh, &r->host, &r->cfg), WAM_BUS_OK);
    assert_int_equal(wam_bus_request_positions(&fresh), WAM_BUS_E_STATE);
    rig_free(r);
}

/* Runs n cycles with zero torque; returns how many ended in each status. */
static void run(rig_t *r, int n, int counts[3])
{
    real_t jt[7] = {R(0), R(0), R(0), R(0), R(0), R(0), R(0)}, jp[7];
    counts[0] = counts[1] = counts[2] = 0;
    for (int k = 0; k < n; k++) {
        counts[rig_cycle(r, jt, jp)]++;
        for (int j = 0; j < 7; j++) {
            assert_near(r_to_double(jp[j]), r->q[j], 2e-4); /* held values stay right */
        }
    }
}

static void test_lost_frames_1_and_10_percent(void **state)
{
    (void)state;
    uint32_t ppm[2] = {10000, 100000};
    for (int t = 0; t < 2; t++) {
        rig_t *r = rig_new("wam7", 10 + (uint64_t)t);
        rig_bring_up(r);
        can_loopback_set_drop(&r->bus, ppm[t]);
        int c[3];
        run(r, 1000, c);
        /* frames are lost (GET P, replies, retries) but a retry within the cycle recovers most,
         * and no puck misses 5 cycles in a row */
        assert_true(r->bus.stats.dropped > 0);
        assert_true(r->wb.stats.retries > 0);
        assert_true(r->wb.stats.lost_replies > 0);
        assert_true(c[WAM_LINK_DEGRADED] > 0);
        assert_int_equal(c[WAM_LINK_FAULT], 0);
        assert_true(r->wb.stats.max_consecutive_miss < r->cfg.miss_cycles_fault);
        /* lost puck-cycles stay well below the raw drop rate thanks to the retry */
        double lost_rate = (double)r->wb.stats.lost_replies / (1000.0 * 7);
        assert_true(lost_rate < (double)ppm[t] / 1e6);
        print_message("drop %.0f %%: lost %.4f of puck-cycles, %d degraded cycles, %llu retries\n",
                      ppm[t] / 1e4, lost_rate, c[WAM_LINK_DEGRADED], (unsigned long long)r->wb.stats.retries);
        rig_free(r);
    }
}

static void test_all_frames_lost(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 12);
    rig_bring_up(r);
    can_loopback_set_drop(&r->bus, 1000000);
    real_t jt[7] = {R(1), R(1), R(1), R(1), R(1), R(1), R(1)}, jp[7];
    int n = r->cfg.miss_cycles_fault;
    for (int k = 1; k < n; k++) {
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_DEGRADED);
    }
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_FAULT); /* exactly at miss_cycles_fault */
    assert_int_equal(r->wb.stats.max_consecutive_miss, n);
    /* nothing reaches the pucks, so the safety module's heartbeat watchdog takes them to IDLE */
    can_wait_us(&r->host, 150000);
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_IDLE);
    assert_int_equal(r->pk.sm.stats.heartbeat_faults, 1);
    assert_true(r->pk.sm.fault_mask & (1u << SAFETY_CH_HEARTBEAT));
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_IDLE);
    }
    /* IDLE brakes: torque opposes motion */
    double qd[7] = {1, 1, 1, 1, 1, 1, 1}, tau[7];
    pucks_joint_torques(&r->pk, qd, tau);
    for (int j = 0; j < 7; j++) {
        assert_true(tau[j] < 0);
    }
    /* the fault is latched */
    can_loopback_set_drop(&r->bus, 0);
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_FAULT);
    assert_int_equal(wam_bus_send_torques(&r->wb, jt), WAM_BUS_E_FAULT);
    rig_free(r);
}

static void test_puck_stops_answering(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 13);
    rig_bring_up(r);
    real_t jt[7] = {R(2), R(0), R(0), R(0), R(0), R(0), R(0)}, jp[7];
    for (int k = 0; k < 50; k++) {
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    }
    assert_true(r->pk.p[0].torque_cmd != 0);
    can_loopback_silence(&r->bus, 3, true); /* puck 3's frames never arrive */
    int n = r->cfg.miss_cycles_fault;
    for (int k = 1; k < n; k++) {
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_DEGRADED);
    }
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_FAULT);
    assert_int_equal(r->wb.fault_node, 3);
    assert_msg_has(&r->wb, "puck 3");
    /* safe hold: the host's SET MODE = IDLE to 0x404 reached the pucks, zero torque commands */
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_IDLE);
        assert_int_equal(r->pk.p[i].torque_cmd, 0);
    }
    double qd[7] = {0}, tau[7];
    pucks_joint_torques(&r->pk, qd, tau);
    for (int j = 0; j < 7; j++) {
        assert_near(tau[j], 0, 1e-12);
    }
    assert_int_equal(r->wb.stats.retries, (uint64_t)n * (uint64_t)r->cfg.position_retries);
    rig_free(r);
}

static void test_late_replies(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 14);
    rig_bring_up(r);
    int c[3];
    /* 0.2 ms late: still before the retry point and the 1.5 ms deadline */
    can_loopback_set_delay(&r->bus, 6, 200);
    run(r, 20, c);
    assert_int_equal(c[WAM_LINK_OK], 20);
    assert_int_equal(r->wb.stats.late_replies, 0);
    /* 1.2 ms late: puck 6's reply (sent ~0.5 ms after GET P) lands after the 1.5 ms deadline and before
     * the next GET P at 2 ms: counted late, the puck counts as missed. Without retries here, so no
     * re-request's answer crosses into the next cycle (the protocol has no sequence numbers: a reply
     * that crosses the next GET P cannot be told from a fresh one). */
    r->cfg.position_retries = 0;
    can_loopback_set_delay(&r->bus, 6, 1200);
    real_t jt[7] = {R(0), R(0), R(0), R(0), R(0), R(0), R(0)}, jp[7];
    int n = r->cfg.miss_cycles_fault;
    for (int k = 1; k < n; k++) {
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_DEGRADED);
    }
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_FAULT);
    assert_int_equal(r->wb.fault_node, 6);
    assert_true(r->wb.stats.late_replies >= (uint64_t)(n - 1));
    rig_free(r);
}

/* A reply late by more than a period lands in the next cycle's window: the marker GETs unmask it. */
static void test_reply_late_past_next_request(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 16);
    rig_bring_up(r);
    int c[3];
    run(r, 20, c);
    assert_int_equal(c[WAM_LINK_OK], 20);
    assert_int_equal(r->wb.stats.resync_markers, 0); /* no extra frame while every puck answers in time */
    /* one lost cycle of puck 3 (silenced, retry included): the next cycle's marker confirms its reply */
    real_t jt[7] = {R(0), R(0), R(0), R(0), R(0), R(0), R(0)}, jp[7];
    can_loopback_silence(&r->bus, 3, true);
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_DEGRADED);
    can_loopback_silence(&r->bus, 3, false);
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_OK);
    uint64_t markers = r->wb.stats.resync_markers; /* 1, or 2 when the retry point came before its reply */
    assert_true(markers >= 1 && markers <= 2);
    assert_int_equal(r->wb.miss[2], 0);
    run(r, 5, c);
    assert_int_equal(c[WAM_LINK_OK], 5);
    assert_int_equal(r->wb.stats.resync_markers, markers);
    /* puck 6 late by 2.5 ms > the 2 ms period: its reply to GET P k comes ~1 ms into cycle k+1, before
     * that cycle's 1.5 ms deadline, where it used to pass for fresh (one cycle stale). Now cycle k+1
     * wants the marker reply after it, which is 2.5 ms late too: every cycle misses, FAULT at the
     * miss_cycles_fault-th, as a silent puck. */
    can_loopback_set_delay(&r->bus, 6, 2500);
    int n = r->cfg.miss_cycles_fault;
    for (int k = 1; k < n; k++) {
        assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_DEGRADED);
    }
    assert_int_equal(rig_cycle(r, jt, jp), WAM_LINK_FAULT);
    assert_int_equal(r->wb.fault_node, 6);
    assert_int_equal(r->wb.stats.max_consecutive_miss, n);
    /* from the second cycle on each window held a position reply of puck 6, unconfirmed */
    assert_true(r->wb.stats.unconfirmed_replies >= (uint64_t)(n - 1));
    assert_true(r->wb.stats.resync_markers >= (uint64_t)(n - 1));
    print_message("reply 2.5 ms late: FAULT after %d cycles, %llu unconfirmed replies, %llu markers\n", n,
                  (unsigned long long)r->wb.stats.unconfirmed_replies,
                  (unsigned long long)r->wb.stats.resync_markers);
    rig_free(r);
    /* the whole link late by a period (every node): one puck in turn stands for all, FAULT as well */
    r = rig_new("wam7", 17);
    rig_bring_up(r);
    can_loopback_set_delay(&r->bus, -1, 2500);
    int k = 0;
    for (; k < 20 && rig_cycle(r, jt, jp) != WAM_LINK_FAULT; k++) {
    }
    assert_int_equal(k + 1, n); /* the first cycle misses all, then the standing-in puck misses on */
    rig_free(r);
}

/* Cycles until the safety module's verdict is not `from` (at most max); returns the count. */
static int cycles_until_safety_changes(rig_t *r, wam_safety_event_t from, int max)
{
    real_t jt[7] = {R(0), R(0), R(0), R(0), R(0), R(0), R(0)}, jp[7];
    int k = 0;
    while (k < max && wam_bus_safety(&r->wb, NULL, 0) == from) {
        (void)rig_cycle(r, jt, jp);
        k++;
    }
    return k;
}

/* The safety module's 0x540 broadcasts are decoded, and its MODE and PEN read without waiting. */
static void test_safety_broadcasts(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 18);
    rig_bring_up(r);
    char text[200];
    assert_int_equal(wam_bus_safety(&r->wb, text, sizeof text), WAM_SAFETY_OK);
    assert_string_equal(text, "safety module active");
    assert_int_equal(r->wb.safety.puck_mode, PUCK_MODE_TORQUE); /* the activate broadcast */
    assert_int_equal(r->wb.stats.safety_broadcasts, 1);
    uint32_t seq0 = r->wb.safety.seq;
    /* TL2 trip: the module idles the pucks; the next cycle has the broadcast and the cause */
    real_t jp[7], trip[7] = {R(0), R(0), R(0), R(0), R(0), R(0), R(6.0)};
    (void)rig_cycle(r, trip, jp);
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_IDLE);
    uint64_t ign0 = r->wb.stats.ignored_frames;
    assert_int_equal(cycles_until_safety_changes(r, WAM_SAFETY_OK, 5), 1);
    assert_int_equal(wam_bus_safety(&r->wb, text, sizeof text), WAM_SAFETY_IDLED);
    assert_string_equal(text, "safety module idled the pucks (torque fault)");
    assert_int_equal(r->wb.safety.mode, SAFETY_MODE_IDLE);
    assert_int_equal(r->wb.safety.pen & 0x38, 4 << 3); /* the TORQUE field: fault */
    assert_true(r->wb.safety.seq > seq0);
    assert_int_equal(r->wb.stats.ignored_frames, ign0); /* nothing of the module's is ignored any more */
    assert_int_equal(r->wb.status, WAM_LINK_OK);         /* the link itself is fine */
    /* an E-stop after it (the pendant): a new report, with the module's MODE */
    uint32_t seq1 = r->wb.safety.seq;
    safety_module_estop(&r->pk.sm);
    assert_int_equal(cycles_until_safety_changes(r, WAM_SAFETY_IDLED, 5), 1);
    assert_int_equal(wam_bus_safety(&r->wb, text, sizeof text), WAM_SAFETY_ESTOP);
    assert_string_equal(text, "safety module: E-stop (torque fault)"); /* the latched torque fault is still shown */
    assert_true(r->wb.safety.seq > seq1);
    /* Shift-idle clears it (IDLE again, no fault), Shift-activate makes it OK */
    safety_module_idle(&r->pk.sm, r->bus.now_us);
    assert_int_equal(cycles_until_safety_changes(r, WAM_SAFETY_ESTOP, 5), 1);
    assert_int_equal(wam_bus_safety(&r->wb, text, sizeof text), WAM_SAFETY_IDLED);
    assert_string_equal(text, "safety module idled the pucks (Shift-idle)");
    assert_true(safety_module_activate(&r->pk.sm, r->bus.now_us));
    assert_int_equal(cycles_until_safety_changes(r, WAM_SAFETY_IDLED, 5), 1);
    assert_int_equal(r->wb.safety.puck_mode, PUCK_MODE_TORQUE);
    /* a pendant E-stop while ACTIVE and fault-free */
    safety_module_estop(&r->pk.sm);
    assert_int_equal(cycles_until_safety_changes(r, WAM_SAFETY_OK, 5), 1);
    assert_int_equal(wam_bus_safety(&r->wb, text, sizeof text), WAM_SAFETY_ESTOP);
    assert_string_equal(text, "safety module: E-stop (pendant)");
    /* every MODE change was broadcast: activate, torque fault, E-stop, Shift-idle, activate, E-stop */
    assert_int_equal(r->wb.stats.safety_broadcasts, 6);
    rig_free(r);
}

static void test_safety_through_the_link(void **state)
{
    (void)state;
    rig_t *r = rig_new("wam7", 15);
    rig_bring_up(r);
    real_t jp[7];
    /* 3 N·m on J7 is 0.2 N·m motor torque = 3511 counts (< TL1); 6 N·m = 7022 counts > TL2 5204 */
    real_t ok[7] = {R(0), R(0), R(0), R(0), R(0), R(0), R(3.0)};
    real_t trip[7] = {R(0), R(0), R(0), R(0), R(0), R(0), R(6.0)};
    for (int k = 0; k < 10; k++) {
        assert_int_equal(rig_cycle(r, ok, jp), WAM_LINK_OK);
    }
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_ACTIVE);
    assert_int_equal(r->pk.p[6].torque_cmd, -3511);
    assert_int_equal(rig_cycle(r, trip, jp), WAM_LINK_OK);
    assert_int_equal(rig_cycle(r, trip, jp), WAM_LINK_OK); /* positions keep coming: the link is fine */
    assert_int_equal(r->pk.sm.mode, SAFETY_MODE_IDLE);
    assert_int_equal(r->pk.sm.stats.torque_faults, 1);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(r->pk.p[i].props[C_MODE], PUCK_MODE_IDLE); /* via the 0x540 broadcast */
    }
    /* E-stop while waiting for activate */
    safety_module_estop(&r->pk.sm);
    assert_int_equal(wam_bus_wait_active(&r->wb), WAM_BUS_E_ESTOP);
    assert_msg_has(&r->wb, "E-stop");
    int32_t mode;
    assert_int_equal(wam_bus_get_property(&r->wb, 10, PUCK_P_MODE, &mode), WAM_BUS_OK);
    assert_int_equal(mode, SAFETY_MODE_ESTOP);
    /* Shift-idle, Shift-activate: back in TORQUE */
    safety_module_idle(&r->pk.sm, r->bus.now_us);
    assert_true(safety_module_activate(&r->pk.sm, r->bus.now_us));
    assert_int_equal(wam_bus_wait_active(&r->wb), WAM_BUS_OK);
    assert_int_equal(rig_cycle(r, ok, jp), WAM_LINK_OK);
    assert_int_equal(r->pk.p[0].props[C_MODE], PUCK_MODE_TORQUE);
    rig_free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_startup_and_cycles),
        cmocka_unit_test(test_startup_wam4),
        cmocka_unit_test(test_missing_puck),
        cmocka_unit_test(test_slow_puck_found_on_rescan),
        cmocka_unit_test(test_wrong_firmware),
        cmocka_unit_test(test_startup_order_on_the_bus),
        cmocka_unit_test(test_set_form_position_replies),
        cmocka_unit_test(test_torque_mode_handshake),
        cmocka_unit_test(test_torque_mode_lockstep_clock),
        cmocka_unit_test(test_startup_timeouts),
        cmocka_unit_test(test_lost_frames_1_and_10_percent),
        cmocka_unit_test(test_all_frames_lost),
        cmocka_unit_test(test_puck_stops_answering),
        cmocka_unit_test(test_late_replies),
        cmocka_unit_test(test_reply_late_past_next_request),
        cmocka_unit_test(test_safety_broadcasts),
        cmocka_unit_test(test_safety_through_the_link),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
