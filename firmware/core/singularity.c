#include <stddef.h>

#include "singularity.h"


sing_thresholds_t singularity_default_thresholds(void)
{
    sing_thresholds_t t;
    t.w_min = R(1e-3);
    t.rate_tol = R(5e-3);
    t.align_tol = R(0.01);
    return t;
}

/* sqrt(det(A·Aᵀ)) of a rows x n matrix: for n = rows + 1 the norm of the
 * maximal minors (Cauchy–Binet; the dets are written to minors if not NULL),
 * for n = rows |det A|, else the LU pivots of A·Aᵀ. */
static real_t sqrt_det_aat(const mat_t *a, real_t *minors)
{
    if (a->cols == a->rows + 1) {
        real_t d[LINALG_MAX_COLS];
        if (mat_maximal_minors(a, d) != LINALG_OK) {
            return R_ZERO;
        }
        if (minors != NULL) {
            for (int i = 0; i < a->cols; i++) {
                minors[i] = d[i];
            }
        }
        return linalg_norm(d, a->cols);
    }
    if (a->cols == a->rows) {
        return r_abs(mat_det(a));
    }
    mat_t g;
    lu_t lu;
    if (a->rows > a->cols || mat_mul_bt(a, a, &g) != LINALG_OK || lu_factor(&g, &lu) != LINALG_OK) {
        return R_ZERO;
    }
    real_t w = R_ONE;
    for (int i = 0; i < lu.n; i++) {
        w = r_mul(w, r_sqrt(r_abs(lu.lu[i][i])));
    }
    return w;
}

/* |a × b| for unit vectors a, b: the sine of the angle between their lines. */
static real_t sin_between(vec3_t a, vec3_t b) { return vec3_norm(vec3_cross(a, b)); }

/* det[a b c] = a·(b × c). */
static real_t det3(vec3_t a, vec3_t b, vec3_t c) { return vec3_dot(a, vec3_cross(b, c)); }

/* The four 3×3 minors of a 3×4 matrix of columns c[0..3]: m[i] = det(c without column i). */
static void minors_3x4(const vec3_t *c, real_t *m)
{
    m[0] = det3(c[1], c[2], c[3]);
    m[1] = det3(c[0], c[2], c[3]);
    m[2] = det3(c[0], c[1], c[3]);
    m[3] = det3(c[0], c[1], c[2]);
}

/*
 * The seven maximal minors of J_W = [[J_C, 0],[J_B, J_D]] (6×7) from its
 * blocks, by the Laplace expansion along the first three rows (the zero block
 * leaves only the column sets inside J_C):
 *   upper column i removed:  det(J_C,−i)·det(J_D)
 *   wrist column j removed:  Σ_i (−1)^(i+1) det(J_C,−i)·det[b_i, d', d'']   (i 1-based)
 * with d', d'' the two wrist axes left. 17 triple products instead of seven
 * 6×6 factorisations; det U6 = 1 makes these J's own minors too.
 */
static void minors_jw(const real_t *dc, const vec3_t *jb, const vec3_t *jd, real_t *m)
{
    real_t det_d = det3(jd[0], jd[1], jd[2]);
    for (int i = 0; i < 4; i++) {
        m[i] = r_mul(dc[i], det_d);
    }
    for (int j = 0; j < 3; j++) {
        vec3_t d1 = jd[j == 0 ? 1 : 0];
        vec3_t d2 = jd[j == 2 ? 1 : 2];
        real_t sum = R_ZERO;
        for (int i = 0; i < 4; i++) {
            real_t t = r_mul(dc[i], det3(jb[i], d1, d2));
            sum = (i % 2 == 0) ? r_sub(sum, t) : r_add(sum, t);
        }
        m[4 + j] = sum;
    }
}

static void shoulder_wrist_measures(const kin_state_t *ks, vec3_t w, bool wrist_arm, sing_measures_t *out)
{
    vec3_t s = ks->frame[2].p;
    vec3_t o3 = ks->frame[3].p;
    vec3_t z3 = kinematics_axis(ks, 4);
    vec3_t d = vec3_sub(w, s);
    real_t r = vec3_norm(d);
    vec3_t b = vec3_sub(w, o3);
    real_t b_par = vec3_dot(b, z3);
    real_t b_perp = vec3_norm(vec3_mac(z3, r_neg(b_par), b));
    vec3_t c = vec3_mac(z3, b_par, vec3_sub(o3, s));
    real_t c_par = vec3_dot(c, z3);
    real_t c_perp = vec3_norm(vec3_mac(z3, r_neg(c_par), c));
    out->sw_distance = r;
    out->sw_distance_max = r_hypot(c_par, r_add(c_perp, b_perp));
    out->sw_distance_min = r_hypot(c_par, r_sub(c_perp, b_perp));
    out->sw_margin = r_max(R_ZERO, r_min(r_sub(out->sw_distance_max, r), r_sub(r, out->sw_distance_min)));
    if (r_gt(r, R_ZERO)) {
        vec3_t dh = vec3_scale(d, r_div(R_ONE, r));
        out->sw_rate_q4 = vec3_dot(dh, vec3_cross(z3, b));
        out->sw_axis1 = sin_between(kinematics_axis(ks, 1), dh);
        if (wrist_arm) {
            out->sw_axis5 = sin_between(kinematics_axis(ks, 5), dh);
        }
    }
}

sing_error_t singularity_measure(const chain_model_t *m, const kin_state_t *ks, int fixed_joint, sing_measures_t *out)
{
    if (m == NULL || ks == NULL || out == NULL || ks->n != m->n_joints || fixed_joint < 0 || fixed_joint > ks->n) {
        return SING_ERR_BAD_INPUT;
    }
    int n = ks->n;
    int task = n >= 6 ? 6 : 3;
    bool wrist_arm = n == 7 && ks->has_wrist;
    bool four_dof = n == 4 && !ks->has_wrist;
    /* spherical shoulder: axes 1-3 meet at S = o_1 = o_2 */
    bool shoulder = n >= 4 && r_is_zero(m->joint[0].a_m) && r_is_zero(m->joint[1].a_m) && r_is_zero(m->joint[1].d_m);

    out->task_dim = task;
    out->has_decoupled = false;
    out->det_jw = R_ZERO;
    out->has_upper = (wrist_arm || four_dof) && shoulder;
    out->upper_arm = R_ZERO;
    out->sw_distance = R_ZERO;
    out->sw_distance_min = R_ZERO;
    out->sw_distance_max = R_ZERO;
    out->sw_margin = R_ZERO;
    out->sw_rate_q4 = R_ZERO;
    out->sw_axis1 = R_ONE;
    out->sw_axis5 = R_ONE;

    real_t minors[LINALG_MAX_COLS];
    bool have_minors = false;
    mat_t jt = ks->J;
    jt.rows = task;
    if (wrist_arm || four_dof) {
        /* W: the point the four upper joints move (wrist centre, or the tool of a 4-DOF arm) */
        vec3_t w = wrist_arm ? ks->wrist_center : ks->tool.p;
        vec3_t jc[4], jb[4];
        for (int i = 0; i < 4; i++) {
            jb[i] = kinematics_axis(ks, i + 1);
            jc[i] = vec3_cross(jb[i], vec3_sub(w, kinematics_axis_origin(ks, i + 1)));
        }
        real_t dc[4];
        minors_3x4(jc, dc);
        out->upper_arm = linalg_norm(dc, 4);
        if (wrist_arm) {
            vec3_t jd[3];
            for (int j = 0; j < 3; j++) {
                jd[j] = kinematics_axis(ks, j + 5);
            }
            minors_jw(dc, jb, jd, minors);
            real_t wj = linalg_norm(minors, 7);
            out->has_decoupled = true;
            out->det_jw = r_mul(wj, wj);
            out->manipulability = wj; /* = sqrt(det J·Jᵀ) by det U6 = 1 (Corollary 1) */
            have_minors = true;
        } else if (ks->ref == KIN_REF_TOOL) {
            /* 4-DOF, position task at the tool: the task Jacobian is J_C itself */
            for (int i = 0; i < 4; i++) {
                minors[i] = dc[i];
            }
            out->manipulability = out->upper_arm;
            have_minors = true;
        }
        if (out->has_upper) {
            shoulder_wrist_measures(ks, w, wrist_arm, out);
        }
    }
    if (!have_minors) {
        if (n == task + 1) {
            out->manipulability = sqrt_det_aat(&jt, minors);
            have_minors = true;
        } else {
            out->manipulability = n >= task ? sqrt_det_aat(&jt, NULL) : R_ZERO;
        }
    }

    out->wrist = wrist_arm ? sin_between(kinematics_axis(ks, 5), kinematics_axis(ks, 7)) : R_ONE;
    out->shoulder = n >= 3 ? sin_between(kinematics_axis(ks, 1), kinematics_axis(ks, 3)) : R_ONE;

    out->fixed_joint = fixed_joint;
    out->det_square = R_ZERO;
    if (fixed_joint >= 1 && have_minors) {
        out->det_square = minors[fixed_joint - 1];
    } else if (fixed_joint == 0 && n == task) {
        out->det_square = mat_det(&jt);
    }
    return SING_OK;
}

sing_class_t singularity_classify(const sing_measures_t *ms, const sing_thresholds_t *th)
{
    if (r_ge(ms->manipulability, th->w_min)) {
        return SING_REGULAR;
    }
    if (ms->has_upper) {
        bool radial = r_lt(r_abs(ms->sw_rate_q4), th->rate_tol);
        bool shoulder_lock = r_lt(ms->shoulder, th->align_tol) && r_lt(ms->sw_axis1, th->align_tol);
        bool wrist_lock = r_lt(ms->wrist, th->align_tol) && r_lt(ms->sw_axis5, th->align_tol);
        if (radial || shoulder_lock || wrist_lock) {
            return SING_INESCAPABLE;
        }
    }
    return SING_ESCAPABLE;
}

const char *singularity_class_name(sing_class_t c)
{
    switch (c) {
    case SING_REGULAR:
        return "regular";
    case SING_ESCAPABLE:
        return "escapable";
    case SING_INESCAPABLE:
        return "inescapable";
    }
    return "unknown";
}

const char *singularity_strerror(sing_error_t e)
{
    switch (e) {
    case SING_OK:
        return "ok";
    case SING_ERR_BAD_INPUT:
        return "bad input (NULL, model mismatch or fixed joint out of range)";
    }
    return "unknown singularity error";
}
