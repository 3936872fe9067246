#include "linalg.h"

/* The eliminations below are written once for any n and specialised for the 6 x 6 and 3 x 3 square
 * Jacobians by inlining them with a constant n (same operations in the same order, loops unrolled). */
#if defined(__GNUC__)
#define LINALG_SPECIALISE static inline __attribute__((always_inline))
#else
#define LINALG_SPECIALISE static inline
#endif

const char *linalg_strerror(linalg_error_t e)
{
    switch (e) {
    case LINALG_OK:
        return "ok";
    case LINALG_ERR_SIZE:
        return "matrix size out of range or mismatched";
    case LINALG_ERR_SINGULAR:
        return "matrix is singular (zero pivot)";
    }
    return "unknown linalg error";
}

/* ---- 3-vectors ------------------------------------------------------------ */

/* vec3_make .. vec3_cross are static inline in linalg.h (called in every inner loop). */

real_t vec3_norm(vec3_t a)
{
#if defined(REAL_FIXED)
    /* Scale by the largest component so the squares neither overflow nor
     * lose the small components to the 2^-20 resolution. */
    real_t m = r_max(r_abs(a.x[0]), r_max(r_abs(a.x[1]), r_abs(a.x[2])));
    if (r_is_zero(m)) {
        return R_ZERO;
    }
    real_t s = R_ZERO;
    for (int i = 0; i < 3; i++) {
        real_t t = r_div(a.x[i], m);
        s = r_mac(t, t, s);
    }
    return r_mul(m, r_sqrt(s));
#else
    return r_sqrt(vec3_dot(a, a));
#endif
}

vec3_t vec3_normalize(vec3_t a)
{
    real_t n = vec3_norm(a);
    if (r_is_zero(n)) {
        return a;
    }
    return vec3_make(r_div(a.x[0], n), r_div(a.x[1], n), r_div(a.x[2], n));
}

/* ---- 3x3 matrices and rotations --------------------------------------- */

mat3_t mat3_identity(void)
{
    mat3_t r;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            r.m[i][j] = i == j ? R_ONE : R_ZERO;
        }
    }
    return r;
}

mat3_t mat3_mul(const mat3_t *a, const mat3_t *b)
{
    mat3_t r;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            r.m[i][j] = r_mac(a->m[i][0], b->m[0][j], r_mac(a->m[i][1], b->m[1][j], r_mul(a->m[i][2], b->m[2][j])));
        }
    }
    return r;
}

mat3_t mat3_tmul(const mat3_t *a, const mat3_t *b)
{
    mat3_t r;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            r.m[i][j] = r_mac(a->m[0][i], b->m[0][j], r_mac(a->m[1][i], b->m[1][j], r_mul(a->m[2][i], b->m[2][j])));
        }
    }
    return r;
}

mat3_t mat3_transpose(const mat3_t *a)
{
    mat3_t r;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            r.m[i][j] = a->m[j][i];
        }
    }
    return r;
}

vec3_t mat3_mul_vec(const mat3_t *a, vec3_t v)
{
    vec3_t r;
    for (int i = 0; i < 3; i++) {
        r.x[i] = r_mac(a->m[i][0], v.x[0], r_mac(a->m[i][1], v.x[1], r_mul(a->m[i][2], v.x[2])));
    }
    return r;
}

vec3_t mat3_tmul_vec(const mat3_t *a, vec3_t v)
{
    vec3_t r;
    for (int i = 0; i < 3; i++) {
        r.x[i] = r_mac(a->m[0][i], v.x[0], r_mac(a->m[1][i], v.x[1], r_mul(a->m[2][i], v.x[2])));
    }
    return r;
}

mat3_t mat3_skew(vec3_t v)
{
    mat3_t r;
    r.m[0][0] = R_ZERO;
    r.m[0][1] = r_neg(v.x[2]);
    r.m[0][2] = v.x[1];
    r.m[1][0] = v.x[2];
    r.m[1][1] = R_ZERO;
    r.m[1][2] = r_neg(v.x[0]);
    r.m[2][0] = r_neg(v.x[1]);
    r.m[2][1] = v.x[0];
    r.m[2][2] = R_ZERO;
    return r;
}

real_t mat3_det(const mat3_t *a)
{
    vec3_t c0 = mat3_col(a, 0);
    vec3_t c1 = mat3_col(a, 1);
    vec3_t c2 = mat3_col(a, 2);
    return vec3_dot(c0, vec3_cross(c1, c2));
}

mat3_t rot_from_axis_angle(vec3_t u, real_t angle_rad)
{
    real_t c = r_cos(angle_rad);
    real_t s = r_sin(angle_rad);
    real_t v = r_sub(R_ONE, c);
    mat3_t r;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            r.m[i][j] = r_mul(r_mul(u.x[i], u.x[j]), v);
        }
        r.m[i][i] = r_add(r.m[i][i], c);
    }
    r.m[0][1] = r_sub(r.m[0][1], r_mul(s, u.x[2]));
    r.m[1][0] = r_add(r.m[1][0], r_mul(s, u.x[2]));
    r.m[0][2] = r_add(r.m[0][2], r_mul(s, u.x[1]));
    r.m[2][0] = r_sub(r.m[2][0], r_mul(s, u.x[1]));
    r.m[1][2] = r_sub(r.m[1][2], r_mul(s, u.x[0]));
    r.m[2][1] = r_add(r.m[2][1], r_mul(s, u.x[0]));
    return r;
}

mat3_t rot_exp(vec3_t w)
{
    real_t th = vec3_norm(w);
    if (r_is_zero(th)) {
        return mat3_identity();
    }
    return rot_from_axis_angle(vec3_scale(w, r_div(R_ONE, th)), th);
}

vec3_t rot_log(const mat3_t *r)
{
    /* v = sinθ·u from the skew part, c = cosθ from the trace. */
    vec3_t v = vec3_make(r_mul(R(0.5), r_sub(r->m[2][1], r->m[1][2])), r_mul(R(0.5), r_sub(r->m[0][2], r->m[2][0])),
                         r_mul(R(0.5), r_sub(r->m[1][0], r->m[0][1])));
    real_t c = r_mul(R(0.5), r_sub(r_add(r->m[0][0], r_add(r->m[1][1], r->m[2][2])), R_ONE));
    c = r_clamp(c, r_neg(R_ONE), R_ONE);
    real_t s = vec3_norm(v);
    real_t th = r_atan2(s, c);
    if (r_ge(c, R_ZERO)) {
        /* θ <= π/2: sinθ >= 0.7 θ/(π/2), the ratio θ/sinθ is well conditioned;
         * below the resolution of s, θ ≈ s (ratio 1). */
        if (r_lt(s, R(1e-6))) {
            return v;
        }
        return vec3_scale(v, r_div(th, s));
    }
    /* θ > π/2: the axis from the symmetric part B = (R + Rᵀ)/2 − c·I = (1 − c)·u·uᵀ,
     * whose column with the largest diagonal is (1 − c)·u_j·u (best conditioned). */
    int j = 0;
    real_t best = r_sub(r->m[0][0], c);
    for (int i = 1; i < 3; i++) {
        real_t d = r_sub(r->m[i][i], c);
        if (r_gt(d, best)) {
            best = d;
            j = i;
        }
    }
    vec3_t col;
    for (int i = 0; i < 3; i++) {
        col.x[i] = i == j ? r_sub(r->m[i][i], c) : r_mul(R(0.5), r_add(r->m[i][j], r->m[j][i]));
    }
    vec3_t u = vec3_normalize(col);
    if (r_lt(vec3_dot(u, v), R_ZERO)) {
        u = vec3_scale(u, r_neg(R_ONE));
    }
    return vec3_scale(u, th);
}

vec3_t rot_error(const mat3_t *rd, const mat3_t *r)
{
    mat3_t rt = mat3_transpose(r);
    mat3_t e = mat3_mul(rd, &rt);
    return rot_log(&e);
}

/* ---- rigid frames ---------------------------------------------------------- */

frame_t frame_identity(void)
{
    frame_t f;
    f.R = mat3_identity();
    f.p = vec3_zero();
    return f;
}

frame_t frame_compose(const frame_t *a, const frame_t *b)
{
    frame_t f;
    f.R = mat3_mul(&a->R, &b->R);
    f.p = vec3_add(mat3_mul_vec(&a->R, b->p), a->p);
    return f;
}

frame_t frame_inverse(const frame_t *f)
{
    frame_t r;
    r.R = mat3_transpose(&f->R);
    r.p = vec3_scale(mat3_tmul_vec(&f->R, f->p), r_neg(R_ONE));
    return r;
}

vec3_t frame_apply(const frame_t *f, vec3_t p) { return vec3_add(mat3_mul_vec(&f->R, p), f->p); }

vec3_t frame_apply_dir(const frame_t *f, vec3_t v) { return mat3_mul_vec(&f->R, v); }

frame_t frame_dh(real_t ct, real_t st, real_t d_m, real_t a_m, real_t ca, real_t sa)
{
    frame_t f;
    f.R.m[0][0] = ct;
    f.R.m[0][1] = r_neg(r_mul(st, ca));
    f.R.m[0][2] = r_mul(st, sa);
    f.R.m[1][0] = st;
    f.R.m[1][1] = r_mul(ct, ca);
    f.R.m[1][2] = r_neg(r_mul(ct, sa));
    f.R.m[2][0] = R_ZERO;
    f.R.m[2][1] = sa;
    f.R.m[2][2] = ca;
    f.p = vec3_make(r_mul(a_m, ct), r_mul(a_m, st), d_m);
    return f;
}

/* ---- dense matrices ------------------------------------------------------------ */

linalg_error_t mat_init(mat_t *m, int rows, int cols)
{
    for (int i = 0; i < LINALG_MAX_ROWS; i++) {
        for (int j = 0; j < LINALG_MAX_COLS; j++) {
            m->a[i][j] = R_ZERO;
        }
    }
    if (rows < 1 || rows > LINALG_MAX_ROWS || cols < 1 || cols > LINALG_MAX_COLS) {
        m->rows = 0;
        m->cols = 0;
        return LINALG_ERR_SIZE;
    }
    m->rows = rows;
    m->cols = cols;
    return LINALG_OK;
}

linalg_error_t mat_identity(mat_t *m, int n)
{
    linalg_error_t e = mat_init(m, n, n);
    if (e != LINALG_OK) {
        return e;
    }
    for (int i = 0; i < n; i++) {
        m->a[i][i] = R_ONE;
    }
    return LINALG_OK;
}

linalg_error_t mat_mul(const mat_t *a, const mat_t *b, mat_t *out)
{
    if (a->cols != b->rows || mat_init(out, a->rows, b->cols) != LINALG_OK) {
        return LINALG_ERR_SIZE;
    }
    for (int i = 0; i < a->rows; i++) {
        for (int j = 0; j < b->cols; j++) {
            real_t s = R_ZERO;
            for (int k = 0; k < a->cols; k++) {
                s = r_mac(a->a[i][k], b->a[k][j], s);
            }
            out->a[i][j] = s;
        }
    }
    return LINALG_OK;
}

linalg_error_t mat_mul_bt(const mat_t *a, const mat_t *b, mat_t *out)
{
    if (a->cols != b->cols || b->rows > LINALG_MAX_COLS || mat_init(out, a->rows, b->rows) != LINALG_OK) {
        return LINALG_ERR_SIZE;
    }
    for (int i = 0; i < a->rows; i++) {
        for (int j = 0; j < b->rows; j++) {
            real_t s = R_ZERO;
            for (int k = 0; k < a->cols; k++) {
                s = r_mac(a->a[i][k], b->a[j][k], s);
            }
            out->a[i][j] = s;
        }
    }
    return LINALG_OK;
}

linalg_error_t mat_transpose(const mat_t *a, mat_t *out)
{
    if (mat_init(out, a->cols, a->rows) != LINALG_OK) {
        return LINALG_ERR_SIZE;
    }
    for (int i = 0; i < a->rows; i++) {
        for (int j = 0; j < a->cols; j++) {
            out->a[j][i] = a->a[i][j];
        }
    }
    return LINALG_OK;
}

void mat_mul_vec(const mat_t *a, const real_t *x, real_t *y)
{
    for (int i = 0; i < a->rows; i++) {
        real_t s = R_ZERO;
        for (int k = 0; k < a->cols; k++) {
            s = r_mac(a->a[i][k], x[k], s);
        }
        y[i] = s;
    }
}

real_t mat_max_abs_diff(const mat_t *a, const mat_t *b)
{
    if (a->rows != b->rows || a->cols != b->cols) {
        return r_neg(R_ONE);
    }
    real_t m = R_ZERO;
    for (int i = 0; i < a->rows; i++) {
        for (int j = 0; j < a->cols; j++) {
            m = r_max(m, r_abs(r_sub(a->a[i][j], b->a[i][j])));
        }
    }
    return m;
}

real_t mat_norm1(const mat_t *a)
{
    real_t m = R_ZERO;
    for (int j = 0; j < a->cols; j++) {
        real_t s = R_ZERO;
        for (int i = 0; i < a->rows; i++) {
            s = r_add(s, r_abs(a->a[i][j]));
        }
        m = r_max(m, s);
    }
    return m;
}

/* ---- LU ------------------------------------------------------------------------- */

#if defined(REAL_FIXED)
/* x = m·2^e with |m| in [0.5, 2) (m = 0 for x = 0); doubling is exact, halving
 * drops at most one LSB of a number >= 2, i.e. a relative 2^-21. */
static real_t normalize_pow2(real_t x, int *e)
{
    if (r_is_zero(x)) {
        return x;
    }
    for (int i = 0; i < 24 && r_ge(r_abs(x), R(2.0)); i++) {
        x = r_mul(x, R(0.5));
        (*e)++;
    }
    for (int i = 0; i < 24 && r_lt(r_abs(x), R(0.5)); i++) {
        x = r_add(x, x);
        (*e)--;
    }
    return x;
}
#endif

real_t linalg_product(const real_t *v, int n)
{
#if defined(REAL_FIXED)
    /* Q12.20 keeps 20 fraction bits: a running product of small factors
     * would lose them all, so every factor and the partial product are kept
     * normalised with a separate power of two, applied once at the end. */
    real_t m = R_ONE;
    int e = 0;
    for (int i = 0; i < n; i++) {
        real_t f = normalize_pow2(v[i], &e);
        if (r_is_zero(f)) {
            return R_ZERO;
        }
        m = normalize_pow2(r_mul(m, f), &e);
    }
    for (int i = 0; i < 64 && e > 0; i++, e--) {
        m = r_add(m, m); /* saturates past the range */
    }
    for (int i = 0; i < 64 && e < 0; i++, e++) {
        m = r_mul(m, R(0.5));
    }
    return m;
#else
    real_t m = R_ONE;
    for (int i = 0; i < n; i++) {
        m = r_mul(m, v[i]);
    }
    return m;
#endif
}

/* The elimination for an n known at the call (the 6 x 6 and 3 x 3 square Jacobians get their own
 * constant-propagated copies: same operations in the same order, loops unrolled by the compiler). */
LINALG_SPECIALISE linalg_error_t lu_factor_n(const mat_t *a, lu_t *lu, int n)
{
    /* eliminate in a local copy (no aliasing through lu, registers for the rows) */
    real_t m[LU_MAX_N][LU_MAX_N];
    int perm[LU_MAX_N];
    for (int i = 0; i < n; i++) {
        perm[i] = i;
        for (int j = 0; j < n; j++) {
            m[i][j] = a->a[i][j];
        }
    }
    lu->n = n;
    lu->norm1 = mat_norm1(a);
    bool neg = false;
    bool zero = false;
    for (int k = 0; k < n; k++) {
        int p = k;
        real_t best = r_abs(m[k][k]);
        for (int i = k + 1; i < n; i++) {
            real_t v = r_abs(m[i][k]);
            if (r_gt(v, best)) {
                best = v;
                p = i;
            }
        }
        if (p != k) {
            for (int j = 0; j < n; j++) {
                real_t t = m[k][j];
                m[k][j] = m[p][j];
                m[p][j] = t;
            }
            int t = perm[k];
            perm[k] = perm[p];
            perm[p] = t;
            neg = !neg;
        }
        real_t piv = m[k][k];
        if (r_is_zero(piv)) {
            zero = true;
            continue;
        }
        real_t inv = r_div(R_ONE, piv);
        for (int i = k + 1; i < n; i++) {
            real_t l = r_mul(m[i][k], inv);
            m[i][k] = l;
            if (r_is_zero(l)) {
                continue;
            }
            for (int j = k + 1; j < n; j++) {
                m[i][j] = r_sub(m[i][j], r_mul(l, m[k][j]));
            }
        }
    }
    real_t piv[LU_MAX_N];
    for (int i = 0; i < LU_MAX_N; i++) {
        piv[i] = R_ZERO;
    }
    real_t pmin = r_abs(m[0][0]);
    real_t pmax = pmin;
    for (int i = 0; i < n; i++) {
        lu->perm[i] = perm[i];
        for (int j = 0; j < n; j++) {
            lu->lu[i][j] = m[i][j];
        }
        piv[i] = m[i][i];
        real_t v = r_abs(m[i][i]);
        pmin = r_min(pmin, v);
        pmax = r_max(pmax, v);
    }
    if (zero) {
        lu->det = R_ZERO;
        lu->rcond = R_ZERO;
        return LINALG_ERR_SINGULAR;
    }
    real_t det = linalg_product(piv, n);
    lu->det = neg ? r_neg(det) : det;
    lu->rcond = r_div(pmin, pmax);
    return LINALG_OK;
}

linalg_error_t lu_factor(const mat_t *a, lu_t *lu)
{
    if (a->rows != a->cols || a->rows < 1 || a->rows > LU_MAX_N) {
        lu->n = 0;
        lu->det = R_ZERO;
        lu->rcond = R_ZERO;
        lu->norm1 = R_ZERO;
        return LINALG_ERR_SIZE;
    }
    if (a->rows == 6) {
        return lu_factor_n(a, lu, 6);
    }
    if (a->rows == 3) {
        return lu_factor_n(a, lu, 3);
    }
    return lu_factor_n(a, lu, a->rows);
}


LINALG_SPECIALISE real_t det_inplace_n(real_t m[LU_MAX_N][LU_MAX_N], int n)
{
    bool neg = false;
    real_t piv[LU_MAX_N];
    for (int k = 0; k < LU_MAX_N; k++) {
        piv[k] = R_ZERO;
    }
    for (int k = 0; k < n; k++) {
        int p = k;
        real_t best = r_abs(m[k][k]);
        for (int i = k + 1; i < n; i++) {
            real_t v = r_abs(m[i][k]);
            if (r_gt(v, best)) {
                best = v;
                p = i;
            }
        }
        if (p != k) {
            for (int j = k; j < n; j++) {
                real_t t = m[k][j];
                m[k][j] = m[p][j];
                m[p][j] = t;
            }
            neg = !neg;
        }
        piv[k] = m[k][k];
        if (r_is_zero(piv[k])) {
            return R_ZERO;
        }
        real_t inv = r_div(R_ONE, piv[k]);
        for (int i = k + 1; i < n; i++) {
            real_t l = r_mul(m[i][k], inv);
            if (r_is_zero(l)) {
                continue;
            }
            for (int j = k + 1; j < n; j++) {
                m[i][j] = r_sub(m[i][j], r_mul(l, m[k][j]));
            }
        }
    }
    real_t det = linalg_product(piv, n);
    return neg ? r_neg(det) : det;
}

real_t linalg_det_inplace(real_t m[LU_MAX_N][LU_MAX_N], int n)
{
    if (n < 1 || n > LU_MAX_N) {
        return R_ZERO;
    }
    if (n == 6) {
        return det_inplace_n(m, 6);
    }
    if (n == 3) {
        return det_inplace_n(m, 3);
    }
    return det_inplace_n(m, n);
}


LINALG_SPECIALISE void lu_solve_n(const lu_t *lu, const real_t *b, real_t *x, int n)
{
    real_t y[LU_MAX_N];
    for (int i = 0; i < n; i++) {
        real_t s = b[lu->perm[i]];
        for (int j = 0; j < i; j++) {
            s = r_sub(s, r_mul(lu->lu[i][j], y[j]));
        }
        y[i] = s;
    }
    for (int i = n - 1; i >= 0; i--) {
        real_t s = y[i];
        for (int j = i + 1; j < n; j++) {
            s = r_sub(s, r_mul(lu->lu[i][j], y[j]));
        }
        y[i] = r_div(s, lu->lu[i][i]);
    }
    for (int i = 0; i < n; i++) {
        x[i] = y[i];
    }
}

linalg_error_t lu_solve(const lu_t *lu, const real_t *b, real_t *x)
{
    int n = lu->n;
    if (n < 1 || n > LU_MAX_N) {
        return LINALG_ERR_SIZE;
    }
    if (r_is_zero(lu->det)) {
        return LINALG_ERR_SINGULAR;
    }
    if (n == 6) {
        lu_solve_n(lu, b, x, 6);
    } else if (n == 3) {
        lu_solve_n(lu, b, x, 3);
    } else {
        lu_solve_n(lu, b, x, n);
    }
    return LINALG_OK;
}


/* Aᵀ·z = b with P·A = L·U: Uᵀ·a = b, Lᵀ·c = a, z[perm[i]] = c[i]. */
static void lu_solve_t(const lu_t *lu, const real_t *b, real_t *z)
{
    int n = lu->n;
    real_t a[LU_MAX_N];
    for (int i = 0; i < n; i++) {
        real_t s = b[i];
        for (int j = 0; j < i; j++) {
            s = r_sub(s, r_mul(lu->lu[j][i], a[j]));
        }
        a[i] = r_div(s, lu->lu[i][i]);
    }
    for (int i = n - 1; i >= 0; i--) {
        real_t s = a[i];
        for (int j = i + 1; j < n; j++) {
            s = r_sub(s, r_mul(lu->lu[j][i], a[j]));
        }
        a[i] = s;
    }
    for (int i = 0; i < n; i++) {
        z[lu->perm[i]] = a[i];
    }
}

static real_t vec_norm1(const real_t *x, int n)
{
    real_t s = R_ZERO;
    for (int i = 0; i < n; i++) {
        s = r_add(s, r_abs(x[i]));
    }
    return s;
}

real_t lu_rcond1(const lu_t *lu)
{
    int n = lu->n;
    if (n < 1 || n > LU_MAX_N || r_is_zero(lu->det) || r_is_zero(lu->norm1)) {
        return R_ZERO;
    }
    /* Hager's estimator, one improvement step: x = (1/n…), y = A⁻¹x,
     * z = A⁻ᵀ·sign(y), then A⁻¹·e_j at j = argmax |z_j|. */
    real_t x[LU_MAX_N];
    real_t y[LU_MAX_N];
    real_t z[LU_MAX_N];
    real_t inv_n = r_div(R_ONE, r_from_int(n));
    for (int i = 0; i < n; i++) {
        x[i] = inv_n;
    }
    (void)lu_solve(lu, x, y);
    real_t est = vec_norm1(y, n);
    for (int i = 0; i < n; i++) {
        x[i] = r_lt(y[i], R_ZERO) ? r_neg(R_ONE) : R_ONE;
    }
    lu_solve_t(lu, x, z);
    int jmax = 0;
    for (int i = 1; i < n; i++) {
        if (r_gt(r_abs(z[i]), r_abs(z[jmax]))) {
            jmax = i;
        }
    }
    for (int i = 0; i < n; i++) {
        x[i] = i == jmax ? R_ONE : R_ZERO;
    }
    (void)lu_solve(lu, x, y);
    est = r_max(est, vec_norm1(y, n));
    if (r_is_zero(est)) {
        return R_ZERO;
    }
    return r_div(r_div(R_ONE, lu->norm1), est);
}

real_t mat_det(const mat_t *a)
{
    lu_t lu;
    if (lu_factor(a, &lu) != LINALG_OK) {
        return R_ZERO;
    }
    return lu.det;
}

real_t mat_det_aat(const mat_t *a)
{
    mat_t g;
    if (a->rows > a->cols || mat_mul_bt(a, a, &g) != LINALG_OK) {
        return R_ZERO;
    }
    return mat_det(&g);
}

linalg_error_t mat_maximal_minors(const mat_t *a, real_t *dets)
{
    int r = a->rows;
    if (r < 1 || r > LU_MAX_N || a->cols != r + 1) {
        return LINALG_ERR_SIZE;
    }
    mat_t sq;
    sq.rows = r;
    sq.cols = r;
    for (int skip = 0; skip <= r; skip++) {
        for (int i = 0; i < r; i++) {
            int c2 = 0;
            for (int c = 0; c <= r; c++) {
                if (c != skip) {
                    sq.a[i][c2++] = a->a[i][c];
                }
            }
        }
        dets[skip] = mat_det(&sq);
    }
    return LINALG_OK;
}

real_t linalg_norm(const real_t *v, int n)
{
    real_t m = R_ZERO;
    for (int i = 0; i < n; i++) {
        m = r_max(m, r_abs(v[i]));
    }
    if (r_is_zero(m)) {
        return R_ZERO;
    }
    real_t s = R_ZERO;
    for (int i = 0; i < n; i++) {
        real_t t = r_div(v[i], m);
        s = r_mac(t, t, s);
    }
    return r_mul(m, r_sqrt(s));
}
