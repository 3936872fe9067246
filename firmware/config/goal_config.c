#include "goal_config.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"

void goal_limits_default(goal_limits_t *l)
{
    l->speed_min_m_s = 1e-4;
    l->speed_max_m_s = 2.0;
    l->angular_speed_default_rad_s = 1.0;
    l->angular_speed_max_rad_s = 4.1888;
    l->duration_max_s = 3600.0;
    l->start_tolerance_m = 0.01;
    l->line_length_max_m = GOAL_LINE_LENGTH_BOUND_M;
    l->quat_norm_tolerance = 1e-3;
}

/* The [goal] keys: their fields and bounds (cfg_real_key_t: lo exclusive when lo_open). */
static const cfg_real_key_t goal_keys[] = {
    {"speed_min_m_s", offsetof(goal_limits_t, speed_min_m_s), 0, 1, true, "m/s"},
    {"speed_max_m_s", offsetof(goal_limits_t, speed_max_m_s), 0, GOAL_SPEED_BOUND_M_S, true, "m/s"},
    {"angular_speed_default_rad_s", offsetof(goal_limits_t, angular_speed_default_rad_s), 0,
     GOAL_ANGULAR_SPEED_BOUND_RAD_S, true, "rad/s"},
    {"angular_speed_max_rad_s", offsetof(goal_limits_t, angular_speed_max_rad_s), 0, GOAL_ANGULAR_SPEED_BOUND_RAD_S,
     true, "rad/s"},
    {"duration_max_s", offsetof(goal_limits_t, duration_max_s), 0, 86400, true, "s"},
    {"start_tolerance_m", offsetof(goal_limits_t, start_tolerance_m), 0, 1, true, "m"},
    {"line_length_max_m", offsetof(goal_limits_t, line_length_max_m), 0, GOAL_LINE_LENGTH_BOUND_M, true, "m"},
    {"quat_norm_tolerance", offsetof(goal_limits_t, quat_norm_tolerance), 0, 0.1, true, "(unitless)"},
};
#define N_GOAL_KEYS (int)(sizeof goal_keys / sizeof goal_keys[0])

typedef struct {
    cfg_error_t *err;
    goal_limits_t *l;
} loader_t;

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    if (strcmp(section, "goal") != 0) {
        return 1; /* the controller loader's (controller_config.h) */
    }
    for (int k = 0; k < N_GOAL_KEYS; k++) {
        if (strcmp(key, goal_keys[k].key) == 0) {
            return cfg_set_real_key(L->err, section, &goal_keys[k], value, L->l);
        }
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

static int load(const char *text, const char *path, goal_limits_t *l, char *err, size_t errlen)
{
    cfg_error_t e;
    goal_limits_default(l);
    cfg_error_init(&e, path, err, errlen);
    loader_t L;
    L.err = &e;
    L.l = l;
    int ret = text != NULL ? cfg_ini_parse_string(text, handler, &L, &e) : cfg_ini_parse_file(path, handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    /* the pairs, once both are known */
    if (!(l->speed_max_m_s >= l->speed_min_m_s)) {
        cfg_error(&e, "goal", "speed_max_m_s", "%g below speed_min_m_s = %g m/s", l->speed_max_m_s, l->speed_min_m_s);
        return cfg_error_finish(&e, 0);
    }
    if (!(l->angular_speed_default_rad_s <= l->angular_speed_max_rad_s)) {
        cfg_error(&e, "goal", "angular_speed_default_rad_s", "%g over angular_speed_max_rad_s = %g rad/s",
                  l->angular_speed_default_rad_s, l->angular_speed_max_rad_s);
        return cfg_error_finish(&e, 0);
    }
    return 0;
}

int goal_config_load(const char *path, goal_limits_t *l, char *err, size_t errlen)
{
    return load(NULL, path, l, err, errlen);
}

int goal_config_parse_string(const char *text, const char *name, goal_limits_t *l, char *err, size_t errlen)
{
    return load(text, name, l, err, errlen);
}

static bool finite_n(const double *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return false;
        }
    }
    return true;
}

int goal_check_request(const goal_limits_t *l, const goal_request_t *g, char *why, size_t len)
{
    if (!finite_n(g->target_m, 3) || (g->has_start && !finite_n(g->start_m, 3)) || !isfinite(g->speed_m_s) ||
        !isfinite(g->angular_speed_rad_s) || !isfinite(g->sine_amplitude_rad) || !isfinite(g->sine_period_s)) {
        snprintf(why, len, "a number is NaN or infinite");
        return -1;
    }
    if (g->target_quat_wxyz != NULL) {
        if (!finite_n(g->target_quat_wxyz, 4)) {
            snprintf(why, len, "orientation is NaN or infinite");
            return -1;
        }
        double n2 = 0;
        for (int i = 0; i < 4; i++) {
            n2 += g->target_quat_wxyz[i] * g->target_quat_wxyz[i];
        }
        if (fabs(sqrt(n2) - 1.0) > l->quat_norm_tolerance) {
            snprintf(why, len, "orientation is not a unit quaternion (|q| = %.6g, tolerance %g)", sqrt(n2),
                     l->quat_norm_tolerance);
            return -1;
        }
    }
    /* a lower bound, not just > 0: a denormal speed is a line that never ends */
    if (!g->hold && !(g->speed_m_s >= l->speed_min_m_s && g->speed_m_s <= l->speed_max_m_s)) {
        snprintf(why, len, "speed %g m/s outside [%g, %g]", g->speed_m_s, l->speed_min_m_s, l->speed_max_m_s);
        return -1;
    }
    if (!g->hold && !(g->angular_speed_rad_s == 0 ||
                      (g->angular_speed_rad_s > 0 && g->angular_speed_rad_s <= l->angular_speed_max_rad_s))) {
        snprintf(why, len, "angular speed %g rad/s outside (0, %g] (0 = the default %g)", g->angular_speed_rad_s,
                 l->angular_speed_max_rad_s, l->angular_speed_default_rad_s);
        return -1;
    }
    if (g->fixed_joint < 0 || g->fixed_joint > g->n_joints) {
        snprintf(why, len, "fixed joint %d outside 1..%d", g->fixed_joint, g->n_joints);
        return -1;
    }
    if (g->sine && !(g->sine_period_s > 0)) {
        snprintf(why, len, "sine policy needs a period > 0");
        return -1;
    }
    return 0;
}

double goal_angular_speed_rad_s(const goal_limits_t *l, double requested_rad_s)
{
    return requested_rad_s > 0 ? requested_rad_s : l->angular_speed_default_rad_s;
}
