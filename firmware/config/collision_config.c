#include "collision_config.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"

#define COORD_MAX_M 5.0
#define RADIUS_MAX_M 1.0
#define SIZE_MAX_M 5.0
#define LENGTH_MIN_M 1e-3

/* Keys of a [shapeN] section, in the order of the bits in seen. */
enum { K_LINK = 0, K_TYPE, K_CENTER, K_P0, K_P1, K_RADIUS, K_SIZE, K_RPY, N_SHAPE_KEYS };
static const char *const shape_keys[N_SHAPE_KEYS] = {"link",     "type",   "center_m", "p0_m",
                                                     "p1_m",     "radius_m", "size_m", "rpy_rad"};
/* which keys each type needs (required) and allows */
static const unsigned type_required[4] = {
    [COLL_SPHERE] = 1u << K_LINK | 1u << K_TYPE | 1u << K_CENTER | 1u << K_RADIUS,
    [COLL_CAPSULE] = 1u << K_LINK | 1u << K_TYPE | 1u << K_P0 | 1u << K_P1 | 1u << K_RADIUS,
    [COLL_BOX] = 1u << K_LINK | 1u << K_TYPE | 1u << K_CENTER | 1u << K_SIZE,
    [COLL_CYLINDER] = 1u << K_LINK | 1u << K_TYPE | 1u << K_P0 | 1u << K_P1 | 1u << K_RADIUS,
};
static const unsigned type_optional[4] = {[COLL_BOX] = 1u << K_RPY};
static const char *const type_names[4] = {"sphere", "capsule", "box", "cylinder"};

typedef struct {
    unsigned seen;
    int line[N_SHAPE_KEYS];
    long link;
    int type;
    double center[3], p0[3], p1[3], radius, size[3], rpy[3];
} shape_raw_t;

typedef struct {
    cfg_error_t *err;
    char robot[CHAIN_NAME_LEN];
    long n_joints;
    double influence;
    unsigned coll_seen; /* bits: robot, n_joints, influence_radius_m */
    int max_index;
    shape_raw_t shape[COLL_MAX_SHAPES];
} loader_t;

static int bad(loader_t *L, const char *section, const char *key, const char *value, const char *what)
{
    cfg_error(L->err, section, key, "'%s' is not %s", value, what);
    return 0;
}

static int handle_collision(loader_t *L, const char *section, const char *key, const char *value)
{
    static const char *const keys[] = {"robot", "n_joints", "influence_radius_m"};
    int k;
    for (k = 0; k < 3; k++) {
        if (strcmp(key, keys[k]) == 0) {
            break;
        }
    }
    if (k == 3) {
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (L->coll_seen & (1u << k)) {
        cfg_error(L->err, section, key, "given twice");
        return 0;
    }
    L->coll_seen |= 1u << k;
    if (k == 0) {
        size_t n = strlen(value);
        if (n < 1 || n >= CHAIN_NAME_LEN) {
            cfg_error(L->err, section, key, "must be 1..%d characters", CHAIN_NAME_LEN - 1);
            return 0;
        }
        memcpy(L->robot, value, n + 1);
        return 1;
    }
    if (k == 1) {
        if (cfg_parse_int(value, &L->n_joints) != 0 || L->n_joints < 1 || L->n_joints > CHAIN_MAX_JOINTS) {
            cfg_error(L->err, section, key, "'%s' is not an integer in 1..%d", value, CHAIN_MAX_JOINTS);
            return 0;
        }
        return 1;
    }
    if (cfg_parse_double(value, &L->influence) != 0 || !(L->influence > 0 && L->influence <= 1.0)) {
        return bad(L, section, key, value, "a number in (0, 1] m");
    }
    return 1;
}

static int vec_in(const double *v, int n, double lo, double hi)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i]) || v[i] < lo || v[i] > hi) {
            return 0;
        }
    }
    return 1;
}

static int handle_shape(loader_t *L, int idx, const char *section, const char *key, const char *value)
{
    shape_raw_t *s = &L->shape[idx - 1];
    int k;
    for (k = 0; k < N_SHAPE_KEYS; k++) {
        if (strcmp(key, shape_keys[k]) == 0) {
            break;
        }
    }
    if (k == N_SHAPE_KEYS) {
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (s->seen & (1u << k)) {
        cfg_error(L->err, section, key, "given twice");
        return 0;
    }
    s->seen |= 1u << k;
    if (idx > L->max_index) {
        L->max_index = idx;
    }
    switch (k) {
    case K_LINK:
        if (cfg_parse_int(value, &s->link) != 0 || s->link < 0 || s->link > CHAIN_MAX_JOINTS) {
            cfg_error(L->err, section, key, "'%s' is not an integer in 0..%d", value, CHAIN_MAX_JOINTS);
            return 0;
        }
        return 1;
    case K_TYPE:
        for (int t = 0; t < 4; t++) {
            if (strcmp(value, type_names[t]) == 0) {
                s->type = t;
                return 1;
            }
        }
        cfg_error(L->err, section, key, "'%s' is not one of sphere, capsule, box, cylinder", value);
        return 0;
    case K_CENTER:
    case K_P0:
    case K_P1: {
        double *v = k == K_CENTER ? s->center : (k == K_P0 ? s->p0 : s->p1);
        if (cfg_parse_vector(value, v, 3) != 0 || !vec_in(v, 3, -COORD_MAX_M, COORD_MAX_M)) {
            return bad(L, section, key, value, "3 numbers x, y, z within +-5 m");
        }
        return 1;
    }
    case K_RADIUS:
        if (cfg_parse_double(value, &s->radius) != 0 || !(s->radius > 0 && s->radius <= RADIUS_MAX_M)) {
            return bad(L, section, key, value, "a number in (0, 1] m");
        }
        return 1;
    case K_SIZE:
        if (cfg_parse_vector(value, s->size, 3) != 0 || !vec_in(s->size, 3, 1e-9, SIZE_MAX_M)) {
            return bad(L, section, key, value, "3 edge lengths in (0, 5] m");
        }
        return 1;
    default: /* K_RPY */
        if (cfg_parse_vector(value, s->rpy, 3) != 0 || !vec_in(s->rpy, 3, -2 * M_PI, 2 * M_PI)) {
            return bad(L, section, key, value, "3 angles roll, pitch, yaw within +-2 pi rad");
        }
        return 1;
    }
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 0;
    }
    if (strcmp(section, "collision") == 0) {
        return handle_collision(L, section, key, value);
    }
    int idx = cfg_section_index(section, "shape", COLL_MAX_SHAPES);
    if (idx > 0) {
        return handle_shape(L, idx, section, key, value);
    }
    cfg_error(L->err, section, key, "unknown section (expected [collision] or [shape1..%d])", COLL_MAX_SHAPES);
    return 0;
}

void coll_rpy_to_R(const double rpy[3], double R[9])
{
    double cr = cos(rpy[0]), sr = sin(rpy[0]), cp = cos(rpy[1]), sp = sin(rpy[1]), cy = cos(rpy[2]), sy = sin(rpy[2]);
    R[0] = cy * cp, R[1] = cy * sp * sr - sy * cr, R[2] = cy * sp * cr + sy * sr;
    R[3] = sy * cp, R[4] = sy * sp * sr + cy * cr, R[5] = sy * sp * cr - cy * sr;
    R[6] = -sp, R[7] = cp * sr, R[8] = cp * cr;
}

static void identity9(double R[9])
{
    memset(R, 0, sizeof(double) * 9);
    R[0] = R[4] = R[8] = 1.0;
}

static int finish(loader_t *L, cfg_error_t *e, coll_model_t *c)
{
    static const char *const ckeys[] = {"robot", "n_joints", "influence_radius_m"};
    for (int k = 0; k < 3; k++) {
        if (!(L->coll_seen & (1u << k))) {
            cfg_error(e, "collision", ckeys[k], "missing");
            return cfg_error_finish(e, 0);
        }
    }
    if (L->max_index < 1) {
        cfg_error(e, "shape1", "", "no [shapeN] section: a collision model needs at least one shape");
        return cfg_error_finish(e, 0);
    }
    memset(c, 0, sizeof *c);
    memcpy(c->robot, L->robot, sizeof c->robot);
    c->n_joints = (int)L->n_joints;
    c->influence_radius_m = L->influence;
    for (int i = 0; i < L->max_index; i++) {
        const shape_raw_t *s = &L->shape[i];
        char sec[16];
        snprintf(sec, sizeof sec, "shape%d", i + 1);
        if (s->seen == 0) {
            cfg_error(e, sec, "", "missing (shapes are numbered 1..%d without gaps)", L->max_index);
            return cfg_error_finish(e, 0);
        }
        if (!(s->seen & (1u << K_TYPE))) {
            cfg_error(e, sec, "type", "missing");
            return cfg_error_finish(e, 0);
        }
        unsigned req = type_required[s->type], allowed = req | type_optional[s->type];
        for (int k = 0; k < N_SHAPE_KEYS; k++) {
            if ((req & (1u << k)) && !(s->seen & (1u << k))) {
                cfg_error(e, sec, shape_keys[k], "missing (a %s needs it)", type_names[s->type]);
                return cfg_error_finish(e, 0);
            }
            if ((s->seen & (1u << k)) && !(allowed & (1u << k))) {
                cfg_error(e, sec, shape_keys[k], "does not belong to a %s", type_names[s->type]);
                return cfg_error_finish(e, 0);
            }
        }
        if (s->link > L->n_joints) {
            cfg_error(e, sec, "link", "%ld is beyond n_joints = %ld", s->link, L->n_joints);
            return cfg_error_finish(e, 0);
        }
        coll_shape_t *o = &c->shape[i];
        o->type = (coll_type_t)s->type;
        o->link = (int)s->link;
        o->radius_m = s->radius;
        identity9(o->R);
        snprintf(o->name, sizeof o->name, "%s", sec);
        if (s->type == COLL_SPHERE || s->type == COLL_BOX) {
            memcpy(o->p0_m, s->center, sizeof o->p0_m);
        } else {
            memcpy(o->p0_m, s->p0, sizeof o->p0_m);
            memcpy(o->p1_m, s->p1, sizeof o->p1_m);
            double len = sqrt(pow(s->p1[0] - s->p0[0], 2) + pow(s->p1[1] - s->p0[1], 2) + pow(s->p1[2] - s->p0[2], 2));
            if (!(len >= LENGTH_MIN_M)) {
                cfg_error(e, sec, "p1_m", "the %s's axis is %.6f m long (at least 0.001 m; use a sphere)",
                          type_names[s->type], len);
                return cfg_error_finish(e, 0);
            }
        }
        if (s->type == COLL_BOX) {
            for (int k = 0; k < 3; k++) {
                o->half_m[k] = 0.5 * s->size[k];
            }
            coll_rpy_to_R(s->rpy, o->R);
        }
    }
    c->n_shapes = L->max_index;
    return 0;
}

int collision_config_load(const char *path, coll_model_t *c, char *err, size_t errlen)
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
    return finish(&L, &e, c) == 0 ? 0 : -1;
}

int collision_config_parse_string(const char *text, const char *name, coll_model_t *c, char *err, size_t errlen)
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
    return finish(&L, &e, c) == 0 ? 0 : -1;
}

int collision_config_check(const coll_model_t *c, const chain_model_t *m, char *err, size_t errlen)
{
    if (strcmp(c->robot, m->name) != 0) {
        snprintf(err, errlen, "collision model is for robot '%s', the chain is '%s'", c->robot, m->name);
        return -1;
    }
    if (c->n_joints != m->n_joints) {
        snprintf(err, errlen, "collision model has n_joints = %d, the chain %d", c->n_joints, m->n_joints);
        return -1;
    }
    return 0;
}

int coll_obstacle_make(int shape, const double xyz_m[3], const double R[9], const double size_m[3], coll_shape_t *out)
{
    if (out == NULL || xyz_m == NULL || R == NULL || size_m == NULL || !vec_in(xyz_m, 3, -1e3, 1e3) ||
        !vec_in(R, 9, -1.0 - 1e-9, 1.0 + 1e-9)) {
        return -1;
    }
    memset(out, 0, sizeof *out);
    out->link = -1;
    memcpy(out->p0_m, xyz_m, sizeof out->p0_m);
    identity9(out->R);
    switch (shape) {
    case 0: /* box */
        if (!vec_in(size_m, 3, 1e-9, 100.0)) {
            return -1;
        }
        out->type = COLL_BOX;
        for (int k = 0; k < 3; k++) {
            out->half_m[k] = 0.5 * size_m[k];
        }
        memcpy(out->R, R, sizeof out->R);
        return 0;
    case 1: /* cylinder along the local z */
        if (!vec_in(size_m, 2, 1e-9, 100.0)) {
            return -1;
        }
        out->type = COLL_CYLINDER;
        out->radius_m = size_m[0];
        for (int k = 0; k < 3; k++) {
            double ax = R[3 * k + 2] * 0.5 * size_m[1];
            out->p0_m[k] = xyz_m[k] - ax;
            out->p1_m[k] = xyz_m[k] + ax;
        }
        return 0;
    case 2: /* sphere */
        if (!vec_in(size_m, 1, 1e-9, 100.0)) {
            return -1;
        }
        out->type = COLL_SPHERE;
        out->radius_m = size_m[0];
        return 0;
    default:
        return -1;
    }
}

void coll_rpy_to_quat(const double rpy_rad[3], double q[4])
{
    double cr = cos(rpy_rad[0] / 2), sr = sin(rpy_rad[0] / 2);
    double cp = cos(rpy_rad[1] / 2), sp = sin(rpy_rad[1] / 2);
    double cy = cos(rpy_rad[2] / 2), sy = sin(rpy_rad[2] / 2);
    q[0] = cr * cp * cy + sr * sp * sy;
    q[1] = sr * cp * cy - cr * sp * sy;
    q[2] = cr * sp * cy + sr * cp * sy;
    q[3] = cr * cp * sy - sr * sp * cy;
}
