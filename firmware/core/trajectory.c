#include <stddef.h>

#include "trajectory.h"

/* Rates above this (1/s, 1/s²) only arise for vanishing paths; capping keeps
 * the fixed-point build in range and such paths last a few ms anyway. */
#define TRAJ_RATE_CAP R(1000.0)
/* Path lengths (m, rad) under this count as zero. */
#define TRAJ_TINY R(1e-6)

const char *traj_strerror(traj_error_t e)
{
    switch (e) {
    case TRAJ_OK:
        return "ok";
    case TRAJ_ERR_BAD_INPUT:
        return "bad input (NULL, non-finite, or a speed/acceleration <= 0)";
    case TRAJ_ERR_RANGE:
        return "joint target outside the position limits";
    }
    return "unknown trajectory error";
}

static bool pos_finite(real_t x) { return r_isfinite(x) && r_gt(x, R_ZERO); }

static bool frame_finite(const frame_t *f)
{
    for (int i = 0; i < 3; i++) {
        if (!r_isfinite(f->p.x[i])) {
            return false;
        }
        for (int j = 0; j < 3; j++) {
            if (!r_isfinite(f->R.m[i][j])) {
                return false;
            }
        }
    }
    return true;
}

/* The trapezoid reaching σ = 1 with cruise rate sd and acceleration sdd. */
static void profile_make(traj_profile_t *p, real_t sd, real_t sdd)
{
    sd = r_min(sd, TRAJ_RATE_CAP);
    sdd = r_min(sdd, TRAJ_RATE_CAP);
    real_t t_a = r_div(sd, sdd);
    /* distance covered while accelerating plus decelerating: sd·t_a */
    if (r_ge(r_mul(sd, t_a), R_ONE)) {
        t_a = r_sqrt(r_div(R_ONE, sdd));
        sd = r_mul(sdd, t_a);
        p->t_cruise_s = R_ZERO;
    } else {
        p->t_cruise_s = r_div(r_sub(R_ONE, r_mul(sd, t_a)), sd);
    }
    p->sd_1_s = sd;
    p->sdd_1_s2 = sdd;
    p->t_acc_s = t_a;
    p->t_total_s = r_add(r_add(t_a, t_a), p->t_cruise_s);
}

static void profile_zero(traj_profile_t *p)
{
    p->sd_1_s = R_ZERO;
    p->sdd_1_s2 = R_ZERO;
    p->t_acc_s = R_ZERO;
    p->t_cruise_s = R_ZERO;
    p->t_total_s = R_ZERO;
}

void traj_profile_eval(const traj_profile_t *p, real_t t_s, real_t *s, real_t *sd, real_t *sdd)
{
    real_t t = r_max(t_s, R_ZERO);
    real_t t1 = p->t_acc_s;
    real_t t2 = r_add(p->t_acc_s, p->t_cruise_s);
    if (r_ge(t, p->t_total_s)) {
        *s = R_ONE;
        *sd = R_ZERO;
        *sdd = R_ZERO;
    } else if (r_lt(t, t1)) {
        *s = r_mul(R(0.5), r_mul(p->sdd_1_s2, r_sq(t)));
        *sd = r_mul(p->sdd_1_s2, t);
        *sdd = p->sdd_1_s2;
    } else if (r_lt(t, t2)) {
        real_t s1 = r_mul(R(0.5), r_mul(p->sdd_1_s2, r_sq(t1)));
        *s = r_mac(p->sd_1_s, r_sub(t, t1), s1);
        *sd = p->sd_1_s;
        *sdd = R_ZERO;
    } else {
        real_t tau = r_sub(p->t_total_s, t);
        *s = r_sub(R_ONE, r_mul(R(0.5), r_mul(p->sdd_1_s2, r_sq(tau))));
        *sd = r_mul(p->sdd_1_s2, tau);
        *sdd = r_neg(p->sdd_1_s2);
    }
    *s = r_clamp(*s, R_ZERO, R_ONE);
}

traj_error_t traj_line(traj_t *t, const frame_t *from, const frame_t *to, real_t v_m_s, real_t a_m_s2, real_t w_rad_s,
                       real_t alpha_rad_s2, bool position_only)
{
    if (t == NULL || from == NULL || to == NULL || !frame_finite(from) || !frame_finite(to) || !pos_finite(v_m_s) ||
        !pos_finite(a_m_s2)) {
        return TRAJ_ERR_BAD_INPUT;
    }
    if (!position_only && (!pos_finite(w_rad_s) || !pos_finite(alpha_rad_s2))) {
        return TRAJ_ERR_BAD_INPUT;
    }
    t->kind = TRAJ_LINE;
    t->position_only = position_only;
    t->start = *from;
    t->end = *to;
    t->n = 0;
    t->dp_m = vec3_sub(to->p, from->p);
    if (position_only) {
        t->w_rad = vec3_zero();
    } else {
        mat3_t rel = mat3_tmul(&from->R, &to->R);
        t->w_rad = rot_log(&rel);
    }
    t->w_base_rad = mat3_mul_vec(&from->R, t->w_rad);
    real_t len = vec3_norm(t->dp_m);
    real_t ang = vec3_norm(t->w_rad);
    bool has_len = r_gt(len, TRAJ_TINY);
    bool has_ang = r_gt(ang, TRAJ_TINY);
    if (!has_len && !has_ang) {
        profile_zero(&t->prof);
        return TRAJ_OK;
    }
    real_t sd = TRAJ_RATE_CAP;
    real_t sdd = TRAJ_RATE_CAP;
    if (has_len) {
        sd = r_min(sd, r_div(v_m_s, len));
        sdd = r_min(sdd, r_div(a_m_s2, len));
    }
    if (has_ang) {
        sd = r_min(sd, r_div(w_rad_s, ang));
        sdd = r_min(sdd, r_div(alpha_rad_s2, ang));
    }
    profile_make(&t->prof, sd, sdd);
    return TRAJ_OK;
}

traj_error_t traj_hold(traj_t *t, const frame_t *pose, real_t duration_s)
{
    if (t == NULL || pose == NULL || !frame_finite(pose) || !r_isfinite(duration_s) || r_lt(duration_s, R_ZERO)) {
        return TRAJ_ERR_BAD_INPUT;
    }
    t->kind = TRAJ_HOLD;
    t->position_only = false;
    t->start = *pose;
    t->end = *pose;
    t->dp_m = vec3_zero();
    t->w_rad = vec3_zero();
    t->w_base_rad = vec3_zero();
    t->n = 0;
    profile_zero(&t->prof);
    t->prof.t_total_s = duration_s;
    t->prof.t_cruise_s = duration_s;
    return TRAJ_OK;
}

traj_error_t traj_joint_move(traj_t *t, const chain_model_t *m, const real_t *q0, const real_t *q1, real_t vel_frac,
                             real_t acc_frac)
{
    if (t == NULL || m == NULL || q0 == NULL || q1 == NULL || !pos_finite(vel_frac) || !pos_finite(acc_frac) ||
        r_gt(vel_frac, R_ONE) || r_gt(acc_frac, R_ONE) || m->n_joints < 1 || m->n_joints > CHAIN_MAX_JOINTS) {
        return TRAJ_ERR_BAD_INPUT;
    }
    int n = m->n_joints;
    real_t sd = TRAJ_RATE_CAP;
    real_t sdd = TRAJ_RATE_CAP;
    bool moves = false;
    for (int i = 0; i < n; i++) {
        if (!r_isfinite(q0[i]) || !r_isfinite(q1[i])) {
            return TRAJ_ERR_BAD_INPUT;
        }
        if (r_lt(q1[i], m->joint[i].q_min_rad) || r_gt(q1[i], m->joint[i].q_max_rad)) {
            return TRAJ_ERR_RANGE;
        }
        t->q0[i] = q0[i];
        t->dq[i] = r_sub(q1[i], q0[i]);
        real_t d = r_abs(t->dq[i]);
        if (r_gt(d, TRAJ_TINY)) {
            moves = true;
            sd = r_min(sd, r_div(r_mul(vel_frac, m->joint[i].qd_max_rad_s), d));
            sdd = r_min(sdd, r_div(r_mul(acc_frac, m->joint[i].qdd_max_rad_s2), d));
        }
    }
    t->kind = TRAJ_JOINT;
    t->position_only = false;
    t->n = n;
    t->dp_m = vec3_zero();
    t->w_rad = vec3_zero();
    t->w_base_rad = vec3_zero();
    t->start = frame_identity();
    t->end = frame_identity();
    if (moves) {
        profile_make(&t->prof, sd, sdd);
    } else {
        profile_zero(&t->prof);
    }
    return TRAJ_OK;
}

real_t traj_duration(const traj_t *t) { return t->prof.t_total_s; }

traj_error_t traj_sample(const traj_t *t, real_t t_s, traj_sample_t *out)
{
    if (t == NULL || out == NULL || !r_isfinite(t_s)) {
        return TRAJ_ERR_BAD_INPUT;
    }
    real_t s;
    real_t sd;
    real_t sdd;
    if (t->kind == TRAJ_HOLD) {
        s = R_ZERO;
        sd = R_ZERO;
        sdd = R_ZERO;
    } else {
        traj_profile_eval(&t->prof, t_s, &s, &sd, &sdd);
    }
    out->sigma = s;
    out->sigma_dot_1_s = sd;
    out->done = r_ge(t_s, t->prof.t_total_s);
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        out->q[i] = R_ZERO;
        out->qd[i] = R_ZERO;
        out->qdd[i] = R_ZERO;
    }
    if (t->kind == TRAJ_JOINT) {
        out->pose = frame_identity();
        out->v_m_s = vec3_zero();
        out->w_rad_s = vec3_zero();
        out->a_m_s2 = vec3_zero();
        for (int i = 0; i < t->n; i++) {
            out->q[i] = r_mac(s, t->dq[i], t->q0[i]);
            out->qd[i] = r_mul(sd, t->dq[i]);
            out->qdd[i] = r_mul(sdd, t->dq[i]);
        }
        return TRAJ_OK;
    }
    out->pose.p = vec3_mac(t->dp_m, s, t->start.p);
    if (t->position_only || t->kind == TRAJ_HOLD) {
        out->pose.R = t->start.R;
    } else {
        mat3_t rs = rot_exp(vec3_scale(t->w_rad, s));
        out->pose.R = mat3_mul(&t->start.R, &rs);
    }
    out->v_m_s = vec3_scale(t->dp_m, sd);
    out->a_m_s2 = vec3_scale(t->dp_m, sdd);
    out->w_rad_s = t->position_only ? vec3_zero() : vec3_scale(t->w_base_rad, sd);
    return TRAJ_OK;
}
