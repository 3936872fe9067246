/*
 * obstacle_truth - the simulator's ground truth about the robot and the obstacles of its scene
 * (issue 17's report keys): every world step, the contacts between a robot link and a scene object
 * (ODE's contact joints: how many steps, the largest total force on the robot, the first and the
 * last step), and the closest distance between the robot's collision shapes (the robot's
 * <name>_collision.ini, the same capsules the world collides) and the static scene objects, by
 * the libccd proximity module on the true joint angles. Obstacles the controller knows and ones it
 * does not are both here: this is what really happened.
 */
#ifndef SIM_OBSTACLE_TRUTH_H
#define SIM_OBSTACLE_TRUTH_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "chain.h"
#include "collision_config.h"
#include "proximity_ccd.h"
#include "scene.h"
#include "world.h"

typedef struct {
    bool distances;     /* a collision model and at least one static object: distances computed */
    coll_model_t coll;
    coll_shape_t obstacle[PROX_MAX_OBSTACLES];
    int n_obstacles;
    prox_params_t params;
    /* results */
    double min_distance_m;    /* over the run (m); 1e9 when none was within the influence radius */
    int min_distance_link;
    uint64_t contact_steps;   /* periods with at least one robot-link–object contact in one of their steps */
    double contact_force_max_n; /* the largest |Σ F| on the robot from the objects in one internal step (N) */
    double first_contact_t_s, last_contact_t_s; /* -1: none */
    uint64_t steps;
} obstacle_truth_t;

/**
 * Sets up for chain m and scene s (may be NULL): loads collision_path (NULL or missing: no
 * distances, contacts still counted) and takes every static object (mass 0) of s as an obstacle.
 * Returns 0, or -1 with the reason when collision_path exists but does not load.
 */
int obstacle_truth_init(obstacle_truth_t *t, const chain_model_t *m, const sim_scene_t *s, const char *collision_path,
                        char *err, size_t errlen);

/**
 * One internal world step (dt_s): the contacts between robot links and scene objects among its n
 * contacts c (sim_world_contacts). Returns
 * the magnitude of their total force on the robot (N), or -1 when no link touches an object; the run's
 * largest force (contact_force_max_n) is taken over these steps, so a short peak is not missed between
 * two control periods.
 */
double obstacle_truth_contacts(obstacle_truth_t *t, const sim_contact_t *c, int n);

/**
 * One world period (the lockstep unit, after its internal steps went through obstacle_truth_contacts):
 * touched whether one of them had a robot–object contact, q the true joint angles now (rad), t_s the
 * world time (s). Counts the contact period and updates the closest distance.
 */
void obstacle_truth_step(obstacle_truth_t *t, const chain_model_t *m, const double *q, bool touched, double t_s);

/** Writes the results as JSON members (no braces, each line ending with a comma). */
void obstacle_truth_write_json(const obstacle_truth_t *t, double period_s, FILE *f);

#endif
