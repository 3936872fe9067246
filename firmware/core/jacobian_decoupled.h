/*
 * jacobian_decoupled.h - the decoupled Jacobian J = U6·J_W of a 7-DOF arm
 * with a spherical wrist (Jeong & Lee 2022, appendix).
 *
 * The arm: joints 1-4 are the "upper" joints, joints 5-7 the wrist, whose
 * three axes meet at the wrist centre O_W (model->wrist_center_frame > 0;
 * WAM 7-DOF: frame 5, HUBO arm: frame 5). With O_E the Jacobian's reference
 * point (kin_state_t.ref_point), p_W = O_E − O_W and p_iW = O_W − O_{i}
 * (O_i a point on joint i's axis), all in the base frame:
 *
 *   J_A = −[p_W×]                         3×3  (m)
 *   J_B = [z1 z2 z3 z4]                   3×4  (upper axes, unit)
 *   J_C = [z1×p_1W  z2×p_2W  z3×p_3W  z4×p_4W]   3×4 (m/rad: the wrist-centre
 *         velocity per upper-joint rate)
 *   J_D = [z5 z6 z7]                      3×3  (wrist axes, unit)
 *
 *   J = [[J_A·J_B + J_C, J_A·J_D],[J_B, J_D]]
 *     = [[I3, J_A],[0, I3]] · [[J_C, 0],[J_B, J_D]] = U6 · J_W
 *
 * det U6 = 1, so det(J·Jᵀ) = det(J_W·J_Wᵀ) (Corollary 1 of the paper): J is
 * singular exactly when J_W is. Because J_W is block lower triangular, its
 * rank is governed by J_C (the four upper joints moving the wrist centre)
 * and J_D (the wrist axes); see docs/singularity.md.
 */
#ifndef ARM_JACOBIAN_DECOUPLED_H
#define ARM_JACOBIAN_DECOUPLED_H

#include "kinematics.h"
#include "linalg.h"

typedef enum {
    JACD_OK = 0,
    JACD_ERR_BAD_INPUT, /* NULL pointer */
    JACD_ERR_NO_WRIST,  /* the model is not a 7-joint arm with its wrist centre at the last three axes */
} jacd_error_t;

/** The blocks, all in the base frame. */
typedef struct {
    vec3_t p_w;      /* O_E − O_W (m) */
    mat3_t JA;       /* −[p_W×] */
    real_t JB[3][4]; /* upper-joint axes */
    real_t JC[3][4]; /* wrist-centre velocity per upper-joint rate (m/rad) */
    mat3_t JD;       /* wrist axes */
    mat_t JW;        /* [[J_C, 0],[J_B, J_D]], 6×7 */
    mat_t U6;        /* [[I, J_A],[0, I]], 6×6 */
} jacd_t;

/**
 * Fills the blocks from a kinematics pass (any reference point: with
 * KIN_REF_WRIST p_W = 0 and U6 = I). Needs ks->n == 7 and ks->has_wrist
 * with the wrist centre on the axes of joints 5-7 (wrist_center_frame in
 * 4..6 — the kinematics pass takes the origin of that frame).
 */
jacd_error_t jacobian_decouple(const kin_state_t *ks, jacd_t *d);

/** J = U6·J_W from the blocks (6×7), for checks: equals ks->J to rounding. */
void jacobian_recompose(const jacd_t *d, mat_t *j_out);

/** det(J_C·J_Cᵀ) (m⁶): zero exactly when the four upper joints cannot move the wrist centre in every direction. */
real_t jacobian_det_jc(const jacd_t *d);

/** det(J_D) = z5·(z6×z7): zero exactly when the wrist axes are coplanar (WAM/HUBO: z5 ∥ z7). */
real_t jacobian_det_jd(const jacd_t *d);

/** A constant English text for an error code. */
const char *jacobian_strerror(jacd_error_t e);

#endif
