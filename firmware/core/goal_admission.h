/*
 * goal_admission - the two predictions a Cartesian goal must pass before it moves the arm, as
 * resumable work that a control loop runs in bounded slices (issue 16: admission out of the
 * real-time path):
 *
 *   reach   every point of the line p0 -> p1, one every step_m, has a position IK solution inside
 *           the joint limits (damped least squares, walking the seed along the line; a point that
 *           fails from the walking seed is retried from seeds pulled towards mid-range);
 *   limits  with the fixed joint held (Lau & Wai's Policy 1), the line's joint path (the IK with
 *           the fixed joint held, redundancy_solve_pose, sampled along the trajectory) stays
 *           margin_rad inside every joint limit (or, for a joint already in that band, does not
 *           move further out).
 *
 * One unit of work is one IK iteration (one kinematics pass); admission_step() stops after the
 * budget it is given, so a cycle's share is bounded whatever the goal. Pure C11, no allocation,
 * all scalar builds.
 */
#ifndef GOAL_ADMISSION_H
#define GOAL_ADMISSION_H

#include <stdbool.h>
#include <stdint.h>

#include "chain.h"
#include "linalg.h"
#include "trajectory.h"

/* At most this many steps along a line (a longer one is the caller's to refuse). */
#define ADMISSION_MAX_STEPS 500
/* IK iterations per point and seed of the reach phase. */
#define ADMISSION_REACH_ITERATIONS 300
/* Seeds per point: the walking seed, then three pulled 0.2, 0.6, 1.0 of the way to mid-range. */
#define ADMISSION_REACH_SEEDS 4
/* Newton iterations per sample of the limit phase (redundancy_solve_pose's budget). */
#define ADMISSION_LIMIT_ITERATIONS 20
/* The most work one admission can take (both phases), in IK iterations. */
#define ADMISSION_WORK_MAX                                                                                       \
    ((uint32_t)(ADMISSION_MAX_STEPS + 1) * ADMISSION_REACH_SEEDS * ADMISSION_REACH_ITERATIONS +                   \
     (uint32_t)ADMISSION_MAX_LIMIT_SAMPLES * ADMISSION_LIMIT_ITERATIONS)
#define ADMISSION_MAX_LIMIT_SAMPLES 200

typedef enum {
    ADM_PENDING = 0,  /* more work to do: call admission_step again */
    ADM_OK,           /* every phase begun has passed */
    ADM_OUT_OF_REACH, /* fail_point has no IK solution inside the joint limits */
    ADM_LIMIT,        /* fail_joint would run into a limit at fail_point (fixed joint held) */
    ADM_BAD_INPUT,    /* NULL, a joint count over CHAIN_MAX_JOINTS, a non-finite point, too many steps */
} admission_status_t;

typedef enum { ADM_PHASE_NONE = 0, ADM_PHASE_REACH, ADM_PHASE_LIMITS } admission_phase_t;

/** The state of one admission (caller-owned; no pointers into other objects are kept). */
typedef struct {
    admission_phase_t phase;
    admission_status_t status;
    int n;
    /* reach */
    vec3_t p0, p1;
    int steps;     /* points 0..steps */
    int point;     /* the point being solved */
    int seed_try;  /* 0 = walking seed, 1..3 = pulled seeds */
    int iter;      /* iterations spent on this point and seed */
    real_t tol_m;
    real_t seed[CHAIN_MAX_JOINTS]; /* the walking seed (the last point's solution), rad */
    real_t q[CHAIN_MAX_JOINTS];    /* the current iterate, rad */
    /* limits */
    int fixed_joint; /* 1-based */
    int task_dim;
    int sample;      /* next sample 1..n_samples */
    int n_samples;
    real_t lo[CHAIN_MAX_JOINTS], hi[CHAIN_MAX_JOINTS]; /* the allowed band, rad */
    real_t q_lim[CHAIN_MAX_JOINTS];                    /* the limit phase's IK iterate, rad */
    /* result */
    uint32_t work;     /* IK iterations spent so far (both phases) */
    vec3_t fail_point; /* m, base frame */
    int fail_joint;    /* 1-based, ADM_LIMIT */
    bool fail_upper;   /* ADM_LIMIT: the upper limit */
} goal_admission_t;

/**
 * Begins the reach phase for the line p0 -> p1 (m, base frame), one point every step_m (m, > 0),
 * IK to |e|∞ < tol_m (m) from the seed q_seed (rad, m->n_joints values). The caller has bounded
 * the line: |p1 − p0| / step_m over ADMISSION_MAX_STEPS gives ADM_BAD_INPUT here.
 */
void admission_reach_begin(goal_admission_t *ad, const chain_model_t *m, const real_t *q_seed, vec3_t p0, vec3_t p1,
                           real_t step_m, real_t tol_m);

/**
 * Begins the limit phase: n_samples (1..ADMISSION_MAX_LIMIT_SAMPLES) samples in time of the
 * trajectory later given to admission_step, the IK with joint fixed_joint (1-based) held at its
 * value in q_start (rad) and a task of task_dim (3 or 6) rows; the band is [q_min + margin_rad,
 * q_max − margin_rad] widened to contain q_start, plus 1e-3 rad for Newton's noise. A model whose
 * joint count is not task_dim + 1 (no fixed-joint IK) passes at once. The work count carries on
 * from the reach phase: ad must come from admission_reach_begin, or be zeroed.
 */
void admission_limits_begin(goal_admission_t *ad, const chain_model_t *m, const real_t *q_start, int fixed_joint,
                            int task_dim, real_t margin_rad, int n_samples);

/**
 * Runs the begun phase for at most budget units of work (IK iterations; a limit sample costs
 * ADMISSION_LIMIT_ITERATIONS and is not split). traj is the line's trajectory (limit phase only;
 * may be NULL in the reach phase). Returns ADM_PENDING while work remains, else the verdict (also
 * in ad->status). A sample whose fixed-joint IK does not converge (a singularity) ends the limit
 * prediction with ADM_OK: the runtime checks take over there.
 */
admission_status_t admission_step(goal_admission_t *ad, const chain_model_t *m, const traj_t *traj, uint32_t budget);

#endif
