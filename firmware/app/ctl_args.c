#include "ctl_args.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

typedef enum { OPT_STR, OPT_FLAG, OPT_DOUBLE, OPT_INT, OPT_FAULT, OPT_HELP } opt_kind_t;

typedef struct {
    const char *name;
    const char *value;   /* the value's name in the help ("" for a flag) */
    opt_kind_t kind;
    size_t off;          /* field offset in ctl_args_t */
    double lo, hi;       /* range of a number */
    const char *help;
} opt_t;

#define F(field) offsetof(ctl_args_t, field)
static const opt_t opts[] = {
    {"--scenario", "FILE", OPT_STR, F(scenario), 0, 0, "scenario file: robot, controller, goals, mode (config/scenarios/)"},
    {"--robot", "FILE", OPT_STR, F(robot), 0, 0, "robot file without a scenario: hold and wait for goals on LCM"},
    {"--controller", "FILE", OPT_STR, F(controller), 0, 0, "controller file (replaces the scenario's)"},
    {"--can", "NAME", OPT_STR, F(can), 0, 0, "CAN backend: socketcan:IFACE (or IFACE), inproc (runs armhil); default the bus file's"},
    {"--mode", "MODE", OPT_STR, F(mode), 0, 0, "lockstep (the CAN traffic is the clock) or realtime"},
    {"--rate", "HZ", OPT_DOUBLE, F(rate_hz), 1, 10000, "control rate in Hz, 1..10000 (default the scenario's)"},
    {"--duration", "S", OPT_DOUBLE, F(duration_s), 0, 1e7, "stop after S seconds of control time (0: the scenario's timeout)"},
    {"--pace", "X", OPT_DOUBLE, F(pace), 0, 1000, "lockstep: at most X control seconds per wall second, e.g. 1 to watch live (0: unpaced)"},
    {"--lcm-url", "URL", OPT_STR, F(lcm_url), 0, 0, "LCM URL for goals, commands and telemetry"},
    {"--no-lcm", "", OPT_FLAG, F(no_lcm), 0, 0, "run without LCM"},
    {"--summary", "FILE", OPT_STR, F(summary), 0, 0, "write the run report (JSON) to FILE at exit"},
    {"--trace", "FILE", OPT_STR, F(trace), 0, 0, "write the per-cycle trace (CSV) to FILE at exit"},
    {"--trace-decimation", "N", OPT_INT, F(trace_decim), 1, 1000000, "keep every N-th cycle in the trace, N >= 1"},
    {"--rt-priority", "P", OPT_INT, F(rt_priority), 1, 99, "SCHED_FIFO priority of the control thread, 1..99 (default 50)"},
    {"--rt-cpu", "N", OPT_INT, F(rt_cpu), -1, 4095, "pin the control thread to CPU N (-1: not pinned)"},
    {"--plant-cpu", "N", OPT_INT, F(plant_cpu), -1, 4095, "pin the in-process robot's thread to CPU N (-1: not pinned)"},
    {"--rt-latency-qos", "", OPT_FLAG, F(rt_latency_qos), 0, 0, "hold /dev/cpu_dma_latency at 0 us while running"},
    {"--sim-config", "FILE", OPT_STR, F(sim_config), 0, 0, "in-process robot's simulator file (default config/sim/<robot>.ini)"},
    {"--truth-trace", "FILE", OPT_STR, F(truth_trace), 0, 0, "in-process robot: write the simulator's per-period ground truth (CSV) to FILE at exit"},
    {"--fault", "KEY=VALUE", OPT_FAULT, F(faults), 0, 0, "inject a fault (docs/faults.md); up to 16, repeatable"},
    {"--quiet", "", OPT_FLAG, F(quiet), 0, 0, "print only errors"},
    {"--help", "", OPT_HELP, F(help), 0, 0, "print this help and exit"},
};
#undef F
#define N_OPTS ((int)(sizeof opts / sizeof opts[0]))

static const char usage_line[] = "usage: armctl (--scenario FILE | --robot FILE) [OPTION ...]   (armctl --help: every option)";

static void opt_line(FILE *f, const opt_t *o)
{
    char left[40];
    snprintf(left, sizeof left, "%s%s%s", o->name, o->value[0] ? " " : "", o->value);
    fprintf(f, "  %-26s %s\n", left, o->help);
}

void ctl_args_help(FILE *f)
{
    fprintf(f, "%s\n\noptions:\n", usage_line);
    for (int i = 0; i < N_OPTS; i++) {
        opt_line(f, &opts[i]);
    }
}

int ctl_parse_double(const char *s, double lo, double hi, double *out)
{
    if (s == NULL || *s == '\0' || strchr(" \t\n\v\f\r", *s) != NULL) {
        return -1;
    }
    if (strpbrk(s, "xXpP") != NULL) {
        return -1; /* no hexadecimal floating point */
    }
    char *end;
    errno = 0;
    double x = strtod(s, &end);
    if (*end != '\0' || errno == ERANGE || !isfinite(x) || x < lo || x > hi) {
        return -1;
    }
    *out = x;
    return 0;
}

int ctl_parse_int(const char *s, long lo, long hi, int *out)
{
    if (s == NULL || *s == '\0') {
        return -1;
    }
    const char *p = (*s == '-' || *s == '+') ? s + 1 : s;
    if (*p == '\0') {
        return -1;
    }
    for (; *p; p++) {
        if (*p < '0' || *p > '9') {
            return -1;
        }
    }
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (*end != '\0' || errno == ERANGE || v < lo || v > hi) {
        return -1;
    }
    *out = (int)v;
    return 0;
}

static const opt_t *find_opt(const char *name)
{
    if (strcmp(name, "-h") == 0) {
        name = "--help";
    }
    for (int i = 0; i < N_OPTS; i++) {
        if (strcmp(opts[i].name, name) == 0) {
            return &opts[i];
        }
    }
    return NULL;
}

/* Takes option o's value v into a; -1 after saying why. */
static int take(ctl_args_t *a, const opt_t *o, const char *v, bool *seen, FILE *err)
{
    char *base = (char *)a;
    int idx = (int)(o - opts);
    if (o->kind != OPT_FAULT && seen[idx]) {
        fprintf(err, "armctl: %s given twice\n", o->name);
        opt_line(err, o);
        return -1;
    }
    seen[idx] = true;
    switch (o->kind) {
    case OPT_STR:
        if (v[0] == '\0') {
            fprintf(err, "armctl: %s: the value is empty\n", o->name);
            opt_line(err, o);
            return -1;
        }
        *(const char **)(void *)(base + o->off) = v;
        return 0;
    case OPT_DOUBLE:
        if (ctl_parse_double(v, o->lo, o->hi, (double *)(void *)(base + o->off)) != 0) {
            fprintf(err, "armctl: %s: '%s' is not a number in [%g, %g]\n", o->name, v, o->lo, o->hi);
            opt_line(err, o);
            return -1;
        }
        return 0;
    case OPT_INT:
        if (ctl_parse_int(v, (long)o->lo, (long)o->hi, (int *)(void *)(base + o->off)) != 0) {
            fprintf(err, "armctl: %s: '%s' is not a whole number in [%ld, %ld]\n", o->name, v, (long)o->lo,
                    (long)o->hi);
            opt_line(err, o);
            return -1;
        }
        return 0;
    case OPT_FAULT:
        if (a->n_faults >= CTL_MAX_FAULTS || strchr(v, '=') == NULL) {
            fprintf(err, "armctl: --fault '%s': %s\n", v,
                    a->n_faults >= CTL_MAX_FAULTS ? "more than 16 --fault options" : "not KEY=VALUE");
            opt_line(err, o);
            return -1;
        }
        a->faults[a->n_faults++] = v;
        return 0;
    default:
        *(bool *)(void *)(base + o->off) = true;
        return 0;
    }
}

int ctl_args_parse(ctl_args_t *a, int argc, char **argv, FILE *err)
{
    memset(a, 0, sizeof *a);
    a->trace_decim = 1;
    a->rt_priority = 50; /* libbarrett's RT priority */
    a->rt_cpu = CTL_CPU_AUTO;
    a->plant_cpu = CTL_CPU_AUTO;
    bool seen[N_OPTS] = {false};
    for (int i = 1; i < argc; i++) {
        const opt_t *o = find_opt(argv[i]);
        if (o == NULL) {
            fprintf(err, "armctl: unknown option '%s'\n%s\n", argv[i], usage_line);
            return -1;
        }
        if (o->kind == OPT_HELP) {
            a->help = true;
            return 0;
        }
        const char *v = "";
        if (o->kind != OPT_FLAG) {
            if (i + 1 >= argc) {
                fprintf(err, "armctl: %s needs a value\n", o->name);
                opt_line(err, o);
                return -1;
            }
            v = argv[++i];
        }
        if (take(a, o, v, seen, err) != 0) {
            return -1;
        }
    }
    if ((a->scenario == NULL) == (a->robot == NULL)) {
        fprintf(err, "armctl: give exactly one of --scenario and --robot\n%s\n", usage_line);
        return -1;
    }
    if (a->mode != NULL && strcmp(a->mode, "lockstep") != 0 && strcmp(a->mode, "realtime") != 0) {
        fprintf(err, "armctl: --mode: '%s' is not lockstep or realtime\n", a->mode);
        opt_line(err, find_opt("--mode"));
        return -1;
    }
    if (a->no_lcm && a->lcm_url != NULL) {
        fprintf(err, "armctl: --no-lcm and --lcm-url contradict each other\n");
        opt_line(err, find_opt("--no-lcm"));
        return -1;
    }
    return 0;
}
