/* The SocketCAN backend's receive path and its user-space filter fallback
 * (used where the kernel or an emulator refuses CAN_RAW_FILTER with
 * ENOPROTOOPT, as qemu-user does). A UDP socket on 127.0.0.1 stands in for
 * the CAN socket: it carries struct can_frame datagrams and answers the
 * SOL_CAN_RAW option with the same ENOPROTOOPT, so this runs on kernels
 * without SocketCAN, natively and under qemu-user. */
#include "test_support.h"

#include <arpa/inet.h>
#include <linux/can.h>
#include <netinet/in.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "can.h"

static int udp_self_socket(void)
{
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    assert_true(fd >= 0);
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    assert_int_equal(bind(fd, (struct sockaddr *)&a, sizeof a), 0);
    socklen_t len = sizeof a;
    assert_int_equal(getsockname(fd, (struct sockaddr *)&a, &len), 0);
    assert_int_equal(connect(fd, (struct sockaddr *)&a, sizeof a), 0);
    return fd;
}

static void put(int fd, uint32_t id, uint8_t b0)
{
    struct can_frame k;
    memset(&k, 0, sizeof k);
    k.can_id = id;
    k.can_dlc = 1;
    k.data[0] = b0;
    assert_int_equal(write(fd, &k, sizeof k), (ssize_t)sizeof k);
}

static void test_user_space_filters_when_the_option_is_refused(void **state)
{
    (void)state;
    can_if_t c;
    int fd = udp_self_socket();
    assert_int_equal(can_socketcan_attach(&c, fd, "udp-test"), CAN_OK);
    /* the host's filter: drop frames FROM the host (FROM field 0), as libbarrett does */
    can_filter_t f = {.id = 0, .mask = 0x3E0, .invert = true};
    assert_int_equal(can_set_filters(&c, &f, 1), CAN_OK);
    assert_true(can_socketcan_user_filters(&c));
    put(fd, 0x404, 0x30); /* host -> group 4: must be filtered */
    put(fd, 0x4A3, 0x01); /* puck 5 position reply: accepted */
    put(fd, 0x00A, 0x02); /* host -> safety: filtered */
    put(fd, 0x546, 0x03); /* safety -> group 6: accepted */
    can_frame_t r;
    assert_int_equal(can_recv(&c, &r, 100000), CAN_OK);
    assert_int_equal(r.id, 0x4A3);
    assert_int_equal(r.data[0], 0x01);
    assert_int_equal(can_recv(&c, &r, 100000), CAN_OK);
    assert_int_equal(r.id, 0x546);
    assert_int_equal(can_recv(&c, &r, 20000), CAN_E_TIMEOUT); /* a filtered frame is not a frame */
    assert_int_equal(c.stats.rx_filtered, 2);
    assert_int_equal(c.stats.rx_frames, 2);
    /* no filters: everything passes */
    assert_int_equal(can_set_filters(&c, NULL, 0), CAN_OK);
    put(fd, 0x404, 0x30);
    assert_int_equal(can_recv(&c, &r, 100000), CAN_OK);
    assert_int_equal(r.id, 0x404);
    can_close(&c);
}

static void test_invalid_frames_are_skipped(void **state)
{
    (void)state;
    can_if_t c;
    int fd = udp_self_socket();
    assert_int_equal(can_socketcan_attach(&c, fd, "udp-test"), CAN_OK);
    put(fd, 0x123 | CAN_EFF_FLAG, 0); /* extended ID: not Puck traffic */
    put(fd, 0x123 | CAN_RTR_FLAG, 0);
    put(fd, 0x123, 7);
    can_frame_t r;
    assert_int_equal(can_recv(&c, &r, 100000), CAN_OK);
    assert_int_equal(r.id, 0x123);
    assert_int_equal(r.data[0], 7);
    can_close(&c);
    assert_int_equal(can_socketcan_attach(&c, -1, "bad"), CAN_E_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_user_space_filters_when_the_option_is_refused),
        cmocka_unit_test(test_invalid_frames_are_skipped),
    };
    return cmocka_run_group_tests_name("can_socketcan", tests, NULL, NULL);
}
