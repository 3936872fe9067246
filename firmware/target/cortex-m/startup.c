/*
 * startup.c - reset and fault vectors for the Cortex-M test images on the
 * MPS2 boards (qemu-system-arm -M mps2-an385 / mps2-an386).
 *
 * The 16-entry vector table goes into section .vectors, which the link puts
 * at address 0 (-Wl,--section-start=.vectors=0; the MPS2 boards' low memory is
 * RAM, so no linker script is needed). Reset enables the FPU when the image is
 * built for one (CP10/CP11 full access in CPACR: executing a VFP instruction
 * with the FPU off locks the core up) and hands over to newlib's _start
 * (rdimon.specs: zeroes .bss, sets up the heap/stack over semihosting, runs
 * main and passes its return value to exit). A fault ends the run with a
 * distinctive exit status instead of hanging until qemu's timeout.
 */
#include <stdint.h>

#include "semihost.h"

/* Exit statuses of a faulted image (the vector runner's own are 0..2). */
#define STARTUP_EXIT_NMI 90
#define STARTUP_EXIT_HARDFAULT 91
#define STARTUP_EXIT_MEMMANAGE 92
#define STARTUP_EXIT_BUSFAULT 93
#define STARTUP_EXIT_USAGEFAULT 94
#define STARTUP_EXIT_UNEXPECTED 95

/* Top of the MPS2 SSRAM2/3 block (0x20000000 + 4 MiB): the initial stack. */
#define STARTUP_STACK_TOP 0x20400000u
#define STARTUP_CPACR ((volatile uint32_t *)0xE000ED88u)

extern void _start(void);
void startup_reset(void);
void startup_nmi(void);
void startup_hardfault(void);
void startup_memmanage(void);
void startup_busfault(void);
void startup_usagefault(void);
void startup_unexpected(void);

void startup_reset(void)
{
#if defined(__ARM_FP)
    *STARTUP_CPACR |= (0xFu << 20); /* CP10, CP11: full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    _start();
    semihost_exit(STARTUP_EXIT_UNEXPECTED); /* _start never returns */
}

void startup_nmi(void) { semihost_puts("startup: NMI\n"); semihost_exit(STARTUP_EXIT_NMI); }
void startup_hardfault(void) { semihost_puts("startup: HardFault\n"); semihost_exit(STARTUP_EXIT_HARDFAULT); }
void startup_memmanage(void) { semihost_puts("startup: MemManage fault\n"); semihost_exit(STARTUP_EXIT_MEMMANAGE); }
void startup_busfault(void) { semihost_puts("startup: BusFault\n"); semihost_exit(STARTUP_EXIT_BUSFAULT); }
void startup_usagefault(void) { semihost_puts("startup: UsageFault\n"); semihost_exit(STARTUP_EXIT_USAGEFAULT); }
void startup_unexpected(void) { semihost_puts("startup: unexpected exception\n"); semihost_exit(STARTUP_EXIT_UNEXPECTED); }

typedef void (*startup_vector_t)(void);

/* Entry 0 is the initial SP, not a function: stored through the same type. */
__attribute__((section(".vectors"), used)) const startup_vector_t startup_vectors[16] = {
    (startup_vector_t)STARTUP_STACK_TOP,
    startup_reset,
    startup_nmi,
    startup_hardfault,
    startup_memmanage,
    startup_busfault,
    startup_usagefault,
    startup_unexpected, /* 7-10 reserved */
    startup_unexpected,
    startup_unexpected,
    startup_unexpected,
    startup_unexpected, /* SVCall */
    startup_unexpected, /* DebugMonitor */
    startup_unexpected, /* reserved */
    startup_unexpected, /* PendSV */
    startup_unexpected, /* SysTick */
};
