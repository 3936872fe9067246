/* The strategy table: adding a strategy is its file plus one line in STRATEGY_LIST. */
#include <stddef.h>

#include "strategy.h"

/* One line per strategy: X(name) for the `const strategy_t strategy_<name>` of strategy/<name>.c. */
#define STRATEGY_LIST(X)                                                                  \
    X(fcc_oa)   /* incident handler: torque / proximity (Lau & Wai §3, 1) */             \
    X(sjvem)    /* prevention: singularity / joint velocity (§3, 2) */                   \
    X(mjac)     /* prevention: mid-range joint angles (§3, 3) */                         \
    X(ieo)      /* free motion: internal energy (§3, 4) */                               \
    X(explicit) /* explicit function of time (Policy 2, Fig. 9) */                       \
    X(hold)     /* redundant joint held (Policy 1) */                                    \
    X(escape)   /* escapable-singularity avoidance (Jeong & Lee 2022) */

#define STRATEGY_DECLARE(n) extern const strategy_t strategy_##n;
#define STRATEGY_ENTRY(n) &strategy_##n,
STRATEGY_LIST(STRATEGY_DECLARE)

const strategy_t *const strategy_table[] = {STRATEGY_LIST(STRATEGY_ENTRY)};

const int strategy_count = (int)(sizeof strategy_table / sizeof strategy_table[0]);

/* bounded by the table length; compares at most 32 characters per name */
static bool name_eq(const char *a, const char *b)
{
    for (int i = 0; i < 32; i++) {
        if (a[i] != b[i]) {
            return false;
        }
        if (a[i] == '\0') {
            return true;
        }
    }
    return false;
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
