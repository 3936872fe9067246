#include "controller_config.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"
#include "loop_config.h"
#include "scalar_conv.h"
#include "strategy/strategy.h"

/* A real-valued key of the controller's own sections: its section and name,
 * and the domain the controller needs (the same bounds as
 * redundancy_params_check, so a file the loader accepts is one the controller
 * runs with). real_field() gives the field of the same index. The
 * strategies' sections ([<strategy name>]) are read from what each strategy
 * declares (strategy.h strategy_param_t: key, range, where the value lives),
 * see strategy_key() below. */
typedef enum { DOM_ANY, DOM_NONNEG, DOM_POS, DOM_FRAC, DOM_GAIN } real_domain_t;

typedef struct {
    const char *section;
    const char *key;
    real_domain_t dom;
} real_key_t;

static const real_key_t real_keys[] = {
    {"controller", "period_s", DOM_POS},
    {"closed_loop", "gain_pos_1_s", DOM_GAIN},
    {"closed_loop", "gain_rot_1_s", DOM_GAIN},
    {"closed_loop", "error_clamp_m", DOM_POS},
    {"closed_loop", "error_clamp_rad", DOM_POS},
    {"square_solve", "det_min", DOM_NONNEG},
    {"selection", "lookahead_s", DOM_NONNEG},
    {"selection", "fixed_rate_frac", DOM_FRAC},
    {"selection", "fixed_accel_frac", DOM_FRAC},
    {"selection", "theta_pre_step_max_rad", DOM_POS},
    {"limits", "velocity_frac", DOM_FRAC},
    {"limits", "accel_frac", DOM_FRAC},
    {"limits", "position_margin_rad", DOM_NONNEG},
};
#define N_REAL_KEYS (int)(sizeof real_keys / sizeof real_keys[0])

static real_t *real_field(redundancy_params_t *p, int k)
{
    real_t *const fields[N_REAL_KEYS] = {
        &p->period_s,
        &p->gain_pos_1_s,
        &p->gain_rot_1_s,
        &p->error_clamp_m,
        &p->error_clamp_rad,
        &p->det_min,
        &p->lookahead_s,
        &p->fixed_rate_frac,
        &p->fixed_accel_frac,
        &p->theta_pre_step_max_rad,
        &p->limit_velocity_frac,
        &p->limit_accel_frac,
        &p->limit_position_margin_rad,
    };
    return fields[k];
}

/* The other keys, handled one by one below (listed for the "given twice" check). */
static const char *const other_keys[][2] = {
    {"controller", "scheme"},     {"controller", "fixed_joint"},  {"controller", "task_dim"},
    {"selection", "candidates"},  {"hierarchy", "mode"},          {"hierarchy", "free_strategy"},
    {"hierarchy", "default_policy"},
};
#define N_OTHER_KEYS (int)(sizeof other_keys / sizeof other_keys[0])

static const char *const region_keys[] = {"shape", "policy", "band_m", "min_m", "max_m",
                                          "az_min_rad", "az_max_rad", "r_min_m", "r_max_m"};
#define N_REGION_KEYS (int)(sizeof region_keys / sizeof region_keys[0])

typedef struct {
    cfg_error_t *err;
    redundancy_params_t *p;
    unsigned char seen_real[N_REAL_KEYS];
    unsigned char seen_other[N_OTHER_KEYS];
    unsigned region_seen[REDUNDANCY_MAX_REGIONS];
    unsigned char seen_strategy[STRATEGY_MAX][STRATEGY_MAX_PARAMS];
} loader_t;

static int fail(loader_t *L, const char *section, const char *key, const char *msg, const char *value)
{
    cfg_error(L->err, section, key, "'%s' %s", value, msg);
    return 0;
}

static int strategy_value(loader_t *L, const char *section, const char *key, const char *value, int *out)
{
    int i = strategy_find(value);
    if (i < 0) {
        char names[160] = "";
        for (int k = 0; k < strategy_count; k++) {
            size_t u = strlen(names);
            snprintf(names + u, sizeof names - u, "%s%s", k > 0 ? " " : "", strategy_table[k]->name);
        }
        cfg_error(L->err, section, key, "'%s' is not a strategy (%s)", value, names);
        return 0;
    }
    *out = i;
    return 1;
}

static int handle_region(loader_t *L, int idx, const char *section, const char *key, const char *value)
{
    region_t *r = &L->p->region[idx - 1];
    int k;
    for (k = 0; k < N_REGION_KEYS; k++) {
        if (strcmp(key, region_keys[k]) == 0) {
            break;
        }
    }
    if (k == N_REGION_KEYS) {
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (L->region_seen[idx - 1] & (1u << k)) {
        cfg_error(L->err, section, key, "given twice");
        return 0;
    }
    L->region_seen[idx - 1] |= 1u << k;
    if (idx > L->p->n_regions) {
        L->p->n_regions = idx;
    }
    double v[3];
    switch (k) {
    case 0:
        if (strcmp(value, "box") == 0) {
            r->shape = REGION_BOX;
        } else if (strcmp(value, "azimuth") == 0) {
            r->shape = REGION_AZIMUTH;
        } else if (strcmp(value, "shell") == 0) {
            r->shape = REGION_SHELL;
        } else {
            return fail(L, section, key, "is not box, azimuth or shell", value);
        }
        return 1;
    case 1:
        return strategy_value(L, section, key, value, &r->policy);
    case 3:
    case 4:
        if (cfg_parse_vector(value, v, 3) != 0) {
            return fail(L, section, key, "is not 3 numbers x, y, z", value);
        }
        for (int i = 0; i < 3; i++) {
            (k == 3 ? &r->min_m : &r->max_m)->x[i] = r_from_double(v[i]);
        }
        return 1;
    default:
        break;
    }
    if (cfg_parse_double(value, v) != 0) {
        return fail(L, section, key, "is not a number", value);
    }
    if (k == 2 && v[0] < 0) {
        return fail(L, section, key, "must be >= 0", value);
    }
    real_t x = r_from_double(v[0]);
    switch (k) {
    case 2:
        r->band_m = x;
        break;
    case 5:
        r->az_min_rad = x;
        break;
    case 6:
        r->az_max_rad = x;
        break;
    case 7:
        r->r_min_m = x;
        break;
    default:
        r->r_max_m = x;
        break;
    }
    return 1;
}

static int handle_other(loader_t *L, int k, const char *section, const char *key, const char *value)
{
    redundancy_params_t *p = L->p;
    long iv;
    switch (k) {
    case 0:
        if (strcmp(value, "open_loop") == 0) {
            p->scheme = SCHEME_OPEN_LOOP;
        } else if (strcmp(value, "closed_loop") == 0) {
            p->scheme = SCHEME_CLOSED_LOOP;
        } else {
            return fail(L, section, key, "is not open_loop or closed_loop", value);
        }
        return 1;
    case 1:
        if (cfg_parse_int(value, &iv) != 0 || iv < 1 || iv > CHAIN_MAX_JOINTS) {
            return fail(L, section, key, "is not a joint number 1..7", value);
        }
        p->fixed_joint = (int)iv;
        return 1;
    case 2:
        if (cfg_parse_int(value, &iv) != 0 || (iv != 3 && iv != 6)) {
            return fail(L, section, key, "is not 3 or 6", value);
        }
        p->task_dim = (int)iv;
        return 1;
    case 3:
        if (cfg_parse_int(value, &iv) != 0 || iv < 3 || iv > REDUNDANCY_MAX_CANDIDATES || iv % 2 == 0) {
            return fail(L, section, key, "is not an odd integer in 3..15", value);
        }
        p->candidates = (int)iv;
        return 1;
    case 4:
        if (strcmp(value, "rule") == 0) {
            p->mode = HIER_MODE_RULE;
        } else if (strcmp(value, "geometric") == 0) {
            p->mode = HIER_MODE_GEOMETRIC;
        } else {
            return fail(L, section, key, "is not rule or geometric", value);
        }
        return 1;
    case 5:
        return strategy_value(L, section, key, value, &p->free_strategy);
    default:
        return strategy_value(L, section, key, value, &p->default_policy);
    }
}

/* The range of d in words, for the message of a value outside it. */
static void range_text(const strategy_param_t *d, char *out, size_t len)
{
    double lo = r_to_double(d->min);
    double hi = r_to_double(d->max);
    bool has_lo = (d->range & (STRATEGY_RANGE_MIN | STRATEGY_RANGE_MIN_OPEN)) != 0;
    bool open = (d->range & STRATEGY_RANGE_MIN_OPEN) != 0;
    if (has_lo && (d->range & STRATEGY_RANGE_MAX)) {
        snprintf(out, len, "must be in %s%g, %g]", open ? "(" : "[", lo, hi);
    } else if (has_lo) {
        snprintf(out, len, "must be %s %g", open ? ">" : ">=", lo);
    } else {
        snprintf(out, len, "must be <= %g", hi);
    }
}

/* Whether v (as the controller will hold it) is in d's range; the bounds compared in double, so a value
 * the loader accepts is one the controller's check accepts. */
static bool in_range(const strategy_param_t *d, double v)
{
    if (!isfinite(v)) {
        return false;
    }
    if ((d->range & STRATEGY_RANGE_MIN) && v < r_to_double(d->min)) {
        return false;
    }
    if ((d->range & STRATEGY_RANGE_MIN_OPEN) && !(v > r_to_double(d->min))) {
        return false;
    }
    return !(d->range & STRATEGY_RANGE_MAX) || v <= r_to_double(d->max);
}

/* Key d of strategy idx's section: parsed as its kind, range-checked, stored where it lives. */
static int strategy_key(loader_t *L, int idx, const strategy_param_t *d, const char *section, const char *key,
                        const char *value)
{
    char why[64];
    range_text(d, why, sizeof why);
    if (d->kind == STRATEGY_PARAM_BOOL) {
        bool b;
        if (cfg_parse_bool(value, &b) != 0) {
            return fail(L, section, key, "is not a boolean", value);
        }
        strategy_param_set(L->p, idx, d, 0, b ? R_ONE : R_ZERO);
        return 1;
    }
    if (d->kind == STRATEGY_PARAM_PER_JOINT) {
        double t[CHAIN_MAX_JOINTS];
        int n = cfg_parse_list(value, t, CHAIN_MAX_JOINTS);
        if (n < 1) {
            return fail(L, section, key, "is not a list of 1..7 numbers", value);
        }
        for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
            double x = n == 1 ? t[0] : (i < n ? t[i] : t[n - 1]);
            if (!in_range(d, x)) {
                return fail(L, section, key, why, value);
            }
            strategy_param_set(L->p, idx, d, i, r_from_double(x));
        }
        return 1;
    }
    double v;
    if (cfg_parse_double(value, &v) != 0) {
        return fail(L, section, key, "is not a number", value);
    }
    if (d->range != 0u && !in_range(d, v)) {
        return fail(L, section, key, why, value);
    }
    strategy_param_set(L->p, idx, d, 0, r_from_double(v));
    return 1;
}

/* The table index of the strategy whose section this is (a strategy with parameters), or -1. */
static int strategy_section(const char *section)
{
    int i = strategy_find(section);
    return (i >= 0 && i < STRATEGY_MAX && strategy_table[i]->n_param > 0) ? i : -1;
}

static bool known_section(const char *section)
{
    static const char *const secs[] = {"controller", "closed_loop", "square_solve", "selection", "hierarchy",
                                       "limits"};
    for (unsigned i = 0; i < sizeof secs / sizeof secs[0]; i++) {
        if (strcmp(section, secs[i]) == 0) {
            return true;
        }
    }
    return false;
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    int ridx = cfg_section_index(section, "region", REDUNDANCY_MAX_REGIONS);
    if (ridx > 0) {
        return handle_region(L, ridx, section, key, value);
    }
    if (strcmp(section, "goal") == 0) {
        return 1; /* the goal limits: goal_config.h loads them from the same file */
    }
    if (loop_config_owns_section(section)) {
        return 1; /* the loop's parameters: loop_config.h loads them from the same file */
    }
    if (strcmp(section, "observer") == 0) {
        return 1; /* the momentum observer's: observer_config.h loads them from the same file */
    }
    int sidx = strategy_section(section);
    if (sidx >= 0) {
        const strategy_t *st = strategy_table[sidx];
        for (int k = 0; k < st->n_param && k < STRATEGY_MAX_PARAMS; k++) {
            if (strcmp(key, st->param[k].key) == 0) {
                if (L->seen_strategy[sidx][k]) {
                    cfg_error(L->err, section, key, "given twice");
                    return 0;
                }
                L->seen_strategy[sidx][k] = 1;
                return strategy_key(L, sidx, &st->param[k], section, key, value);
            }
        }
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (!known_section(section)) {
        cfg_error(L->err, section, key, "unknown section");
        return 0;
    }
    for (int k = 0; k < N_REAL_KEYS; k++) {
        if (strcmp(section, real_keys[k].section) == 0 && strcmp(key, real_keys[k].key) == 0) {
            if (L->seen_real[k]) {
                cfg_error(L->err, section, key, "given twice");
                return 0;
            }
            L->seen_real[k] = 1;
            double v;
            if (cfg_parse_double(value, &v) != 0) {
                return fail(L, section, key, "is not a number", value);
            }
            switch (real_keys[k].dom) {
            case DOM_NONNEG:
                if (v < 0) {
                    return fail(L, section, key, "must be >= 0", value);
                }
                break;
            case DOM_POS:
                if (!(v > 0)) {
                    return fail(L, section, key, "must be > 0", value);
                }
                break;
            case DOM_FRAC:
                if (!(v > 0 && v <= 1)) {
                    return fail(L, section, key, "must be in (0, 1]", value);
                }
                break;
            case DOM_GAIN:
                if (!(v >= 0 && v <= CONTROLLER_GAIN_MAX_1_S)) {
                    cfg_error(L->err, section, key, "%g outside [0, %g] 1/s (gain x period must stay below 1)", v,
                              CONTROLLER_GAIN_MAX_1_S);
                    return 0;
                }
                break;
            case DOM_ANY:
                break;
            }
            *real_field(L->p, k) = r_from_double(v);
            return 1;
        }
    }
    for (int k = 0; k < N_OTHER_KEYS; k++) {
        if (strcmp(section, other_keys[k][0]) == 0 && strcmp(key, other_keys[k][1]) == 0) {
            if (L->seen_other[k]) {
                cfg_error(L->err, section, key, "given twice");
                return 0;
            }
            L->seen_other[k] = 1;
            return handle_other(L, k, section, key, value);
        }
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

/* Regions must be numbered 1..n without gaps, and name a shape, a policy and the shape's bounds. */
static int check_regions(loader_t *L)
{
    static const char *const need[] = {"min_m, max_m", "az_min_rad, az_max_rad", "r_min_m, r_max_m"};
    static const unsigned need_mask[] = {(1u << 3) | (1u << 4), (1u << 5) | (1u << 6), (1u << 7) | (1u << 8)};
    for (int r = 0; r < L->p->n_regions; r++) {
        char sec[32];
        snprintf(sec, sizeof sec, "region%d", r + 1);
        unsigned s = L->region_seen[r];
        if (s == 0) {
            cfg_error(L->err, sec, "", "missing (regions are numbered 1..n without gaps)");
            return -1;
        }
        if (!(s & 1u) || !(s & 2u)) {
            cfg_error(L->err, sec, (s & 1u) ? "policy" : "shape", "missing");
            return -1;
        }
        int shape = (int)L->p->region[r].shape;
        if ((s & need_mask[shape]) != need_mask[shape]) {
            cfg_error(L->err, sec, need[shape], "missing for this shape");
            return -1;
        }
    }
    return 0;
}

static int load(const char *text, const char *path, redundancy_params_t *p, char *err, size_t errlen)
{
    loader_t L;
    cfg_error_t e;
    int bad;
    if (!strategy_table_check(&bad)) {
        snprintf(err, errlen, "%s: strategy table: '%s' is declared wrongly (strategy/strategy.h: params, tier, "
                 "triggers, unique telemetry and policy ids)",
                 path, bad >= 0 && bad < strategy_count && strategy_table[bad]->name ? strategy_table[bad]->name : "?");
        return -1;
    }
    memset(&L, 0, sizeof L);
    redundancy_params_default(p);
    p->n_regions = 0;
    for (int r = 0; r < REDUNDANCY_MAX_REGIONS; r++) {
        memset(&p->region[r], 0, sizeof p->region[r]);
        p->region[r].policy = strategy_find("hold");
    }
    cfg_error_init(&e, path, err, errlen);
    L.err = &e;
    L.p = p;
    int ret = text != NULL ? cfg_ini_parse_string(text, handler, &L, &e) : cfg_ini_parse_file(path, handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    if (check_regions(&L) != 0) {
        return cfg_error_finish(&e, 0);
    }
    return 0;
}

int controller_config_load(const char *path, redundancy_params_t *p, char *err, size_t errlen)
{
    return load(NULL, path, p, err, errlen);
}

int controller_config_parse_string(const char *text, const char *name, redundancy_params_t *p, char *err,
                                   size_t errlen)
{
    return load(text, name, p, err, errlen);
}
