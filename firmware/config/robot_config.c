#include "robot_config.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"
#include "chain_model.h"
#include "scalar_conv.h"

/* Keys of a [jointN] section, in the order of the bits in seen_mask. */
static const char *const joint_keys[] = {
    "a_m",        "alpha_rad",   "d_m",          "theta_offset_rad", "q_min_rad",          "q_max_rad",
    "qd_max_rad_s", "qdd_max_rad_s2", "tau_max_nm", "mass_kg",          "com_m",              "inertia_kgm2",
    "rotor_inertia_kgm2", "home_rad",
};
#define N_JOINT_KEYS (int)(sizeof joint_keys / sizeof joint_keys[0])
#define JOINT_OPTIONAL_MASK (1u << 3) /* theta_offset_rad */

static const char *const foreign_prefixes[] = {"bus", "puck", "transmission", "servo", "sim", "pelvis", "torso"};

typedef struct {
    double a, alpha, d, theta, qmin, qmax, qdmax, qddmax, taumax, mass, com[3], inertia[6], rotor, home;
} joint_raw_t;

typedef struct {
    cfg_error_t *err;
    char name[CHAIN_NAME_LEN];
    long n_joints;
    double gravity[3];
    long wrist;
    double base_xyz[3], base_rpy[3];
    double tool[4]; /* a, alpha, d, theta */
    unsigned robot_seen, base_seen, tool_seen;
    unsigned joint_seen[CHAIN_MAX_JOINTS];
    joint_raw_t joint[CHAIN_MAX_JOINTS];
} loader_t;

static int bad_number(loader_t *L, const char *section, const char *key, const char *value, const char *what)
{
    cfg_error(L->err, section, key, "'%s' is not %s", value, what);
    return 0;
}

static int handle_joint(loader_t *L, int idx, const char *section, const char *key, const char *value)
{
    joint_raw_t *j = &L->joint[idx - 1];
    int k;
    for (k = 0; k < N_JOINT_KEYS; k++) {
        if (strcmp(key, joint_keys[k]) == 0) {
            break;
        }
    }
    if (k == N_JOINT_KEYS) {
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (L->joint_seen[idx - 1] & (1u << k)) {
        cfg_error(L->err, section, key, "given twice");
        return 0;
    }
    L->joint_seen[idx - 1] |= 1u << k;
    double *scalars[] = {&j->a,     &j->alpha, &j->d,    &j->theta, &j->qmin, &j->qmax, &j->qdmax,
                         &j->qddmax, &j->taumax, &j->mass, NULL,      NULL,      &j->rotor, &j->home};
    if (scalars[k]) {
        if (cfg_parse_double(value, scalars[k]) != 0) {
            return bad_number(L, section, key, value, "a number");
        }
        return 1;
    }
    if (k == 10) {
        return cfg_parse_vector(value, j->com, 3) == 0 ? 1 : bad_number(L, section, key, value, "3 numbers x, y, z");
    }
    return cfg_parse_vector(value, j->inertia, 6) == 0
               ? 1
               : bad_number(L, section, key, value, "6 numbers Ixx, Iyy, Izz, Ixy, Ixz, Iyz");
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1; /* keep only the first error */
    }
    if (strcmp(section, "robot") == 0) {
        if (strcmp(key, "name") == 0) {
            if (strlen(value) == 0 || strlen(value) >= CHAIN_NAME_LEN) {
                cfg_error(L->err, section, key, "must be 1..%d characters", CHAIN_NAME_LEN - 1);
                return 0;
            }
            snprintf(L->name, sizeof L->name, "%s", value);
            L->robot_seen |= 1;
        } else if (strcmp(key, "n_joints") == 0) {
            if (cfg_parse_int(value, &L->n_joints) != 0 || L->n_joints < 1 || L->n_joints > CHAIN_MAX_JOINTS) {
                cfg_error(L->err, section, key, "'%s' is not an integer in 1..%d", value, CHAIN_MAX_JOINTS);
                return 0;
            }
            L->robot_seen |= 2;
        } else if (strcmp(key, "gravity_m_s2") == 0) {
            if (cfg_parse_vector(value, L->gravity, 3) != 0) {
                return bad_number(L, section, key, value, "3 numbers x, y, z");
            }
            L->robot_seen |= 4;
        } else if (strcmp(key, "wrist_center_frame") == 0) {
            if (cfg_parse_int(value, &L->wrist) != 0) {
                return bad_number(L, section, key, value, "an integer");
            }
            L->robot_seen |= 8;
        } else {
            cfg_error(L->err, section, key, "unknown key");
            return 0;
        }
        return 1;
    }
    if (strcmp(section, "base") == 0) {
        if (strcmp(key, "xyz_m") == 0) {
            L->base_seen |= 1;
            return cfg_parse_vector(value, L->base_xyz, 3) == 0 ? 1
                                                                 : bad_number(L, section, key, value, "3 numbers");
        }
        if (strcmp(key, "rpy_rad") == 0) {
            L->base_seen |= 2;
            return cfg_parse_vector(value, L->base_rpy, 3) == 0 ? 1
                                                                 : bad_number(L, section, key, value, "3 numbers");
        }
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (strcmp(section, "tool") == 0) {
        static const char *const tk[] = {"a_m", "alpha_rad", "d_m", "theta_rad"};
        for (int k = 0; k < 4; k++) {
            if (strcmp(key, tk[k]) == 0) {
                L->tool_seen |= 1u << k;
                return cfg_parse_double(value, &L->tool[k]) == 0 ? 1 : bad_number(L, section, key, value, "a number");
            }
        }
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    int idx = cfg_section_index(section, "joint", CHAIN_MAX_JOINTS);
    if (idx > 0) {
        return handle_joint(L, idx, section, key, value);
    }
    for (unsigned k = 0; k < sizeof foreign_prefixes / sizeof foreign_prefixes[0]; k++) {
        if (strncmp(section, foreign_prefixes[k], strlen(foreign_prefixes[k])) == 0) {
            return 1;
        }
    }
    cfg_error(L->err, section, key, "unknown section");
    return 0;
}

frame_t robot_config_frame_xyz_rpy(const double xyz[3], const double rpy[3])
{
    double cr = cos(rpy[0]), sr = sin(rpy[0]);
    double cp = cos(rpy[1]), sp = sin(rpy[1]);
    double cy = cos(rpy[2]), sy = sin(rpy[2]);
    double R[3][3] = {
        {cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr},
        {sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr},
        {-sp, cp * sr, cp * cr},
    };
    frame_t f;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            f.R.m[i][j] = r_from_double(R[i][j]);
        }
        f.p.x[i] = r_from_double(xyz[i]);
    }
    return f;
}

/* The fixed DH link Rz(θ)·Tz(d)·Tx(a)·Rx(α) as a frame. */
static frame_t dh_frame(double a, double alpha, double d, double theta)
{
    double ct = cos(theta), st = sin(theta), ca = cos(alpha), sa = sin(alpha);
    double R[3][3] = {{ct, -st * ca, st * sa}, {st, ct * ca, -ct * sa}, {0, sa, ca}};
    double p[3] = {a * ct, a * st, d};
    frame_t f;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            f.R.m[i][j] = r_from_double(R[i][j]);
        }
        f.p.x[i] = r_from_double(p[i]);
    }
    return f;
}

static int finish_load(const loader_t *L, cfg_error_t *e, chain_model_t *m);

int robot_config_load(const char *path, chain_model_t *m, char *err, size_t errlen)
{
    loader_t L;
    cfg_error_t e;
    memset(&L, 0, sizeof L);
    cfg_error_init(&e, path, err, errlen);
    L.err = &e;
    int ret = cfg_ini_parse_file(path, handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    return finish_load(&L, &e, m);
}

int robot_config_parse_string(const char *text, const char *name, chain_model_t *m, char *err, size_t errlen)
{
    loader_t L;
    cfg_error_t e;
    memset(&L, 0, sizeof L);
    cfg_error_init(&e, name, err, errlen);
    L.err = &e;
    int ret = cfg_ini_parse_string(text, handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    return finish_load(&L, &e, m);
}

static int finish_load(const loader_t *L, cfg_error_t *e, chain_model_t *m)
{
    static const char *const robot_keys[] = {"name", "n_joints", "gravity_m_s2", "wrist_center_frame"};
    for (int k = 0; k < 4; k++) {
        if (!(L->robot_seen & (1u << k))) {
            cfg_error(e, "robot", robot_keys[k], "missing");
            return cfg_error_finish(e, 0);
        }
    }
    if (L->base_seen != 3) {
        cfg_error(e, "base", (L->base_seen & 1) ? "rpy_rad" : "xyz_m", "missing");
        return cfg_error_finish(e, 0);
    }
    if (L->tool_seen != 15) {
        cfg_error(e, "tool", "a_m, alpha_rad, d_m, theta_rad", "missing (all four are required)");
        return cfg_error_finish(e, 0);
    }
    for (int i = 0; i < L->n_joints; i++) {
        unsigned need = ((1u << N_JOINT_KEYS) - 1u) & ~JOINT_OPTIONAL_MASK;
        unsigned missing = need & ~L->joint_seen[i];
        if (missing) {
            char sec[24];
            snprintf(sec, sizeof sec, "joint%d", i + 1);
            int k = 0;
            while (!(missing & (1u << k))) {
                k++;
            }
            cfg_error(e, sec, joint_keys[k], "missing");
            return cfg_error_finish(e, 0);
        }
    }
    for (int i = (int)L->n_joints; i < CHAIN_MAX_JOINTS; i++) {
        if (L->joint_seen[i]) {
            char sec[24];
            snprintf(sec, sizeof sec, "joint%d", i + 1);
            cfg_error(e, sec, "", "section beyond n_joints = %ld", L->n_joints);
            return cfg_error_finish(e, 0);
        }
    }

    memset(m, 0, sizeof *m);
    snprintf(m->name, sizeof m->name, "%s", L->name);
    m->n_joints = (int)L->n_joints;
    m->wrist_center_frame = (int)L->wrist;
    for (int k = 0; k < 3; k++) {
        m->gravity_m_s2.x[k] = r_from_double(L->gravity[k]);
    }
    m->base = robot_config_frame_xyz_rpy(L->base_xyz, L->base_rpy);
    m->tool = dh_frame(L->tool[0], L->tool[1], L->tool[2], L->tool[3]);
    for (int i = 0; i < m->n_joints; i++) {
        const joint_raw_t *j = &L->joint[i];
        chain_joint_t *o = &m->joint[i];
        o->a_m = r_from_double(j->a);
        o->alpha_rad = r_from_double(j->alpha);
        o->d_m = r_from_double(j->d);
        o->theta_offset_rad = r_from_double(j->theta);
        o->q_min_rad = r_from_double(j->qmin);
        o->q_max_rad = r_from_double(j->qmax);
        o->qd_max_rad_s = r_from_double(j->qdmax);
        o->qdd_max_rad_s2 = r_from_double(j->qddmax);
        o->tau_max_nm = r_from_double(j->taumax);
        o->mass_kg = r_from_double(j->mass);
        for (int k = 0; k < 3; k++) {
            o->com_m.x[k] = r_from_double(j->com[k]);
        }
        for (int k = 0; k < 6; k++) {
            o->inertia_kgm2[k] = r_from_double(j->inertia[k]);
        }
        o->rotor_inertia_kgm2 = r_from_double(j->rotor);
        o->home_rad = r_from_double(j->home);
    }
    chain_error_where_t where;
    chain_error_t ce = chain_validate(m, &where);
    if (ce != CHAIN_OK) {
        char sec[24];
        if (where.joint > 0) {
            snprintf(sec, sizeof sec, "joint%d", where.joint);
        } else {
            snprintf(sec, sizeof sec, "robot");
        }
        cfg_error(e, sec, where.field, "%s", chain_strerror(ce));
        return cfg_error_finish(e, 0);
    }
    return 0;
}
