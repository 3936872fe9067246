/*
 * scene_obstacles - the static objects of a scene file (config/scenes/ files: [boxN], [cylinderN],
 * [sphereN] with mass_kg = 0) as the controller's known obstacles: what a scenario with
 * obstacles_known = true gives FCC/OA. Only those sections are read ([scene] and [debris] are the
 * simulator's and skipped); in them every key is checked as the simulator's loader checks it (the
 * simulator's contact compliance, contact_stiffness_n_m and contact_damping_ns_m, is checked and not kept).
 */
#ifndef ARM_SCENE_OBSTACLES_H
#define ARM_SCENE_OBSTACLES_H

#include <stddef.h>

#define SCENE_OBSTACLES_MAX 32

/** One static object: shape 0 box (size = full lengths x, y, z), 1 cylinder (radius, length), 2 sphere (radius). */
typedef struct {
    int shape;
    double xyz_m[3];   /* centre, world frame (m) */
    double rpy_rad[3]; /* R = Rz(yaw)·Ry(pitch)·Rx(roll) */
    double size_m[3];
} scene_obstacle_t;

/**
 * Loads the static objects of the scene at path (at most max; movable ones, mass_kg > 0, are left
 * out). Returns their count, or -1 with "file:line: [section] key: message" in err.
 */
int scene_obstacles_load(const char *path, scene_obstacle_t *out, int max, char *err, size_t errlen);

#endif
