/* firmware/config/bus_config.c: the robots' [bus], [bus_safety], [transmission], [puckN] sections. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bus_config.h"
#include "robot_config.h"
#include "test_support.h"

static void test_wam7_and_wam4(void **state)
{
    (void)state;
    bus_config_t b;
    char err[256];
    if (bus_config_load("config/robots/wam7.ini", &b, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(b.n_pucks, 7);
    assert_string_equal(b.interface, "vcan0");
    assert_int_equal(b.bitrate_bit_s, 1000000);
    assert_near(b.period_s, 0.002, 0);
    assert_int_equal(b.safety_node_id, 10);
    assert_int_equal(b.tl1_counts, 4731);
    assert_int_equal(b.tl2_counts, 5204);
    assert_int_equal(b.vl1_q12, 2048);
    assert_int_equal(b.vl2_q12, 4096);
    int32_t ipnm[7] = {2700, 2700, 2700, 2700, 6500, 6500, 17474};
    for (int i = 0; i < 7; i++) {
        assert_int_equal(b.puck[i].node_id, i + 1);
        assert_int_equal(b.puck[i].torque_group, i < 4 ? 0x401 : 0x402);
        assert_int_equal(b.puck[i].pidx, i < 4 ? i + 1 : i - 3);
        assert_int_equal(b.cts[i], 4096);
        assert_int_equal(b.ipnm[i], ipnm[i]);
    }
    assert_near(b.j2mp[1][2], -16.8155, 0);
    assert_near(b.j2mp[4][5], -9.7, 0);
    assert_near(r_to_double(b.tx.m2jp[0][0]), -1.0 / 42, 1e-6);
    if (bus_config_load("config/robots/wam4.ini", &b, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(b.n_pucks, 4);
    /* the robot loader still accepts the files with the appended sections */
    chain_model_t m;
    assert_int_equal(robot_config_load("config/robots/wam7.ini", &m, err, sizeof err), 0);
}

static const char base_ini[] =
    "[robot]\nn_joints = 2\n"
    "[bus]\ninterface = vcan0\nbitrate_bit_s = 1000000\nperiod_s = 0.002\nenumerate_timeout_s = 0.001\n"
    "property_timeout_s = 0.005\nproperty_retries = 2\nwake_gap_s = 0.01\nwake_wait_s = 1\n"
    "wait_idle_timeout_s = 1\nwait_active_timeout_s = 1\nposition_timeout_s = 0.0015\nposition_retries = 1\n"
    "miss_cycles_fault = 5\npuck_boot_s = 0.3\n"
    "[bus_safety]\nnode_id = 10\nvers = 200\ntl1_counts = 4731\ntl2_counts = 5204\nvl1_q12_m_s = 2048\n"
    "vl2_q12_m_s = 4096\nheartbeat_timeout_s = 0.1\npoint_radius_m = 0.9\n"
    "[transmission]\nj2mp_row1 = -42, 0\nj2mp_row2 = 0, 28.25\ncts_counts_per_rev = 4096, 4096\n"
    "ipnm_counts_per_nm = 2700, 2700\n"
    "[puck1]\nnode_id = 1\nmotor = 1\ntorque_group = 1\npidx = 1\nvers = 200\nrole = 256\n"
    "[puck2]\nnode_id = 2\nmotor = 2\ntorque_group = 1\npidx = 2\nvers = 200\nrole = 256\n"
    "[joint1]\nanything = 1\n";

/* Writes base_ini with `from` replaced by `to`, loads it, returns the result and the message. */
static int load_variant(const char *from, const char *to, char *err, size_t errlen, char *path)
{
    char text[4096];
    const char *p = strstr(base_ini, from);
    assert_non_null(p);
    size_t pre = (size_t)(p - base_ini);
    snprintf(text, sizeof text, "%.*s%s%s", (int)pre, base_ini, to, p + strlen(from));
    strcpy(path, "/tmp/test_bus_config_XXXXXX");
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    fputs(text, f);
    fclose(f);
    bus_config_t b;
    int r = bus_config_load(path, &b, err, errlen);
    unlink(path);
    return r;
}

static void expect_error(const char *from, const char *to, const char *needle)
{
    char err[256], path[64];
    assert_int_equal(load_variant(from, to, err, sizeof err, path), -1);
    if (strstr(err, needle) == NULL || strstr(err, path) == NULL) {
        fail_msg("error '%s' lacks '%s' or the file name", err, needle);
    }
}

static void test_errors(void **state)
{
    (void)state;
    char err[256], path[64];
    assert_int_equal(load_variant("[joint1]", "[joint1]", err, sizeof err, path), 0);
    expect_error("puck_boot_s = 0.3\n", "puck_boot_s = 0.3\nbaud = 1\n", ":18: [bus] baud: unknown key");
    expect_error("[bus_safety]\n", "[bus_extra]\nx = 1\n[bus_safety]\n", "[bus_extra] x: unknown section");
    expect_error("[puck2]\nnode_id = 2\n", "[puck2]\nnode_id = 2\ngain = 3\n", "[puck2] gain: unknown key");
    expect_error("[puck2]\nnode_id = 2\n", "[puck3]\nnode_id = 2\n", "[puck3] node_id: puck section beyond");
    expect_error("tl2_counts = 5204\n", "", "[bus_safety] tl2_counts: missing");
    expect_error("j2mp_row2 = 0, 28.25\n", "", "[transmission] j2mp_row2: missing");
    expect_error("j2mp_row2 = 0, 28.25", "j2mp_row2 = 0, 28.25 rad", "[transmission] j2mp_row2: '0, 28.25 rad' is not 2 numbers");
    expect_error("j2mp_row2 = 0, 28.25", "j2mp_row2 = 0, 0", "j2mp_row1: transmission matrix is singular");
    expect_error("ipnm_counts_per_nm = 2700, 2700", "ipnm_counts_per_nm = 2700, 27.5", "entry 2 (27.5) is not an integer");
    expect_error("period_s = 0.002", "period_s = fast", "[bus] period_s: 'fast' is not a number");
    expect_error("torque_group = 1\npidx = 2", "torque_group = 3\npidx = 2", "[puck2] torque_group");
    expect_error("torque_group = 1\npidx = 2", "torque_group = 1\npidx = 1", "[puck2] pidx: slot 1 of group 0x401 used twice");
    expect_error("[puck2]\nnode_id = 2\n", "[puck2]\nnode_id = 10\n", "[puck2] node_id: 10 is the safety module");
    expect_error("tl1_counts = 4731", "tl1_counts = 6000", "warning limits must not exceed");
    expect_error("interface = vcan0\n", "interface = vcan0\ninterface = can0\n", "[bus] interface: given twice");
}

/* The humanoid's bus: 11 motors (the arm's 7 and the pelvis's 4, [bus] n_motors), packed torques on 0x40D. */
static void test_hubo_bus(void **state)
{
    (void)state;
    bus_config_t b;
    char err[256];
    if (bus_config_load("config/robots/hubo_arm.ini", &b, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(b.n_pucks, 11);
    assert_int_equal(b.n_motors, 11);
    assert_near(b.period_s, 0.005, 0);
    for (int i = 0; i < 11; i++) {
        assert_int_equal(b.puck[i].motor, i + 1);
        assert_int_equal(b.puck[i].torque_group, i < 4 ? 0x401u : (i < 7 ? 0x402u : PUCK_GRP_PELVIS));
        assert_near(b.j2mp[i][i], 100.0, 0);
        assert_near(r_to_double(b.tx.m2jp[i][i]), 0.01, strncmp(REAL_NAME, "fixed", 5) == 0 ? 1e-6 : 1e-9); /* Q12.20: 2^-20 */
    }
    assert_int_equal(b.puck[10].node_id, 9); /* waist yaw, docs/can.md */
    assert_int_equal(b.ipnm[9], 400);
    /* a packed-torque frame for the pelvis group encodes (0x40D); another group is refused */
    can_frame_t f;
    const int32_t v[4] = {100, -200, 300, -400};
    assert_int_equal(puck_encode_torques(&f, PUCK_GRP_PELVIS, v), PUCK_OK);
    assert_int_equal(f.id, PUCK_GRP_PELVIS);
    uint32_t g;
    int32_t back[4];
    assert_int_equal(puck_decode_torques(&f, &g, back), PUCK_OK);
    assert_int_equal(g, PUCK_GRP_PELVIS);
    assert_int_equal(back[3], -400);
    assert_int_equal(puck_encode_torques(&f, 0x40Cu, v), PUCK_E_ARG);
}

static void expect_hubo_error(const char *from, const char *to, const char *needle)
{
    char path[64];
    ts_write_variant("config/robots/hubo_arm.ini", from, to, path);
    bus_config_t b;
    char err[256];
    int rc = bus_config_load(path, &b, err, sizeof err);
    unlink(path);
    assert_int_equal(rc, -1);
    if (strstr(err, needle) == NULL) {
        fail_msg("error '%s' lacks '%s'", err, needle);
    }
}

static void test_hubo_bus_errors(void **state)
{
    (void)state;
    expect_hubo_error("n_motors = 11 ", "n_motors = 12 ", "[bus] n_motors: '12' is not an integer in [robot] n_joints..11");
    expect_hubo_error("n_motors = 11 ", "n_motors = 5 ", "[bus] n_motors");
    expect_hubo_error("torque_group = 13  ", "torque_group = 12  ", "torque_group: 12 is not a packed-torque group");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wam7_and_wam4),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_hubo_bus),
        cmocka_unit_test(test_hubo_bus_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
