/* tests/hal/test_can_contract.c - the CAN contract (firmware/hal/can.h): backends opened by name
 * through the registry, a backend registered at run time, the bus state (loopback settable,
 * SocketCAN from error frames), the frame type shared with the core. */
#include <linux/can.h>
#include <linux/can/error.h>
#include <stddef.h>
#include <string.h>

#include "can.h"
#include "can_loopback.h"
#include "puck.h" /* after can.h: the core's definition of can_frame_t is the same one */
#include "test_support.h"

static void test_frame_type_shared(void **state)
{
    (void)state;
    /* one type: a puck encoder fills the frame can_send takes */
    can_frame_t f;
    puck_encode_get_position(&f);
    assert_true(can_frame_valid(&f));
    assert_int_equal(sizeof(can_frame_t), 16);
    assert_int_equal(offsetof(can_frame_t, dlc), 4);
    assert_int_equal(offsetof(can_frame_t, data), 5);
}

static void test_open_by_name(void **state)
{
    (void)state;
    static can_loopback_bus_t bus;
    can_loopback_bus_init(&bus, 0, 1);
    assert_int_equal(can_loopback_bus_register(&bus, "t"), 0);
    can_if_t a, b;
    char err[256];
    assert_int_equal(can_open(&a, "loopback:t", err, sizeof err), CAN_OK);
    assert_int_equal(can_open(&b, "loopback:t", err, sizeof err), CAN_OK);
    can_frame_t f = {.id = 0x404, .dlc = 1, .data = {0x30}}, r;
    assert_int_equal(can_send(&a, &f), CAN_OK);
    assert_int_equal(can_recv(&b, &r, 1000), CAN_OK);
    assert_int_equal(r.id, 0x404);
    assert_int_equal(can_recv(&a, &r, 0), CAN_E_TIMEOUT); /* never its own frames */
    can_close(&a);
    can_close(&b);
    /* an unregistered loopback bus */
    assert_int_equal(can_open(&a, "loopback:none", err, sizeof err), CAN_E_NO_DEVICE);
    assert_non_null(strstr(err, "none"));
    /* an unknown scheme: refused, naming the schemes this program has */
    assert_int_equal(can_open(&a, "inproc:", err, sizeof err), CAN_E_NO_BACKEND);
    assert_non_null(strstr(err, "socketcan:"));
    assert_non_null(strstr(err, "loopback:"));
    /* a bare name is a SocketCAN interface (this kernel may lack SocketCAN or the interface) */
    can_err_t e = can_open(&a, "nosuchcan9", err, sizeof err);
    assert_true(e == CAN_E_NOT_SUPPORTED || e == CAN_E_NO_DEVICE);
    assert_non_null(strstr(err, "nosuchcan9"));
    assert_int_equal(can_open(&a, "", err, sizeof err), CAN_E_ARG);
}

static int opened;
static can_err_t fake_open(can_if_t *c, const char *arg, char *err, int errlen)
{
    (void)err;
    (void)errlen;
    static can_loopback_bus_t fb;
    can_loopback_bus_init(&fb, 0, 2);
    opened++;
    assert_string_equal(arg, "x");
    return can_loopback_open(c, &fb, "fake");
}

static void test_register_backend(void **state)
{
    (void)state;
    static const can_backend_t fake = {"fake", "test", fake_open};
    static const can_backend_t dup = {"loopback", "dup", fake_open};
    assert_int_equal(can_register_backend(&fake), CAN_OK);
    assert_int_equal(can_register_backend(&fake), CAN_E_ARG);
    assert_int_equal(can_register_backend(&dup), CAN_E_ARG);
    can_if_t c;
    char err[128];
    assert_int_equal(can_open(&c, "fake:x", err, sizeof err), CAN_OK);
    assert_int_equal(opened, 1);
    assert_string_equal(c.name, "fake");
    can_close(&c);
}

static void test_state(void **state)
{
    (void)state;
    static can_loopback_bus_t bus;
    can_loopback_bus_init(&bus, 0, 1);
    can_if_t a;
    assert_int_equal(can_loopback_open(&a, &bus, "a"), CAN_OK);
    assert_int_equal(can_get_state(&a), CAN_STATE_ERROR_ACTIVE);
    can_loopback_set_state(&a, CAN_STATE_BUS_OFF);
    assert_int_equal(can_get_state(&a), CAN_STATE_BUS_OFF);
    assert_string_equal(can_state_name(can_get_state(&a)), "bus-off");
    can_close(&a);
    assert_int_equal(can_get_state(&a), CAN_STATE_ERROR_ACTIVE);
    /* SocketCAN's error frames (linux/can/error.h) */
    uint8_t d[8] = {0};
    assert_int_equal(can_socketcan_state_from_error(0x123, d, CAN_STATE_ERROR_WARNING), CAN_STATE_ERROR_WARNING);
    assert_int_equal(can_socketcan_state_from_error(CAN_ERR_FLAG | CAN_ERR_BUSOFF, d, CAN_STATE_ERROR_ACTIVE),
                     CAN_STATE_BUS_OFF);
    assert_int_equal(can_socketcan_state_from_error(CAN_ERR_FLAG | CAN_ERR_RESTARTED, d, CAN_STATE_BUS_OFF),
                     CAN_STATE_ERROR_ACTIVE);
    d[1] = CAN_ERR_CRTL_TX_PASSIVE;
    assert_int_equal(can_socketcan_state_from_error(CAN_ERR_FLAG | CAN_ERR_CRTL, d, CAN_STATE_ERROR_ACTIVE),
                     CAN_STATE_ERROR_PASSIVE);
    d[1] = CAN_ERR_CRTL_RX_WARNING;
    assert_int_equal(can_socketcan_state_from_error(CAN_ERR_FLAG | CAN_ERR_CRTL, d, CAN_STATE_ERROR_ACTIVE),
                     CAN_STATE_ERROR_WARNING);
    d[1] = CAN_ERR_CRTL_ACTIVE;
    assert_int_equal(can_socketcan_state_from_error(CAN_ERR_FLAG | CAN_ERR_CRTL, d, CAN_STATE_ERROR_PASSIVE),
                     CAN_STATE_ERROR_ACTIVE);
    d[1] = CAN_ERR_CRTL_RX_OVERFLOW; /* not a state change */
    assert_int_equal(can_socketcan_state_from_error(CAN_ERR_FLAG | CAN_ERR_CRTL, d, CAN_STATE_ERROR_PASSIVE),
                     CAN_STATE_ERROR_PASSIVE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_type_shared),
        cmocka_unit_test(test_open_by_name),
        cmocka_unit_test(test_register_backend),
        cmocka_unit_test(test_state),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
