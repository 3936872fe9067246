/* Linux SocketCAN raw backend of can.h. */
#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/select.h>
#include <sys/time.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "can.h"

/* SocketCAN's private state in can_if_t.priv. */
typedef struct {
    int fd;            /* the raw socket, -1 when closed */
    bool user_filters; /* the kernel refused CAN_RAW_FILTER (ENOPROTOOPT, e.g. under qemu-user): filter here */
} sc_priv_t;
_Static_assert(sizeof(sc_priv_t) <= CAN_IF_PRIV_BYTES, "SocketCAN state fits can_if_t.priv");

static sc_priv_t *priv_of(can_if_t *c) { return (sc_priv_t *)(void *)c->priv; }

bool can_socketcan_user_filters(const can_if_t *c)
{
    return c != NULL && ((const sc_priv_t *)(const void *)c->priv)->user_filters;
}

can_state_t can_socketcan_state_from_error(uint32_t can_id, const uint8_t data[8], can_state_t prev)
{
    if ((can_id & CAN_ERR_FLAG) == 0) {
        return prev;
    }
    if (can_id & CAN_ERR_BUSOFF) {
        return CAN_STATE_BUS_OFF;
    }
    if (can_id & CAN_ERR_RESTARTED) {
        return CAN_STATE_ERROR_ACTIVE;
    }
    if (can_id & CAN_ERR_CRTL) {
        uint8_t d = data[1];
        if (d & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
            return CAN_STATE_ERROR_PASSIVE;
        }
        if (d & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) {
            return CAN_STATE_ERROR_WARNING;
        }
        if (d == CAN_ERR_CRTL_ACTIVE) {
            return CAN_STATE_ERROR_ACTIVE;
        }
    }
    return prev;
}

static can_err_t sc_send(can_if_t *c, const can_frame_t *f)
{
    struct can_frame k;
    memset(&k, 0, sizeof k);
    k.can_id = f->id & CAN_SFF_MASK;
    k.can_dlc = f->dlc;
    memcpy(k.data, f->data, f->dlc);
    ssize_t w = write(priv_of(c)->fd, &k, sizeof k);
    if (w == (ssize_t)sizeof k) {
        return CAN_OK;
    }
    c->sys_errno = errno;
    return (errno == ENOBUFS || errno == EAGAIN) ? CAN_E_FULL : CAN_E_IO;
}

static int64_t sc_now_us(can_if_t *c)
{
    (void)c;
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static can_err_t sc_recv(can_if_t *c, can_frame_t *f, int64_t timeout_us)
{
    int64_t deadline = sc_now_us(c) + (timeout_us < 0 ? 0 : timeout_us);
    for (;;) {
        /* select() for µs resolution: poll()'s ms would overshoot a 1.5 ms reply deadline */
        struct timeval tv, *tvp = NULL;
        if (timeout_us >= 0) {
            int64_t left = deadline - sc_now_us(c);
            if (left < 0) {
                left = 0;
            }
            tv.tv_sec = (time_t)(left / 1000000);
            tv.tv_usec = (suseconds_t)(left % 1000000);
            tvp = &tv;
        }
        fd_set rd;
        FD_ZERO(&rd);
        FD_SET(priv_of(c)->fd, &rd);
        int r = select(priv_of(c)->fd + 1, &rd, NULL, NULL, tvp);
        if (r < 0) {
            if (errno == EINTR) {
                continue;
            }
            c->sys_errno = errno;
            return CAN_E_IO;
        }
        if (r == 0) {
            return CAN_E_TIMEOUT;
        }
        struct can_frame k;
        ssize_t n = read(priv_of(c)->fd, &k, sizeof k);
        if (n != (ssize_t)sizeof k) {
            c->sys_errno = errno;
            return CAN_E_IO;
        }
        if (k.can_id & CAN_ERR_FLAG) {
            c->state = can_socketcan_state_from_error(k.can_id, k.data, c->state);
            continue; /* an error frame: the state, not data */
        }
        if ((k.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) != 0 || k.can_dlc > 8) {
            continue; /* not a classical data frame with a standard ID */
        }
        if (priv_of(c)->user_filters && !can_filters_accept(c->filters, c->n_filters, k.can_id & CAN_SFF_MASK)) {
            c->stats.rx_filtered++;
            continue; /* what the kernel filter would have dropped */
        }
        memset(f, 0, sizeof *f);
        f->id = k.can_id & CAN_SFF_MASK;
        f->dlc = k.can_dlc;
        memcpy(f->data, k.data, k.can_dlc);
        return CAN_OK;
    }
}

static can_err_t sc_set_filters(can_if_t *c, const can_filter_t *flt, int n)
{
    struct can_filter k[CAN_MAX_FILTERS];
    for (int i = 0; i < n; i++) {
        k[i].can_id = (flt[i].id & CAN_SFF_MASK) | (flt[i].invert ? CAN_INV_FILTER : 0);
        k[i].can_mask = (flt[i].mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    if (n == 0) {
        k[0].can_id = 0;
        k[0].can_mask = 0;
        n = 1;
    }
    priv_of(c)->user_filters = false;
    if (setsockopt(priv_of(c)->fd, SOL_CAN_RAW, CAN_RAW_FILTER, k, (socklen_t)(sizeof k[0] * (size_t)n)) != 0) {
        if (errno == ENOPROTOOPT) {
            /* qemu-user (Debian's 7.2) does not emulate CAN_RAW_FILTER: apply the
             * same filters in sc_recv instead (the loopback backend's code) */
            priv_of(c)->user_filters = true;
            return CAN_OK;
        }
        c->sys_errno = errno;
        return CAN_E_IO;
    }
    return CAN_OK;
}

static void sc_wait_us(can_if_t *c, int64_t us)
{
    (void)c;
    struct timespec ts = {.tv_sec = us / 1000000, .tv_nsec = (us % 1000000) * 1000};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

static void sc_close(can_if_t *c)
{
    if (priv_of(c)->fd >= 0) {
        close(priv_of(c)->fd);
        priv_of(c)->fd = -1;
    }
}

static const can_ops_t sc_ops = {sc_send, sc_recv, sc_set_filters, sc_now_us, sc_wait_us, sc_close};

can_err_t can_socketcan_open(can_if_t *c, const char *ifname, char *err, int errlen)
{
    memset(c, 0, sizeof *c);
    priv_of(c)->fd = -1;
    snprintf(c->name, sizeof c->name, "%s", ifname);
    int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        c->sys_errno = errno;
        if (errno == EAFNOSUPPORT) {
            if (err) {
                snprintf(err, (size_t)errlen,
                         "socketcan %s: this kernel has no SocketCAN (socket(PF_CAN) failed: %s); "
                         "use tools/vm/vcan-run to run inside a VM with vcan",
                         ifname, strerror(errno));
            }
            return CAN_E_NOT_SUPPORTED;
        }
        if (err) {
            snprintf(err, (size_t)errlen, "socketcan %s: socket(PF_CAN): %s", ifname, strerror(errno));
        }
        return CAN_E_IO;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) != 0) {
        c->sys_errno = errno;
        if (err) {
            snprintf(err, (size_t)errlen, "socketcan %s: no such interface (%s); create it with "
                     "'ip link add dev %s type vcan && ip link set up %s'", ifname, strerror(errno), ifname, ifname);
        }
        close(fd);
        return CAN_E_NO_DEVICE;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) != 0) {
        c->sys_errno = errno;
        if (err) {
            snprintf(err, (size_t)errlen, "socketcan %s: bind: %s", ifname, strerror(errno));
        }
        close(fd);
        return CAN_E_IO;
    }
    /* error frames for the bus state (can_get_state): bus-off, controller state changes, restarts */
    can_err_mask_t em = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_RESTARTED;
    (void)setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em); /* best effort: qemu-user may refuse */
    priv_of(c)->fd = fd;
    c->ops = &sc_ops;
    return CAN_OK;
}

can_err_t can_socketcan_attach(can_if_t *c, int fd, const char *name)
{
    memset(c, 0, sizeof *c);
    priv_of(c)->fd = -1;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "fd");
    if (fd < 0) {
        return CAN_E_ARG;
    }
    priv_of(c)->fd = fd;
    c->ops = &sc_ops;
    return CAN_OK;
}
