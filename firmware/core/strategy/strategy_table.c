/* The strategy table: adding a strategy is its file plus one line in STRATEGY_LIST. */
#include <stddef.h>

#include "strategy.h"

/* Lines a test build appends to the table (a file that defines STRATEGY_EXTRA(X) as its X(name) lines and
 * includes this one, e.g. tests/core/strategy_table_probe.c); none in the firmware. */
#ifndef STRATEGY_EXTRA
#define STRATEGY_EXTRA(X)
#endif

/* One line per strategy: X(name) for the `const strategy_t strategy_<name>` of strategy/<name>.c. */
#define STRATEGY_LIST(X)                                                                  \
    X(fcc_oa)   /* incident handler: torque / proximity (Lau & Wai §3, 1) */             \
    X(sjvem)    /* prevention: singularity / joint velocity (§3, 2) */                   \
    X(mjac)     /* prevention: mid-range joint angles (§3, 3) */                         \
    X(ieo)      /* free motion: internal energy (§3, 4) */                               \
    X(explicit) /* explicit function of time (Policy 2, Fig. 9) */                       \
    X(hold)     /* redundant joint held (Policy 1) */                                    \
    X(escape)   /* escapable-singularity avoidance (Jeong & Lee 2022) */            \
    STRATEGY_EXTRA(X)

#define STRATEGY_DECLARE(n) extern const strategy_t strategy_##n;
#define STRATEGY_ENTRY(n) &strategy_##n,
STRATEGY_LIST(STRATEGY_DECLARE)

const strategy_t *const strategy_table[] = {STRATEGY_LIST(STRATEGY_ENTRY)};

const int strategy_count = (int)(sizeof strategy_table / sizeof strategy_table[0]);

/* bounded by the table length; compares at most 32 characters per name, and stops at the first
 * difference or the common end, so neither string is read past its NUL */
static bool name_eq(const char *a, const char *b)
{
    for (int i = 0; i < 32; i++) {
        /* cppcheck takes the shortest literal passed for b ("regions") as b's size for all 32 steps */
        // cppcheck-suppress arrayIndexOutOfBounds
        if (a[i] != b[i]) {
            return false;
        }
        if (a[i] == '\0') {
            return true;
        }
    }
    return false;
}

const strategy_rule_t *strategy_rule_find(hierarchy_rule_t r)
{
    if (r == HIER_RULE_PLUGIN) {
        return NULL;
    }
    for (int i = 0; i < strategy_count; i++) {
        const strategy_t *s = strategy_table[i];
        for (int t = 0; t < s->n_trigger && t < STRATEGY_MAX_TRIGGERS; t++) {
            for (int j = 0; j < STRATEGY_TRIGGER_RULES; j++) {
                const strategy_rule_t *d = &s->trigger[t].rules[j];
                if (d->name != NULL && d->rule == r) {
                    return d;
                }
            }
        }
    }
    return NULL;
}

int strategy_find(const char *name)
{
    if (name == NULL) {
        return -1;
    }
    for (int i = 0; i < strategy_count; i++) {
        if (name_eq(strategy_table[i]->name, name)) {
            return i;
        }
    }
    return -1;
}

/* The names of the two hierarchy modes as policies. */
static const char policy_hierarchy[] = "hierarchy";
static const char policy_regions[] = "regions";

int strategy_policy_find(const char *name)
{
    if (name == NULL) {
        return -1;
    }
    if (name_eq(name, policy_hierarchy)) {
        return STRATEGY_POLICY_HIERARCHY;
    }
    if (name_eq(name, policy_regions)) {
        return STRATEGY_POLICY_REGIONS;
    }
    for (int i = 0; i < strategy_count; i++) {
        const strategy_t *s = strategy_table[i];
        if (s->policy_id >= 0 && name_eq(s->policy_name != NULL ? s->policy_name : s->name, name)) {
            return s->policy_id;
        }
    }
    return -1;
}

int strategy_policy_strategy(int id)
{
    for (int i = 0; id >= 0 && i < strategy_count; i++) {
        if (strategy_table[i]->policy_id == id) {
            return i;
        }
    }
    return -1;
}

const char *strategy_policy_name(int id)
{
    if (id == STRATEGY_POLICY_HIERARCHY) {
        return policy_hierarchy;
    }
    if (id == STRATEGY_POLICY_REGIONS) {
        return policy_regions;
    }
    int i = strategy_policy_strategy(id);
    if (i < 0) {
        return NULL;
    }
    return strategy_table[i]->policy_name != NULL ? strategy_table[i]->policy_name : strategy_table[i]->name;
}

/* Whether d's field or slot lies inside a redundancy_params_t (for strategy idx). */
static inline bool param_place_ok(int idx, const strategy_param_t *d)
{
    if (d->slot >= 0) {
        return idx >= 0 && idx < STRATEGY_MAX && d->slot < STRATEGY_PARAM_SLOTS;
    }
    size_t size = d->kind == STRATEGY_PARAM_PER_JOINT ? sizeof(real_t) * CHAIN_MAX_JOINTS
                  : d->kind == STRATEGY_PARAM_BOOL    ? sizeof(bool)
                                                      : sizeof(real_t);
    return d->offset <= sizeof(redundancy_params_t) - size;
}

real_t strategy_param_get(const redundancy_params_t *p, int idx, const strategy_param_t *d, int j)
{
    if (!param_place_ok(idx, d)) {
        return R_ZERO;
    }
    if (d->slot >= 0) {
        return p->strategy_param[idx][d->slot];
    }
    const void *f = (const unsigned char *)p + d->offset;
    if (d->kind == STRATEGY_PARAM_BOOL) {
        return *(const bool *)f ? R_ONE : R_ZERO;
    }
    if (d->kind == STRATEGY_PARAM_PER_JOINT) {
        return (j >= 0 && j < CHAIN_MAX_JOINTS) ? ((const real_t *)f)[j] : R_ZERO;
    }
    return *(const real_t *)f;
}

void strategy_param_set(redundancy_params_t *p, int idx, const strategy_param_t *d, int j, real_t v)
{
    if (!param_place_ok(idx, d)) {
        return;
    }
    if (d->slot >= 0) {
        p->strategy_param[idx][d->slot] = v;
        return;
    }
    void *f = (unsigned char *)p + d->offset;
    if (d->kind == STRATEGY_PARAM_BOOL) {
        *(bool *)f = r_gt(v, R_ZERO);
    } else if (d->kind == STRATEGY_PARAM_PER_JOINT) {
        if (j >= 0 && j < CHAIN_MAX_JOINTS) {
            ((real_t *)f)[j] = v;
        }
    } else {
        *(real_t *)f = v;
    }
}

/* v against d's range flags (finite, min, max): the per-cycle part of strategy_param_in_range */
static inline bool in_range(const strategy_param_t *d, real_t v)
{
    unsigned r = d->range;
    return r_isfinite(v) && (!(r & STRATEGY_RANGE_MIN) || !r_lt(v, d->min)) &&
           (!(r & STRATEGY_RANGE_MIN_OPEN) || r_gt(v, d->min)) && (!(r & STRATEGY_RANGE_MAX) || r_le(v, d->max));
}

bool strategy_param_in_range(const strategy_param_t *d, real_t v)
{
    return d->kind == STRATEGY_PARAM_BOOL || in_range(d, v);
}

void strategy_params_default(redundancy_params_t *p)
{
    for (int i = 0; i < STRATEGY_MAX; i++) {
        for (int k = 0; k < STRATEGY_PARAM_SLOTS; k++) {
            p->strategy_param[i][k] = R_ZERO;
        }
    }
    for (int i = 0; i < strategy_count && i < STRATEGY_MAX; i++) {
        const strategy_t *s = strategy_table[i];
        for (int k = 0; k < s->n_param && k < STRATEGY_MAX_PARAMS; k++) {
            int nj = s->param[k].kind == STRATEGY_PARAM_PER_JOINT ? CHAIN_MAX_JOINTS : 1;
            for (int j = 0; j < nj; j++) {
                strategy_param_set(p, i, &s->param[k], j, s->param[k].def);
            }
        }
    }
}

/* A declaration the defaults, the check and the loader can use. */
static bool strategy_well_formed(const strategy_t *s)
{
    bool ok = s->name != NULL && s->cost != NULL && s->n_param >= 0 && s->n_param <= STRATEGY_MAX_PARAMS &&
              (s->n_param == 0 || s->param != NULL) && s->n_trigger >= 0 && s->n_trigger <= STRATEGY_MAX_TRIGGERS &&
              (s->n_trigger == 0 || s->trigger != NULL) && (s->tier != STRATEGY_TIER_POLICY || s->n_trigger == 0) &&
              (s->tier == STRATEGY_TIER_INCIDENT || s->tier == STRATEGY_TIER_PREVENTION ||
               s->tier == STRATEGY_TIER_POLICY) &&
              s->policy_id < STRATEGY_POLICY_MAX && s->policy_id != STRATEGY_POLICY_HIERARCHY &&
              s->policy_id != STRATEGY_POLICY_REGIONS;
    for (int k = 0; ok && k < s->n_param; k++) {
        const strategy_param_t *d = &s->param[k];
        ok = d->key != NULL && d->unit != NULL &&
             (d->slot < 0 || (d->slot < STRATEGY_PARAM_SLOTS && d->kind == STRATEGY_PARAM_REAL)) &&
             strategy_param_in_range(d, d->def);
    }
    for (int t = 0; ok && t < s->n_trigger; t++) {
        ok = s->trigger[t].membership != NULL;
    }
    return ok;
}

bool strategy_table_check(int *bad)
{
    *bad = -1;
    for (int i = 0; i < strategy_count; i++) {
        const strategy_t *s = strategy_table[i];
        bool ok = i < STRATEGY_MAX && strategy_well_formed(s);
        for (int k = 0; ok && k < s->n_param; k++) {
            ok = param_place_ok(i, &s->param[k]);
        }
        for (int o = 0; ok && o < i; o++) {
            /* one name, one telemetry id and one policy id per strategy */
            ok = !name_eq(strategy_table[o]->name, s->name) && strategy_table[o]->telemetry_id != s->telemetry_id &&
                 (s->policy_id < 0 || strategy_table[o]->policy_id != s->policy_id);
        }
        if (!ok) {
            *bad = i;
            return false;
        }
    }
    return true;
}

/* Run every cycle (redundancy_params_check): the values straight from their places, no call per value. */
bool strategy_params_check(const redundancy_params_t *p, int n_joints, int *bad)
{
    *bad = -1;
    int nj_max = n_joints < CHAIN_MAX_JOINTS ? n_joints : CHAIN_MAX_JOINTS;
    for (int i = 0; i < strategy_count && i < STRATEGY_MAX; i++) {
        const strategy_t *s = strategy_table[i];
        bool ok = true;
        for (int k = 0; ok && k < s->n_param && k < STRATEGY_MAX_PARAMS; k++) {
            const strategy_param_t *d = &s->param[k];
            if (d->kind == STRATEGY_PARAM_BOOL) {
                continue;
            }
            if (!param_place_ok(i, d)) {
                ok = false;
                break;
            }
            const real_t *v = d->slot >= 0 ? &p->strategy_param[i][d->slot]
                                            : (const real_t *)(const void *)((const unsigned char *)p + d->offset);
            int nj = d->kind == STRATEGY_PARAM_PER_JOINT ? nj_max : 1;
            for (int j = 0; ok && j < nj; j++) {
                ok = in_range(d, v[j]);
            }
        }
        if (!ok) {
            *bad = i;
            return false;
        }
    }
    return strategy_count <= STRATEGY_MAX;
}

real_t strategy_membership(real_t x, real_t threshold, real_t band)
{
    if (!r_gt(band, R_ZERO)) {
        return r_gt(x, threshold) ? R_ONE : R_ZERO;
    }
    real_t u = r_clamp(r_add(r_div(r_sub(x, threshold), band), R(0.5)), R_ZERO, R_ONE);
    /* smoothstep 3u² − 2u³: zero slope at both ends, so weights start and stop gently */
    return r_mul(r_sq(u), r_sub(R(3.0), r_add(u, u)));
}

vec3_t strategy_point_velocity(const kin_state_t *ks, int link, vec3_t p, const real_t *qd)
{
    vec3_t v = vec3_zero();
    int last = link < ks->n ? link : ks->n;
    for (int i = 1; i <= last; i++) {
        vec3_t z = kinematics_axis(ks, i);
        vec3_t o = kinematics_axis_origin(ks, i);
        v = vec3_mac(vec3_cross(z, vec3_sub(p, o)), qd[i - 1], v);
    }
    return v;
}

real_t strategy_max_velocity_ratio(const chain_model_t *m, const real_t *qd)
{
    real_t worst = R_ZERO;
    for (int i = 0; i < m->n_joints; i++) {
        worst = r_max(worst, r_div(r_abs(qd[i]), m->joint[i].qd_max_rad_s));
    }
    return worst;
}
