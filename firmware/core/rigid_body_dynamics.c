#include "rigid_body_dynamics.h"

#include "dynamics.h"

/* A spatial motion vector (angular w; linear v = velocity of the body point at the base origin) or
 * a spatial force (moment n about the base origin; force f), both in base-frame coordinates. */
typedef struct {
    vec3_t w;
    vec3_t v;
} sv_t;

/* A body's spatial inertia about the base origin: mass, first moment h = m·c, and the rotational
 * inertia about the origin J = I_c + m·(|c|²·1 − c·cᵀ). Additive over bodies (composites). */
typedef struct {
    real_t mass;
    vec3_t h;
    mat3_t J;
} sinertia_t;

static sv_t sv_zero(void)
{
    sv_t s = {vec3_zero(), vec3_zero()};
    return s;
}

static sv_t sv_add(sv_t a, sv_t b)
{
    sv_t s = {vec3_add(a.w, b.w), vec3_add(a.v, b.v)};
    return s;
}

static sv_t sv_scale(sv_t a, real_t k)
{
    sv_t s = {vec3_scale(a.w, k), vec3_scale(a.v, k)};
    return s;
}

/* motion · force (power pairing) */
static real_t sv_dot(sv_t m, sv_t f) { return r_add(vec3_dot(m.w, f.w), vec3_dot(m.v, f.v)); }

/* motion × motion: (a.w × b.w, a.w × b.v + a.v × b.w) */
static sv_t sv_crm(sv_t a, sv_t b)
{
    sv_t s = {vec3_cross(a.w, b.w), vec3_add(vec3_cross(a.w, b.v), vec3_cross(a.v, b.w))};
    return s;
}

/* motion ×* force: (a.w × f.w + a.v × f.v, a.w × f.v) */
static sv_t sv_crf(sv_t a, sv_t f)
{
    sv_t s = {vec3_add(vec3_cross(a.w, f.w), vec3_cross(a.v, f.v)), vec3_cross(a.w, f.v)};
    return s;
}

/* I·V = (J·w + h × v, m·v − h × w): the spatial momentum of velocity V. */
static sv_t si_apply(const sinertia_t *in, sv_t x)
{
    sv_t s = {vec3_add(mat3_mul_vec(&in->J, x.w), vec3_cross(in->h, x.v)),
              vec3_sub(vec3_scale(x.v, in->mass), vec3_cross(in->h, x.w))};
    return s;
}

static void si_add(sinertia_t *acc, const sinertia_t *b)
{
    acc->mass = r_add(acc->mass, b->mass);
    acc->h = vec3_add(acc->h, b->h);
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) {
            acc->J.m[r][c] = r_add(acc->J.m[r][c], b->J.m[r][c]);
        }
    }
}

/* Link i's (1-based) spatial inertia about the base origin at the configuration of ks. */
static sinertia_t link_inertia(const chain_model_t *m, const kin_state_t *ks, int i)
{
    const chain_joint_t *j = &m->joint[i - 1];
    const mat3_t *R = &ks->frame[i].R;
    const real_t *I6 = j->inertia_kgm2;
    mat3_t Il = {{{I6[0], I6[3], I6[4]}, {I6[3], I6[1], I6[5]}, {I6[4], I6[5], I6[2]}}};
    mat3_t RI = mat3_mul(R, &Il);
    mat3_t Rt = mat3_transpose(R);
    sinertia_t s;
    s.J = mat3_mul(&RI, &Rt); /* about the COM, base axes */
    vec3_t c = dynamics_link_com(m, ks, i);
    s.mass = j->mass_kg;
    s.h = vec3_scale(c, j->mass_kg);
    real_t cc = vec3_dot(c, c);
    for (int r = 0; r < 3; r++) {
        for (int k = 0; k < 3; k++) {
            real_t t = r_neg(r_mul(s.h.x[r], c.x[k]));
            if (r == k) {
                t = r_add(t, r_mul(j->mass_kg, cc));
            }
            s.J.m[r][k] = r_add(s.J.m[r][k], t);
        }
    }
    return s;
}

/* Joint i's (1-based) motion axis S_i = (z, o × z). */
static sv_t joint_axis(const kin_state_t *ks, int i)
{
    vec3_t z = kinematics_axis(ks, i);
    vec3_t o = kinematics_axis_origin(ks, i);
    sv_t s = {z, vec3_cross(o, z)};
    return s;
}

void rbd_mat_mul_vec(const rbd_mat_t *a, const real_t *x, real_t *y)
{
    for (int r = 0; r < a->n; r++) {
        real_t s = R_ZERO;
        for (int c = 0; c < a->n; c++) {
            s = r_mac(a->a[r][c], x[c], s);
        }
        y[r] = s;
    }
}

/* M from the links' spatial inertias li and the joint axes S (CRBA). */
static void crba(const chain_model_t *m, int n, const sinertia_t *li, const sv_t *S, bool with_rotor, rbd_mat_t *M)
{
    sinertia_t comp;
    comp.mass = R_ZERO;
    comp.h = vec3_zero();
    comp.J = mat3_identity();
    for (int r = 0; r < 3; r++) {
        comp.J.m[r][r] = R_ZERO;
    }
    M->n = n;
    for (int j = n; j >= 1; j--) {
        si_add(&comp, &li[j - 1]);
        sv_t F = si_apply(&comp, S[j - 1]);
        for (int i = 1; i <= j; i++) {
            real_t v = sv_dot(S[i - 1], F);
            M->a[i - 1][j - 1] = v;
            M->a[j - 1][i - 1] = v;
        }
        if (with_rotor) {
            M->a[j - 1][j - 1] = r_add(M->a[j - 1][j - 1], m->joint[j - 1].rotor_inertia_kgm2);
        }
    }
}

/* Cᵀq̇ from li and S: (V_i × S_i)·H_i. */
static void ctq(int n, const sinertia_t *li, const sv_t *S, const real_t *qd, real_t *out)
{
    sv_t V[CHAIN_MAX_JOINTS];
    sv_t acc = sv_zero();
    for (int i = 1; i <= n; i++) {
        acc = sv_add(acc, sv_scale(S[i - 1], qd[i - 1]));
        V[i - 1] = acc;
    }
    sv_t H = sv_zero(); /* momentum of links i..n */
    for (int i = n; i >= 1; i--) {
        H = sv_add(H, si_apply(&li[i - 1], V[i - 1]));
        out[i - 1] = sv_dot(sv_crm(V[i - 1], S[i - 1]), H);
    }
}

static void links_and_axes(const chain_model_t *m, const kin_state_t *ks, sinertia_t *li, sv_t *S)
{
    for (int i = 1; i <= ks->n; i++) {
        li[i - 1] = link_inertia(m, ks, i);
        S[i - 1] = joint_axis(ks, i);
    }
}

void rbd_mass_matrix(const chain_model_t *m, const kin_state_t *ks, bool with_rotor, rbd_mat_t *M)
{
    sinertia_t li[CHAIN_MAX_JOINTS];
    sv_t S[CHAIN_MAX_JOINTS];
    links_and_axes(m, ks, li, S);
    crba(m, ks->n, li, S, with_rotor, M);
}

void rbd_coriolis_transpose_qd(const chain_model_t *m, const kin_state_t *ks, const real_t *qd, real_t *out)
{
    sinertia_t li[CHAIN_MAX_JOINTS];
    sv_t S[CHAIN_MAX_JOINTS];
    links_and_axes(m, ks, li, S);
    ctq(ks->n, li, S, qd, out);
}

void rbd_mass_matrix_and_ctq(const chain_model_t *m, const kin_state_t *ks, const real_t *qd, rbd_mat_t *M,
                             real_t *ctq_out)
{
    sinertia_t li[CHAIN_MAX_JOINTS];
    sv_t S[CHAIN_MAX_JOINTS];
    links_and_axes(m, ks, li, S);
    crba(m, ks->n, li, S, true, M);
    ctq(ks->n, li, S, qd, ctq_out);
}

real_t rbd_kinetic_energy(const chain_model_t *m, const kin_state_t *ks, const real_t *qd)
{
    /* link by link from the COM velocity and the angular velocity: ½m|v_c|² + ½ωᵀI_cω, plus ½I_r·q̇² */
    const int n = ks->n;
    real_t t2 = R_ZERO; /* 2T */
    for (int i = 1; i <= n; i++) {
        const chain_joint_t *j = &m->joint[i - 1];
        vec3_t c = dynamics_link_com(m, ks, i);
        vec3_t v = vec3_zero();
        vec3_t wk = vec3_zero();
        for (int k = 1; k <= i; k++) {
            vec3_t z = kinematics_axis(ks, k);
            vec3_t o = kinematics_axis_origin(ks, k);
            v = vec3_mac(vec3_cross(z, vec3_sub(c, o)), qd[k - 1], v);
            wk = vec3_mac(z, qd[k - 1], wk);
        }
        const mat3_t *R = &ks->frame[i].R;
        vec3_t wl = mat3_tmul_vec(R, wk); /* ω in DH frame i, where the inertia is given */
        const real_t *I6 = j->inertia_kgm2;
        mat3_t Il = {{{I6[0], I6[3], I6[4]}, {I6[3], I6[1], I6[5]}, {I6[4], I6[5], I6[2]}}};
        t2 = r_add(t2, r_mul(j->mass_kg, vec3_dot(v, v)));
        t2 = r_add(t2, vec3_dot(wl, mat3_mul_vec(&Il, wl)));
        t2 = r_add(t2, r_mul(j->rotor_inertia_kgm2, r_sq(qd[i - 1])));
    }
    return r_mul(R(0.5), t2);
}

void rbd_inverse_dynamics(const chain_model_t *m, const kin_state_t *ks, const real_t *qd, const real_t *qdd,
                          bool with_gravity, real_t *tau)
{
    const int n = ks->n;
    sv_t S[CHAIN_MAX_JOINTS], f[CHAIN_MAX_JOINTS];
    sv_t V = sv_zero();
    sv_t A = sv_zero();
    if (with_gravity) {
        /* a base accelerating upwards at −g stands in for gravity (spatial acceleration) */
        A.v = vec3_scale(dynamics_gravity_base(m), R(-1.0));
    }
    for (int i = 1; i <= n; i++) {
        sv_t s = joint_axis(ks, i);
        S[i - 1] = s;
        V = sv_add(V, sv_scale(s, qd[i - 1]));
        A = sv_add(A, sv_add(sv_scale(s, qdd[i - 1]), sv_scale(sv_crm(V, s), qd[i - 1])));
        sinertia_t li = link_inertia(m, ks, i);
        f[i - 1] = sv_add(si_apply(&li, A), sv_crf(V, si_apply(&li, V)));
    }
    sv_t F = sv_zero();
    for (int i = n; i >= 1; i--) {
        F = sv_add(F, f[i - 1]);
        tau[i - 1] = r_mac(m->joint[i - 1].rotor_inertia_kgm2, qdd[i - 1], sv_dot(S[i - 1], F));
    }
}
