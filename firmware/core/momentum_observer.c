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

mobs_error_t mobs_update(mobs_t *o, const chain_model_t *m, const kin_state_t *ks, const real_t *qd,
                         const real_t *tau_applied_nm, real_t *tau_ext_nm)
{
    if (o == NULL || m == NULL || ks == NULL || qd == NULL || tau_applied_nm == NULL || o->n < 1 ||
        o->n != m->n_joints || ks->n != o->n) {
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
    real_t z[CHAIN_MAX_JOINTS], r[CHAIN_MAX_JOINTS];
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
            real_t rate = r_add(r_add(tau_applied_nm[i], o->r[i]), r_mul(R(0.5), r_add(o->beta_prev[i], beta[i])));
            z[i] = r_mac(o->dt_s, rate, o->z[i]);
            r[i] = r_mul(o->gain_1_s[i], r_sub(p[i], z[i]));
        } else {
            z[i] = p[i];
            r[i] = R_ZERO;
        }
        if (!r_isfinite(z[i]) || !r_isfinite(r[i])) {
            return MOBS_ERR_NOT_FINITE;
        }
    }
    for (int i = 0; i < n; i++) {
        o->z[i] = z[i];
        o->r[i] = r[i];
        o->beta_prev[i] = beta[i];
        if (tau_ext_nm != NULL) {
            tau_ext_nm[i] = r[i];
        }
    }
    o->started = true;
    return MOBS_OK;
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
