#include "ctl_obstacles.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "scene_obstacles.h"

int ctl_obstacles_setup(ctl_t *c, char *err, size_t errlen)
{
    const ctl_setup_t *S = c->S;
    bool known = S->have_scn && S->scn.obstacles_known;
    c->obstacles_ready = false;
    char cpath[256];
    snprintf(cpath, sizeof cpath, "config/robots/%s_collision.ini", S->model.name);
    if (S->has_body) {
        /* the humanoid: its collision model's base-fixed box is the torso, the arm's only obstacle; app_body
         * computes the link–torso proximities every cycle and hands them to FCC/OA (app_body_set_self_collision).
         * A scene's obstacles would stand in the world while the arm's base rides on the pelvis: not known */
        if (known) {
            snprintf(err, errlen, "%s: obstacles_known is not for the humanoid (only its torso is known)", S->scn.name);
            return -1;
        }
        if (app_obstacles_init(&c->obstacles, cpath, &S->model, err, errlen) != 0) {
            return -1;
        }
        app_body_set_self_collision(&c->body, &c->obstacles);
        return 0;
    }
    FILE *f = fopen(cpath, "r");
    if (f == NULL) {
        if (known) {
            snprintf(err, errlen, "obstacles_known = true but %s does not open", cpath);
            return -1;
        }
        return 0; /* no collision model: ARM_SCENE is refused with that reason */
    }
    fclose(f);
    if (app_obstacles_init(&c->obstacles, cpath, &S->model, err, errlen) != 0) {
        return -1;
    }
    c->obstacles_ready = true;
    if (!known) {
        return 0;
    }
    if (S->scn.scene_path[0] == '\0') {
        snprintf(err, errlen, "%s: obstacles_known = true but the scenario has no scene", S->scn.name);
        return -1;
    }
    scene_obstacle_t so[APP_MAX_OBSTACLES];
    int n = scene_obstacles_load(S->scn.scene_path, so, APP_MAX_OBSTACLES, err, errlen);
    if (n < 0) {
        return -1;
    }
    app_obstacle_spec_t spec[APP_MAX_OBSTACLES];
    for (int k = 0; k < n; k++) {
        spec[k].shape = so[k].shape;
        memcpy(spec[k].xyz_m, so[k].xyz_m, sizeof spec[k].xyz_m);
        memcpy(spec[k].size_m, so[k].size_m, sizeof spec[k].size_m);
        coll_rpy_to_quat(so[k].rpy_rad, spec[k].quat_wxyz);
    }
    if (app_obstacles_stage(&c->obstacles, 0, n, spec, err, errlen) != 0) {
        return -1;
    }
    app_ctl_set_proximity_source(&c->app, app_obstacles_proximities, &c->obstacles);
    return 0;
}

int ctl_obstacles_stage_scene(app_obstacles_t *o, bool ready, const lcm_link_scene_t *sc, char *why, size_t len)
{
    if (!ready) {
        snprintf(why, len, "scene %d refused: no collision model for this robot (config/robots/<name>_collision.ini), "
                 "or the humanoid (only its torso is known)", (int)sc->scene_id);
        return -1;
    }
    int n = sc->n_obstacles;
    if (n < 0 || n > APP_MAX_OBSTACLES) {
        snprintf(why, len, "scene %d refused: %d obstacles, at most %d", (int)sc->scene_id, n, APP_MAX_OBSTACLES);
        return -1;
    }
    app_obstacle_spec_t spec[APP_MAX_OBSTACLES];
    for (int k = 0; k < n; k++) {
        const armlcm_obstacle_t *ob = &sc->obstacles[k];
        spec[k].shape = ob->shape; /* obstacle_t's SHAPE_ codes are app_obstacle_spec_t's */
        memcpy(spec[k].xyz_m, ob->pose.position_m, sizeof spec[k].xyz_m);
        memcpy(spec[k].quat_wxyz, ob->pose.quat_wxyz, sizeof spec[k].quat_wxyz);
        memcpy(spec[k].size_m, ob->size_m, sizeof spec[k].size_m);
    }
    return app_obstacles_stage(o, sc->scene_id, n, spec, why, len);
}
