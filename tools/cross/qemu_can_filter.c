/* qemu_can_filter.c - LD_PRELOAD library for a cross-built program run under
 * qemu-user on a SocketCAN interface: emulates the CAN_RAW_FILTER socket
 * option, which qemu-user (Debian's 7.2) does not translate.
 *
 * Why: under qemu-aarch64-static, setsockopt(SOL_CAN_RAW, CAN_RAW_FILTER)
 * fails with ENOPROTOOPT ("unimplemented" in linux-user/syscall.c), so armctl's
 * wam_bus_init cannot set libbarrett's host filter and start-up stops with
 * "cannot set the receive filter on vcan0". Everything else a raw CAN socket
 * needs (socket, SIOCGIFINDEX, bind, read, write, select) passes through qemu
 * unchanged, because struct can_frame and sockaddr_can have the same layout
 * on x86-64 and aarch64 (both little-endian).
 *
 * What it does, only when the real setsockopt reports ENOPROTOOPT for
 * CAN_RAW_FILTER (on a kernel that supports the option, nothing changes):
 *  - setsockopt stores the filters for the socket and returns 0;
 *  - read on that socket drops frames the filters reject, as the kernel would
 *    (a blocking read waits for the next accepted frame);
 *  - select reports that socket readable only when the frame at the head of
 *    its queue is accepted (rejected frames are consumed), and waits again for
 *    the rest of the timeout when nothing else is ready, so a caller's
 *    select-then-read deadline behaves as with the kernel filter;
 *  - close forgets the socket's filters.
 * The match is the kernel's (net/can/af_can.c): frame id & mask == filter id &
 * mask, negated for CAN_INV_FILTER, any filter accepting; error frames are
 * dropped (no error mask is emulated); an empty filter list accepts nothing.
 * recv/recvmsg/poll are not wrapped: the project's backend
 * (firmware/hal/can_socketcan.c) uses select + read only.
 *
 * Used by tools/cross/hil-aarch64 (qemu-aarch64-static -E LD_PRELOAD=...);
 * built by mk/cross.mk as $(BUILD)/<target>/lib/qemu_can_filter.so. Not for
 * the robot: there the kernel filters. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#define QCF_MAX_FD 1024
#define QCF_MAX_FILTERS 64

typedef struct {
    atomic_int active; /* 1 = filters emulated on this fd */
    int n;
    struct can_filter f[QCF_MAX_FILTERS];
} qcf_fd_t;

static qcf_fd_t qcf_fds[QCF_MAX_FD];
static atomic_int qcf_announced;

typedef int (*setsockopt_fn)(int, int, int, const void *, socklen_t);
typedef ssize_t (*read_fn)(int, void *, size_t);
typedef int (*select_fn)(int, fd_set *, fd_set *, fd_set *, struct timeval *);
typedef int (*close_fn)(int);

/* The next definition of name (libc's) into *fn (a function pointer of size
 * fn_size); 0 on success. memcpy, because ISO C has no cast from void * to a
 * function pointer (POSIX guarantees the representation). */
static int qcf_next(const char *name, void *fn, size_t fn_size)
{
    void *p = dlsym(RTLD_NEXT, name);
    if (p == NULL || fn_size != sizeof p) {
        fprintf(stderr, "qemu_can_filter: dlsym(%s) failed\n", name);
        errno = ENOSYS;
        return -1;
    }
    memcpy(fn, &p, sizeof p);
    return 0;
}

static setsockopt_fn real_setsockopt;
static read_fn real_read;
static select_fn real_select;
static close_fn real_close;

/* Resolves libc's functions at load time, before the program's threads run
 * (each wrapper still resolves its own lazily if called earlier). */
__attribute__((constructor)) static void qcf_init(void)
{
    (void)qcf_next("setsockopt", &real_setsockopt, sizeof real_setsockopt);
    (void)qcf_next("read", &real_read, sizeof real_read);
    (void)qcf_next("select", &real_select, sizeof real_select);
    (void)qcf_next("close", &real_close, sizeof real_close);
}

static int qcf_emulated(int fd)
{
    return fd >= 0 && fd < QCF_MAX_FD && atomic_load(&qcf_fds[fd].active);
}

/* The kernel's raw-socket receive decision for one classical frame. */
static int qcf_accepts(int fd, const struct can_frame *k)
{
    const qcf_fd_t *e = &qcf_fds[fd];
    if ((k->can_id & CAN_ERR_FLAG) != 0) {
        return 0;
    }
    for (int i = 0; i < e->n; i++) {
        canid_t inv = e->f[i].can_id & CAN_INV_FILTER;
        canid_t id = e->f[i].can_id & ~CAN_INV_FILTER;
        canid_t mask = e->f[i].can_mask;
        int match = (k->can_id & mask) == (id & mask);
        if (match != (inv != 0)) {
            return 1;
        }
    }
    return 0;
}

int setsockopt(int fd, int level, int optname, const void *optval, socklen_t optlen)
{
    if (real_setsockopt == NULL && qcf_next("setsockopt", &real_setsockopt, sizeof real_setsockopt) != 0) {
        return -1;
    }
    int r = real_setsockopt(fd, level, optname, optval, optlen);
    if (r == 0 || errno != ENOPROTOOPT || level != SOL_CAN_RAW || optname != CAN_RAW_FILTER) {
        return r;
    }
    size_t n = optlen / sizeof(struct can_filter);
    if (fd < 0 || fd >= QCF_MAX_FD || optlen % sizeof(struct can_filter) != 0 || n > QCF_MAX_FILTERS ||
        (n > 0 && optval == NULL)) {
        errno = ENOPROTOOPT;
        return -1;
    }
    qcf_fd_t *e = &qcf_fds[fd];
    atomic_store(&e->active, 0);
    e->n = (int)n;
    if (n > 0) {
        memcpy(e->f, optval, optlen);
    }
    atomic_store(&e->active, 1);
    if (atomic_exchange(&qcf_announced, 1) == 0) {
        fprintf(stderr, "qemu_can_filter: setsockopt(CAN_RAW_FILTER) is not supported here (qemu-user); "
                        "%d filter(s) on fd %d emulated in user space\n", (int)n, fd);
    }
    return 0;
}

ssize_t read(int fd, void *buf, size_t count)
{
    if (real_read == NULL && qcf_next("read", &real_read, sizeof real_read) != 0) {
        return -1;
    }
    if (!qcf_emulated(fd) || count < sizeof(struct can_frame)) {
        return real_read(fd, buf, count);
    }
    for (;;) {
        ssize_t n = real_read(fd, buf, count);
        if (n != (ssize_t)sizeof(struct can_frame)) {
            return n; /* errors, and CAN FD frames (not filtered: the backend rejects them anyway) */
        }
        struct can_frame k;
        memcpy(&k, buf, sizeof k);
        if (qcf_accepts(fd, &k)) {
            return n;
        }
    }
}

/* Consumes the rejected frames at the head of fd's queue; 1 if an accepted
 * frame is left at the head, 0 if the queue is empty, -1 on another error. */
static int qcf_drain_rejected(int fd)
{
    for (;;) {
        struct can_frame k;
        ssize_t m = recv(fd, &k, sizeof k, MSG_PEEK | MSG_DONTWAIT);
        if (m < 0) {
            return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : -1;
        }
        if (m != (ssize_t)sizeof k || qcf_accepts(fd, &k)) {
            return 1;
        }
        if (recv(fd, &k, sizeof k, MSG_DONTWAIT) < 0) {
            return (errno == EAGAIN || errno == EWOULDBLOCK) ? 0 : -1;
        }
    }
}

int select(int nfds, fd_set *rd, fd_set *wr, fd_set *ex, struct timeval *tv)
{
    if (real_select == NULL && qcf_next("select", &real_select, sizeof real_select) != 0) {
        return -1;
    }
    fd_set rd0, wr0, ex0;
    if (rd != NULL) {
        rd0 = *rd;
    }
    if (wr != NULL) {
        wr0 = *wr;
    }
    if (ex != NULL) {
        ex0 = *ex;
    }
    /* each pass returns, or has consumed rejected frames only and waits again for the rest of *tv */
    for (;;) {
        int r = real_select(nfds, rd, wr, ex, tv);
        if (r <= 0 || rd == NULL) {
            return r;
        }
        int limit = nfds < QCF_MAX_FD ? nfds : QCF_MAX_FD;
        for (int fd = 0; fd < limit; fd++) {
            if (qcf_emulated(fd) && FD_ISSET(fd, rd) && qcf_drain_rejected(fd) == 0) {
                FD_CLR(fd, rd);
                r--;
            }
        }
        if (r > 0) {
            return r;
        }
        if (tv != NULL && tv->tv_sec == 0 && tv->tv_usec == 0) {
            return 0; /* Linux's select left the remaining time in *tv: none left */
        }
        if (rd != NULL) {
            *rd = rd0;
        }
        if (wr != NULL) {
            *wr = wr0;
        }
        if (ex != NULL) {
            *ex = ex0;
        }
    }
}

int close(int fd)
{
    if (real_close == NULL && qcf_next("close", &real_close, sizeof real_close) != 0) {
        return -1;
    }
    if (fd >= 0 && fd < QCF_MAX_FD) {
        atomic_store(&qcf_fds[fd].active, 0);
    }
    return real_close(fd);
}
