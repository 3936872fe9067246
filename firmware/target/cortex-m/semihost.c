/*
 * semihost.c - ARM semihosting through BKPT 0xAB (the M-profile form).
 */
#include "semihost.h"

#define SH_SYS_WRITE0 0x04
#define SH_SYS_EXIT_EXTENDED 0x20
#define SH_ADP_STOPPED_APPLICATION_EXIT 0x20026

static int semihost_call(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void semihost_puts(const char *s)
{
    (void)semihost_call(SH_SYS_WRITE0, s);
}

void semihost_put_int(int64_t v)
{
    char buf[24];
    int i = (int)sizeof buf - 1;
    /* magnitude as unsigned so INT64_MIN is fine */
    uint64_t u = v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;
    buf[i] = '\0';
    do {
        buf[--i] = (char)('0' + (int)(u % 10u));
        u /= 10u;
    } while (u != 0u && i > 1);
    if (v < 0) {
        buf[--i] = '-';
    }
    semihost_puts(&buf[i]);
}

void semihost_exit(int code)
{
    /* the extended exit carries the status: { reason, code } */
    uint32_t block[2] = {SH_ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code};
    for (;;) {
        (void)semihost_call(SH_SYS_EXIT_EXTENDED, block);
    }
}
