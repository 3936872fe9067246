#include "servo.h"

bool servo_init(servo_t *s, const servo_gains_t *g, real_t dt_s)
{
    if (g->n < 1 || g->n > CHAIN_MAX_JOINTS || !r_gt(dt_s, R_ZERO)) {
        return false;
    }
    for (int i = 0; i < g->n; i++) {
        const real_t v[5] = {g->kp[i], g->ki[i], g->kd[i], g->integral_limit_nm[i], g->tau_max_nm[i]};
        for (int k = 0; k < 5; k++) {
            if (!r_isfinite(v[k]) || r_lt(v[k], R_ZERO)) {
                return false;
            }
        }
    }
    s->g = *g;
    s->dt_s = dt_s;
    servo_reset(s);
    return true;
}

void servo_reset(servo_t *s)
{
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        s->integral[i] = R_ZERO;
        s->saturated[i] = false;
    }
}

int servo_update(servo_t *s, const real_t *q_d, const real_t *qd_d, const real_t *q, const real_t *qd,
                 const real_t *tau_g, const real_t *tau_ff, real_t *tau_out)
{
    int n_sat = 0;
    for (int i = 0; i < s->g.n; i++) {
        real_t e = r_sub(q_d[i], q[i]);
        real_t ed = r_sub(qd_d[i], qd[i]);
        /* conditional integration: freeze the integrator while the output is saturated */
        if (!s->saturated[i] && r_gt(s->g.ki[i], R_ZERO)) {
            real_t in = r_add(s->integral[i], r_mul(e, s->dt_s));
            real_t lim = r_div(s->g.integral_limit_nm[i], s->g.ki[i]);
            s->integral[i] = r_clamp(in, r_neg(lim), lim);
        }
        real_t tau = r_add(r_mul(s->g.kp[i], e), r_add(r_mul(s->g.ki[i], s->integral[i]), r_mul(s->g.kd[i], ed)));
        if (tau_g) {
            tau = r_add(tau, tau_g[i]);
        }
        if (tau_ff) {
            tau = r_add(tau, tau_ff[i]);
        }
        real_t lim = s->g.tau_max_nm[i];
        s->saturated[i] = r_gt(r_abs(tau), lim);
        if (s->saturated[i]) {
            n_sat++;
        }
        tau_out[i] = r_clamp(tau, r_neg(lim), lim);
    }
    return n_sat;
}
