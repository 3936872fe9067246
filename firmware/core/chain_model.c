#include "chain_model.h"

static chain_error_t fail_at(chain_error_where_t *w, int joint, const char *field, chain_error_t e)
{
    if (w) {
        w->joint = joint;
        w->field = field;
    }
    return e;
}

static bool rotation_ok(const mat3_t *R)
{
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            if (!r_isfinite(R->m[i][j])) {
                return false;
            }
            real_t dot = R_ZERO;
            for (int k = 0; k < 3; k++) {
                dot = r_mac(R->m[i][k], R->m[j][k], dot);
            }
            real_t want = i == j ? R_ONE : R_ZERO;
            if (r_gt(r_abs(r_sub(dot, want)), R(1e-3))) {
                return false;
            }
        }
    }
    return true;
}

chain_error_t chain_validate(const chain_model_t *m, chain_error_where_t *where)
{
    if (m->n_joints < 1 || m->n_joints > CHAIN_MAX_JOINTS) {
        return fail_at(where, 0, "n_joints", CHAIN_ERR_JOINT_COUNT);
    }
    if (!rotation_ok(&m->base.R)) {
        return fail_at(where, 0, "base.rpy_rad", CHAIN_ERR_NOT_ROTATION);
    }
    if (!rotation_ok(&m->tool.R)) {
        return fail_at(where, 0, "tool", CHAIN_ERR_NOT_ROTATION);
    }
    for (int k = 0; k < 3; k++) {
        if (!r_isfinite(m->base.p.x[k])) {
            return fail_at(where, 0, "base.xyz_m", CHAIN_ERR_NOT_FINITE);
        }
        if (!r_isfinite(m->tool.p.x[k])) {
            return fail_at(where, 0, "tool", CHAIN_ERR_NOT_FINITE);
        }
        if (!r_isfinite(m->gravity_m_s2.x[k])) {
            return fail_at(where, 0, "gravity_m_s2", CHAIN_ERR_NOT_FINITE);
        }
    }
    if (m->wrist_center_frame < 0 || m->wrist_center_frame > m->n_joints) {
        return fail_at(where, 0, "wrist_center_frame", CHAIN_ERR_WRIST_FRAME);
    }
    for (int i = 0; i < m->n_joints; i++) {
        const chain_joint_t *j = &m->joint[i];
        int n = i + 1;
        const struct {
            real_t v;
            const char *name;
        } finite[] = {
            {j->a_m, "a_m"},
            {j->alpha_rad, "alpha_rad"},
            {j->d_m, "d_m"},
            {j->theta_offset_rad, "theta_offset_rad"},
            {j->q_min_rad, "q_min_rad"},
            {j->q_max_rad, "q_max_rad"},
            {j->qd_max_rad_s, "qd_max_rad_s"},
            {j->qdd_max_rad_s2, "qdd_max_rad_s2"},
            {j->tau_max_nm, "tau_max_nm"},
            {j->mass_kg, "mass_kg"},
            {j->com_m.x[0], "com_m"},
            {j->com_m.x[1], "com_m"},
            {j->com_m.x[2], "com_m"},
            {j->inertia_kgm2[0], "inertia_kgm2"},
            {j->inertia_kgm2[1], "inertia_kgm2"},
            {j->inertia_kgm2[2], "inertia_kgm2"},
            {j->inertia_kgm2[3], "inertia_kgm2"},
            {j->inertia_kgm2[4], "inertia_kgm2"},
            {j->inertia_kgm2[5], "inertia_kgm2"},
            {j->rotor_inertia_kgm2, "rotor_inertia_kgm2"},
            {j->home_rad, "home_rad"},
        };
        for (unsigned k = 0; k < sizeof finite / sizeof finite[0]; k++) {
            if (!r_isfinite(finite[k].v)) {
                return fail_at(where, n, finite[k].name, CHAIN_ERR_NOT_FINITE);
            }
        }
        if (!r_lt(j->q_min_rad, j->q_max_rad)) {
            return fail_at(where, n, "q_min_rad", CHAIN_ERR_LIMIT_ORDER);
        }
        if (!r_gt(j->qd_max_rad_s, R_ZERO)) {
            return fail_at(where, n, "qd_max_rad_s", CHAIN_ERR_NOT_POSITIVE);
        }
        if (!r_gt(j->qdd_max_rad_s2, R_ZERO)) {
            return fail_at(where, n, "qdd_max_rad_s2", CHAIN_ERR_NOT_POSITIVE);
        }
        if (!r_gt(j->tau_max_nm, R_ZERO)) {
            return fail_at(where, n, "tau_max_nm", CHAIN_ERR_NOT_POSITIVE);
        }
        if (r_lt(j->mass_kg, R_ZERO)) {
            return fail_at(where, n, "mass_kg", CHAIN_ERR_NOT_POSITIVE);
        }
        if (r_lt(j->rotor_inertia_kgm2, R_ZERO)) {
            return fail_at(where, n, "rotor_inertia_kgm2", CHAIN_ERR_NOT_POSITIVE);
        }
        for (int k = 0; k < 3; k++) {
            if (r_lt(j->inertia_kgm2[k], R_ZERO)) {
                return fail_at(where, n, "inertia_kgm2", CHAIN_ERR_NOT_POSITIVE);
            }
        }
        if (r_lt(j->home_rad, j->q_min_rad) || r_gt(j->home_rad, j->q_max_rad)) {
            return fail_at(where, n, "home_rad", CHAIN_ERR_HOME_LIMITS);
        }
    }
    return fail_at(where, 0, "", CHAIN_OK);
}

const char *chain_strerror(chain_error_t e)
{
    switch (e) {
    case CHAIN_OK:
        return "ok";
    case CHAIN_ERR_JOINT_COUNT:
        return "joint count outside 1..7";
    case CHAIN_ERR_NOT_FINITE:
        return "value is not a finite number";
    case CHAIN_ERR_LIMIT_ORDER:
        return "lower limit is not below the upper limit";
    case CHAIN_ERR_NOT_POSITIVE:
        return "value must be positive";
    case CHAIN_ERR_NOT_ROTATION:
        return "rotation is not orthonormal";
    case CHAIN_ERR_WRIST_FRAME:
        return "wrist_center_frame outside 0..n_joints";
    case CHAIN_ERR_HOME_LIMITS:
        return "home position outside the joint limits";
    }
    return "unknown error";
}
