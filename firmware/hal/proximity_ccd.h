/*
 * proximity_ccd.h - link-obstacle distances and witness points with libccd, on the Linux side,
 * for the core's FCC/OA strategy (firmware/core/strategy/strategy.h proximity_t).
 *
 * Method (docs/obstacles.md §2). libccd 2.1 has intersection and penetration depth, not
 * distance. Every shape is a core swept by a radius (sphere = point + r, capsule = segment + r,
 * box and cylinder = themselves + 0). For a link shape L and an obstacle B:
 *   1. bounding spheres farther apart than the influence radius rho: no call, nothing reported;
 *   2. libccd's GJK (ccdGJKIntersect) on L inflated by rho against B: no intersection means the
 *      distance is at least rho: nothing reported;
 *   3. otherwise the distance is computed on the cores: a sphere link's centre and its nearest
 *      obstacle point; along a capsule's segment, whose distance to the obstacle's core is
 *      convex, a golden-section search (48 steps); for box/cylinder links, alternating
 *      projections between the cores (at most 64 steps). d = |a − b| − r_L − r_B for the nearest
 *      core points a, b, u = (a − b)/|a − b| (within 1e-6 m of the analytic distance on the
 *      tests' 1800 random pairs, measured ≤ 3e-16 m). libccd's own EPA answer (rho − depth) is
 *      not used there: on these curved shapes it is off by 0.7 mm and 1.2° at tolerance 1e-6 and
 *      2 mm and 5° at its default 1e-4, and it costs ~20 µs a pair;
 *   4. witnesses: a − r_L·u on the link, b + r_B·u on the obstacle (both on their surfaces).
 *      When the cores themselves overlap (a = b: deeper than r_L + r_B), d = rho − depth and u
 *      come from libccd's EPA (ccdGJKPenetration, to ~1 mm), and both witnesses are taken at the
 *      common core point.
 * Per (link, obstacle) the nearest of the link's shapes counts; the results are sorted by
 * distance and the nearest `cap` written. Shapes with link = 0 in the collision model (e.g. the
 * humanoid's torso) are obstacles fixed in the base frame, checked against every moving link.
 * Allocation: ccdGJKIntersect allocates nothing (measured: 0 mallocs in 100 calls); libccd's
 * EPA, reached only for a deep overlap, mallocs (~108 blocks a call). Nothing else allocates.
 */
#ifndef ARM_PROXIMITY_CCD_H
#define ARM_PROXIMITY_CCD_H

#include "collision_config.h"
#include "kinematics.h"
#include "strategy/strategy.h"

#define PROX_MAX_OBSTACLES 32

typedef struct {
    double influence_m;           /* rho: distances beyond it are not reported (m) */
    double epa_tolerance;         /* libccd epa_tolerance (default 1e-6) */
    unsigned long max_iterations; /* libccd GJK/EPA iteration bound (default 100) */
} prox_params_t;

/** Counters of one prox_compute call. */
typedef struct {
    int pairs;        /* link shape x obstacle pairs considered */
    int rejected;     /* skipped by the bounding-sphere test */
    int ccd_calls;    /* ccdGJKPenetration calls */
    int ccd_failures; /* calls that returned an error (treated as out of range) */
    int in_range;     /* pairs within the influence radius */
    int found;        /* (link, obstacle) proximities before truncation to cap */
} prox_stats_t;

/** One pair's answer, world/base frame. */
typedef struct {
    double distance_m;        /* signed: < 0 when overlapping (m) */
    double link_point_m[3];   /* closest point on the link shape (m) */
    double obstacle_point_m[3];
    double normal[3];         /* unit, from the obstacle towards the link */
} prox_pair_t;

/** The defaults: rho from the model (or 0.15 m for c = NULL), tolerance 1e-6, 100 iterations. */
void prox_params_default(const coll_model_t *c, prox_params_t *p);

/** s (in the frame f maps into the base frame) posed in the base frame, into *out (link kept). */
void prox_pose_shape(const coll_shape_t *s, const frame_t *f, coll_shape_t *out);

/**
 * Distance between a link shape and an obstacle, both already in the base frame. Returns 1 with
 * *out filled when the distance is under p->influence_m, 0 when it is not (or libccd failed:
 * then -1), *out untouched otherwise.
 */
int prox_pair(const coll_shape_t *link, const coll_shape_t *obstacle, const prox_params_t *p, prox_pair_t *out);

/**
 * Proximities of every link of the collision model c at the configuration of ks (kinematics of
 * the chain c belongs to) against obstacles[0..n_obstacles-1] (base frame, link -1) and the
 * model's own link-0 shapes: the nearest per (link, obstacle) within the influence radius, sorted
 * by distance, at most cap written into out (link 1-based, point on the link, normal from the
 * obstacle, distance; real_t as the core takes them). Returns the number written, or -1 for bad
 * input (NULL, n_obstacles outside 0..PROX_MAX_OBSTACLES, ks->n != c->n_joints). st may be NULL.
 */
int prox_compute(const coll_model_t *c, const kin_state_t *ks, const coll_shape_t *obstacles, int n_obstacles,
                 const prox_params_t *p, proximity_t *out, int cap, prox_stats_t *st);

#endif
