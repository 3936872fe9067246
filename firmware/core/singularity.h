/*
 * singularity.h - singularity measures of a configuration, every cycle, and
 * the class regular / escapable / inescapable (Jeong & Lee 2022).
 *
 * The derivation of the rule is in docs/singularity.md. In short, with S the
 * shoulder centre (where the first three joint axes meet: origin of DH
 * frame 0 for the WAM and HUBO models) and W the "arm point" the four upper
 * joints move (the wrist centre for a 7-DOF arm with spherical wrist, the
 * tool point for a 4-DOF arm), the distance r = |W − S| depends on q4 alone:
 *   r(q4)² = K + A·cos(q4 − φ)
 * and every self-motion keeps W fixed, hence r, hence q4 (up to the mirror
 * root). Self-motions of these arms are the swivel: the upper arm turning
 * about the shoulder–wrist line. The upper-arm block J_C loses the radial
 * direction exactly where dr/dq4 = 0, i.e. r = r_max (stretched elbow) or
 * r = r_min (folded): no self-motion changes r, so that singularity is
 * INESCAPABLE; only moving the shoulder (pelvis) helps. A gimbal lock (wrist
 * axes z5 ∥ z7, shoulder axes z1 ∥ z3) that makes J singular changes under the
 * swivel and is ESCAPABLE — unless the aligned axis lies on the shoulder–wrist
 * line, where the swivel is a rotation about that very axis and the lock
 * persists (also INESCAPABLE).
 *
 * All measures are in the base frame and SI units; "n/a" values are 0 with
 * the matching has_* flag false.
 */
#ifndef ARM_SINGULARITY_H
#define ARM_SINGULARITY_H

#include <stdbool.h>

#include "chain.h"
#include "kinematics.h"

typedef enum {
    SING_REGULAR = 0,
    SING_ESCAPABLE,
    SING_INESCAPABLE,
} sing_class_t;

typedef enum {
    SING_OK = 0,
    SING_ERR_BAD_INPUT, /* NULL pointer, or a fixed joint outside 0..n */
} sing_error_t;

/** Measures of one configuration. */
typedef struct {
    int task_dim; /* 6 (pose) for n >= 6, 3 (position) for n < 6: the rows used below */
    /* w = sqrt(det(J·Jᵀ)) over the task rows of J at the kinematics' reference point
     * (6-D task: units m³, the three linear rows carry m; 3-D task: m³), computed as the
     * norm of the maximal minors (Cauchy–Binet; for the 7-DOF arms from the blocks of J_W,
     * equal to J's by det U6 = 1), never through the squared conditioning of J·Jᵀ */
    real_t manipulability;
    /* det(J_W·J_Wᵀ) (Jeong & Lee Corollary 1: equals det(J·Jᵀ)); has_decoupled false -> 0 */
    bool has_decoupled;
    real_t det_jw;
    /* sqrt(det(J_C·J_Cᵀ)) (m³): the four upper joints' ability to move W; needs has_upper */
    bool has_upper;
    real_t upper_arm;
    /* |z5 × z7| = |sin| of the angle between the first and last wrist axes (WAM, HUBO: |sin q6|);
     * 1 when the arm has no wrist */
    real_t wrist;
    /* |z1 × z3| = |sin| of the angle between the first and third shoulder axes (WAM: |sin q2|) */
    real_t shoulder;
    /* shoulder–arm-point distance r = |W − S| (m), its extremes over q4 (stationary values of
     * r(q4), whether or not inside the joint limits), the margin min(r_max − r, r − r_min) (m)
     * and dr/dq4 (m/rad); needs has_upper */
    real_t sw_distance;
    real_t sw_distance_min;
    real_t sw_distance_max;
    real_t sw_margin;
    real_t sw_rate_q4;
    /* |z1 × ŵ| and |z5 × ŵ| with ŵ = (W − S)/r: how far the first shoulder axis and the first
     * wrist axis are from the shoulder–wrist line (the swivel axis); 1 when not applicable */
    real_t sw_axis1;
    real_t sw_axis5;
    /* det of the square Jacobian with joint fixed_joint removed (1-based; 0 = none asked, or
     * det J itself when n equals the task size), over the task rows; the same value
     * square_jacobian_factor() reports, up to rounding */
    int fixed_joint;
    real_t det_square;
} sing_measures_t;

/** Thresholds of the classification (defaults: singularity_default_thresholds()). */
typedef struct {
    /* J counts as singular when w = manipulability < w_min (units of w); default 1e-3 */
    real_t w_min;
    /* the rank loss is in the upper arm (inescapable) when |dr/dq4| < rate_tol (m/rad); default 5e-3 */
    real_t rate_tol;
    /* two axes count as aligned when the |sin| of their angle is < align_tol; default 0.01 */
    real_t align_tol;
} sing_thresholds_t;

/** The defaults documented in docs/singularity.md. */
sing_thresholds_t singularity_default_thresholds(void);

/**
 * Computes every measure for a configuration whose kinematics (FK + J) is
 * in ks (model m, the one ks was computed with). fixed_joint (1-based,
 * 0 = none) selects the square Jacobian whose determinant is reported.
 */
sing_error_t singularity_measure(const chain_model_t *m, const kin_state_t *ks, int fixed_joint, sing_measures_t *out);

/**
 * The class of a configuration from its measures: REGULAR when J is not
 * singular (w >= w_min); otherwise INESCAPABLE when the rank loss survives
 * the swivel self-motion — |dr/dq4| < rate_tol (stretched/folded elbow), or
 * the shoulder gimbal (z1 ∥ z3) with z1 on the shoulder–wrist line, or the
 * wrist gimbal (z5 ∥ z7) with z5 on that line — and ESCAPABLE otherwise. The square Jacobian's
 * determinant does not enter (an algorithmic singularity of one fixed-joint
 * choice is reported by square_solve, not here).
 */
sing_class_t singularity_classify(const sing_measures_t *ms, const sing_thresholds_t *th);

/** "regular", "escapable", "inescapable". */
const char *singularity_class_name(sing_class_t c);

/** A constant English text for an error code. */
const char *singularity_strerror(sing_error_t e);

#endif
