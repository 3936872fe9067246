#include <stddef.h>

#include "goal_admission.h"

#include "kinematics.h"
#include "redundancy.h"

/* Pulls of the retry seeds towards mid-range: a seed at a singularity (the folded home pose: elbow
 * at pi, joints on their limits) gives the Newton steps no direction. */
static real_t pull_frac(int seed_try)
{
    return seed_try == 1 ? R(0.2) : (seed_try == 2 ? R(0.6) : R(1.0));
}

static vec3_t line_point(const goal_admission_t *ad, int s)
{
    real_t t = ad->steps > 0 ? r_div(r_from_int(s), r_from_int(ad->steps)) : R_ZERO;
    return vec3_mac(vec3_sub(ad->p1, ad->p0), t, ad->p0);
}

static void seed_for_try(goal_admission_t *ad, const chain_model_t *m)
{
    for (int i = 0; i < ad->n; i++) {
        if (ad->seed_try == 0) {
            ad->q[i] = ad->seed[i];
        } else {
            real_t mid = r_mul(R(0.5), r_add(m->joint[i].q_min_rad, m->joint[i].q_max_rad));
            ad->q[i] = r_add(ad->seed[i], r_mul(pull_frac(ad->seed_try), r_sub(mid, ad->seed[i])));
        }
    }
    ad->iter = 0;
}

void admission_reach_begin(goal_admission_t *ad, const chain_model_t *m, const real_t *q_seed, vec3_t p0, vec3_t p1,
                           real_t step_m, real_t tol_m)
{
    ad->phase = ADM_PHASE_REACH;
    ad->status = ADM_PENDING;
    ad->work = 0;
    ad->fail_joint = 0;
    ad->fail_upper = false;
    ad->fail_point = p1;
    ad->n = m != NULL ? m->n_joints : 0;
    if (m == NULL || q_seed == NULL || ad->n < 1 || ad->n > CHAIN_MAX_JOINTS || !r_gt(step_m, R_ZERO)) {
        ad->status = ADM_BAD_INPUT;
        return;
    }
    for (int r = 0; r < 3; r++) {
        if (!r_isfinite(p0.x[r]) || !r_isfinite(p1.x[r])) {
            ad->status = ADM_BAD_INPUT;
            return;
        }
    }
    real_t len = vec3_norm(vec3_sub(p1, p0));
    if (r_gt(len, r_mul(step_m, r_from_int(ADMISSION_MAX_STEPS)))) {
        ad->status = ADM_BAD_INPUT;
        return;
    }
    ad->p0 = p0;
    ad->p1 = p1;
    ad->steps = r_floor_int(r_div(len, step_m)) + 1;
    if (ad->steps > ADMISSION_MAX_STEPS) {
        ad->steps = ADMISSION_MAX_STEPS;
    }
    ad->tol_m = tol_m;
    ad->point = 0;
    ad->seed_try = 0;
    for (int i = 0; i < ad->n; i++) {
        ad->seed[i] = q_seed[i];
    }
    seed_for_try(ad, m);
}

void admission_limits_begin(goal_admission_t *ad, const chain_model_t *m, const real_t *q_start, int fixed_joint,
                            int task_dim, real_t margin_rad, int n_samples)
{
    ad->phase = ADM_PHASE_LIMITS;
    ad->status = ADM_PENDING;
    ad->n = m != NULL ? m->n_joints : 0;
    if (m == NULL || q_start == NULL || ad->n < 1 || ad->n > CHAIN_MAX_JOINTS || n_samples < 1 ||
        n_samples > ADMISSION_MAX_LIMIT_SAMPLES || fixed_joint < 1 || fixed_joint > ad->n) {
        ad->status = ADM_BAD_INPUT;
        return;
    }
    if (ad->n != task_dim + 1) {
        ad->status = ADM_OK;
        return;
    }
    ad->fixed_joint = fixed_joint;
    ad->task_dim = task_dim;
    ad->n_samples = n_samples;
    ad->sample = 1;
    for (int i = 0; i < ad->n; i++) {
        const chain_joint_t *j = &m->joint[i];
        ad->lo[i] = r_sub(r_min(r_add(j->q_min_rad, margin_rad), q_start[i]), R(1e-3));
        ad->hi[i] = r_add(r_max(r_sub(j->q_max_rad, margin_rad), q_start[i]), R(1e-3));
        ad->q_lim[i] = q_start[i];
    }
}

/*
 * One damped-least-squares iteration towards target on the position rows: q += s·Jᵀ(JJᵀ + λ²I)⁻¹e,
 * the step capped at 0.2 rad on its largest joint, then clamped into the limits. Returns true when
 * |e|∞ < tol before the step (q is then the solution).
 */
static bool reach_iteration(goal_admission_t *ad, const chain_model_t *m, vec3_t target, bool *kin_failed)
{
    kin_state_t ks;
    if (kinematics_compute(m, ad->q, KIN_REF_TOOL, &ks) != KIN_OK) {
        *kin_failed = true;
        return false;
    }
    vec3_t e = vec3_sub(target, ks.tool.p);
    real_t emax = r_max(r_abs(e.x[0]), r_max(r_abs(e.x[1]), r_abs(e.x[2])));
    if (r_lt(emax, ad->tol_m)) {
        return true;
    }
    /* A = J_p·J_pᵀ + λ²I is symmetric positive definite: elimination without pivoting */
    real_t A[3][4];
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            real_t s = R_ZERO;
            for (int j = 0; j < ad->n; j++) {
                s = r_mac(ks.J.a[r][j], ks.J.a[c][j], s);
            }
            A[r][c] = r == c ? r_add(s, R(1e-4)) : s;
        }
        A[r][3] = e.x[r];
    }
    for (int c = 0; c < 3; c++) {
        for (int r = c + 1; r < 3; r++) {
            real_t f = r_div(A[r][c], A[c][c]);
            for (int k = c; k < 4; k++) {
                A[r][k] = r_sub(A[r][k], r_mul(f, A[c][k]));
            }
        }
    }
    real_t y[3];
    for (int r = 2; r >= 0; r--) {
        real_t s = A[r][3];
        for (int k = r + 1; k < 3; k++) {
            s = r_sub(s, r_mul(A[r][k], y[k]));
        }
        y[r] = r_div(s, A[r][r]);
    }
    real_t dq[CHAIN_MAX_JOINTS], smax = R_ZERO;
    for (int j = 0; j < ad->n; j++) {
        dq[j] = r_add(r_mul(ks.J.a[0][j], y[0]), r_add(r_mul(ks.J.a[1][j], y[1]), r_mul(ks.J.a[2][j], y[2])));
        smax = r_max(smax, r_abs(dq[j]));
    }
    real_t sc = r_gt(smax, R(0.2)) ? r_div(R(0.2), smax) : R_ONE;
    for (int j = 0; j < ad->n; j++) {
        ad->q[j] = r_clamp(r_add(ad->q[j], r_mul(sc, dq[j])), m->joint[j].q_min_rad, m->joint[j].q_max_rad);
    }
    return false;
}

static admission_status_t reach_step(goal_admission_t *ad, const chain_model_t *m, uint32_t budget)
{
    uint32_t spent = 0;
    while (spent < budget) {
        vec3_t pt = line_point(ad, ad->point);
        bool kin_failed = false;
        bool done = reach_iteration(ad, m, pt, &kin_failed);
        spent++;
        ad->work++;
        ad->iter++;
        if (done) {
            for (int i = 0; i < ad->n; i++) {
                ad->seed[i] = ad->q[i];
            }
            if (ad->point >= ad->steps) {
                return ADM_OK;
            }
            ad->point++;
            ad->seed_try = 0;
            seed_for_try(ad, m);
        } else if (kin_failed || ad->iter >= ADMISSION_REACH_ITERATIONS) {
            if (kin_failed || ad->seed_try + 1 >= ADMISSION_REACH_SEEDS) {
                ad->fail_point = pt;
                return ADM_OUT_OF_REACH;
            }
            ad->seed_try++;
            seed_for_try(ad, m);
        }
    }
    return ADM_PENDING;
}

static admission_status_t limits_step(goal_admission_t *ad, const chain_model_t *m, const traj_t *traj, uint32_t budget)
{
    if (traj == NULL) {
        return ADM_BAD_INPUT;
    }
    real_t dur = traj_duration(traj);
    uint32_t spent = 0;
    while (ad->sample <= ad->n_samples) {
        if (spent >= budget) {
            return ADM_PENDING;
        }
        real_t t = r_mul(dur, r_div(r_from_int(ad->sample), r_from_int(ad->n_samples)));
        traj_sample_t smp;
        spent += ADMISSION_LIMIT_ITERATIONS;
        ad->work += ADMISSION_LIMIT_ITERATIONS;
        if (traj_sample(traj, t, &smp) != TRAJ_OK ||
            redundancy_solve_pose(m, ad->task_dim, ad->fixed_joint, &smp.pose, ad->q_lim, ADMISSION_LIMIT_ITERATIONS,
                                  R(1e-5), R(1e-4), ad->q_lim) != RED_OK) {
            return ADM_OK;
        }
        for (int i = 0; i < ad->n; i++) {
            if (r_lt(ad->q_lim[i], ad->lo[i]) || r_gt(ad->q_lim[i], ad->hi[i])) {
                ad->fail_joint = i + 1;
                ad->fail_upper = r_gt(ad->q_lim[i], ad->hi[i]);
                ad->fail_point = smp.pose.p;
                return ADM_LIMIT;
            }
        }
        ad->sample++;
    }
    return ADM_OK;
}

admission_status_t admission_step(goal_admission_t *ad, const chain_model_t *m, const traj_t *traj, uint32_t budget)
{
    if (ad == NULL) {
        return ADM_BAD_INPUT;
    }
    if (ad->status != ADM_PENDING) {
        return ad->status;
    }
    if (m == NULL || m->n_joints != ad->n) {
        ad->status = ADM_BAD_INPUT;
        return ad->status;
    }
    if (ad->phase == ADM_PHASE_REACH) {
        ad->status = reach_step(ad, m, budget);
    } else if (ad->phase == ADM_PHASE_LIMITS) {
        ad->status = limits_step(ad, m, traj, budget);
    } else {
        ad->status = ADM_BAD_INPUT;
    }
    return ad->status;
}
