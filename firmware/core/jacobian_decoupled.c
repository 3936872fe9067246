#include <stddef.h>
#include "jacobian_decoupled.h"

const char *jacobian_strerror(jacd_error_t e)
{
    switch (e) {
    case JACD_OK:
        return "ok";
    case JACD_ERR_BAD_INPUT:
        return "bad input (NULL)";
    case JACD_ERR_NO_WRIST:
        return "not a 7-joint arm with a spherical wrist";
    }
    return "unknown decoupled-Jacobian error";
}

jacd_error_t jacobian_decouple(const kin_state_t *ks, jacd_t *d)
{
    if (ks == NULL || d == NULL) {
        return JACD_ERR_BAD_INPUT;
    }
    if (ks->n != 7 || !ks->has_wrist) {
        return JACD_ERR_NO_WRIST;
    }
    vec3_t w = ks->wrist_center;
    d->p_w = vec3_sub(ks->ref_point, w);
    d->JA = mat3_skew(vec3_scale(d->p_w, r_neg(R_ONE)));
    (void)mat_init(&d->JW, 6, 7);
    (void)mat_identity(&d->U6, 6);
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            d->U6.a[r][c + 3] = d->JA.m[r][c];
        }
    }
    for (int i = 0; i < 4; i++) {
        vec3_t z = kinematics_axis(ks, i + 1);
        vec3_t v = vec3_cross(z, vec3_sub(w, kinematics_axis_origin(ks, i + 1)));
        for (int r = 0; r < 3; r++) {
            d->JB[r][i] = z.x[r];
            d->JC[r][i] = v.x[r];
            d->JW.a[r][i] = v.x[r];
            d->JW.a[r + 3][i] = z.x[r];
        }
    }
    for (int i = 0; i < 3; i++) {
        vec3_t z = kinematics_axis(ks, i + 5);
        for (int r = 0; r < 3; r++) {
            d->JD.m[r][i] = z.x[r];
            d->JW.a[r + 3][i + 4] = z.x[r];
        }
    }
    return JACD_OK;
}

void jacobian_recompose(const jacd_t *d, mat_t *j_out) { (void)mat_mul(&d->U6, &d->JW, j_out); }

real_t jacobian_det_jc(const jacd_t *d)
{
    mat_t c;
    (void)mat_init(&c, 3, 4);
    for (int r = 0; r < 3; r++) {
        for (int i = 0; i < 4; i++) {
            c.a[r][i] = d->JC[r][i];
        }
    }
    return mat_det_aat(&c);
}

real_t jacobian_det_jd(const jacd_t *d) { return mat3_det(&d->JD); }
