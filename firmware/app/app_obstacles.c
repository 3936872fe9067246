#include "app_obstacles.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "scalar_conv.h"

int app_obstacles_init(app_obstacles_t *o, const char *path, const chain_model_t *m, char *err, size_t errlen)
{
    memset(o, 0, sizeof *o);
    if (collision_config_load(path, &o->coll, err, errlen) != 0 ||
        collision_config_check(&o->coll, m, err, errlen) != 0) {
        return -1;
    }
    prox_params_default(&o->coll, &o->params);
    for (int k = 0; k < o->coll.n_shapes; k++) {
        o->n_fixed += o->coll.shape[k].link == 0;
    }
    o->min_distance_m = 1e9;
    o->active_scene_id = -1;
    return 0;
}

/* R (row-major, the primitive's axes in the base frame) of the unit quaternion q = (w, x, y, z). */
static void quat_to_R(const double q[4], double R[9])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    R[0] = 1 - 2 * (y * y + z * z);
    R[1] = 2 * (x * y - w * z);
    R[2] = 2 * (x * z + w * y);
    R[3] = 2 * (x * y + w * z);
    R[4] = 1 - 2 * (x * x + z * z);
    R[5] = 2 * (y * z - w * x);
    R[6] = 2 * (x * z - w * y);
    R[7] = 2 * (y * z + w * x);
    R[8] = 1 - 2 * (x * x + y * y);
}

int app_obstacles_stage(app_obstacles_t *o, int32_t scene_id, int n, const app_obstacle_spec_t *spec, char *why,
                        size_t whylen)
{
    if (n < 0 || n > APP_MAX_OBSTACLES) {
        snprintf(why, whylen, "scene %d refused: %d obstacles, at most %d", (int)scene_id, n, APP_MAX_OBSTACLES);
        return -1;
    }
    coll_shape_t tmp[APP_MAX_OBSTACLES];
    memset(tmp, 0, sizeof tmp);
    for (int k = 0; k < n; k++) {
        const app_obstacle_spec_t *sp = &spec[k];
        double n2 = 0;
        bool finite = true;
        for (int i = 0; i < 4; i++) {
            finite = finite && isfinite(sp->quat_wxyz[i]);
            n2 += sp->quat_wxyz[i] * sp->quat_wxyz[i];
        }
        for (int i = 0; i < 3; i++) {
            finite = finite && isfinite(sp->xyz_m[i]) && isfinite(sp->size_m[i]);
        }
        if (!finite) {
            snprintf(why, whylen, "scene %d refused: obstacle %d has a number that is NaN or infinite", (int)scene_id, k);
            return -1;
        }
        if (fabs(n2 - 1.0) > 1e-3) {
            snprintf(why, whylen, "scene %d refused: obstacle %d's orientation is not a unit quaternion", (int)scene_id,
                     k);
            return -1;
        }
        int used = sp->shape == 0 ? 3 : (sp->shape == 1 ? 2 : 1);
        for (int i = 0; i < used; i++) {
            if (!(sp->size_m[i] > 0 && sp->size_m[i] <= 10.0)) {
                snprintf(why, whylen, "scene %d refused: obstacle %d's size %g m outside (0, 10] m", (int)scene_id, k,
                         sp->size_m[i]);
                return -1;
            }
        }
        double R[9];
        quat_to_R(sp->quat_wxyz, R);
        if (coll_obstacle_make(sp->shape, sp->xyz_m, R, sp->size_m, &tmp[k]) != 0) {
            snprintf(why, whylen, "scene %d refused: obstacle %d has an unknown shape %d", (int)scene_id, k, sp->shape);
            return -1;
        }
    }
    memcpy(o->staged, tmp, sizeof(coll_shape_t) * (size_t)n);
    o->n_staged = n;
    o->staged_scene_id = scene_id;
    o->have_staged = true;
    snprintf(why, whylen, "scene %d: %d obstacles, in effect from the next cycle", (int)scene_id, n);
    return 0;
}

int app_obstacles_proximities(void *ctx, const kin_state_t *ks, proximity_t *out, int cap)
{
    app_obstacles_t *o = ctx;
    if (o->have_staged) {
        memcpy(o->active, o->staged, sizeof(coll_shape_t) * (size_t)o->n_staged);
        o->n_active = o->n_staged;
        o->active_scene_id = o->staged_scene_id;
        o->have_staged = false;
        o->scenes_applied++;
    }
    o->min_distance_m = 1e9;
    o->min_link = 0;
    if (o->n_active == 0 && o->n_fixed == 0) {
        memset(&o->stats, 0, sizeof o->stats);
        return 0;
    }
    int n = prox_compute(&o->coll, ks, o->active, o->n_active, &o->params, out, cap, &o->stats);
    if (n < 0) {
        return 0;
    }
    if (n > 0) {
        o->min_distance_m = r_to_double(out[0].distance_m);
        o->min_link = out[0].link;
    }
    return n;
}
