#include "body_config.h"

#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"
#include "scalar_conv.h"

typedef enum { K_NUM, K_VEC3, K_INT } kind_t;

typedef struct {
    const char *section;
    const char *key;
    kind_t kind;
    void *dst; /* double, double[3] or long */
} body_key_t;

#define MAX_KEYS 24

typedef struct {
    cfg_error_t *err;
    const body_key_t *keys;
    int n_keys;
    unsigned char seen[MAX_KEYS];
} loader_t;

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    int known_section = 0;
    for (int i = 0; i < L->n_keys; i++) {
        const body_key_t *k = &L->keys[i];
        if (strcmp(section, k->section) != 0) {
            continue;
        }
        known_section = 1;
        if (strcmp(key, k->key) != 0) {
            continue;
        }
        if (L->seen[i]) {
            cfg_error(L->err, section, key, "given twice");
            return 0;
        }
        L->seen[i] = 1;
        int ok;
        if (k->kind == K_NUM) {
            ok = cfg_parse_double(value, k->dst) == 0;
        } else if (k->kind == K_VEC3) {
            ok = cfg_parse_vector(value, k->dst, 3) == 0;
        } else {
            ok = cfg_parse_int(value, k->dst) == 0;
        }
        if (!ok) {
            cfg_error(L->err, section, key, "'%s' is not %s", value,
                      k->kind == K_NUM ? "a number" : (k->kind == K_VEC3 ? "3 numbers x, y, z" : "an integer"));
            return 0;
        }
        return 1;
    }
    cfg_error(L->err, section, key, known_section ? "unknown key" : "unknown section");
    return 0;
}

/* Parses path against the key table; every key is required. */
static int load_table(const char *path, const body_key_t *keys, int n, cfg_error_t *e)
{
    loader_t L;
    memset(&L, 0, sizeof L);
    L.err = e;
    L.keys = keys;
    L.n_keys = n;
    int ret = cfg_ini_parse_file(path, handler, &L, e);
    if (cfg_error_finish(e, ret) != 0) {
        return -1;
    }
    for (int i = 0; i < n; i++) {
        if (!L.seen[i]) {
            cfg_error(e, keys[i].section, keys[i].key, "missing");
            return cfg_error_finish(e, 0);
        }
    }
    return 0;
}

int body_config_load(const char *path, wb_body_t *b, char *err, size_t errlen)
{
    double shoulder[3], legs[7], pel[12];
    const body_key_t keys[] = {
        {"torso", "waist_to_shoulder_m", K_VEC3, shoulder},
        {"legs", "upper_leg_m", K_NUM, &legs[0]},
        {"legs", "lower_leg_m", K_NUM, &legs[1]},
        {"legs", "hip_half_width_m", K_NUM, &legs[2]},
        {"legs", "ankle_height_m", K_NUM, &legs[3]},
        {"legs", "knee_min_rad", K_NUM, &legs[4]},
        {"legs", "knee_max_rad", K_NUM, &legs[5]},
        {"legs", "knee_nominal_rad", K_NUM, &legs[6]},
        {"pelvis", "x_min_m", K_NUM, &pel[0]},
        {"pelvis", "x_max_m", K_NUM, &pel[1]},
        {"pelvis", "y_min_m", K_NUM, &pel[2]},
        {"pelvis", "y_max_m", K_NUM, &pel[3]},
        {"pelvis", "z_min_m", K_NUM, &pel[4]},
        {"pelvis", "z_max_m", K_NUM, &pel[5]},
        {"pelvis", "yaw_min_rad", K_NUM, &pel[6]},
        {"pelvis", "yaw_max_rad", K_NUM, &pel[7]},
        {"pelvis", "weight_x", K_NUM, &pel[8]},
        {"pelvis", "weight_y", K_NUM, &pel[9]},
        {"pelvis", "weight_z", K_NUM, &pel[10]},
        {"pelvis", "weight_yaw_m2_rad2", K_NUM, &pel[11]},
    };
    cfg_error_t e;
    cfg_error_init(&e, path, err, errlen);
    if (load_table(path, keys, (int)(sizeof keys / sizeof keys[0]), &e) != 0) {
        return -1;
    }
    memset(b, 0, sizeof *b);
    for (int i = 0; i < 3; i++) {
        b->waist_to_shoulder_m.x[i] = r_from_double(shoulder[i]);
    }
    b->upper_leg_m = r_from_double(legs[0]);
    b->lower_leg_m = r_from_double(legs[1]);
    b->hip_half_width_m = r_from_double(legs[2]);
    b->ankle_height_m = r_from_double(legs[3]);
    b->knee_min_rad = r_from_double(legs[4]);
    b->knee_max_rad = r_from_double(legs[5]);
    b->knee_nominal_rad = r_from_double(legs[6]);
    for (int i = 0; i < WB_N_VARS; i++) {
        b->lo.u[i] = r_from_double(pel[2 * i]);
        b->hi.u[i] = r_from_double(pel[2 * i + 1]);
        b->weight.u[i] = r_from_double(pel[8 + i]);
    }
    wb_error_t we = whole_body_validate(b);
    if (we != WB_OK) {
        const char *sec = (we == WB_ERR_LEG_LENGTHS || we == WB_ERR_KNEE_RANGE) ? "legs" : "pelvis";
        cfg_error(&e, sec, "", "%s", whole_body_strerror(we));
        return cfg_error_finish(&e, 0);
    }
    return 0;
}

int body_constraint_load(const char *path, pelvis_constraint_t *c, body_constraint_info_t *info, char *err,
                         size_t errlen)
{
    double rmin, rmax, eps, pct, bw, smin, smax, peak;
    long samples, seed, min_count, shell, covered, total;
    const body_key_t keys[] = {
        {"constraint", "r_min_m", K_NUM, &rmin},
        {"constraint", "r_max_m", K_NUM, &rmax},
        {"montecarlo", "samples", K_INT, &samples},
        {"montecarlo", "seed", K_INT, &seed},
        {"montecarlo", "epsilon_m3", K_NUM, &eps},
        {"montecarlo", "percentile_pct", K_NUM, &pct},
        {"montecarlo", "bin_width_m", K_NUM, &bw},
        {"montecarlo", "min_bin_count", K_INT, &min_count},
        {"montecarlo", "r_stretch_min_m", K_NUM, &smin},
        {"montecarlo", "r_stretch_max_m", K_NUM, &smax},
        {"montecarlo", "measure_peak_m3", K_NUM, &peak},
        {"montecarlo", "shell_samples", K_INT, &shell},
        {"montecarlo", "direction_cells_covered", K_INT, &covered},
        {"montecarlo", "direction_cells_total", K_INT, &total},
    };
    cfg_error_t e;
    cfg_error_init(&e, path, err, errlen);
    if (load_table(path, keys, (int)(sizeof keys / sizeof keys[0]), &e) != 0) {
        return -1;
    }
    if (!(rmin > 0 && rmin < rmax)) {
        cfg_error(&e, "constraint", "r_min_m", "need 0 < r_min_m < r_max_m (got %g, %g)", rmin, rmax);
        return cfg_error_finish(&e, 0);
    }
    if (!(rmax <= smax && smin <= rmin)) {
        cfg_error(&e, "constraint", "r_max_m", "the shell [%g, %g] must lie inside the sampled range [%g, %g]", rmin,
                  rmax, smin, smax);
        return cfg_error_finish(&e, 0);
    }
    if (samples < 1 || !(eps > 0) || !(pct > 0 && pct < 100) || !(bw > 0) || covered < 0 || covered > total) {
        cfg_error(&e, "montecarlo", "", "inconsistent provenance (samples, epsilon, percentile, bins, cells)");
        return cfg_error_finish(&e, 0);
    }
    c->r_min_m = r_from_double(rmin);
    c->r_max_m = r_from_double(rmax);
    if (info != NULL) {
        info->samples = samples;
        info->seed = seed;
        info->epsilon_m3 = eps;
        info->percentile_pct = pct;
        info->bin_width_m = bw;
        info->r_stretch_min_m = smin;
        info->r_stretch_max_m = smax;
        info->direction_cells_covered = covered;
        info->direction_cells_total = total;
    }
    return 0;
}
