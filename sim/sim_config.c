#include "sim_config.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"

void sim_config_defaults(sim_config_t *c, int n_joints)
{
    memset(c, 0, sizeof *c);
    c->dt_s = 1e-3;
    c->world_erp = 0.2;   /* ODE's default */
    c->world_cfm = 1e-10; /* ODE's double-precision default */
    c->contact_mu = 0.8;
    c->contact_erp = 0.2;
    c->contact_cfm = 1e-5;
    c->contact_max_per_pair = 4;
    c->tool_radius_m = 0.0;
    c->n_joints = n_joints;
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        c->link_radius_m[i] = 0.04;
    }
    sim_pelvis_config_t *p = &c->pelvis;
    static const double qmin[] = {-0.10, -0.08, 0.45, -1.5708}, qmax[] = {0.10, 0.08, 0.78, 1.5708};
    static const double home[] = {0, 0, 0.72, 0}, effort[] = {2000, 2000, 2000, 200};
    for (int k = 0; k < SIM_PELVIS_DOF; k++) {
        p->q_min[k] = qmin[k];
        p->q_max[k] = qmax[k];
        p->home[k] = home[k];
        p->effort_max[k] = effort[k];
        p->damping[k] = 0;
        p->rotor[k] = 0;
    }
    p->carriage_mass_kg = 0.5;
    p->pelvis_mass_kg = 11.87;
    p->pelvis_box_m[0] = 0.2, p->pelvis_box_m[1] = 0.3, p->pelvis_box_m[2] = 0.15;
    p->torso_mass_kg = 24.99;
    p->torso_com_m[2] = 0.25;
    p->torso_inertia_kgm2[0] = 0.8, p->torso_inertia_kgm2[1] = 0.7, p->torso_inertia_kgm2[2] = 0.4;
    p->torso_box_m[0] = 0.25, p->torso_box_m[1] = 0.34, p->torso_box_m[2] = 0.45;
    p->torso_box_center_m[2] = 0.28;
    p->arm_mount_m[1] = -0.242, p->arm_mount_m[2] = 0.456;
}

typedef enum { K_DOUBLE, K_VEC3, K_INT, K_BOOL } key_type_t;

typedef struct {
    const char *key;
    key_type_t type;
    size_t offset; /* into sim_config_t (sections sim, pelvis) */
} key_def_t;

#define KD(k, t, field) {k, t, offsetof(sim_config_t, field)}

static const key_def_t sim_keys[] = {
    KD("dt_s", K_DOUBLE, dt_s),
    KD("world_erp", K_DOUBLE, world_erp),
    KD("world_cfm", K_DOUBLE, world_cfm),
    KD("contact_mu", K_DOUBLE, contact_mu),
    KD("contact_erp", K_DOUBLE, contact_erp),
    KD("contact_cfm", K_DOUBLE, contact_cfm),
    KD("contact_max_per_pair", K_INT, contact_max_per_pair),
    KD("tool_radius_m", K_DOUBLE, tool_radius_m),
};

static const key_def_t pelvis_keys[] = {
    KD("enabled", K_BOOL, pelvis.enabled),
    KD("x_min_m", K_DOUBLE, pelvis.q_min[SIM_PELVIS_X]),
    KD("x_max_m", K_DOUBLE, pelvis.q_max[SIM_PELVIS_X]),
    KD("y_min_m", K_DOUBLE, pelvis.q_min[SIM_PELVIS_Y]),
    KD("y_max_m", K_DOUBLE, pelvis.q_max[SIM_PELVIS_Y]),
    KD("z_min_m", K_DOUBLE, pelvis.q_min[SIM_PELVIS_Z]),
    KD("z_max_m", K_DOUBLE, pelvis.q_max[SIM_PELVIS_Z]),
    KD("yaw_min_rad", K_DOUBLE, pelvis.q_min[SIM_PELVIS_YAW]),
    KD("yaw_max_rad", K_DOUBLE, pelvis.q_max[SIM_PELVIS_YAW]),
    KD("home_m", K_VEC3, pelvis.home[0]),
    KD("home_yaw_rad", K_DOUBLE, pelvis.home[SIM_PELVIS_YAW]),
    KD("carriage_mass_kg", K_DOUBLE, pelvis.carriage_mass_kg),
    KD("pelvis_mass_kg", K_DOUBLE, pelvis.pelvis_mass_kg),
    KD("pelvis_box_m", K_VEC3, pelvis.pelvis_box_m),
    KD("torso_mass_kg", K_DOUBLE, pelvis.torso_mass_kg),
    KD("torso_com_m", K_VEC3, pelvis.torso_com_m),
    KD("torso_inertia_kgm2", K_VEC3, pelvis.torso_inertia_kgm2),
    KD("torso_box_m", K_VEC3, pelvis.torso_box_m),
    KD("torso_box_center_m", K_VEC3, pelvis.torso_box_center_m),
    KD("slider_damping_ns_m", K_DOUBLE, pelvis.damping[SIM_PELVIS_X]),
    KD("yaw_damping_nms_rad", K_DOUBLE, pelvis.damping[SIM_PELVIS_YAW]),
    KD("force_max_n", K_DOUBLE, pelvis.effort_max[SIM_PELVIS_X]),
    KD("yaw_torque_max_nm", K_DOUBLE, pelvis.effort_max[SIM_PELVIS_YAW]),
    KD("slider_rotor_mass_kg", K_DOUBLE, pelvis.rotor[SIM_PELVIS_X]),
    KD("yaw_rotor_inertia_kgm2", K_DOUBLE, pelvis.rotor[SIM_PELVIS_YAW]),
    KD("arm_mount_m", K_VEC3, pelvis.arm_mount_m),
};

typedef struct {
    sim_config_t *c;
    cfg_error_t *err;
    int n_joints;
} loader_t;

static int set_key(loader_t *L, const key_def_t *defs, size_t n, const char *section, const char *key,
                   const char *value)
{
    for (size_t k = 0; k < n; k++) {
        if (strcmp(defs[k].key, key) != 0) {
            continue;
        }
        char *base = (char *)L->c + defs[k].offset;
        switch (defs[k].type) {
        case K_DOUBLE:
            if (cfg_parse_double(value, (double *)(void *)base) != 0 || !isfinite(*(double *)(void *)base)) {
                cfg_error(L->err, section, key, "'%s' is not a number", value);
                return 0;
            }
            return 1;
        case K_VEC3:
            if (cfg_parse_vector(value, (double *)(void *)base, 3) != 0) {
                cfg_error(L->err, section, key, "'%s' is not 3 numbers", value);
                return 0;
            }
            return 1;
        case K_INT: {
            long v;
            if (cfg_parse_int(value, &v) != 0 || v < 1 || v > 64) {
                cfg_error(L->err, section, key, "'%s' is not an integer in 1..64", value);
                return 0;
            }
            *(int *)(void *)base = (int)v;
            return 1;
        }
        case K_BOOL: {
            bool b;
            if (cfg_parse_bool(value, &b) != 0) {
                cfg_error(L->err, section, key, "'%s' is not a boolean", value);
                return 0;
            }
            *(int *)(void *)base = b ? 1 : 0;
            return 1;
        }
        }
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    if (strcmp(section, "sim") == 0) {
        int ok = set_key(L, sim_keys, sizeof sim_keys / sizeof sim_keys[0], section, key, value);
        /* range-check here too, so the error carries the line (check() repeats it for defaults) */
        if (ok && strcmp(key, "dt_s") == 0 && !(L->c->dt_s > 0 && L->c->dt_s <= 1e-3)) {
            cfg_error(L->err, section, key, "'%s' must be in (0, 0.001] s", value);
            return 0;
        }
        return ok;
    }
    if (strcmp(section, "pelvis") == 0) {
        int ok = set_key(L, pelvis_keys, sizeof pelvis_keys / sizeof pelvis_keys[0], section, key, value);
        /* the slider keys set the x entry; y and z share it */
        sim_pelvis_config_t *p = &L->c->pelvis;
        p->damping[SIM_PELVIS_Y] = p->damping[SIM_PELVIS_Z] = p->damping[SIM_PELVIS_X];
        p->effort_max[SIM_PELVIS_Y] = p->effort_max[SIM_PELVIS_Z] = p->effort_max[SIM_PELVIS_X];
        p->rotor[SIM_PELVIS_Y] = p->rotor[SIM_PELVIS_Z] = p->rotor[SIM_PELVIS_X];
        return ok;
    }
    int idx = cfg_section_index(section, "sim", CHAIN_MAX_JOINTS);
    if (idx > 0) {
        if (idx > L->n_joints) {
            cfg_error(L->err, section, key, "the robot has only %d joints", L->n_joints);
            return 0;
        }
        double *dst = NULL;
        if (strcmp(key, "damping_nms_rad") == 0) {
            dst = &L->c->damping_nms_rad[idx - 1];
        } else if (strcmp(key, "coulomb_nm") == 0) {
            dst = &L->c->coulomb_nm[idx - 1];
        } else if (strcmp(key, "link_radius_m") == 0) {
            dst = &L->c->link_radius_m[idx - 1];
        } else {
            cfg_error(L->err, section, key, "unknown key");
            return 0;
        }
        if (cfg_parse_double(value, dst) != 0 || !isfinite(*dst) || *dst < 0) {
            cfg_error(L->err, section, key, "'%s' is not a number >= 0", value);
            return 0;
        }
        return 1;
    }
    cfg_error(L->err, section, key, "unknown section");
    return 0;
}

static int check(const sim_config_t *c, cfg_error_t *e)
{
    if (!(c->dt_s > 0 && c->dt_s <= 1e-3)) {
        cfg_error(e, "sim", "dt_s", "must be in (0, 0.001] s");
    } else if (!(c->world_erp > 0 && c->world_erp <= 1) || !(c->contact_erp > 0 && c->contact_erp <= 1)) {
        cfg_error(e, "sim", "erp", "world_erp and contact_erp must be in (0, 1]");
    } else if (!(c->world_cfm >= 0) || !(c->contact_cfm >= 0) || !(c->contact_mu >= 0)) {
        cfg_error(e, "sim", "cfm", "world_cfm, contact_cfm and contact_mu must be >= 0");
    } else if (c->tool_radius_m < 0) {
        cfg_error(e, "sim", "tool_radius_m", "must be >= 0");
    } else if (c->pelvis.enabled) {
        const sim_pelvis_config_t *p = &c->pelvis;
        for (int k = 0; k < SIM_PELVIS_DOF; k++) {
            if (!(p->q_min[k] < p->q_max[k]) || p->home[k] < p->q_min[k] || p->home[k] > p->q_max[k]) {
                cfg_error(e, "pelvis", "limits", "degree of freedom %d: need min < max and home within", k);
                return -1;
            }
            if (!(p->effort_max[k] > 0) || p->damping[k] < 0 || p->rotor[k] < 0) {
                cfg_error(e, "pelvis", "effort", "need force/torque max > 0, damping and rotor >= 0");
                return -1;
            }
        }
        if (!(p->carriage_mass_kg > 0 && p->pelvis_mass_kg > 0 && p->torso_mass_kg > 0)) {
            cfg_error(e, "pelvis", "mass", "carriage, pelvis and torso masses must be > 0");
        }
        if (p->q_max[SIM_PELVIS_YAW] - p->q_min[SIM_PELVIS_YAW] > 6.0) {
            cfg_error(e, "pelvis", "yaw_max_rad", "the yaw range must be below 6 rad (ODE stops)");
        }
    }
    return e->failed ? -1 : 0;
}

int sim_config_load(const char *path, int n_joints, sim_config_t *c, char *err, size_t errlen)
{
    cfg_error_t e;
    loader_t L;
    sim_config_defaults(c, n_joints);
    cfg_error_init(&e, path, err, errlen);
    L.c = c;
    L.err = &e;
    L.n_joints = n_joints;
    int ret = cfg_ini_parse_file(path, handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    if (check(c, &e) != 0) {
        (void)cfg_error_finish(&e, 0);
        return -1;
    }
    return 0;
}
