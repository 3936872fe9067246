#include <stddef.h>
#include "kinematics.h"

const char *kinematics_strerror(kin_error_t e)
{
    switch (e) {
    case KIN_OK:
        return "ok";
    case KIN_ERR_BAD_INPUT:
        return "bad input (NULL, joint count or reference point)";
    case KIN_ERR_NOT_FINITE:
        return "a joint angle is not finite";
    case KIN_ERR_NO_WRIST:
        return "wrist-centre reference asked of a model without a wrist centre";
    }
    return "unknown kinematics error";
}

static kin_error_t check_input(const chain_model_t *m, const real_t *q)
{
    if (m == NULL || q == NULL || m->n_joints < 1 || m->n_joints > CHAIN_MAX_JOINTS) {
        return KIN_ERR_BAD_INPUT;
    }
    for (int i = 0; i < m->n_joints; i++) {
        if (!r_isfinite(q[i])) {
            return KIN_ERR_NOT_FINITE;
        }
    }
    return KIN_OK;
}

/* cos and sin of a constant twist angle α. The arms' α are 0, ±π/2 and π,
 * as the loader stores them (the literal values of R_HALF_PI and R_PI):
 * those get their exact values without two trigonometric calls per joint
 * per cycle — half the cost of FK in double. */
static void alpha_cs(real_t alpha, real_t *c, real_t *s)
{
    if (r_is_zero(alpha)) {
        *c = R_ONE;
        *s = R_ZERO;
    } else if (r_eq(alpha, R_HALF_PI)) {
        *c = R_ZERO;
        *s = R_ONE;
    } else if (r_eq(alpha, r_neg(R_HALF_PI))) {
        *c = R_ZERO;
        *s = r_neg(R_ONE);
    } else if (r_eq(alpha, R_PI) || r_eq(alpha, r_neg(R_PI))) {
        *c = r_neg(R_ONE);
        *s = R_ZERO;
    } else {
        *c = r_cos(alpha);
        *s = r_sin(alpha);
    }
}

/*
 * out = prev · Rz(θ)·Tz(d)·Tx(a)·Rx(α) for joint jt at angle q (rad), by
 * columns (x, y, z of prev; c/s of θ and α):
 *   u   = −sθ·x + cθ·y
 *   x'  =  cθ·x + sθ·y
 *   y'  =  cα·u + sα·z
 *   z'  = −sα·u + cα·z
 *   p'  =  p + d·z + a·x'
 * 30 multiplications instead of a general 4×4 product.
 */
static void dh_step(const frame_t *prev, const chain_joint_t *jt, real_t q, frame_t *out)
{
    real_t th = r_add(q, jt->theta_offset_rad);
    real_t ct, st;
    r_sincos(th, &st, &ct); /* one CORDIC run in the fixed build; gcc fuses sin+cos elsewhere */
    real_t ca, sa;
    alpha_cs(jt->alpha_rad, &ca, &sa);
    for (int r = 0; r < 3; r++) {
        real_t x = prev->R.m[r][0];
        real_t y = prev->R.m[r][1];
        real_t z = prev->R.m[r][2];
        real_t u = r_sub(r_mul(ct, y), r_mul(st, x));
        real_t xn = r_mac(ct, x, r_mul(st, y));
        out->R.m[r][0] = xn;
        out->R.m[r][1] = r_mac(ca, u, r_mul(sa, z));
        out->R.m[r][2] = r_sub(r_mul(ca, z), r_mul(sa, u));
        out->p.x[r] = r_mac(jt->a_m, xn, r_mac(jt->d_m, z, prev->p.x[r]));
    }
}

kin_error_t kinematics_fk(const chain_model_t *m, const real_t *q, frame_t *tool)
{
    kin_error_t e = check_input(m, q);
    if (e != KIN_OK || tool == NULL) {
        return e != KIN_OK ? e : KIN_ERR_BAD_INPUT;
    }
    frame_t f[2];
    f[0] = m->base;
    for (int i = 0; i < m->n_joints; i++) {
        dh_step(&f[i % 2], &m->joint[i], q[i], &f[(i + 1) % 2]);
    }
    *tool = frame_compose(&f[m->n_joints % 2], &m->tool);
    return KIN_OK;
}

static kin_error_t compute(const chain_model_t *m, const real_t *q, kin_ref_t ref, kin_state_t *ks, bool jacobian);

kin_error_t kinematics_compute(const chain_model_t *m, const real_t *q, kin_ref_t ref, kin_state_t *ks)
{
    return compute(m, q, ref, ks, true);
}

kin_error_t kinematics_compute_frames(const chain_model_t *m, const real_t *q, kin_ref_t ref, kin_state_t *ks)
{
    return compute(m, q, ref, ks, false);
}

static kin_error_t compute(const chain_model_t *m, const real_t *q, kin_ref_t ref, kin_state_t *ks, bool jacobian)
{
    kin_error_t e = check_input(m, q);
    if (e != KIN_OK) {
        return e;
    }
    if (ks == NULL || (ref != KIN_REF_TOOL && ref != KIN_REF_WRIST)) {
        return KIN_ERR_BAD_INPUT;
    }
    int n = m->n_joints;
    bool has_wrist = m->wrist_center_frame > 0 && m->wrist_center_frame <= n;
    if (ref == KIN_REF_WRIST && !has_wrist) {
        return KIN_ERR_NO_WRIST;
    }
    ks->n = n;
    ks->ref = ref;
    ks->has_wrist = has_wrist;
    ks->frame[0] = m->base;
    for (int i = 0; i < n; i++) {
        dh_step(&ks->frame[i], &m->joint[i], q[i], &ks->frame[i + 1]);
    }
    ks->tool = frame_compose(&ks->frame[n], &m->tool);
    ks->wrist_center = has_wrist ? ks->frame[m->wrist_center_frame].p : ks->tool.p;
    ks->ref_point = ref == KIN_REF_WRIST ? ks->wrist_center : ks->tool.p;

    ks->J.rows = 6;
    ks->J.cols = n;
    for (int i = 0; jacobian && i < n; i++) {
        vec3_t z = mat3_col(&ks->frame[i].R, 2);
        vec3_t v = vec3_cross(z, vec3_sub(ks->ref_point, ks->frame[i].p));
        for (int r = 0; r < 3; r++) {
            ks->J.a[r][i] = v.x[r];
            ks->J.a[r + 3][i] = z.x[r];
        }
    }
    /* keep the unused storage defined (the struct may be copied/compared whole) */
    for (int i = jacobian ? n : 0; i < LINALG_MAX_COLS; i++) {
        for (int r = 0; r < 6; r++) {
            ks->J.a[r][i] = R_ZERO;
        }
    }
    return KIN_OK;
}

vec3_t kinematics_axis(const kin_state_t *ks, int joint_1based) { return mat3_col(&ks->frame[joint_1based - 1].R, 2); }

vec3_t kinematics_axis_origin(const kin_state_t *ks, int joint_1based) { return ks->frame[joint_1based - 1].p; }

void kinematics_jacobian_at(const kin_state_t *ks, vec3_t point, mat_t *j_out)
{
    vec3_t d = vec3_sub(point, ks->ref_point);
    *j_out = ks->J;
    for (int i = 0; i < ks->n; i++) {
        vec3_t w = vec3_make(ks->J.a[3][i], ks->J.a[4][i], ks->J.a[5][i]);
        vec3_t add = vec3_cross(w, d);
        for (int r = 0; r < 3; r++) {
            j_out->a[r][i] = r_add(j_out->a[r][i], add.x[r]);
        }
    }
}

bool kinematics_within_limits(const chain_model_t *m, const real_t *q)
{
    for (int i = 0; i < m->n_joints; i++) {
        if (r_lt(q[i], m->joint[i].q_min_rad) || r_gt(q[i], m->joint[i].q_max_rad)) {
            return false;
        }
    }
    return true;
}

void kinematics_motion_links(const kin_state_t *ks, const real_t *d, kin_motion_t *km)
{
    int n = ks->n;
    km->n = n;
    km->omega[0] = vec3_zero();
    km->alpha[0] = vec3_zero();
    km->v_o[0] = vec3_zero();
    km->a_o[0] = vec3_zero();
    /* link i turns about z_{i-1} (carried by link i-1) through o_{i-1}; o_{i-1} lies on that axis */
    for (int i = 1; i <= n; i++) {
        vec3_t z = mat3_col(&ks->frame[i - 1].R, 2);
        vec3_t zd = vec3_cross(km->omega[i - 1], z);
        km->omega[i] = vec3_mac(z, d[i - 1], km->omega[i - 1]);
        km->alpha[i] = vec3_mac(zd, d[i - 1], km->alpha[i - 1]);
        vec3_t r = vec3_sub(ks->frame[i].p, ks->frame[i - 1].p);
        km->v_o[i] = vec3_add(km->v_o[i - 1], vec3_cross(km->omega[i], r));
        km->a_o[i] = vec3_add(km->a_o[i - 1], vec3_add(vec3_cross(km->alpha[i], r),
                                                       vec3_cross(km->omega[i], vec3_cross(km->omega[i], r))));
    }
}

void kinematics_motion(const kin_state_t *ks, const real_t *d, kin_motion_t *km)
{
    int n = ks->n;
    kinematics_motion_links(ks, d, km);
    /* P's velocity is J·d (the Jacobian's linear rows) */
    vec3_t vp = vec3_zero();
    for (int i = 0; i < n; i++) {
        vp = vec3_mac(vec3_make(ks->J.a[0][i], ks->J.a[1][i], ks->J.a[2][i]), d[i], vp);
    }
    km->v_ref = vp;
    km->Jd.rows = 6;
    km->Jd.cols = n;
    km->Jdd.rows = 6;
    km->Jdd.cols = n;
    vec3_t zd_col[CHAIN_MAX_JOINTS];
    vec3_t rel_v[CHAIN_MAX_JOINTS];
    vec3_t ap = vec3_zero();
    /* column i: [z × (P − o); z], z = z_{i}, o = o_{i} of frame i (joint i+1) */
    for (int i = 0; i < n; i++) {
        vec3_t z = mat3_col(&ks->frame[i].R, 2);
        vec3_t zd = vec3_cross(km->omega[i], z);
        vec3_t rp = vec3_sub(ks->ref_point, ks->frame[i].p);
        vec3_t rv = vec3_sub(vp, km->v_o[i]);
        vec3_t lin = vec3_add(vec3_cross(zd, rp), vec3_cross(z, rv));
        for (int r = 0; r < 3; r++) {
            km->Jd.a[r][i] = lin.x[r];
            km->Jd.a[r + 3][i] = zd.x[r];
        }
        ap = vec3_mac(lin, d[i], ap);
        zd_col[i] = zd;
        rel_v[i] = rv;
    }
    km->a_ref = ap;
    for (int i = 0; i < n; i++) {
        vec3_t z = mat3_col(&ks->frame[i].R, 2);
        vec3_t zdd = vec3_add(vec3_cross(km->alpha[i], z), vec3_cross(km->omega[i], zd_col[i]));
        vec3_t rp = vec3_sub(ks->ref_point, ks->frame[i].p);
        vec3_t ra = vec3_sub(ap, km->a_o[i]);
        vec3_t two_zd = vec3_add(zd_col[i], zd_col[i]);
        vec3_t lin = vec3_add(vec3_add(vec3_cross(zdd, rp), vec3_cross(two_zd, rel_v[i])),
                              vec3_cross(z, ra));
        for (int r = 0; r < 3; r++) {
            km->Jdd.a[r][i] = lin.x[r];
            km->Jdd.a[r + 3][i] = zdd.x[r];
        }
    }
    for (int i = n; i < LINALG_MAX_COLS; i++) {
        for (int r = 0; r < 6; r++) {
            km->Jd.a[r][i] = R_ZERO;
            km->Jdd.a[r][i] = R_ZERO;
        }
    }
}

void kinematics_point_motion(const kin_state_t *ks, const kin_motion_t *km, int link, vec3_t x, vec3_t *v,
                             vec3_t *a)
{
    vec3_t r = vec3_sub(x, ks->frame[link].p);
    vec3_t w = km->omega[link];
    *v = vec3_add(km->v_o[link], vec3_cross(w, r));
    *a = vec3_add(km->a_o[link], vec3_add(vec3_cross(km->alpha[link], r), vec3_cross(w, vec3_cross(w, r))));
}

void kinematics_link_velocities(const kin_state_t *ks, const real_t *qd, vec3_t *omega, vec3_t *v_o)
{
    omega[0] = vec3_zero();
    v_o[0] = vec3_zero();
    for (int i = 1; i <= ks->n; i++) {
        omega[i] = vec3_mac(mat3_col(&ks->frame[i - 1].R, 2), qd[i - 1], omega[i - 1]);
        v_o[i] = vec3_add(v_o[i - 1], vec3_cross(omega[i], vec3_sub(ks->frame[i].p, ks->frame[i - 1].p)));
    }
}
