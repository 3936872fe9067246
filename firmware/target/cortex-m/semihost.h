/*
 * semihost.h - the few ARM semihosting calls the Cortex-M test images use
 * (qemu-system-arm -semihosting): text to the host's console and an exit
 * status that becomes qemu's exit code. Integer-only, no newlib printf, so
 * the fixed-point image stays free of floating-point code.
 */
#ifndef ARM_TARGET_SEMIHOST_H
#define ARM_TARGET_SEMIHOST_H

#include <stdint.h>

/** Writes a NUL-terminated string to the host console (SYS_WRITE0). */
void semihost_puts(const char *s);

/** Writes a signed decimal integer (no newline). */
void semihost_put_int(int64_t v);

/** Ends the program with exit status code (SYS_EXIT_EXTENDED); does not return. */
void semihost_exit(int code) __attribute__((noreturn));

#endif
