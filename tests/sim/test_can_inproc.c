/* tests/sim/test_can_inproc.c - the in-process CAN bus between threads (sim/main/can_inproc.c). */
#include <pthread.h>
#include <string.h>

#include "main/can_inproc.h"
#include "test_support.h"

static void test_frames_pass_between_endpoints(void **state)
{
    (void)state;
    can_inproc_bus_t *bus = can_inproc_bus_create();
    assert_non_null(bus);
    can_if_t a, b;
    assert_int_equal(can_inproc_open(&a, bus, "a"), CAN_OK);
    assert_int_equal(can_inproc_open(&b, bus, "b"), CAN_OK);
    can_frame_t f = {.id = 0x404, .dlc = 1, .data = {0x30}};
    assert_int_equal(can_send(&a, &f), CAN_OK);
    can_frame_t r;
    assert_int_equal(can_recv(&b, &r, 1000), CAN_OK);
    assert_int_equal(r.id, 0x404);
    assert_int_equal(r.dlc, 1);
    assert_int_equal(r.data[0], 0x30);
    /* an endpoint never receives its own frames */
    assert_int_equal(can_recv(&a, &r, 0), CAN_E_TIMEOUT);
    /* filters: libbarrett's host filter drops frames from node 0 */
    can_filter_t flt = {.id = 0, .mask = 0x3E0, .invert = true};
    assert_int_equal(can_set_filters(&b, &flt, 1), CAN_OK);
    assert_int_equal(can_send(&a, &f), CAN_OK);
    can_frame_t g = {.id = 0x4A3, .dlc = 3, .data = {0, 0, 2}};
    assert_int_equal(can_send(&a, &g), CAN_OK);
    assert_int_equal(can_recv(&b, &r, 1000), CAN_OK);
    assert_int_equal(r.id, 0x4A3);
    assert_int_equal(can_get_stats(&b).rx_filtered, 1);
    /* a timeout waits about as long as asked */
    int64_t t0 = can_now_us(&b);
    assert_int_equal(can_recv(&b, &r, 20000), CAN_E_TIMEOUT);
    int64_t dt = can_now_us(&b) - t0;
    assert_true(dt >= 19000 && dt < 500000);
    can_close(&a);
    can_close(&b);
    can_inproc_bus_destroy(bus);
}

typedef struct {
    can_if_t *c;
    int n;
} echo_t;

/* The other thread answers every frame with id + 1. */
static void *echo_main(void *arg)
{
    echo_t *e = arg;
    for (int i = 0; i < e->n; i++) {
        can_frame_t f;
        if (can_recv(e->c, &f, 1000000) != CAN_OK) {
            return NULL;
        }
        f.id += 1;
        (void)can_send(e->c, &f);
    }
    return NULL;
}

static void test_request_reply_across_threads(void **state)
{
    (void)state;
    can_inproc_bus_t *bus = can_inproc_bus_create();
    can_if_t a, b;
    assert_int_equal(can_inproc_open(&a, bus, "ctl"), CAN_OK);
    assert_int_equal(can_inproc_open(&b, bus, "plant"), CAN_OK);
    echo_t e = {&b, 500};
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, echo_main, &e), 0);
    for (int i = 0; i < 500; i++) {
        can_frame_t f = {.id = (uint32_t)(0x100 + (i % 64)), .dlc = 2, .data = {(uint8_t)i, 0xAB}};
        assert_int_equal(can_send(&a, &f), CAN_OK);
        can_frame_t r;
        assert_int_equal(can_recv(&a, &r, 1000000), CAN_OK);
        assert_int_equal(r.id, f.id + 1);
        assert_int_equal(r.data[0], (uint8_t)i);
    }
    pthread_join(th, NULL);
    assert_int_equal(can_get_stats(&a).tx_frames, 500);
    assert_int_equal(can_get_stats(&a).rx_frames, 500);
    can_close(&a);
    can_close(&b);
    can_inproc_bus_destroy(bus);
}

/* A receiver that does not read loses frames past its queue, counted, and the sender never blocks. */
static void test_full_queue_drops_and_counts(void **state)
{
    (void)state;
    can_inproc_bus_t *bus = can_inproc_bus_create();
    can_if_t a, b;
    assert_int_equal(can_inproc_open(&a, bus, "a"), CAN_OK);
    assert_int_equal(can_inproc_open(&b, bus, "b"), CAN_OK);
    can_frame_t f = {.id = 0x1, .dlc = 0};
    for (int i = 0; i < CAN_INPROC_QUEUE_LEN + 10; i++) {
        assert_int_equal(can_send(&a, &f), CAN_OK);
    }
    assert_int_equal(can_inproc_overflows(bus), 10);
    assert_int_equal(can_get_stats(&b).rx_overflow, 10);
    can_close(&a);
    can_close(&b);
    can_inproc_bus_destroy(bus);
}

/* The batch robot: answers every frame with a burst of 7 (one per puck) and wakes the requester once,
 * when it waits for the next request. */
static void *burst_main(void *arg)
{
    echo_t *e = arg;
    can_inproc_set_batch(e->c, true);
    for (int i = 0; i < e->n; i++) {
        can_frame_t f;
        if (can_recv(e->c, &f, 1000000) != CAN_OK) {
            return NULL;
        }
        for (int k = 0; k < 7; k++) {
            can_frame_t r = f;
            r.id = f.id + 1 + (uint32_t)k;
            (void)can_send(e->c, &r);
        }
    }
    /* the last burst is owed a wake-up: this endpoint never waits again, closing pays it */
    can_close(e->c);
    return NULL;
}

static void test_batch_endpoint_wakes_once_per_burst(void **state)
{
    (void)state;
    can_inproc_bus_t *bus = can_inproc_bus_create();
    can_if_t a, b;
    assert_int_equal(can_inproc_open(&a, bus, "ctl"), CAN_OK);
    assert_int_equal(can_inproc_open(&b, bus, "plant"), CAN_OK);
    /* single thread: a batch sender's frames are queued at once (a poll finds them) */
    can_inproc_set_batch(&b, true);
    can_frame_t f = {.id = 0x404, .dlc = 1, .data = {0x30}};
    assert_int_equal(can_send(&b, &f), CAN_OK);
    can_frame_t r;
    assert_int_equal(can_recv(&a, &r, 0), CAN_OK);
    assert_int_equal(r.id, 0x404);
    can_inproc_set_batch(&b, false);
    /* across threads: 200 requests, 7 replies each, all in order, none waiting for a timeout (1 s each:
     * 200 s if the wake-up were lost; a few ms per request here even on a loaded machine) */
    echo_t e = {&b, 200};
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, burst_main, &e), 0);
    int64_t t0 = can_now_us(&a);
    for (int i = 0; i < 200; i++) {
        can_frame_t q = {.id = (uint32_t)(0x100 + 8 * (i % 32)), .dlc = 1, .data = {(uint8_t)i}};
        assert_int_equal(can_send(&a, &q), CAN_OK);
        for (int k = 0; k < 7; k++) {
            assert_int_equal(can_recv(&a, &r, 1000000), CAN_OK);
            assert_int_equal(r.id, q.id + 1 + (uint32_t)k);
            assert_int_equal(r.data[0], (uint8_t)i);
        }
    }
    int64_t dt = can_now_us(&a) - t0;
    pthread_join(th, NULL);
    assert_true(dt < 20000000);
    assert_int_equal(can_get_stats(&a).rx_frames, 1 + 7 * 200);
    can_close(&a);
    can_inproc_bus_destroy(bus);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frames_pass_between_endpoints),
        cmocka_unit_test(test_request_reply_across_threads),
        cmocka_unit_test(test_full_queue_drops_and_counts),
        cmocka_unit_test(test_batch_endpoint_wakes_once_per_burst),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
