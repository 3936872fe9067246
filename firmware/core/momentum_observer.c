#include "momentum_observer.h"

#include <stddef.h>

#include "dynamics.h"
#include "rigid_body_dynamics.h"

mobs_error_t mobs_init(mobs_t *o, int n, real_t dt_s, const real_t *gain_1_s)
{
    if (o == NULL) {
        return MOBS_ERR_BAD_INPUT;
    }
    o->n = 0;
    o->started = false;
    if (gain_1_s == NULL || n < 1 || n > CHAIN_MAX_JOINTS || !r_isfinite(dt_s) || !r_gt(dt_s, R_ZERO)) {
        return MOBS_ERR_BAD_INPUT;
    }
    for (int i = 0; i < n; i++) {
        real_t kdt = r_mul(gain_1_s[i], dt_s);
        if (!r_isfinite(gain_1_s[i]) || !r_gt(kdt, R_ZERO) || r_gt(kdt, R_ONE)) {
            return MOBS_ERR_BAD_INPUT;
        }
    }
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        o->gain_1_s[i] = i < n ? gain_1_s[i] : R_ZERO;
        o->z[i] = R_ZERO;
        o->beta_prev[i] = R_ZERO;
        o->r[i] = R_ZERO;
    }
    o->dt_s = dt_s;
    o->n = n;
    return MOBS_OK;
}

void mobs_reset(mobs_t *o)
{
    if (o == NULL) {
        return;
    }
    o->started = false;
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        o->r[i] = R_ZERO;
    }
}

/* One update; in != NULL: the rate is in's and the known torques go through in's low-pass. */
static mobs_error_t update(mobs_t *o, mobs_input_t *in, const chain_model_t *m, const kin_state_t *ks,
                           const real_t *qd, const real_t *tau_applied_nm, real_t *tau_ext_nm)
{
    if (o == NULL || m == NULL || ks == NULL || qd == NULL || tau_applied_nm == NULL || o->n < 1 ||
        o->n != m->n_joints || ks->n != o->n || (in != NULL && in->vf.n != o->n)) {
        return MOBS_ERR_BAD_INPUT;
    }
    const int n = o->n;
    for (int i = 0; i < n; i++) {
        if (!r_isfinite(qd[i]) || !r_isfinite(tau_applied_nm[i])) {
            return MOBS_ERR_NOT_FINITE;
        }
    }
    rbd_mat_t M;
    real_t p[CHAIN_MAX_JOINTS], ctq[CHAIN_MAX_JOINTS], g[CHAIN_MAX_JOINTS], beta[CHAIN_MAX_JOINTS];
    real_t z[CHAIN_MAX_JOINTS], r[CHAIN_MAX_JOINTS], u[CHAIN_MAX_JOINTS], u_f[CHAIN_MAX_JOINTS];
    real_t uh[CHAIN_MAX_JOINTS];
    rbd_mass_matrix_and_ctq(m, ks, qd, &M, ctq);
    rbd_mat_mul_vec(&M, qd, p);
    dynamics_gravity_torques(m, ks, g);
    for (int i = 0; i < n; i++) {
        beta[i] = r_sub(ctq[i], g[i]);
        if (!r_isfinite(p[i]) || !r_isfinite(beta[i])) {
            return MOBS_ERR_NOT_FINITE;
        }
    }
    for (int i = 0; i < n; i++) {
        if (o->started) {
            u[i] = r_add(tau_applied_nm[i], r_mul(R(0.5), r_add(o->beta_prev[i], beta[i])));
            if (in == NULL) {
                uh[i] = u[i];
                u_f[i] = u[i];
            } else {
                uh[i] = r_sub(u[i], r_mul(in->lag_periods, r_sub(u[i], in->u_prev[i])));
                u_f[i] = r_add(r_mul(in->vf.b, r_add(uh[i], in->uh_prev[i])), r_mul(in->vf.a, in->u_f[i]));
            }
            z[i] = r_mac(o->dt_s, r_add(u_f[i], o->r[i]), o->z[i]);
            r[i] = r_mul(o->gain_1_s[i], r_sub(p[i], z[i]));
        } else {
            /* the low-pass's history: at the first start constant momentum, no external torque (u = 0);
             * at a restart mid-run the current u, held (β_{k−1} unknown: β_k) */
            u[i] = (in != NULL && in->u_primed) ? r_add(tau_applied_nm[i], beta[i]) : R_ZERO;
            uh[i] = u[i];
            u_f[i] = u[i];
            z[i] = p[i];
            r[i] = R_ZERO;
        }
        if (!r_isfinite(z[i]) || !r_isfinite(r[i]) || !r_isfinite(u_f[i])) {
            return MOBS_ERR_NOT_FINITE;
        }
    }
    for (int i = 0; i < n; i++) {
        o->z[i] = z[i];
        o->r[i] = r[i];
        o->beta_prev[i] = beta[i];
        if (in != NULL) {
            in->u_f[i] = u_f[i];
            in->u_prev[i] = u[i];
            in->uh_prev[i] = uh[i];
        }

    }
    for (int i = 0; i < n; i++) {
        if (tau_ext_nm != NULL) {
            tau_ext_nm[i] = r[i];
        }
    }
    if (in != NULL) {
        in->u_primed = true;
    }
    o->started = true;
    return MOBS_OK;
}

mobs_error_t mobs_update(mobs_t *o, const chain_model_t *m, const kin_state_t *ks, const real_t *qd,
                         const real_t *tau_applied_nm, real_t *tau_ext_nm)
{
    return update(o, NULL, m, ks, qd, tau_applied_nm, tau_ext_nm);
}

mobs_error_t mobs_update_aligned(mobs_t *o, mobs_input_t *in, const chain_model_t *m, const kin_state_t *ks,
                                 const real_t *tau_applied_nm, real_t *tau_ext_nm)
{
    if (in == NULL) {
        return MOBS_ERR_BAD_INPUT;
    }
    return update(o, in, m, ks, in->vf.qd, tau_applied_nm, tau_ext_nm);
}

bool mobs_input_init(mobs_input_t *in, int n, real_t dt_s, real_t omega_rad_s, real_t lag_periods)
{
    if (in == NULL || !r_isfinite(dt_s) || !r_isfinite(omega_rad_s) || !r_isfinite(lag_periods) ||
        r_lt(lag_periods, R_ZERO) || r_gt(lag_periods, R_ONE) || !r_gt(dt_s, R_ZERO) ||
        r_gt(r_mul(omega_rad_s, dt_s), R(2.0)) || !velocity_filter_init(&in->vf, n, dt_s, omega_rad_s)) {
        return false;
    }
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        in->u_f[i] = R_ZERO;
        in->u_prev[i] = R_ZERO;
        in->uh_prev[i] = R_ZERO;
    }
    in->lag_periods = lag_periods;
    in->u_primed = false;
    return true;
}

const real_t *mobs_input_rate(mobs_input_t *in, const real_t *q, real_t dt_s)
{
    return velocity_filter_update_dt(&in->vf, q, dt_s);
}

const char *mobs_strerror(mobs_error_t e)
{
    switch (e) {
    case MOBS_OK:
        return "ok";
    case MOBS_ERR_BAD_INPUT:
        return "bad input (NULL, joint count, period or gain)";
    case MOBS_ERR_NOT_FINITE:
        return "a rate, torque or dynamics term is not finite";
    }
    return "unknown observer error";
}
