/* qemu_can_filter_test.c - checks tools/cross/qemu_can_filter.so's emulation
 * of CAN_RAW_FILTER without a CAN socket: a UDP socket on 127.0.0.1 answers
 * setsockopt(SOL_CAN_RAW, CAN_RAW_FILTER) with ENOPROTOOPT, as qemu-user does
 * for a CAN socket, so the library takes it over; struct can_frame datagrams
 * sent to the socket itself then stand for frames on the bus. Run with the
 * library preloaded (natively, and the cross build under qemu-user:
 * tools/cross/qemu-run). Checks the kernel's semantics: inverted and plain
 * masks, error frames dropped, an empty list accepting nothing, a select that
 * does not report a rejected frame and still waits its whole timeout, a
 * blocking read that skips rejected frames. Prints PASS:/FAIL: lines. */
#include <arpa/inet.h>
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <netinet/in.h>
#include <stdio.h>
#include <string.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

static int fails;

static void check(const char *name, int ok, const char *detail)
{
    printf("%s: qemu_can_filter: %s (%s)\n", ok ? "PASS" : "FAIL", name, detail);
    fails += !ok;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void send_frame(int fd, canid_t id)
{
    struct can_frame k;
    memset(&k, 0, sizeof k);
    k.can_id = id;
    k.can_dlc = 2;
    k.data[0] = 0xAB;
    if (send(fd, &k, sizeof k, 0) != (ssize_t)sizeof k) {
        perror("send");
    }
}

/* select on fd for timeout_ms: its result, and the time it took in *took_s. */
static int wait_readable(int fd, int timeout_ms, double *took_s)
{
    fd_set rd;
    FD_ZERO(&rd);
    FD_SET(fd, &rd);
    struct timeval tv = {.tv_sec = timeout_ms / 1000, .tv_usec = (timeout_ms % 1000) * 1000};
    double t0 = now_s();
    int r = select(fd + 1, &rd, NULL, NULL, &tv);
    *took_s = now_s() - t0;
    return r;
}

static int set_filters(int fd, const struct can_filter *f, int n)
{
    return setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, f, (socklen_t)(sizeof f[0] * (size_t)n));
}

int main(void)
{
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t al = sizeof a;
    if (fd < 0 || bind(fd, (struct sockaddr *)&a, sizeof a) != 0 || getsockname(fd, (struct sockaddr *)&a, &al) != 0 ||
        connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        printf("FAIL: qemu_can_filter: a UDP socket on 127.0.0.1 (%s)\n", strerror(errno));
        return 1;
    }
    char d[200];
    double took;

    /* libbarrett's host filter as wam_bus_init sets it: drop frames whose FROM field (bits 5-9) is 0 */
    struct can_filter host = {.can_id = 0 | CAN_INV_FILTER, .can_mask = 0x3E0 | CAN_EFF_FLAG | CAN_RTR_FLAG};
    int r = set_filters(fd, &host, 1);
    snprintf(d, sizeof d, "setsockopt returned %d (%s)", r, r ? strerror(errno) : "ok");
    check("CAN_RAW_FILTER taken over when the socket answers ENOPROTOOPT", r == 0, d);

    send_frame(fd, 0x001); /* from the host: rejected */
    r = wait_readable(fd, 200, &took);
    snprintf(d, sizeof d, "select returned %d after %.3f s", r, took);
    check("a rejected frame does not wake select, which waits its whole 0.2 s", r == 0 && took >= 0.18, d);

    send_frame(fd, 0x001);
    send_frame(fd, 0x421); /* from node 1 to group 1: accepted */
    r = wait_readable(fd, 200, &took);
    struct can_frame k;
    memset(&k, 0, sizeof k);
    ssize_t n = r == 1 ? read(fd, &k, sizeof k) : -1;
    snprintf(d, sizeof d, "select %d, read %zd bytes, id 0x%03X", r, n, (unsigned)k.can_id);
    check("select and read skip a rejected frame to the accepted one", r == 1 && n == (ssize_t)sizeof k &&
                                                                           k.can_id == 0x421 && k.data[0] == 0xAB,
          d);

    send_frame(fd, 0x002);
    send_frame(fd, CAN_ERR_FLAG | 0x425); /* an error frame: dropped (no error mask) */
    send_frame(fd, 0x3E1);
    memset(&k, 0, sizeof k);
    n = read(fd, &k, sizeof k);
    snprintf(d, sizeof d, "read %zd bytes, id 0x%03X", n, (unsigned)k.can_id);
    check("a blocking read returns the next accepted frame", n == (ssize_t)sizeof k && k.can_id == 0x3E1, d);

    struct can_filter only = {.can_id = 0x421, .can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
    set_filters(fd, &only, 1);
    send_frame(fd, 0x422);
    send_frame(fd, 0x421 | CAN_RTR_FLAG); /* the RTR bit is in the mask: rejected */
    send_frame(fd, 0x421);
    memset(&k, 0, sizeof k);
    n = read(fd, &k, sizeof k);
    snprintf(d, sizeof d, "read %zd bytes, id 0x%08X", n, (unsigned)k.can_id);
    check("a plain filter accepts only its id (RTR in the mask)", n == (ssize_t)sizeof k && k.can_id == 0x421, d);

    set_filters(fd, NULL, 0);
    send_frame(fd, 0x421);
    r = wait_readable(fd, 50, &took);
    snprintf(d, sizeof d, "select returned %d after %.3f s", r, took);
    check("an empty filter list accepts nothing", r == 0, d);

    close(fd);
    return fails ? 1 : 0;
}
