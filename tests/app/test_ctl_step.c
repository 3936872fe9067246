/* tests/app/test_ctl_step.c - the control loop's step (firmware/app/ctl_step.c) over the loopback CAN
 * bus, opened by name through the can.h registry, against the emulated pucks and safety module:
 * read -> control -> send each cycle, the Puck link fault and its safe hold, the CAN bus state in
 * the telemetry, the end of a run, and the run report. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "can_loopback.h"
#include "ctl_step.h"
#include "pucks.h"
#include "scalar_conv.h"
#include "test_support.h"

typedef struct {
    ctl_setup_t S;
    ctl_t c;
    can_loopback_bus_t bus;
    can_if_t can, sim;
    pucks_t pk;
    pucks_link_t link;
    double q[PUCK_MAX_MOTORS], qd[PUCK_MAX_MOTORS]; /* the world the pucks measure (rad, rad/s) */
} step_rig_t;

static void world_state(void *user, double *q, double *qd)
{
    step_rig_t *r = user;
    for (int j = 0; j < r->S.model.n_joints; j++) {
        q[j] = r->q[j];
        qd[j] = r->qd[j];
    }
}

/* The controller for robot wam4 in lockstep (duration_s > 0: the run's length) on "loopback:step". */
static step_rig_t *rig_new(double duration_s)
{
    step_rig_t *r = calloc(1, sizeof *r);
    assert_non_null(r);
    char *argv[] = {"armctl", "--robot", "config/robots/wam4.ini", "--mode", "lockstep", "--can", "loopback:step",
                    "--no-lcm", "--quiet", "--duration", "1", NULL};
    ctl_args_t A;
    assert_int_equal(ctl_args_parse(&A, 11, argv, stderr), 0);
    A.duration_s = duration_s;
    char err[512];
    if (ctl_setup_load(&r->S, &A, false, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    ctl_setup_lockstep_timing(&r->S, 0);
    can_loopback_bus_init(&r->bus, r->S.bus.bitrate_bit_s, 1);
    assert_int_equal(can_loopback_bus_register(&r->bus, "step"), 0);
    assert_int_equal(can_open(&r->can, A.can, err, sizeof err), CAN_OK);
    assert_int_equal(can_loopback_open(&r->sim, &r->bus, "pucks"), CAN_OK);
    for (int j = 0; j < r->S.model.n_joints; j++) {
        r->q[j] = r->S.q0d[j];
    }
    pucks_world_t w = {.user = r, .joint_state = world_state, .point_speed = NULL};
    pucks_init(&r->pk, &r->S.bus, w, 0);
    r->pk.auto_activate = true;
    r->link.pk = &r->pk;
    r->link.c = &r->sim;
    can_loopback_set_idle_hook(&r->bus, pucks_loopback_hook, &r->link);
    r->c.quiet = true;
    ctl_fault_init(&r->c.cf, &r->c.seen);
    if (ctl_init(&r->c, &r->S, &r->can, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    lcm_link_config_t lc;
    lcm_link_config_default(&lc);
    lc.url[0] = '\0'; /* offline */
    lc.control_rate_hz = r->S.P.rate_hz;
    lc.n_joints = r->S.model.n_joints;
    assert_int_equal(lcm_link_open(&r->c.T.link, &lc), LCM_LINK_OK);
    assert_int_equal(ctl_startup(&r->c), 0);
    return r;
}

static void rig_free(step_rig_t *r)
{
    lcm_link_close(r->c.T.link);
    can_close(&r->can);
    can_close(&r->sim);
    free(r);
}

/* One step, then the rest of the period on the bus's clock (the loop's job in lockstep). */
static bool rig_step(step_rig_t *r)
{
    int64_t t0 = can_now_us(&r->can);
    bool over = ctl_step(&r->c);
    int64_t left = t0 + (int64_t)llround(1e6 / r->S.P.rate_hz) - can_now_us(&r->can);
    if (left > 0) {
        can_wait_us(&r->can, left);
    }
    return over;
}

static int torque_groups(const bus_config_t *b)
{
    unsigned g = 0;
    for (int i = 0; i < b->n_pucks; i++) {
        g |= 1u << (b->puck[i].torque_group & 0xFu);
    }
    return __builtin_popcount(g);
}

/* Every cycle reads every puck, computes the hold torques and sends them; a moved joint is read and
 * pushed back. */
static void test_step_reads_controls_sends(void **state)
{
    (void)state;
    step_rig_t *r = rig_new(10.0);
    ctl_t *c = &r->c;
    int n = r->S.model.n_joints;
    /* enable waits for every puck to confirm MODE = torque (the handshake runs in the first cycles) */
    int k0 = 0;
    while (c->app.sup.state != SUP_HOLD && k0 < 10) {
        assert_false(rig_step(r));
        k0++;
    }
    assert_int_equal(c->app.sup.state, SUP_HOLD);
    assert_true(k0 >= 1 && k0 <= 3);
    uint64_t tf0 = r->pk.stats.torque_frames;
    for (int k = 0; k < 20; k++) {
        assert_false(rig_step(r));
    }
    assert_int_equal(c->wb.stats.cycles, 20 + k0);
    assert_int_equal(c->wb.stats.replies, (20 + k0) * n);
    assert_int_equal(c->wb.stats.lost_replies, 0);
    assert_int_equal(r->pk.stats.torque_frames - tf0, (uint64_t)(20 * torque_groups(&r->S.bus)));
    assert_int_equal(c->app.cycle, 20 + k0);
    assert_int_equal(c->app.sup.state, SUP_HOLD);
    /* read: the measured joints are the world's (within an encoder count) */
    for (int j = 0; j < n; j++) {
        assert_near(r_to_double(c->app.q[j]), r->q[j], 1e-3);
    }
    /* control + send: gravity is held, so some torque is commanded and reaches the pucks */
    int nonzero = 0;
    for (int j = 0; j < n; j++) {
        nonzero += r->pk.p[j].torque_cmd != 0;
    }
    assert_true(nonzero > 0);
    /* the world moves joint 1 by +0.05 rad: the next cycle reads it and the servo pushes back (tau falls) */
    double tau_before = r_to_double(c->app.tau[0]);
    int32_t cmd_before = r->pk.p[0].torque_cmd;
    r->q[0] += 0.05;
    assert_false(rig_step(r));
    assert_near(r_to_double(c->app.q[0]), r->q[0], 1e-3);
    assert_true(r_to_double(c->app.tau[0]) < tau_before - 0.1);
    assert_true(r->pk.p[0].torque_cmd != cmd_before);
    rig_free(r);
}

/* A puck goes silent: the link faults after miss_cycles_fault cycles, the controller goes to FAULT,
 * the pucks are told to brake and the torques are zero; the fault is logged. */
static void test_step_silent_puck_faults_safe(void **state)
{
    (void)state;
    step_rig_t *r = rig_new(10.0);
    ctl_t *c = &r->c;
    for (int k = 0; k < 5; k++) {
        assert_false(rig_step(r));
    }
    can_loopback_silence(&r->bus, r->S.bus.puck[1].node_id, true);
    int steps = 0;
    while (c->app.sup.state != SUP_FAULT && steps < 50) {
        (void)rig_step(r);
        steps++;
    }
    assert_int_equal(c->app.sup.state, SUP_FAULT);
    assert_true(steps <= r->S.bus.miss_cycles_fault + 1);
    assert_int_equal(c->seen.link_first_miss_cycle, 6);
    assert_true(c->seen.first_fault_cycle >= 6);
    assert_true(c->seen.safe_cycle >= c->seen.first_fault_cycle);
    assert_true(c->held);
    assert_true(c->flog.n >= 1);
    assert_int_equal(c->flog.e[0].code, APP_FAULT_CAN_LINK);
    (void)rig_step(r);
    for (int j = 0; j < r->S.model.n_joints; j++) {
        assert_int_equal(r->pk.p[j].torque_cmd, 0);
    }
    rig_free(r);
}

/* The CAN endpoint's error state reaches ARM_STATUS's can.bus_state (and the report). */
static void test_step_bus_state_in_telemetry(void **state)
{
    (void)state;
    step_rig_t *r = rig_new(10.0);
    ctl_t *c = &r->c;
    int64_t decim = lcm_link_status_decimation(c->T.link);
    for (int64_t k = 0; k < decim; k++) {
        (void)rig_step(r);
    }
    assert_int_equal(c->T.st.can.bus_state, ARMLCM_CAN_STATS_T_BUS_ACTIVE);
    can_loopback_set_state(&r->can, CAN_STATE_ERROR_PASSIVE);
    assert_int_equal(can_get_state(&r->can), CAN_STATE_ERROR_PASSIVE);
    for (int64_t k = 0; k < decim; k++) {
        (void)rig_step(r);
    }
    assert_int_equal(c->T.st.can.bus_state, ARMLCM_CAN_STATS_T_BUS_PASSIVE);
    rig_free(r);
}

/* The run ends at its duration, completed; the report says so, and says interrupted when it was. */
static void test_step_run_ends_and_report(void **state)
{
    (void)state;
    step_rig_t *r = rig_new(0.1);
    ctl_t *c = &r->c;
    int steps = 1;
    while (!rig_step(r) && steps < 1000) {
        steps++;
    }
    assert_int_equal(steps, (int)llround(0.1 * r->S.P.rate_hz));
    assert_int_equal(c->status, CTL_RUN_COMPLETED);
    rt_setup_t rts;
    memset(&rts, 0, sizeof rts);
    for (int k = 0; k < CTL_FAULT_LOG_MAX + 3; k++) {
        app_fault_event_t fe = {c->app.cycle, APP_FAULT_GOAL_REFUSED, 1, 7, "goal 7 refused: \x01\x1b[2J"};
        ctl_fault_log_add(&c->flog, &c->app, &fe);
    }
    ctl_report_t rep = {.name = "t", .status = CTL_RUN_INTERRUPTED, .signal = 15, .mode = "lockstep",
                        .transport = "loopback:step", .app = &c->app, .rs = &c->rs, .rts = &rts, .wb = &c->wb,
                        .link = c->T.link, .seen = &c->seen, .faults = &c->flog, .plant_cpu = -1};
    char path[] = "/tmp/test_ctl_step_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    assert_int_equal(ctl_report_write(path, &rep), 0);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    static char text[1 << 16];
    size_t len = fread(text, 1, sizeof text - 1, f);
    text[len] = '\0';
    fclose(f);
    unlink(path);
    assert_non_null(strstr(text, "\"status\": \"interrupted\""));
    assert_non_null(strstr(text, "\"interrupted_by\": \"SIGTERM\""));
    assert_non_null(strstr(text, "\"final_state\": \"hold\""));
    assert_non_null(strstr(text, "\"faults_truncated\": true"));
    assert_non_null(strstr(text, "\"faults_dropped\": 3"));
    assert_non_null(strstr(text, "\"can_bus_state\": \"error-active\""));
    assert_non_null(strstr(text, "goal 7 refused: \\\\x01\\\\x1B[2J"));
    for (size_t i = 0; i < len; i++) {
        assert_true((unsigned char)text[i] >= 0x20 || text[i] == '\n');
    }
    rig_free(r);
}

/* An operator E-stop over LCM whose source carries control bytes: acted on in the next step, and the
 * source reaches the controller's reason text (log, ARM_STATUS, report) escaped. */
static void test_step_operator_source_escaped(void **state)
{
    (void)state;
    step_rig_t *r = rig_new(10.0);
    ctl_t *c = &r->c;
    (void)rig_step(r);
    armlcm_operator_command_t op = {.utime = 1, .seq = 1, .command = ARMLCM_OPERATOR_COMMAND_T_CMD_ESTOP,
                                    .source = "evil\x1b[2J\n"};
    uint8_t buf[256];
    int len = armlcm_operator_command_t_encode(buf, 0, sizeof buf, &op);
    assert_true(len > 0);
    assert_int_equal(lcm_link_inject(c->T.link, "ARM_OPERATOR_CMD", buf, len), AW_OK);
    (void)rig_step(r);
    assert_int_equal(c->app.sup.state, SUP_ESTOP);
    assert_non_null(strstr(c->app.state_reason, "operator estop from evil\\x1B[2J\\x0A"));
    assert_non_null(strstr(c->T.st.state_reason, "evil\\x1B[2J\\x0A"));
    for (const char *p = c->app.state_reason; *p; p++) {
        assert_true((unsigned char)*p >= 0x20);
    }
    rig_free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_step_reads_controls_sends),
        cmocka_unit_test(test_step_silent_puck_faults_safe),
        cmocka_unit_test(test_step_bus_state_in_telemetry),
        cmocka_unit_test(test_step_run_ends_and_report),
        cmocka_unit_test(test_step_operator_source_escaped),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
