#include "loop_config.h"

#include <math.h>
#include <string.h>

#include "cfg_parse.h"

void loop_params_default(loop_params_t *l)
{
    l->velocity_filter_omega_rad_s = 180.0;
    l->line_accel_m_s2 = 2.0;
    l->line_angular_accel_rad_s2 = 4.0;
    l->home_vel_frac = 0.3;
    l->workspace_z_min_m = -10.0;
    l->admission_work_per_cycle = 150;
    l->tracking_fault_m = 0.05;
    l->velocity_fault_frac = 1.5;
    l->velocity_fault_cycles = 5;
    l->limit_fault_margin_rad = 0.01;
    l->stall_fault_s = 0.05;
    l->torque_ramp_s = 0.02;
    l->torque_confirm_timeout_s = 0.05;
}

typedef enum { LOOP_REAL, LOOP_INT, LOOP_U32 } loop_kind_t;

/* A key: its section, field and bounds (lo exclusive when lo_open; integers are always [lo, hi]). */
typedef struct {
    const char *section;
    const char *key;
    size_t off;
    loop_kind_t kind;
    double lo, hi;
    bool lo_open;
    const char *unit;
} loop_key_t;

#define LOOP_REAL_KEY(sec, f, lo, hi, open, unit) {sec, #f, offsetof(loop_params_t, f), LOOP_REAL, lo, hi, open, unit}

static const loop_key_t loop_keys[] = {
    LOOP_REAL_KEY("estimation", velocity_filter_omega_rad_s, 1, 1e4, false, "rad/s"),
    LOOP_REAL_KEY("trajectory", line_accel_m_s2, 0, 100, true, "m/s^2"),
    LOOP_REAL_KEY("trajectory", line_angular_accel_rad_s2, 0, 1000, true, "rad/s^2"),
    LOOP_REAL_KEY("trajectory", home_vel_frac, 0, 1, true, "(fraction of the joint limits)"),
    LOOP_REAL_KEY("admission", workspace_z_min_m, -CFG_MAX_LENGTH_M, CFG_MAX_LENGTH_M, false, "m"),
    {"admission", "admission_work_per_cycle", offsetof(loop_params_t, admission_work_per_cycle), LOOP_U32, 1, 100000,
     false, "IK iterations"},
    LOOP_REAL_KEY("faults", tracking_fault_m, 0, 1, false, "m"),
    LOOP_REAL_KEY("faults", velocity_fault_frac, 0, 10, true, "(fraction of qd_max_rad_s)"),
    {"faults", "velocity_fault_cycles", offsetof(loop_params_t, velocity_fault_cycles), LOOP_INT, 1, 10000, false,
     "cycles"},
    LOOP_REAL_KEY("faults", limit_fault_margin_rad, 0, 1, false, "rad"),
    LOOP_REAL_KEY("faults", stall_fault_s, 0, 1, true, "s"),
    LOOP_REAL_KEY("enable", torque_ramp_s, 0, 5, true, "s"),
    LOOP_REAL_KEY("enable", torque_confirm_timeout_s, 0, 5, true, "s"),
};
#define N_LOOP_KEYS (int)(sizeof loop_keys / sizeof loop_keys[0])

bool loop_config_owns_section(const char *section)
{
    for (int k = 0; k < N_LOOP_KEYS; k++) {
        if (strcmp(section, loop_keys[k].section) == 0) {
            return true;
        }
    }
    return false;
}

/* One value into its field, range-checked: 1, or 0 with the error recorded. */
static int set_value(cfg_error_t *e, const loop_key_t *lk, const char *value, loop_params_t *l)
{
    char *dst = (char *)l + lk->off;
    if (lk->kind != LOOP_REAL) {
        long v;
        if (cfg_parse_int(value, &v) != 0 || !(v >= lk->lo && v <= lk->hi)) {
            cfg_error(e, lk->section, lk->key, "'%s' is not an integer in [%g, %g] %s", value, lk->lo, lk->hi,
                      lk->unit);
            return 0;
        }
        if (lk->kind == LOOP_INT) {
            *(int *)(void *)dst = (int)v;
        } else {
            *(uint32_t *)(void *)dst = (uint32_t)v;
        }
        return 1;
    }
    const cfg_real_key_t rk = {lk->key, lk->off, lk->lo, lk->hi, lk->lo_open, lk->unit};
    return cfg_set_real_key(e, lk->section, &rk, value, l);
}

typedef struct {
    cfg_error_t *err;
    loop_params_t *l;
} loader_t;

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    if (!loop_config_owns_section(section)) {
        return 1; /* the controller loader's (controller_config.h) or the goal loader's (goal_config.h) */
    }
    for (int k = 0; k < N_LOOP_KEYS; k++) {
        if (strcmp(section, loop_keys[k].section) == 0 && strcmp(key, loop_keys[k].key) == 0) {
            return set_value(L->err, &loop_keys[k], value, L->l);
        }
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

static int load(const char *text, const char *path, loop_params_t *l, char *err, size_t errlen)
{
    cfg_error_t e;
    loop_params_default(l);
    cfg_error_init(&e, path, err, errlen);
    loader_t L;
    L.err = &e;
    L.l = l;
    int ret = text != NULL ? cfg_ini_parse_string(text, handler, &L, &e) : cfg_ini_parse_file(path, handler, &L, &e);
    return cfg_error_finish(&e, ret) != 0 ? -1 : 0;
}

int loop_config_load(const char *path, loop_params_t *l, char *err, size_t errlen)
{
    return load(NULL, path, l, err, errlen);
}

int loop_config_parse_string(const char *text, const char *name, loop_params_t *l, char *err, size_t errlen)
{
    return load(text, name, l, err, errlen);
}
