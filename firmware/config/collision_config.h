/*
 * collision_config.h - collision geometry of a robot's links (config/robots/<robot>_collision.ini)
 * and the obstacle primitives it is checked against, for the Linux-side proximity module
 * (firmware/hal/proximity_ccd.h). Host-side only (doubles, libinih).
 *
 * File format (units in the key names; every number with its source in the file):
 *   [collision]  robot = <name of the chain model>, n_joints = 1..7,
 *                influence_radius_m = (0, 1]   distances beyond it are not computed
 *   [shapeN]     N = 1..COLL_MAX_SHAPES, numbered without gaps
 *                link = 0..n_joints   0: fixed in the base frame, the frame kinematics.h expresses its
 *                                     frames in (not DH frame 0), e.g. the humanoid's torso, which is
 *                                     then an obstacle for every link; i: moves with DH frame i
 *                type = sphere | capsule | box | cylinder
 *                sphere:   center_m = x, y, z; radius_m
 *                capsule:  p0_m, p1_m (segment ends); radius_m
 *                cylinder: p0_m, p1_m (centres of the flat ends); radius_m
 *                box:      center_m; size_m = full edge lengths x, y, z; rpy_rad (optional, 0)
 *                          (R = Rz(yaw)·Ry(pitch)·Rx(roll), box axes in the link frame)
 * Coordinates are in the link's DH frame (link 0: the base frame), m. Range checks: |coordinate|
 * ≤ 5 m, radius in (0, 1] m, edge lengths in (0, 5] m, capsule/cylinder length ≥ 1 mm, |angle|
 * ≤ 2π. An unknown section or key, a key that does not belong to the shape's type, a key given
 * twice, a missing key or a value out of range is an error "<file>:<line>: [section] key: message".
 */
#ifndef ARM_COLLISION_CONFIG_H
#define ARM_COLLISION_CONFIG_H

#include <stddef.h>

#include "chain.h"

#define COLL_MAX_SHAPES 16
#define COLL_NAME_LEN 24

typedef enum { COLL_SPHERE = 0, COLL_CAPSULE, COLL_BOX, COLL_CYLINDER } coll_type_t;

/** One convex primitive, in the frame of its link (or the world for an obstacle). */
typedef struct {
    coll_type_t type;
    int link;          /* 0 = base frame, 1..n = DH frame link, -1 = an obstacle in the world/base frame */
    double p0_m[3];    /* sphere/box: centre; capsule/cylinder: one end of the axis segment */
    double p1_m[3];    /* capsule/cylinder: the other end (unused otherwise) */
    double radius_m;   /* sphere/capsule/cylinder */
    double half_m[3];  /* box: half edge lengths */
    double R[9];       /* box: its axes in the frame, row-major (identity for the other types) */
    char name[COLL_NAME_LEN]; /* the section name, e.g. "shape3" */
} coll_shape_t;

/** A robot's collision model. */
typedef struct {
    char robot[CHAIN_NAME_LEN];
    int n_joints;
    double influence_radius_m;
    int n_shapes;
    coll_shape_t shape[COLL_MAX_SHAPES];
} coll_model_t;

/** Loads path into *c. Returns 0, or -1 with a message in err. */
int collision_config_load(const char *path, coll_model_t *c, char *err, size_t errlen);

/** Same, from the text of a file (name is used in error messages). */
int collision_config_parse_string(const char *text, const char *name, coll_model_t *c, char *err, size_t errlen);

/** Checks that c belongs to the chain m (same name and joint count). Returns 0, or -1 with a message. */
int collision_config_check(const coll_model_t *c, const chain_model_t *m, char *err, size_t errlen);

/**
 * An obstacle primitive in the convention of scenes and ARM_SCENE (lcmtypes/obstacle_t.lcm):
 * shape 0 = box (size = full lengths x, y, z), 1 = cylinder (size = radius, length along the
 * local z), 2 = sphere (size = radius); centre xyz (m) and orientation R (row-major, the
 * primitive's axes in the world). Writes *out with link = -1. Returns 0, or -1 for an unknown
 * shape, a non-finite value or a size outside (0, 100] m.
 */
int coll_obstacle_make(int shape, const double xyz_m[3], const double R[9], const double size_m[3], coll_shape_t *out);

/** R (row-major) = Rz(yaw)·Ry(pitch)·Rx(roll) from rpy (rad). */
void coll_rpy_to_R(const double rpy_rad[3], double R[9]);

/** The same rotation as a unit quaternion q = (w, x, y, z). */
void coll_rpy_to_quat(const double rpy_rad[3], double q[4]);

#endif
