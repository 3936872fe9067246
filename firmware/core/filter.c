#include "filter.h"

/* The Tustin coefficients and 1/T for period dt_s (> 0). */
static void set_period(velocity_filter_t *f, real_t dt_s)
{
    real_t wt = r_mul(f->omega_rad_s, dt_s);
    real_t den = r_add(R(2.0), wt);
    f->b = r_div(wt, den);
    f->a = r_div(r_sub(R(2.0), wt), den);
    f->inv_dt_s = r_div(R_ONE, dt_s);
    f->dt_s = dt_s;
}

bool velocity_filter_init(velocity_filter_t *f, int n, real_t dt_s, real_t omega_rad_s)
{
    if (n < 1 || n > CHAIN_MAX_JOINTS || !r_gt(dt_s, R_ZERO) || !r_gt(omega_rad_s, R_ZERO)) {
        return false;
    }
    f->n = n;
    f->omega_rad_s = omega_rad_s;
    f->dt_nominal_s = dt_s;
    set_period(f, dt_s);
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        f->q_prev[i] = R_ZERO;
        f->x_prev[i] = R_ZERO;
        f->qd[i] = R_ZERO;
    }
    f->primed = false;
    return true;
}

const real_t *velocity_filter_update_dt(velocity_filter_t *f, const real_t *q, real_t dt_s)
{
    /* a late sample (a stalled host) spans more than one period: the difference is divided by the
     * time it really spans, and the low-pass is discretised for it, so a stall is no velocity spike */
    if (!r_gt(dt_s, R_ZERO) || !r_isfinite(dt_s)) {
        dt_s = f->dt_nominal_s;
    }
    if (!r_eq(dt_s, f->dt_s)) {
        set_period(f, dt_s);
    }
    return velocity_filter_update(f, q);
}

const real_t *velocity_filter_update(velocity_filter_t *f, const real_t *q)
{
    for (int i = 0; i < f->n; i++) {
        if (!f->primed) {
            f->q_prev[i] = q[i];
            continue;
        }
        real_t x = r_mul(r_sub(q[i], f->q_prev[i]), f->inv_dt_s);
        f->qd[i] = r_add(r_mul(f->b, r_add(x, f->x_prev[i])), r_mul(f->a, f->qd[i]));
        f->x_prev[i] = x;
        f->q_prev[i] = q[i];
    }
    f->primed = true;
    return f->qd;
}
