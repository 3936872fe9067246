#include "scene_obstacles.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

#include <stdio.h>

#include "cfg_parse.h"

typedef struct {
    cfg_error_t *err;
    scene_obstacle_t obj[SCENE_OBSTACLES_MAX];
    double mass_kg[SCENE_OBSTACLES_MAX];
    int used[SCENE_OBSTACLES_MAX];
    int shape_of[SCENE_OBSTACLES_MAX];
} loader_t;

/* The object slot of section "boxN" / "cylinderN" / "sphereN" (slots are per file, in the order met). */
static int slot_of(const char *section, int *shape)
{
    static const char *prefix[3] = {"box", "cylinder", "sphere"};
    for (int s = 0; s < 3; s++) {
        int n = cfg_section_index(section, prefix[s], SCENE_OBSTACLES_MAX);
        if (n > 0) {
            *shape = s;
            return s * SCENE_OBSTACLES_MAX + n - 1;
        }
    }
    return -1;
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    int shape = -1;
    int slot = slot_of(section, &shape);
    if (slot < 0) {
        return 1; /* [scene], [debris]: the simulator's */
    }
    /* up to SCENE_OBSTACLES_MAX objects in all: slots fold into the table by first use */
    int k = -1;
    for (int i = 0; i < SCENE_OBSTACLES_MAX; i++) {
        if (L->used[i] == slot + 1) {
            k = i;
            break;
        }
        if (L->used[i] == 0) {
            L->used[i] = slot + 1;
            L->shape_of[i] = shape;
            L->obj[i].shape = shape == 0 ? 0 : (shape == 1 ? 1 : 2);
            k = i;
            break;
        }
    }
    if (k < 0) {
        cfg_error(L->err, section, key, "more than %d objects", SCENE_OBSTACLES_MAX);
        return 0;
    }
    scene_obstacle_t *o = &L->obj[k];
    if (strcmp(key, "xyz_m") == 0) {
        if (cfg_parse_vector(value, o->xyz_m, 3) != 0) {
            cfg_error(L->err, section, key, "need 3 numbers x, y, z (m)");
            return 0;
        }
        return 1;
    }
    if (strcmp(key, "rpy_rad") == 0 && shape != 2) {
        if (cfg_parse_vector(value, o->rpy_rad, 3) != 0) {
            cfg_error(L->err, section, key, "need 3 numbers roll, pitch, yaw (rad)");
            return 0;
        }
        return 1;
    }
    if (strcmp(key, "mass_kg") == 0) {
        if (cfg_parse_double(value, &L->mass_kg[k]) != 0 || L->mass_kg[k] < 0) {
            cfg_error(L->err, section, key, "need a mass >= 0 (kg)");
            return 0;
        }
        return 1;
    }
    if (strcmp(key, "contact_stiffness_n_m") == 0 || strcmp(key, "contact_damping_ns_m") == 0) {
        /* the simulator's contact compliance (sim/scene.h): checked, not the controller's to know */
        double v;
        bool stiff = key[8] == 's';
        if (cfg_parse_double(value, &v) != 0 || !(stiff ? v > 0 : v >= 0) || !isfinite(v)) {
            cfg_error(L->err, section, key, stiff ? "need a stiffness > 0 (N/m)" : "need a damping >= 0 (N*s/m)");
            return 0;
        }
        return 1;
    }
    if (shape == 0 && strcmp(key, "size_m") == 0) {
        if (cfg_parse_vector(value, o->size_m, 3) != 0) {
            cfg_error(L->err, section, key, "need 3 edge lengths (m)");
            return 0;
        }
        return 1;
    }
    if (shape != 0 && strcmp(key, "radius_m") == 0) {
        if (cfg_parse_double(value, &o->size_m[0]) != 0) {
            cfg_error(L->err, section, key, "need a radius (m)");
            return 0;
        }
        return 1;
    }
    if (shape == 1 && strcmp(key, "length_m") == 0) {
        if (cfg_parse_double(value, &o->size_m[1]) != 0) {
            cfg_error(L->err, section, key, "need a length (m)");
            return 0;
        }
        return 1;
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

int scene_obstacles_load(const char *path, scene_obstacle_t *out, int max, char *err, size_t errlen)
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
    int n = 0;
    for (int i = 0; i < SCENE_OBSTACLES_MAX && L.used[i] != 0; i++) {
        if (L.mass_kg[i] > 0) {
            continue;
        }
        if (n >= max) {
            snprintf(err, errlen, "%s: more than %d static objects", path, max);
            return -1;
        }
        out[n++] = L.obj[i];
    }
    return n;
}
