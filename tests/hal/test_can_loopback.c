/* The in-memory CAN backend: delivery, filters, virtual time, wire time, fault injection. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bus_time.h"
#include "can_loopback.h"
#include "test_support.h"

static can_frame_t frame(uint32_t id, uint8_t dlc, uint8_t b0)
{
    can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.dlc = dlc;
    f.data[0] = b0;
    return f;
}

static void test_delivery_and_filters(void **state)
{
    (void)state;
    can_loopback_bus_t *bus = calloc(1, sizeof *bus);
    can_if_t a, b, c;
    can_loopback_bus_init(bus, 0, 1);
    assert_int_equal(can_loopback_open(&a, bus, "a"), CAN_OK);
    assert_int_equal(can_loopback_open(&b, bus, "b"), CAN_OK);
    assert_int_equal(can_loopback_open(&c, bus, "c"), CAN_OK);
    /* c accepts only frames from node 5 to group 3 */
    can_filter_t only = {.id = 0x4A3, .mask = 0x7FF, .invert = false};
    assert_int_equal(can_set_filters(&c, &only, 1), CAN_OK);
    can_frame_t f = frame(0x404, 1, 0x30), g;
    assert_int_equal(can_send(&a, &f), CAN_OK);
    assert_int_equal(can_recv(&b, &g, 0), CAN_OK);
    assert_int_equal(g.id, 0x404);
    assert_int_equal(g.data[0], 0x30);
    assert_int_equal(can_recv(&a, &g, 0), CAN_E_TIMEOUT); /* never its own frame */
    assert_int_equal(can_recv(&c, &g, 0), CAN_E_TIMEOUT); /* filtered */
    assert_int_equal(c.stats.rx_filtered, 1);
    f = frame(0x4A3, 3, 0);
    assert_int_equal(can_send(&b, &f), CAN_OK);
    assert_int_equal(can_recv(&c, &g, 0), CAN_OK);
    assert_int_equal(g.id, 0x4A3);
    assert_int_equal(can_recv(&a, &g, 0), CAN_OK);
    /* inverse filter (libbarrett's host filter): drop frames from node 0 */
    can_filter_t not_host = {.id = 0, .mask = 0x3E0, .invert = true};
    assert_int_equal(can_set_filters(&a, &not_host, 1), CAN_OK);
    f = frame(0x005, 1, 5);
    assert_int_equal(can_send(&b, &f), CAN_OK);
    assert_int_equal(can_recv(&a, &g, 0), CAN_E_TIMEOUT);
    f = frame(0x0A6, 6, 0x85);
    assert_int_equal(can_send(&b, &f), CAN_OK);
    assert_int_equal(can_recv(&a, &g, 0), CAN_OK);
    /* invalid frames and arguments */
    f = frame(0x800, 1, 0);
    assert_int_equal(can_send(&a, &f), CAN_E_ARG);
    f = frame(0x100, 9, 0);
    assert_int_equal(can_send(&a, &f), CAN_E_ARG);
    assert_int_equal(a.stats.tx_errors, 2);
    assert_int_equal(can_set_filters(&a, &not_host, CAN_MAX_FILTERS + 1), CAN_E_ARG);
    can_close(&a);
    can_close(&b);
    can_close(&c);
    can_close(&c); /* idempotent */
    free(bus);
}

static void test_virtual_time_and_wire_time(void **state)
{
    (void)state;
    can_loopback_bus_t *bus = calloc(1, sizeof *bus);
    can_if_t a, b;
    can_loopback_bus_init(bus, 1000000, 1);
    can_loopback_open(&a, bus, "a");
    can_loopback_open(&b, bus, "b");
    can_frame_t f = frame(0x401, 8, 0xAA), g;
    int bits = bus_time_frame_bits(&f);
    assert_true(bits >= 111 && bits <= 135);
    assert_int_equal(can_send(&a, &f), CAN_OK);
    assert_int_equal(can_send(&a, &f), CAN_OK);
    /* not on the wire yet at t = 0 */
    assert_int_equal(can_recv(&b, &g, 0), CAN_E_TIMEOUT);
    assert_int_equal(can_recv(&b, &g, 1000), CAN_OK);
    assert_int_equal(can_now_us(&b), bits); /* 1 bit = 1 µs */
    assert_int_equal(can_recv(&b, &g, 1000), CAN_OK);
    assert_int_equal(can_now_us(&b), 2 * bits); /* frames serialise on the wire */
    /* a timeout advances the clock by exactly the timeout */
    int64_t t = can_now_us(&b);
    assert_int_equal(can_recv(&b, &g, 500), CAN_E_TIMEOUT);
    assert_int_equal(can_now_us(&b), t + 500);
    assert_int_equal(b.stats.timeouts, 2);
    can_wait_us(&a, 1000);
    assert_int_equal(can_now_us(&a), t + 1500);
    assert_int_equal(bus->stats.bits, (uint64_t)(2 * bits));
    free(bus);
}

/* Idle hook: an echo device that answers every frame with id+1 after being polled. */
typedef struct {
    can_if_t *c;
    int answered;
} echo_t;

static int64_t echo_hook(void *ctx, int64_t now)
{
    echo_t *e = ctx;
    (void)now;
    can_frame_t f;
    while (can_recv(e->c, &f, 0) == CAN_OK) {
        f.id += 1;
        can_send(e->c, &f);
        e->answered++;
    }
    return -1;
}

static void test_idle_hook_lockstep(void **state)
{
    (void)state;
    can_loopback_bus_t *bus = calloc(1, sizeof *bus);
    can_if_t a, b;
    can_loopback_bus_init(bus, 1000000, 1);
    can_loopback_open(&a, bus, "host");
    can_loopback_open(&b, bus, "echo");
    echo_t e = {&b, 0};
    can_loopback_set_idle_hook(bus, echo_hook, &e);
    can_frame_t f = frame(0x100, 2, 7), g;
    for (int k = 0; k < 100; k++) {
        assert_int_equal(can_send(&a, &f), CAN_OK);
        assert_int_equal(can_recv(&a, &g, 10000), CAN_OK);
        assert_int_equal(g.id, 0x101);
        assert_int_equal(g.data[0], 7);
    }
    assert_int_equal(e.answered, 100);
    /* 100 round trips of two 2-byte frames: 2·(63 + stuffing) µs each */
    assert_true(bus->now_us >= 100 * 2 * 63 && bus->now_us <= 100 * 2 * 80);
    free(bus);
}

static void test_fault_injection(void **state)
{
    (void)state;
    can_loopback_bus_t *bus = calloc(1, sizeof *bus);
    can_if_t a, b;
    can_frame_t f = frame(0x4A3, 3, 0), g;
    /* drop 10 %, seeded: about 1000 of 10000, and the same count with the same seed */
    uint64_t dropped[2];
    for (int rep = 0; rep < 2; rep++) {
        can_loopback_bus_init(bus, 0, 42);
        can_loopback_open(&a, bus, "a");
        can_loopback_open(&b, bus, "b");
        can_loopback_set_drop(bus, 100000);
        int got = 0;
        for (int k = 0; k < 10000; k++) {
            can_send(&a, &f);
            got += can_recv(&b, &g, 0) == CAN_OK;
        }
        dropped[rep] = bus->stats.dropped;
        assert_int_equal(got + (int)bus->stats.dropped, 10000);
        assert_true(bus->stats.dropped > 900 && bus->stats.dropped < 1100);
    }
    assert_int_equal(dropped[0], dropped[1]);
    /* all */
    can_loopback_set_drop(bus, 1000000);
    can_send(&a, &f);
    assert_int_equal(can_recv(&b, &g, 100), CAN_E_TIMEOUT);
    can_loopback_set_drop(bus, 0);
    /* silence node 5 only */
    can_loopback_silence(bus, 5, true);
    can_send(&a, &f);
    assert_int_equal(can_recv(&b, &g, 100), CAN_E_TIMEOUT);
    can_frame_t other = frame(0x4C3, 3, 0);
    can_send(&a, &other);
    assert_int_equal(can_recv(&b, &g, 100), CAN_OK);
    assert_int_equal(bus->stats.silenced, 1);
    can_loopback_silence(bus, 5, false);
    /* delay node 5 by 300 µs */
    can_loopback_set_delay(bus, 5, 300);
    int64_t t0 = bus->now_us;
    can_send(&a, &f);
    assert_int_equal(can_recv(&b, &g, 200), CAN_E_TIMEOUT);
    assert_int_equal(can_recv(&b, &g, 200), CAN_OK);
    assert_int_equal(bus->now_us, t0 + 300);
    assert_int_equal(bus->stats.delayed, 1);
    free(bus);
}

static void test_queue_overflow(void **state)
{
    (void)state;
    can_loopback_bus_t *bus = calloc(1, sizeof *bus);
    can_if_t a, b;
    can_loopback_bus_init(bus, 0, 1);
    can_loopback_open(&a, bus, "a");
    can_loopback_open(&b, bus, "b");
    can_frame_t f = frame(0x10, 0, 0);
    for (int k = 0; k < CANLB_QUEUE_LEN + 10; k++) {
        can_send(&a, &f);
    }
    assert_int_equal(b.stats.rx_overflow, 10);
    free(bus);
}

static void test_socketcan_reports_missing_kernel_support(void **state)
{
    (void)state;
    can_if_t c;
    char err[256] = "";
    can_err_t e = can_socketcan_open(&c, "vcan0", err, sizeof err);
    if (e == CAN_OK) {
        can_close(&c); /* a host with vcan0: nothing to assert about the error path */
        return;
    }
    /* this machine: no AF_CAN (EAFNOSUPPORT), or no vcan0 device; either way a clear sentence */
    assert_true(e == CAN_E_NOT_SUPPORTED || e == CAN_E_NO_DEVICE);
    assert_true(strstr(err, "vcan0") != NULL);
    if (e == CAN_E_NOT_SUPPORTED) {
        assert_true(strstr(err, "no SocketCAN") != NULL);
    }
    e = can_socketcan_open(&c, "nosuchcan9", err, sizeof err);
    assert_true(e == CAN_E_NOT_SUPPORTED || e == CAN_E_NO_DEVICE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_delivery_and_filters),
        cmocka_unit_test(test_virtual_time_and_wire_time),
        cmocka_unit_test(test_idle_hook_lockstep),
        cmocka_unit_test(test_fault_injection),
        cmocka_unit_test(test_queue_overflow),
        cmocka_unit_test(test_socketcan_reports_missing_kernel_support),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
