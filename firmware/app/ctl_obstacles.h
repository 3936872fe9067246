/*
 * ctl_obstacles - the obstacles armctl gives FCC/OA (issue 17): at start, the robot's collision
 * model (config/robots/<name>_collision.ini, when there is one) and, for a scenario with
 * obstacles_known = true, the static objects of its scene; during the run, ARM_SCENE messages
 * staged into the same set (app_obstacles.h: in effect from the next cycle).
 */
#ifndef CTL_OBSTACLES_H
#define CTL_OBSTACLES_H

#include <stdbool.h>
#include <stddef.h>

#include "app_obstacles.h"
#include "ctl_step.h"
#include "lcm_link.h"

/**
 * Loads c's collision model and, when the scenario knows its obstacles, stages the scene's static
 * objects and makes them c->app's proximity source. The humanoid: its collision model (needed),
 * whose base-fixed box is the torso, goes to app_body (app_body_set_self_collision), which feeds
 * the link–torso proximities to FCC/OA; no scene obstacles. 0, or -1 with the file and reason in err (a scenario that knows its obstacles needs both
 * files).
 */
int ctl_obstacles_setup(ctl_t *c, char *err, size_t errlen);

/**
 * Stages an ARM_SCENE message (lcm_link checked its fields). Refused (-1, reason in why) when not
 * ready (no collision model, or the humanoid) or when app_obstacles_stage refuses it; 0 with a
 * summary in why.
 */
int ctl_obstacles_stage_scene(app_obstacles_t *o, bool ready, const lcm_link_scene_t *sc, char *why, size_t len);

#endif
