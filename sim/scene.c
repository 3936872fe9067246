#include "scene.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"

void sim_debris_defaults(sim_debris_params_t *d)
{
    memset(d, 0, sizeof *d);
    d->seed = 1;
    d->n_boxes = 30;
    d->region_min_m[0] = 0.40, d->region_min_m[1] = -0.55;
    d->region_max_m[0] = 0.70, d->region_max_m[1] = 0.05;
    d->base_z_m = 0.0;
    d->size_min_m = 0.06;
    d->size_max_m = 0.16;
    d->density_kg_m3 = 400.0; /* light wood / packed cardboard */
    d->settle_s = 2.0;
    d->settle_v_max_m_s = 0.005;
}

enum { SEEN_SIZE = 1, SEEN_XYZ = 2, SEEN_RADIUS = 4, SEEN_LENGTH = 8, SEEN_DAMPING = 16 };

typedef struct {
    sim_scene_t *s;
    cfg_error_t *err;
    unsigned seen[SIM_MAX_OBJECTS];
    int scene_seen_robot;
} loader_t;

static int number(loader_t *L, const char *section, const char *key, const char *value, double *out)
{
    if (cfg_parse_double(value, out) != 0 || !isfinite(*out)) {
        cfg_error(L->err, section, key, "'%s' is not a number", value);
        return 0;
    }
    return 1;
}

static int vector(loader_t *L, const char *section, const char *key, const char *value, double *out, int n)
{
    if (cfg_parse_vector(value, out, n) != 0) {
        cfg_error(L->err, section, key, "'%s' is not %d numbers", value, n);
        return 0;
    }
    return 1;
}

static int positive(loader_t *L, const char *section, const char *key, const double *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!(v[i] > 0)) {
            cfg_error(L->err, section, key, "must be > 0");
            return 0;
        }
    }
    return 1;
}

static int object_key(loader_t *L, sim_shape_t shape, const char *section, const char *key, const char *value)
{
    sim_scene_t *s = L->s;
    int idx = -1;
    for (int i = 0; i < s->n_objects; i++) {
        if (strcmp(s->object[i].name, section) == 0) {
            idx = i;
            break;
        }
    }
    if (idx < 0) {
        if (s->n_objects >= SIM_MAX_OBJECTS) {
            cfg_error(L->err, section, key, "more than %d objects", SIM_MAX_OBJECTS);
            return 0;
        }
        idx = s->n_objects++;
        memset(&s->object[idx], 0, sizeof s->object[idx]);
        s->object[idx].shape = shape;
        snprintf(s->object[idx].name, sizeof s->object[idx].name, "%s", section);
    }
    sim_object_t *o = &s->object[idx];
    if (strcmp(key, "xyz_m") == 0) {
        L->seen[idx] |= SEEN_XYZ;
        return vector(L, section, key, value, o->xyz_m, 3);
    }
    if (strcmp(key, "rpy_rad") == 0 && shape != SIM_SHAPE_SPHERE) {
        return vector(L, section, key, value, o->rpy_rad, 3);
    }
    if (strcmp(key, "mass_kg") == 0) {
        if (!number(L, section, key, value, &o->mass_kg)) {
            return 0;
        }
        if (o->mass_kg < 0) {
            cfg_error(L->err, section, key, "must be >= 0 (0 = static)");
            return 0;
        }
        return 1;
    }
    if (strcmp(key, "contact_stiffness_n_m") == 0) {
        return number(L, section, key, value, &o->contact_stiffness_n_m) &&
               positive(L, section, key, &o->contact_stiffness_n_m, 1);
    }
    if (strcmp(key, "contact_damping_ns_m") == 0) {
        L->seen[idx] |= SEEN_DAMPING;
        if (!number(L, section, key, value, &o->contact_damping_ns_m)) {
            return 0;
        }
        if (o->contact_damping_ns_m < 0) {
            cfg_error(L->err, section, key, "must be >= 0");
            return 0;
        }
        return 1;
    }
    if (shape == SIM_SHAPE_BOX && strcmp(key, "size_m") == 0) {
        L->seen[idx] |= SEEN_SIZE | SEEN_RADIUS | SEEN_LENGTH;
        return vector(L, section, key, value, o->size_m, 3) && positive(L, section, key, o->size_m, 3);
    }
    if (shape != SIM_SHAPE_BOX && strcmp(key, "radius_m") == 0) {
        L->seen[idx] |= SEEN_RADIUS | SEEN_SIZE | (shape == SIM_SHAPE_SPHERE ? SEEN_LENGTH : 0);
        return number(L, section, key, value, &o->size_m[0]) && positive(L, section, key, o->size_m, 1);
    }
    if (shape == SIM_SHAPE_CYLINDER && strcmp(key, "length_m") == 0) {
        L->seen[idx] |= SEEN_LENGTH;
        return number(L, section, key, value, &o->size_m[1]) && positive(L, section, key, &o->size_m[1], 1);
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

static int path_value(loader_t *L, const char *section, const char *key, const char *value, char *dst)
{
    if (strlen(value) == 0 || strlen(value) >= SIM_PATH_LEN) {
        cfg_error(L->err, section, key, "must be a path of 1..%d characters", SIM_PATH_LEN - 1);
        return 0;
    }
    snprintf(dst, SIM_PATH_LEN, "%s", value);
    return 1;
}

static int debris_key(loader_t *L, const char *section, const char *key, const char *value)
{
    sim_debris_params_t *d = &L->s->debris;
    d->enabled = 1;
    if (strcmp(key, "seed") == 0 || strcmp(key, "n_boxes") == 0) {
        long v;
        if (cfg_parse_int(value, &v) != 0 || v < 0 || (strcmp(key, "n_boxes") == 0 && v > SIM_MAX_OBJECTS)) {
            cfg_error(L->err, section, key, "'%s' is not an integer in range", value);
            return 0;
        }
        if (key[0] == 's') {
            d->seed = (uint64_t)v;
        } else {
            d->n_boxes = (int)v;
        }
        return 1;
    }
    if (strcmp(key, "region_min_m") == 0) {
        return vector(L, section, key, value, d->region_min_m, 2);
    }
    if (strcmp(key, "region_max_m") == 0) {
        return vector(L, section, key, value, d->region_max_m, 2);
    }
    static const char *const names[] = {"base_z_m", "size_min_m", "size_max_m", "density_kg_m3", "settle_s",
                                        "settle_v_max_m_s"};
    double *dst[] = {&d->base_z_m, &d->size_min_m, &d->size_max_m, &d->density_kg_m3, &d->settle_s,
                     &d->settle_v_max_m_s};
    for (int k = 0; k < 6; k++) {
        if (strcmp(key, names[k]) == 0) {
            if (!number(L, section, key, value, dst[k])) {
                return 0;
            }
            if (k > 0 && !(*dst[k] > 0)) {
                cfg_error(L->err, section, key, "must be > 0");
                return 0;
            }
            return 1;
        }
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    if (strcmp(section, "scene") == 0) {
        if (strcmp(key, "robot") == 0) {
            L->scene_seen_robot = 1;
            return path_value(L, section, key, value, L->s->robot_file);
        }
        if (strcmp(key, "sim") == 0) {
            return path_value(L, section, key, value, L->s->sim_file);
        }
        if (strcmp(key, "ground") == 0) {
            bool b;
            if (cfg_parse_bool(value, &b) != 0) {
                cfg_error(L->err, section, key, "'%s' is not a boolean", value);
                return 0;
            }
            L->s->ground = b;
            return 1;
        }
        if (strcmp(key, "ground_z_m") == 0) {
            return number(L, section, key, value, &L->s->ground_z_m);
        }
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (strcmp(section, "debris") == 0) {
        return debris_key(L, section, key, value);
    }
    if (cfg_section_index(section, "box", SIM_MAX_OBJECTS) > 0) {
        return object_key(L, SIM_SHAPE_BOX, section, key, value);
    }
    if (cfg_section_index(section, "cylinder", SIM_MAX_OBJECTS) > 0) {
        return object_key(L, SIM_SHAPE_CYLINDER, section, key, value);
    }
    if (cfg_section_index(section, "sphere", SIM_MAX_OBJECTS) > 0) {
        return object_key(L, SIM_SHAPE_SPHERE, section, key, value);
    }
    cfg_error(L->err, section, key, "unknown section");
    return 0;
}

int sim_scene_load(const char *path, sim_scene_t *s, char *err, size_t errlen)
{
    cfg_error_t e;
    loader_t L;
    memset(s, 0, sizeof *s);
    memset(&L, 0, sizeof L);
    sim_debris_defaults(&s->debris);
    cfg_error_init(&e, path, err, errlen);
    L.s = s;
    L.err = &e;
    int ret = cfg_ini_parse_file(path, handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    if (!L.scene_seen_robot) {
        cfg_error(&e, "scene", "robot", "missing");
    }
    for (int i = 0; i < s->n_objects && !e.failed; i++) {
        unsigned need = SEEN_SIZE | SEEN_XYZ | SEEN_RADIUS | SEEN_LENGTH;
        if ((L.seen[i] & need) != need) {
            cfg_error(&e, s->object[i].name, (L.seen[i] & SEEN_XYZ) ? "size_m/radius_m/length_m" : "xyz_m",
                      "missing");
        } else if ((L.seen[i] & SEEN_DAMPING) && !(s->object[i].contact_stiffness_n_m > 0)) {
            cfg_error(&e, s->object[i].name, "contact_damping_ns_m", "needs contact_stiffness_n_m");
        }
    }
    const sim_debris_params_t *d = &s->debris;
    if (!e.failed && d->enabled &&
        (d->size_min_m > d->size_max_m || d->region_min_m[0] >= d->region_max_m[0] ||
         d->region_min_m[1] >= d->region_max_m[1])) {
        cfg_error(&e, "debris", "region_min_m", "need region_min < region_max and size_min <= size_max");
    }
    if (e.failed) {
        (void)cfg_error_finish(&e, 0);
        return -1;
    }
    return 0;
}
