/* libFuzzer target: the simulator's loaders on arbitrary files (they take a
 * path: fed through a memfd). The first byte picks the loader:
 *   even: the scene loader (sim/scene.c, sim_scene_load);
 *   odd:  the simulator config (sim/sim_config.c, sim_config_load) for an
 *         arm of 1 + (byte >> 1) % 7 joints.
 * Invariants: a refusal names the file; an accepted scene has its objects
 * within the array, valid shapes, positive finite sizes, non-negative mass
 * and terminated names; an accepted sim config has a step in (0, 1 ms],
 * finite non-negative damping, friction and radii. */
#define _GNU_SOURCE /* fuzz_support.h: memfd_create */
#include <math.h>

#include "chain.h"
#include "fuzz_support.h"
#include "scene.h"
#include "sim_config.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define CHECK(c) FUZZ_CHECK("fuzz_sim_configs", c)

static fuzz_file_t file_ = {.fd = -2};

static int finite_n(const double *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static void check_scene(const sim_scene_t *s)
{
    CHECK(memchr(s->robot_file, 0, sizeof s->robot_file) && memchr(s->sim_file, 0, sizeof s->sim_file));
    CHECK(isfinite(s->ground_z_m));
    CHECK(s->n_objects >= 0 && s->n_objects <= SIM_MAX_OBJECTS);
    for (int i = 0; i < s->n_objects; i++) {
        const sim_object_t *o = &s->object[i];
        CHECK(o->shape == SIM_SHAPE_BOX || o->shape == SIM_SHAPE_CYLINDER || o->shape == SIM_SHAPE_SPHERE);
        int dims = o->shape == SIM_SHAPE_BOX ? 3 : (o->shape == SIM_SHAPE_CYLINDER ? 2 : 1);
        for (int j = 0; j < dims; j++) {
            CHECK(isfinite(o->size_m[j]) && o->size_m[j] > 0);
        }
        CHECK(finite_n(o->xyz_m, 3) && finite_n(o->rpy_rad, 3));
        CHECK(isfinite(o->mass_kg) && o->mass_kg >= 0);
        CHECK(memchr(o->name, 0, sizeof o->name) != NULL);
    }
    const sim_debris_params_t *d = &s->debris;
    if (d->enabled) {
        CHECK(d->n_boxes >= 0);
        CHECK(finite_n(d->region_min_m, 2) && finite_n(d->region_max_m, 2) && isfinite(d->base_z_m));
        CHECK(isfinite(d->size_min_m) && isfinite(d->size_max_m) && d->size_min_m > 0 &&
              d->size_min_m <= d->size_max_m);
        CHECK(isfinite(d->density_kg_m3) && d->density_kg_m3 > 0);
        CHECK(isfinite(d->settle_s) && d->settle_s >= 0 && isfinite(d->settle_v_max_m_s));
    }
}

static void check_sim(const sim_config_t *c, int n)
{
    CHECK(isfinite(c->dt_s) && c->dt_s > 0 && c->dt_s <= 1e-3);
    CHECK(isfinite(c->world_erp) && isfinite(c->world_cfm) && isfinite(c->contact_mu));
    CHECK(isfinite(c->contact_erp) && isfinite(c->contact_cfm) && c->contact_max_per_pair >= 0);
    CHECK(isfinite(c->tool_radius_m) && c->tool_radius_m >= 0);
    CHECK(c->n_joints == n);
    for (int i = 0; i < n; i++) {
        CHECK(isfinite(c->damping_nms_rad[i]) && c->damping_nms_rad[i] >= 0);
        CHECK(isfinite(c->coulomb_nm[i]) && c->coulomb_nm[i] >= 0);
        CHECK(isfinite(c->link_radius_m[i]) && c->link_radius_m[i] >= 0);
    }
    const sim_pelvis_config_t *p = &c->pelvis;
    if (p->enabled) {
        for (int k = 0; k < SIM_PELVIS_DOF; k++) {
            CHECK(isfinite(p->q_min[k]) && isfinite(p->q_max[k]) && p->q_min[k] <= p->q_max[k]);
            CHECK(isfinite(p->home[k]) && isfinite(p->damping[k]) && isfinite(p->effort_max[k]));
        }
        CHECK(isfinite(p->pelvis_mass_kg) && isfinite(p->torso_mass_kg) && isfinite(p->carriage_mass_kg));
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || size > FUZZ_MAX_TEXT) {
        return 0;
    }
    if (fuzz_file_write(&file_, data + 1, size - 1) != 0) {
        return 0;
    }
    char err[512];
    if ((data[0] & 1u) == 0) {
        static sim_scene_t s;
        if (sim_scene_load(file_.path, &s, err, sizeof err) != 0) {
            CHECK(fuzz_err_names(err, sizeof err, file_.path));
        } else {
            check_scene(&s);
        }
    } else {
        static sim_config_t c;
        int n = 1 + (data[0] >> 1) % 7;
        if (sim_config_load(file_.path, n, &c, err, sizeof err) != 0) {
            CHECK(fuzz_err_names(err, sizeof err, file_.path));
        } else {
            check_sim(&c, n);
        }
    }
    return 0;
}
