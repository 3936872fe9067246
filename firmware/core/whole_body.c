#include "whole_body.h"

/* Hip–ankle distance at knee bend kappa (m). */
static real_t leg_distance(const wb_body_t *b, real_t kappa)
{
    real_t l1 = b->upper_leg_m;
    real_t l2 = b->lower_leg_m;
    real_t s = r_add(r_add(r_sq(l1), r_sq(l2)), r_mul(r_mul(R(2.0), r_mul(l1, l2)), r_cos(kappa)));
    return r_sqrt(s);
}

/* The ankle -> hip vector of either leg (the same for both: pelvis upright, feet fixed). */
static vec3_t leg_vector(const wb_body_t *b, const wb_pelvis_t *u)
{
    real_t h = r_sub(whole_body_nominal_height(b), b->ankle_height_m);
    return vec3_make(u->u[WB_X], u->u[WB_Y], r_add(h, u->u[WB_Z]));
}

static bool all_finite(const real_t *v, int n)
{
    for (int i = 0; i < n; i++) {
        if (!r_isfinite(v[i])) {
            return false;
        }
    }
    return true;
}

wb_error_t whole_body_validate(const wb_body_t *b)
{
    if (b == 0) {
        return WB_ERR_BAD_INPUT;
    }
    const real_t scalars[] = {b->waist_to_shoulder_m.x[0], b->waist_to_shoulder_m.x[1], b->waist_to_shoulder_m.x[2],
                              b->upper_leg_m,  b->lower_leg_m,  b->hip_half_width_m, b->ankle_height_m,
                              b->knee_min_rad, b->knee_max_rad, b->knee_nominal_rad};
    if (!all_finite(scalars, (int)(sizeof scalars / sizeof scalars[0])) || !all_finite(b->lo.u, WB_N_VARS) ||
        !all_finite(b->hi.u, WB_N_VARS) || !all_finite(b->weight.u, WB_N_VARS)) {
        return WB_ERR_BAD_INPUT;
    }
    if (!r_gt(b->upper_leg_m, R_ZERO) || !r_gt(b->lower_leg_m, R_ZERO) || r_lt(b->hip_half_width_m, R_ZERO) ||
        !r_gt(b->ankle_height_m, R_ZERO)) {
        return WB_ERR_LEG_LENGTHS;
    }
    if (r_lt(b->knee_min_rad, R_ZERO) || !r_lt(b->knee_min_rad, b->knee_nominal_rad) ||
        !r_lt(b->knee_nominal_rad, b->knee_max_rad) || r_gt(b->knee_max_rad, R_PI)) {
        return WB_ERR_KNEE_RANGE;
    }
    for (int i = 0; i < WB_N_VARS; i++) {
        if (r_gt(b->lo.u[i], R_ZERO) || r_lt(b->hi.u[i], R_ZERO)) {
            return WB_ERR_LIMIT_ORDER;
        }
        if (!r_gt(b->weight.u[i], R_ZERO)) {
            return WB_ERR_WEIGHT;
        }
    }
    /* |v|² = x² + y² + (H + z)² over the box: the largest at a corner of (x, y) with the
     * z end farthest from −H, the smallest at the (x, y) point nearest 0 and the z end nearest −H. */
    real_t h = r_sub(whole_body_nominal_height(b), b->ankle_height_m);
    real_t zlo = r_add(h, b->lo.u[WB_Z]);
    real_t zhi = r_add(h, b->hi.u[WB_Z]);
    if (!r_gt(zlo, R_ZERO)) {
        return WB_ERR_LEG_REACH; /* the hip would go below the ankle */
    }
    real_t xmax = r_max(r_abs(b->lo.u[WB_X]), r_abs(b->hi.u[WB_X]));
    real_t ymax = r_max(r_abs(b->lo.u[WB_Y]), r_abs(b->hi.u[WB_Y]));
    real_t dmax = vec3_norm(vec3_make(xmax, ymax, zhi));
    real_t dmin = zlo; /* u_x = u_y = 0 lies in the box (checked above) */
    if (r_gt(dmax, leg_distance(b, b->knee_min_rad)) || r_lt(dmin, leg_distance(b, b->knee_max_rad))) {
        return WB_ERR_LEG_REACH;
    }
    return WB_OK;
}

real_t whole_body_nominal_height(const wb_body_t *b)
{
    return r_add(b->ankle_height_m, leg_distance(b, b->knee_nominal_rad));
}

vec3_t whole_body_pelvis_world(const wb_body_t *b, const wb_pelvis_t *u)
{
    return vec3_make(u->u[WB_X], u->u[WB_Y], r_add(whole_body_nominal_height(b), u->u[WB_Z]));
}

frame_t whole_body_arm_base(const wb_body_t *b, const wb_pelvis_t *u)
{
    frame_t f = frame_identity();
    real_t c = r_cos(u->u[WB_YAW]);
    real_t s = r_sin(u->u[WB_YAW]);
    f.R.m[0][0] = c;
    f.R.m[0][1] = r_neg(s);
    f.R.m[1][0] = s;
    f.R.m[1][1] = c;
    f.p = vec3_add(whole_body_pelvis_world(b, u), mat3_mul_vec(&f.R, b->waist_to_shoulder_m));
    return f;
}

vec3_t whole_body_shoulder_world(const wb_body_t *b, const wb_pelvis_t *u)
{
    frame_t f = whole_body_arm_base(b, u);
    return f.p;
}

frame_t whole_body_world_to_arm(const wb_body_t *b, const wb_pelvis_t *u, const frame_t *world_pose)
{
    frame_t base = whole_body_arm_base(b, u);
    frame_t inv = frame_inverse(&base);
    return frame_compose(&inv, world_pose);
}

vec3_t whole_body_point_to_arm(const wb_body_t *b, const wb_pelvis_t *u, vec3_t world_point)
{
    frame_t base = whole_body_arm_base(b, u);
    return mat3_tmul_vec(&base.R, vec3_sub(world_point, base.p));
}

wb_error_t whole_body_leg_ik(const wb_body_t *b, const wb_pelvis_t *u, wb_leg_t *leg)
{
    if (b == 0 || u == 0 || leg == 0) {
        return WB_ERR_BAD_INPUT;
    }
    vec3_t v = leg_vector(b, u);
    real_t d = vec3_norm(v);
    real_t dlo = leg_distance(b, b->knee_max_rad);
    real_t dhi = leg_distance(b, b->knee_min_rad);
    wb_error_t st = (r_lt(d, dlo) || r_gt(d, dhi)) ? WB_ERR_OUT_OF_LIMITS : WB_OK;
    d = r_clamp(d, dlo, dhi);
    real_t l1 = b->upper_leg_m;
    real_t l2 = b->lower_leg_m;
    /* cos κ = (d² − L1² − L2²) / (2·L1·L2) */
    real_t ck = r_div(r_sub(r_sq(d), r_add(r_sq(l1), r_sq(l2))), r_mul(R(2.0), r_mul(l1, l2)));
    leg->knee_rad = r_acos(ck);
    /* angle between the thigh and the hip–ankle line: cos α1 = (L1² + d² − L2²) / (2·L1·d) */
    real_t ca = r_div(r_sub(r_add(r_sq(l1), r_sq(d)), r_sq(l2)), r_mul(R(2.0), r_mul(l1, d)));
    real_t alpha1 = r_acos(ca);
    real_t lateral = r_hypot(v.x[1], v.x[2]);
    real_t line_pitch = r_atan2(v.x[0], lateral); /* hip ahead of the ankle: the line leans back from the hip */
    leg->hip_pitch_rad = r_sub(line_pitch, alpha1);
    leg->ankle_pitch_rad = r_neg(r_add(leg->hip_pitch_rad, leg->knee_rad));
    leg->hip_roll_rad = r_atan2(r_neg(v.x[1]), v.x[2]);
    leg->ankle_roll_rad = r_neg(leg->hip_roll_rad);
    return st;
}

void whole_body_mount_joints(const wb_body_t *b, const wb_pelvis_t *u, real_t out[WB_N_VARS])
{
    out[WB_X] = u->u[WB_X];
    out[WB_Y] = u->u[WB_Y];
    out[WB_Z] = r_add(whole_body_nominal_height(b), u->u[WB_Z]);
    out[WB_YAW] = u->u[WB_YAW];
}

bool whole_body_within_limits(const wb_body_t *b, const wb_pelvis_t *u)
{
    for (int i = 0; i < WB_N_VARS; i++) {
        if (!r_isfinite(u->u[i]) || r_lt(u->u[i], b->lo.u[i]) || r_gt(u->u[i], b->hi.u[i])) {
            return false;
        }
    }
    return true;
}

real_t whole_body_motion_cost(const wb_body_t *b, const wb_pelvis_t *a, const wb_pelvis_t *from)
{
    real_t c = R_ZERO;
    for (int i = 0; i < WB_N_VARS; i++) {
        c = r_mac(b->weight.u[i], r_sq(r_sub(a->u[i], from->u[i])), c);
    }
    return c;
}

const char *whole_body_strerror(wb_error_t e)
{
    switch (e) {
    case WB_OK:
        return "ok";
    case WB_ERR_BAD_INPUT:
        return "bad input (NULL pointer or a non-finite number)";
    case WB_ERR_LEG_LENGTHS:
        return "leg lengths and ankle height must be > 0, hip half width >= 0";
    case WB_ERR_KNEE_RANGE:
        return "knee limits must satisfy 0 <= min < nominal < max <= pi";
    case WB_ERR_LIMIT_ORDER:
        return "pelvis limits must satisfy lo <= 0 <= hi";
    case WB_ERR_WEIGHT:
        return "pelvis cost weights must be > 0";
    case WB_ERR_LEG_REACH:
        return "the pelvis box leaves the legs' reach within the knee limits";
    case WB_ERR_OUT_OF_LIMITS:
        return "pelvis set-point outside the limits";
    }
    return "unknown whole_body error";
}
