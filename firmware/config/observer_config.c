#include "observer_config.h"

#include <stdbool.h>
#include <string.h>

#include "cfg_parse.h"

void observer_params_default(observer_params_t *o)
{
    o->gain_1_s = 100.0;
    o->velocity_omega_rad_s = 180.0;
    o->difference_lag_periods = 0.25;
}

/* The [observer] keys: their fields and bounds (cfg_real_key_t: lo exclusive when lo_open). */
static const cfg_real_key_t obs_keys[] = {
    {"gain_1_s", offsetof(observer_params_t, gain_1_s), 0, OBS_GAIN_BOUND_1_S, true, "1/s"},
    {"velocity_omega_rad_s", offsetof(observer_params_t, velocity_omega_rad_s), 0, OBS_OMEGA_BOUND_RAD_S, true,
     "rad/s"},
    {"difference_lag_periods", offsetof(observer_params_t, difference_lag_periods), 0, 1, false, "periods"},
};
#define N_OBS_KEYS (int)(sizeof obs_keys / sizeof obs_keys[0])

typedef struct {
    cfg_error_t *err;
    observer_params_t *o;
    bool seen[N_OBS_KEYS];
} loader_t;

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    if (strcmp(section, "observer") != 0) {
        return 1; /* the controller loader's (controller_config.h) or [goal]'s (goal_config.h) */
    }
    for (int k = 0; k < N_OBS_KEYS; k++) {
        if (strcmp(key, obs_keys[k].key) != 0) {
            continue;
        }
        if (L->seen[k]) {
            cfg_error(L->err, section, key, "given twice");
            return 0;
        }
        L->seen[k] = true;
        return cfg_set_real_key(L->err, section, &obs_keys[k], value, L->o);
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

static int load(const char *text, const char *path, observer_params_t *o, char *err, size_t errlen)
{
    cfg_error_t e;
    observer_params_default(o);
    cfg_error_init(&e, path, err, errlen);
    loader_t L;
    memset(&L, 0, sizeof L);
    L.err = &e;
    L.o = o;
    int ret = text != NULL ? cfg_ini_parse_string(text, handler, &L, &e) : cfg_ini_parse_file(path, handler, &L, &e);
    return cfg_error_finish(&e, ret);
}

int observer_config_load(const char *path, observer_params_t *o, char *err, size_t errlen)
{
    return load(NULL, path, o, err, errlen);
}

int observer_config_parse_string(const char *text, const char *name, observer_params_t *o, char *err, size_t errlen)
{
    return load(text, name, o, err, errlen);
}
