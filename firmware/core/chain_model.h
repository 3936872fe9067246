/*
 * chain_model.h - validation of a chain_model_t before the core uses it.
 */
#ifndef ARM_CHAIN_MODEL_H
#define ARM_CHAIN_MODEL_H

#include "chain.h"

typedef enum {
    CHAIN_OK = 0,
    CHAIN_ERR_JOINT_COUNT,  /* n_joints outside 1..CHAIN_MAX_JOINTS */
    CHAIN_ERR_NOT_FINITE,   /* a number is NaN/inf (or saturated in fixed point) */
    CHAIN_ERR_LIMIT_ORDER,  /* q_min_rad >= q_max_rad */
    CHAIN_ERR_NOT_POSITIVE, /* a limit or mass that must be > 0 (>= 0 for masses/inertias) is not */
    CHAIN_ERR_NOT_ROTATION, /* base or tool R is not orthonormal within 1e-3 */
    CHAIN_ERR_WRIST_FRAME,  /* wrist_center_frame outside 0..n_joints */
    CHAIN_ERR_HOME_LIMITS,  /* home outside the position limits */
} chain_error_t;

/** Where validation failed: joint index (1-based, 0 = model level) and field name. */
typedef struct {
    int joint;
    const char *field;
} chain_error_where_t;

/**
 * Checks every number of the model (finite, limits ordered, velocity,
 * acceleration and torque limits > 0, masses and inertias >= 0, rotations
 * orthonormal, home within limits). Returns CHAIN_OK or the first error,
 * with its joint and field in *where (if where is not NULL).
 */
chain_error_t chain_validate(const chain_model_t *m, chain_error_where_t *where);

/** A constant English text for an error code. */
const char *chain_strerror(chain_error_t e);

#endif
