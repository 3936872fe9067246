/*
 * armkin - forward kinematics, Jacobian, singularity measures and the
 * fixed-joint square solve of a robot config, as one JSON object on stdout.
 *
 *   armkin --robot config/robots/wam7.ini --q 0.1,0.2,0.3,0.4,0.5,0.6,0.7
 *          [--fixed-joint K] [--twist vx,vy,vz,wx,wy,wz | --velocity vx,vy,vz]
 *          [--ref tool|wrist]
 *
 * Output keys: robot, q (rad), position (m, base frame), rotation (3 rows),
 * jacobian (6 rows of n: vx vy vz wx wy wz, base frame, at the reference
 * point), ref, manipulability, det_jw (null without a spherical wrist),
 * singularity (regular/escapable/inescapable with the default thresholds of
 * singularity.h), within_limits, measures {...}; with --twist/--velocity also
 * fixed_joint, det_square, qdot (rad/s) and status (ok/singular).
 * Defaults: --ref tool; --fixed-joint 3 when the robot has one joint more
 * than the task (7 joints with --twist, 4 with --velocity), none when equal.
 * Bad input: exit 2, a message on stderr naming the argument and the reason
 * (and the option's line of --help), nothing on stdout. Numbers are decimal
 * only (0x10, inf, nan refused); lists hold at most 8 values.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cfg_parse.h"
#include "kinematics.h"
#include "rigid_body_dynamics.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "singularity.h"
#include "square_solve.h"

#define MAX_LIST 8

/* The options, one line each (--help prints them; a bad value prints its option's line). */
typedef struct {
    const char *name;
    const char *arg;
    const char *help;
} opt_t;

static const opt_t opts[] = {
    {"--robot", "FILE.ini", "robot config (config/robots/*.ini); required"},
    {"--q", "q1,...,qn", "joint angles (rad), one per joint of the robot; required"},
    {"--fixed-joint", "K", "joint held fixed in the square solve (1..n, 0 = none; default 3 for n = task + 1)"},
    {"--twist", "vx,vy,vz,wx,wy,wz", "tool twist to solve for (m/s, rad/s, base frame); not with --velocity"},
    {"--velocity", "vx,vy,vz", "tool linear velocity to solve for (m/s, base frame); not with --twist"},
    {"--ref", "tool|wrist", "reference point of the Jacobian and the position (default tool)"},
    {"--help", NULL, "print this help and exit"},
};
#define N_OPTS (int)(sizeof opts / sizeof opts[0])

static void opt_line(FILE *f, const opt_t *o)
{
    char head[48];
    snprintf(head, sizeof head, "%s%s%s", o->name, o->arg ? " " : "", o->arg ? o->arg : "");
    fprintf(f, "  %-30s %s\n", head, o->help);
}

static const opt_t *find_opt(const char *name)
{
    for (int i = 0; i < N_OPTS; i++) {
        if (strcmp(opts[i].name, name) == 0) {
            return &opts[i];
        }
    }
    return NULL;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: armkin --robot FILE.ini --q q1,...,qn [--fixed-joint K]\n"
            "              [--twist vx,vy,vz,wx,wy,wz | --velocity vx,vy,vz] [--ref tool|wrist]\n"
            "Prints forward kinematics, the Jacobian, the joint-space inertia (with and without the\n"
            "rotors), singularity measures and (with --twist or\n"
            "--velocity) the fixed-joint square solve as one JSON object. Numbers are decimal\n"
            "(no hex, inf or nan); lists are comma-separated, at most %d values.\n"
            "options:\n",
            MAX_LIST);
    for (int i = 0; i < N_OPTS; i++) {
        opt_line(f, &opts[i]);
    }
}

/* "armkin: ARG: MSG: 'VALUE'", then ARG's line of the help when ARG is an option. */
static int fail(const char *arg, const char *msg, const char *value)
{
    if (value != NULL) {
        fprintf(stderr, "armkin: %s: %s: '%s'\n", arg, msg, value);
    } else {
        fprintf(stderr, "armkin: %s: %s\n", arg, msg);
    }
    const opt_t *o = find_opt(arg);
    if (o != NULL) {
        opt_line(stderr, o);
    }
    return 2;
}

/* A decimal number only: no hex, inf, nan, blanks (cfg_parse_decimal). */
static int strict_number(const char *s, size_t len, double *out) { return cfg_parse_decimal(s, len, out); }

/* Parses "a,b,c" into v (at most max decimal numbers). Returns the count, or -1 with the reason in why. */
static int parse_list(const char *s, double *v, int max, char *why, size_t whylen)
{
    int n = 0, total = 1;
    for (const char *c = s; *c; c++) {
        total += *c == ',';
    }
    if (total > max) {
        snprintf(why, whylen, "too many values: %d, at most %d", total, max);
        return -1;
    }
    const char *p = s;
    for (;;) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        while (len > 0 && *p == ' ') {
            p++;
            len--;
        }
        while (len > 0 && p[len - 1] == ' ') {
            len--;
        }
        if (strict_number(p, len, &v[n]) != 0) {
            snprintf(why, whylen, "value %d ('%.*s') is not a finite decimal number", n + 1,
                     (int)(len > 40 ? 40 : len), p);
            return -1;
        }
        n++;
        if (comma == NULL) {
            return n;
        }
        p = comma + 1;
    }
}

static void print_num(double v)
{
    if (fabs(v) < 5e-13) {
        v = 0.0; /* no "-0" or 1e-17 noise in the JSON */
    }
    printf("%.10g", v);
}

static void print_vec(const double *v, int n)
{
    printf("[");
    for (int i = 0; i < n; i++) {
        if (i) {
            printf(", ");
        }
        print_num(v[i]);
    }
    printf("]");
}

static void print_real_vec(const real_t *v, int n)
{
    double d[MAX_LIST];
    for (int i = 0; i < n; i++) {
        d[i] = r_to_double(v[i]);
    }
    print_vec(d, n);
}

static void print_json_string(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        if (*s == '"' || *s == '\\') {
            putchar('\\');
        }
        if ((unsigned char)*s < 0x20) {
            printf("\\u%04x", (unsigned char)*s);
            continue;
        }
        putchar(*s);
    }
    putchar('"');
}

int main(int argc, char **argv)
{
    const char *robot = NULL;
    const char *q_arg = NULL;
    const char *twist_arg = NULL;
    const char *vel_arg = NULL;
    const char *fixed_arg = NULL;
    const char *ref_arg = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char **slot = NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        }
        if (strcmp(a, "--robot") == 0) {
            slot = &robot;
        } else if (strcmp(a, "--q") == 0) {
            slot = &q_arg;
        } else if (strcmp(a, "--twist") == 0) {
            slot = &twist_arg;
        } else if (strcmp(a, "--velocity") == 0) {
            slot = &vel_arg;
        } else if (strcmp(a, "--fixed-joint") == 0) {
            slot = &fixed_arg;
        } else if (strcmp(a, "--ref") == 0) {
            slot = &ref_arg;
        } else {
            fprintf(stderr, "armkin: %s: unknown argument; the options are:\n", a);
            for (int k = 0; k < N_OPTS; k++) {
                opt_line(stderr, &opts[k]);
            }
            return 2;
        }
        if (i + 1 >= argc) {
            return fail(a, "missing value", NULL);
        }
        if (*slot != NULL) {
            return fail(a, "given twice", NULL);
        }
        *slot = argv[++i];
    }
    if (robot == NULL) {
        usage(stderr);
        return fail("--robot", "missing (a robot config file is required)", NULL);
    }
    if (q_arg == NULL) {
        usage(stderr);
        return fail("--q", "missing (joint angles in rad are required)", NULL);
    }
    if (twist_arg != NULL && vel_arg != NULL) {
        return fail("--twist", "give either --twist or --velocity, not both", NULL);
    }

    chain_model_t m;
    char err[512];
    if (robot_config_load(robot, &m, err, sizeof err) != 0) {
        return fail("--robot", err, robot);
    }
    int n = m.n_joints;

    double qd[MAX_LIST];
    char why[128];
    int nq = parse_list(q_arg, qd, MAX_LIST, why, sizeof why);
    if (nq < 0) {
        return fail("--q", why, q_arg);
    }
    if (nq != n) {
        char msg[96];
        snprintf(msg, sizeof msg, "%d joint angles given, robot %s has %d", nq, m.name, n);
        return fail("--q", msg, q_arg);
    }
    real_t q[CHAIN_MAX_JOINTS];
    for (int i = 0; i < n; i++) {
        q[i] = r_from_double(qd[i]);
    }

    kin_ref_t ref = KIN_REF_TOOL;
    if (ref_arg != NULL) {
        if (strcmp(ref_arg, "tool") == 0) {
            ref = KIN_REF_TOOL;
        } else if (strcmp(ref_arg, "wrist") == 0) {
            ref = KIN_REF_WRIST;
            if (m.wrist_center_frame <= 0) {
                return fail("--ref", "this robot has no wrist centre", ref_arg);
            }
        } else {
            return fail("--ref", "must be 'tool' or 'wrist'", ref_arg);
        }
    }

    int task = 0;
    double vd[MAX_LIST];
    if (twist_arg != NULL) {
        task = 6;
        int nv = parse_list(twist_arg, vd, MAX_LIST, why, sizeof why);
        if (nv < 0) {
            return fail("--twist", why, twist_arg);
        }
        if (nv != 6) {
            snprintf(why, sizeof why, "%d values given, needs 6 (vx,vy,vz,wx,wy,wz)", nv);
            return fail("--twist", why, twist_arg);
        }
    } else if (vel_arg != NULL) {
        task = 3;
        int nv = parse_list(vel_arg, vd, MAX_LIST, why, sizeof why);
        if (nv < 0) {
            return fail("--velocity", why, vel_arg);
        }
        if (nv != 3) {
            snprintf(why, sizeof why, "%d values given, needs 3 (vx,vy,vz)", nv);
            return fail("--velocity", why, vel_arg);
        }
    }

    int k = -1;
    if (fixed_arg != NULL) {
        char *end;
        errno = 0;
        long kl = strtol(fixed_arg, &end, 10);
        if (fixed_arg[0] < '0' || fixed_arg[0] > '9' || *end != '\0' || errno != 0 || kl < 0 || kl > n) {
            char msg[64];
            snprintf(msg, sizeof msg, "must be an integer 0..%d (0 = none)", n);
            return fail("--fixed-joint", msg, fixed_arg);
        }
        k = (int)kl;
    }
    if (task != 0) {
        if (n != task && n != task + 1) {
            char msg[128];
            snprintf(msg, sizeof msg, "a %d-D task needs %d or %d joints, robot %s has %d", task, task, task + 1,
                     m.name, n);
            return fail(twist_arg != NULL ? "--twist" : "--velocity", msg, NULL);
        }
        if (k < 0) {
            k = n == task + 1 ? 3 : 0;
        }
        if ((n == task + 1 && k == 0) || (n == task && k != 0)) {
            char msg[128];
            snprintf(msg, sizeof msg, "with %d joints and a %d-D task %s", n, task,
                     n == task ? "no joint can be fixed (use 0)" : "one joint must be fixed (1..n)");
            return fail("--fixed-joint", msg, fixed_arg);
        }
    }

    kin_state_t ks;
    kin_error_t ke = kinematics_compute(&m, q, ref, &ks);
    if (ke != KIN_OK) {
        return fail("--q", kinematics_strerror(ke), q_arg);
    }
    sing_measures_t ms;
    sing_error_t se = singularity_measure(&m, &ks, k > 0 ? k : 0, &ms);
    if (se != SING_OK) {
        return fail("--fixed-joint", singularity_strerror(se), fixed_arg);
    }
    sing_thresholds_t th = singularity_default_thresholds();
    sing_class_t cls = singularity_classify(&ms, &th);

    real_t qdot[CHAIN_MAX_JOINTS];
    real_t det_sq = R_ZERO;
    sq_status_t st = SQ_OK;
    if (task != 0) {
        real_t v[6];
        for (int i = 0; i < task; i++) {
            v[i] = r_from_double(vd[i]);
        }
        st = square_jacobian_solve(&ks.J, task, k, R_ZERO, v, SQ_DET_MIN_DEFAULT, qdot, &det_sq);
        if (st == SQ_BAD_INPUT) {
            return fail(twist_arg != NULL ? "--twist" : "--velocity", square_solve_strerror(st), NULL);
        }
    }

    /* ---- output: everything validated, print the one object ---- */
    printf("{\n  \"robot\": ");
    print_json_string(m.name);
    printf(",\n  \"n_joints\": %d,\n  \"q\": ", n);
    print_real_vec(q, n);
    printf(",\n  \"ref\": \"%s\",\n  \"position\": ", ref == KIN_REF_TOOL ? "tool" : "wrist");
    print_real_vec(ks.tool.p.x, 3);
    printf(",\n  \"rotation\": [");
    for (int r = 0; r < 3; r++) {
        printf(r ? ", " : "");
        print_real_vec(ks.tool.R.m[r], 3);
    }
    printf("],\n  \"wrist_center\": ");
    if (ks.has_wrist) {
        print_real_vec(ks.wrist_center.x, 3);
    } else {
        printf("null");
    }
    printf(",\n  \"jacobian\": [");
    for (int r = 0; r < 6; r++) {
        printf(r ? ",\n               " : "");
        print_real_vec(ks.J.a[r], n);
    }
    /* the joint-space inertia (CRBA) with the rotors' reflected inertia and of the links alone */
    printf("],\n  \"mass_matrix_kgm2\": [");
    for (int w = 0; w < 2; w++) {
        rbd_mat_t M;
        rbd_mass_matrix(&m, &ks, w == 0, &M);
        if (w == 1) {
            printf("],\n  \"mass_matrix_links_kgm2\": [");
        }
        for (int r = 0; r < n; r++) {
            printf(r ? ",\n               " : "");
            print_real_vec(M.a[r], n);
        }
    }
    printf("],\n  \"manipulability\": ");
    print_num(r_to_double(ms.manipulability));
    printf(",\n  \"det_jw\": ");
    if (ms.has_decoupled) {
        printf("%.10g", r_to_double(ms.det_jw));
    } else {
        printf("null");
    }
    printf(",\n  \"singularity\": \"%s\",\n  \"within_limits\": %s,\n", singularity_class_name(cls),
           kinematics_within_limits(&m, q) ? "true" : "false");
    printf("  \"measures\": {\"task_dim\": %d, \"upper_arm\": ", ms.task_dim);
    print_num(r_to_double(ms.upper_arm));
    printf(", \"wrist\": ");
    print_num(r_to_double(ms.wrist));
    printf(", \"shoulder\": ");
    print_num(r_to_double(ms.shoulder));
    if (ms.has_upper) {
        printf(", \"sw_distance\": ");
        print_num(r_to_double(ms.sw_distance));
        printf(", \"sw_distance_min\": ");
        print_num(r_to_double(ms.sw_distance_min));
        printf(", \"sw_distance_max\": ");
        print_num(r_to_double(ms.sw_distance_max));
        printf(", \"sw_margin\": ");
        print_num(r_to_double(ms.sw_margin));
        printf(", \"sw_rate_q4\": ");
        print_num(r_to_double(ms.sw_rate_q4));
    }
    printf(", \"w_min\": ");
    print_num(r_to_double(th.w_min));
    printf("}");
    if (task != 0) {
        printf(",\n  \"fixed_joint\": %d,\n  \"det_square\": %.10g,\n  \"qdot\": ", k, r_to_double(det_sq));
        print_real_vec(qdot, n);
        printf(",\n  \"status\": \"%s\"", st == SQ_OK ? "ok" : "singular");
    }
    printf("\n}\n");
    return 0;
}
