/*
 * cm_vectors.h - the test-vector set the Cortex-M images check on target.
 *
 * tools/cross/gen_vectors.c (built against the host double core) computes
 * every input and expected output in double and writes one C file per scalar
 * type with the values already in that type (Q12.20 raw integers for the
 * fixed build, float literals for the float build), so the image converts
 * nothing at run time. Tolerances are absolute, in the quantity's unit, and
 * derived by the generator from the scalar type's resolution (see there).
 * tests/target/cm_vectors_runner.c runs each vector through the target's core
 * and reports the failures over semihosting; its exit status is the result.
 */
#ifndef ARM_CM_VECTORS_H
#define ARM_CM_VECTORS_H

#include "chain.h"
#include "chain_model.h"

/** Scalar primitives of scalar.h checked against libm in double. */
typedef enum {
    CMV_OP_SIN = 0,
    CMV_OP_COS,
    CMV_OP_ATAN2,
    CMV_OP_SQRT,
    CMV_OP_MUL,
    CMV_OP_DIV,
    CMV_OP_HYPOT,
    CMV_OP_WRAP_PI,
    CMV_OP_ACOS,
    CMV_OP_COUNT
} cmv_op_t;

typedef struct {
    int op;      /* cmv_op_t */
    real_t a;    /* first argument (atan2: y) */
    real_t b;    /* second argument (atan2: x), unused for one-argument ops */
    real_t want; /* expected result */
    real_t tol;  /* |result - want| <= tol */
} cmv_scalar_t;

/** chain_validate() on a (possibly deliberately broken) model. */
typedef struct {
    const char *what;   /* which mutation of the robot model, for the report */
    chain_model_t model;
    int want_error;     /* chain_error_t */
    int want_joint;     /* where.joint */
} cmv_validate_t;

/** kinematics_compute(model, q, KIN_REF_TOOL): tool pose and 6 x n Jacobian. */
typedef struct {
    real_t q[CHAIN_MAX_JOINTS];
    real_t tool_p[3];     /* m, base frame */
    real_t tool_R[3][3];  /* rotation base <- tool */
    real_t J[6][CHAIN_MAX_JOINTS];
    real_t tol_p;         /* m */
    real_t tol_R;         /* dimensionless */
    real_t tol_J;         /* m/rad (rows 0-2), dimensionless (rows 3-5) */
} cmv_kin_t;

/** square_jacobian_solve() on the tool Jacobian at q with fixed joint k. */
typedef struct {
    real_t q[CHAIN_MAX_JOINTS];
    int task_dim;
    int k;                 /* 1-based fixed joint */
    real_t qdot_k;         /* rad/s */
    real_t v[6];           /* twist, m/s and rad/s */
    int want_status;       /* sq_status_t */
    real_t qdot[CHAIN_MAX_JOINTS]; /* rad/s (when want_status == SQ_OK) */
    real_t det;            /* det J_sq */
    real_t tol_qdot;       /* rad/s */
    real_t tol_det;
} cmv_square_t;

/**
 * redundancy_step() (the full control cycle: trajectory sample, hierarchy
 * θ_pre search, square solve, limits as path scaling) for `cycles` cycles of
 * a line from -> to, from rest at q0, with redundancy_params_default() and
 * measured = commanded joints. Checked: the status of every cycle and the
 * set-points after the last one.
 */
typedef struct {
    real_t q0[CHAIN_MAX_JOINTS];
    frame_t from;          /* tool poses, base frame */
    frame_t to;
    real_t v_m_s;
    real_t a_m_s2;
    real_t w_rad_s;
    real_t alpha_rad_s2;
    int cycles;
    int want_status;       /* redundancy_error_t of every cycle */
    real_t q[CHAIN_MAX_JOINTS];  /* position set-points after the last cycle (rad) */
    real_t qd[CHAIN_MAX_JOINTS]; /* velocity set-points (rad/s) */
    real_t tol_q;          /* rad */
    real_t tol_qd;         /* rad/s */
} cmv_redundancy_t;

/** Everything, plus the inputs of the benchmarked control step. */
typedef struct {
    const char *robot;        /* robot config the set was made from */
    const char *scalar;       /* REAL_NAME it was made for: checked on target */
    int corrupted;            /* 1: one expected value deliberately wrong */
    const chain_model_t *model;
    const cmv_scalar_t *scalar_vec;
    int n_scalar;
    const cmv_validate_t *validate_vec;
    int n_validate;
    const cmv_kin_t *kin_vec;
    int n_kin;
    const cmv_square_t *square_vec;
    int n_square;
    const cmv_redundancy_t *red_vec;
    int n_red;
} cmv_set_t;

extern const cmv_set_t cmv_set;

#endif
