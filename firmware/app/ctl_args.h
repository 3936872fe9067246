/*
 * ctl_args.h - armctl's command line: one table of options, each with a
 * one-line description (--help prints them all), strict value parsing
 * (whole-string numbers in a stated range; an option given twice is
 * refused), and every refusal names the option and prints its line.
 */
#ifndef ARM_CTL_ARGS_H
#define ARM_CTL_ARGS_H

#include <stdbool.h>
#include <stdio.h>

#define CTL_CPU_AUTO (-2) /* --rt-cpu / --plant-cpu not given */
#define CTL_MAX_FAULTS 16

typedef struct {
    const char *scenario;
    const char *robot;
    const char *controller;
    const char *can;     /* a CAN name for can_open: socketcan:vcan0, vcan0, inproc, ... */
    const char *mode;    /* "lockstep" / "realtime" / NULL (the scenario's) */
    const char *lcm_url;
    bool no_lcm;
    double rate_hz;      /* 0: the scenario's (or the bus file's) */
    double duration_s;   /* 0: the scenario's timeout (or unlimited) */
    double pace;         /* lockstep: at most this many control seconds per wall second (0: as fast as it goes) */
    const char *summary;
    const char *trace;
    int trace_decim;     /* >= 1 */
    int rt_priority;     /* SCHED_FIFO priority, 1..99 */
    int rt_cpu;          /* the control thread's CPU (-1: not pinned, CTL_CPU_AUTO) */
    int plant_cpu;       /* the in-process robot thread's CPU (-1: not pinned, CTL_CPU_AUTO) */
    bool rt_latency_qos; /* hold /dev/cpu_dma_latency at 0 us while running */
    const char *sim_config;
    const char *truth_trace; /* the in-process robot's per-period ground truth (CSV), NULL: none */
    bool quiet;
    const char *faults[CTL_MAX_FAULTS]; /* --fault KEY=VALUE (docs/faults.md) */
    int n_faults;
    bool help;           /* --help was given (the caller prints ctl_args_help and exits 0) */
} ctl_args_t;

/**
 * Parses argv[1..argc) into a. Returns 0, or -1 after printing to err a sentence naming the bad
 * option or value and that option's help line (an unknown option: the usage line). --help sets
 * a->help and stops parsing.
 */
int ctl_args_parse(ctl_args_t *a, int argc, char **argv, FILE *err);

/** Prints the usage line and every option with its one-line description. */
void ctl_args_help(FILE *f);

/**
 * Strict numbers: the whole of s is a finite decimal number within [lo, hi] (ctl_parse_double), an
 * integer within [lo, hi] (ctl_parse_int; no "0x", no fraction, no spaces). 0, or -1 leaving *out.
 */
int ctl_parse_double(const char *s, double lo, double hi, double *out);
int ctl_parse_int(const char *s, long lo, long hi, int *out);

#endif
