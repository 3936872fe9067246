/*
 * app_obstacles - the obstacles the controller knows, turned into the link–obstacle proximities
 * FCC/OA acts on (issue 17). The robot's collision geometry (config/robots/<robot>_collision.ini,
 * collision_config.h) against a set of convex obstacles (the scenario's scene, or ARM_SCENE over
 * LCM), distances by libccd (hal/proximity_ccd.h), every cycle, from the cycle's own kinematics
 * pass (app_ctl_set_proximity_source). A new set is staged (validated, copied into fixed storage)
 * and takes effect at the start of the next cycle: no allocation, and never half a set.
 */
#ifndef APP_OBSTACLES_H
#define APP_OBSTACLES_H

#include <stdbool.h>
#include <stddef.h>

#include "collision_config.h"
#include "kinematics.h"
#include "proximity_ccd.h"
#include "strategy/strategy.h"

#define APP_MAX_OBSTACLES PROX_MAX_OBSTACLES

/** One obstacle as ARM_SCENE's obstacle_t gives it (base frame). */
typedef struct {
    int shape;            /* 0 box (size = full lengths), 1 cylinder (radius, length), 2 sphere (radius) */
    double xyz_m[3];      /* centre (m) */
    double quat_wxyz[4];  /* orientation, unit */
    double size_m[3];     /* m, see shape */
} app_obstacle_spec_t;

typedef struct {
    coll_model_t coll;
    prox_params_t params;
    int n_fixed;          /* the model's base-fixed (link-0) shapes, obstacles in every cycle: the HUBO torso */
    coll_shape_t active[APP_MAX_OBSTACLES];
    int n_active;
    int32_t active_scene_id;
    coll_shape_t staged[APP_MAX_OBSTACLES];
    int n_staged;
    int32_t staged_scene_id;
    bool have_staged;
    /* the last cycle's result */
    double min_distance_m; /* the nearest link–obstacle distance (m), 1e9 with none in range */
    int min_link;          /* its link (1-based), 0 with none */
    prox_stats_t stats;
    uint64_t scenes_applied;
} app_obstacles_t;

/**
 * Loads the collision model at path and checks it against chain m. Returns 0, or -1 with the reason
 * in err (file, line, key).
 */
int app_obstacles_init(app_obstacles_t *o, const char *path, const chain_model_t *m, char *err, size_t errlen);

/**
 * Stages a set of n obstacles spec[0..n-1] (replacing the whole set; n = 0 clears it), in the
 * chain's base frame. Refused (nothing staged, -1, reason in why) when n is over APP_MAX_OBSTACLES, a shape is
 * unknown, a number is not finite, a quaternion is not a unit one (1e-3), or a size is outside
 * (0, 10] m. The set takes effect at the start of the next cycle.
 */
int app_obstacles_stage(app_obstacles_t *o, int32_t scene_id, int n, const app_obstacle_spec_t *spec, char *why,
                        size_t whylen);

/**
 * The proximity source for app_ctl (app_proximity_fn): applies a staged set, then the proximities
 * of every link shape against the active obstacles and the model's base-fixed (link-0) shapes at the
 * configuration of ks, nearest first, at most cap of them (only pairs within the model's influence
 * radius). ctx is the app_obstacles_t. Returns their count.
 */
int app_obstacles_proximities(void *ctx, const kin_state_t *ks, proximity_t *out, int cap);

#endif
