#include "servo_config.h"

#include <string.h>

#include "cfg_parse.h"
#include "scenario_config.h"

/* The per-joint gain lists, in the order of the bits of loader_t.seen. */
typedef struct {
    const char *key;
    size_t off;
    double max;
} gain_key_t;

static const gain_key_t gain_keys[] = {
    {"kp_nm_rad", offsetof(servo_config_t, kp_nm_rad), SCN_SERVO_KP_MAX},
    {"ki_nm_rad_s", offsetof(servo_config_t, ki_nm_rad_s), SCN_SERVO_KI_MAX},
    {"kd_nm_s_rad", offsetof(servo_config_t, kd_nm_s_rad), SCN_SERVO_KD_MAX},
};
#define N_GAIN_KEYS (int)(sizeof gain_keys / sizeof gain_keys[0])
#define SEEN_INTEGRAL (1u << N_GAIN_KEYS)

typedef struct {
    cfg_error_t *err;
    servo_config_t *c;
    long n_joints;
    unsigned seen;
} loader_t;

static int gain_list(loader_t *L, const gain_key_t *gk, const char *section, const char *value)
{
    if (L->n_joints < 1) {
        cfg_error(L->err, section, gk->key, "[robot] n_joints must come first");
        return 0;
    }
    double v[64]; /* room to count a list longer than any robot's */
    int n = cfg_parse_list(value, v, 64);
    if (n < 0) {
        cfg_error(L->err, section, gk->key, "'%s' is not a list of numbers", value);
        return 0;
    }
    if (n != L->n_joints) {
        cfg_error(L->err, section, gk->key, "%d values, the robot has %ld joints ([robot] n_joints)", n, L->n_joints);
        return 0;
    }
    double *dst = (double *)(void *)((char *)L->c + gk->off);
    for (int i = 0; i < n; i++) {
        if (!(v[i] >= 0 && v[i] <= gk->max)) {
            cfg_error(L->err, section, gk->key, "gain %d (%g) outside [0, %g] (scenario_config.h)", i + 1, v[i],
                      gk->max);
            return 0;
        }
        dst[i] = v[i];
    }
    return 1;
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    if (strcmp(section, "robot") == 0) {
        if (strcmp(key, "n_joints") == 0 &&
            (cfg_parse_int(value, &L->n_joints) != 0 || L->n_joints < 1 || L->n_joints > CHAIN_MAX_JOINTS)) {
            cfg_error(L->err, section, key, "'%s' is not an integer in 1..%d", value, CHAIN_MAX_JOINTS);
            return 0;
        }
        return 1;
    }
    if (strncmp(section, "servo", 5) != 0) {
        return 1; /* the robot loader's and the bus loader's sections */
    }
    if (strcmp(section, "servo") != 0) {
        cfg_error(L->err, section, key, "unknown section");
        return 0;
    }
    for (int k = 0; k < N_GAIN_KEYS; k++) {
        if (strcmp(key, gain_keys[k].key) == 0) {
            L->seen |= 1u << k;
            return gain_list(L, &gain_keys[k], section, value);
        }
    }
    if (strcmp(key, "integral_limit_frac") == 0) {
        double v;
        L->seen |= SEEN_INTEGRAL;
        if (cfg_parse_double(value, &v) != 0) {
            cfg_error(L->err, section, key, "'%s' is not a number", value);
            return 0;
        }
        if (!(v > 0 && v <= 1)) {
            cfg_error(L->err, section, key, "%g outside (0, 1] (fraction of tau_max_nm)", v);
            return 0;
        }
        L->c->integral_limit_frac = v;
        return 1;
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

static int load(const char *text, const char *path, servo_config_t *c, char *err, size_t errlen)
{
    cfg_error_t e;
    memset(c, 0, sizeof *c);
    cfg_error_init(&e, path, err, errlen);
    loader_t L;
    L.err = &e;
    L.c = c;
    L.n_joints = 0;
    L.seen = 0;
    int ret = text != NULL ? cfg_ini_parse_string(text, handler, &L, &e) : cfg_ini_parse_file(path, handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    for (int k = 0; k <= N_GAIN_KEYS; k++) {
        if (!(L.seen & (1u << k))) {
            cfg_error(&e, "servo", k < N_GAIN_KEYS ? gain_keys[k].key : "integral_limit_frac", "missing");
            return cfg_error_finish(&e, 0);
        }
    }
    c->n = (int)L.n_joints;
    return 0;
}

int servo_config_load(const char *path, servo_config_t *c, char *err, size_t errlen)
{
    return load(NULL, path, c, err, errlen);
}

int servo_config_parse_string(const char *text, const char *name, servo_config_t *c, char *err, size_t errlen)
{
    return load(text, name, c, err, errlen);
}
