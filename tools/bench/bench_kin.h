/*
 * bench_kin.h - the C interface of the KDL half of the kinematics benchmark
 * (bench_kin_kdl.cpp, C++): the same chain, the same configurations, timed
 * the same way (blocks of consecutive configurations, median ns per call).
 */
#ifndef ARM_BENCH_KIN_H
#define ARM_BENCH_KIN_H

#ifdef __cplusplus
extern "C" {
#endif

/** One standard DH row: T = Rz(θ + theta)·Tz(d)·Tx(a)·Rx(alpha) (m, rad). */
typedef struct {
    double a, alpha, d, theta;
} bk_dh_t;

typedef enum {
    BK_KDL_FK = 0,      /* ChainFkSolverPos_recursive::JntToCart */
    BK_KDL_JAC,         /* ChainJntToJacSolver::JntToJac */
    BK_KDL_PINV,        /* ChainIkSolverVel_pinv::CartToJnt (Jacobian + SVD inside) */
    BK_KDL_WDLS,        /* ChainIkSolverVel_wdls::CartToJnt */
    BK_KDL_PINV_GIVENS, /* ChainIkSolverVel_pinv_givens::CartToJnt */
    BK_KDL_N_OPS
} bk_kdl_op_t;

/** Builds the KDL chain (n revolute DH rows + a tool row). Returns 0 or -1. */
int bk_kdl_init(const bk_dh_t *rows, int n, const bk_dh_t *tool);

/** Tool position (m) at q, for the cross-check against the core. */
void bk_kdl_fk(const double *q, double *p);

/** qdot for one twist at q with an operation (the solvers), for the cross-check. */
int bk_kdl_solve(int op, const double *q, const double *twist, double *qdot);

/**
 * Times op over nconf configurations (q: nconf × n, row-major) in blocks of
 * block consecutive calls, passes times over the whole set; writes the median
 * of the per-call block averages (ns) to *median_ns. twist: 6 values.
 */
void bk_kdl_time(int op, const double *q, int nconf, const double *twist, int block, int passes,
                 double *median_ns);

const char *bk_kdl_op_name(int op);

#ifdef __cplusplus
}
#endif

#endif
