/*
 * linalg.h - fixed-size vectors, rotations, frames and small dense matrices.
 *
 * All sizes are compile-time bounds (no VLAs, no malloc); matrices up to
 * LINALG_MAX_ROWS x LINALG_MAX_COLS are stored row-major in mat_t with their
 * used size in rows/cols. Units are whatever the caller's quantities carry.
 */
#ifndef ARM_LINALG_H
#define ARM_LINALG_H

#include "scalar.h"

#define LINALG_MAX_ROWS 6
#define LINALG_MAX_COLS 7

/** A 3-vector (m, m/s, rad/s, N, … as the caller's quantity). */
typedef struct {
    real_t x[3];
} vec3_t;

/** A 3x3 matrix, row-major: m[row][col]. Rotations are mat3_t with R·Rᵀ = I. */
typedef struct {
    real_t m[3][3];
} mat3_t;

/** A rigid transform: p_parent = R·p_child + p. p in m. */
typedef struct {
    mat3_t R;
    vec3_t p;
} frame_t;

/** A dense matrix of up to 6x7 entries; the used block is rows x cols. */
typedef struct {
    int rows;
    int cols;
    real_t a[LINALG_MAX_ROWS][LINALG_MAX_COLS];
} mat_t;

/* Operations (linalg.c) are declared below. */

/* ---- status ------------------------------------------------------------ */

/** Result of the factorisations and solves. */
typedef enum {
    LINALG_OK = 0,
    LINALG_ERR_SIZE,     /* a dimension outside 1..LINALG_MAX_* or mismatched */
    LINALG_ERR_SINGULAR, /* an exactly zero pivot: the matrix is singular */
} linalg_error_t;

/** A constant English text for an error code. */
const char *linalg_strerror(linalg_error_t e);

/* ---- 3-vectors ------------------------------------------------------------ */

/* The small vector operations are static inline (the kinematics, the J-dot pass and the costs call
 * them in every inner loop; a call each cost as much as the arithmetic). */
/** The vector (x, y, z). */
static inline vec3_t vec3_make(real_t x, real_t y, real_t z)
{
    vec3_t v;
    v.x[0] = x;
    v.x[1] = y;
    v.x[2] = z;
    return v;
}
/** (0, 0, 0). */
static inline vec3_t vec3_zero(void) { return vec3_make(R_ZERO, R_ZERO, R_ZERO); }
/** a + b. */
static inline vec3_t vec3_add(vec3_t a, vec3_t b)
{
    return vec3_make(r_add(a.x[0], b.x[0]), r_add(a.x[1], b.x[1]), r_add(a.x[2], b.x[2]));
}
/** a − b. */
static inline vec3_t vec3_sub(vec3_t a, vec3_t b)
{
    return vec3_make(r_sub(a.x[0], b.x[0]), r_sub(a.x[1], b.x[1]), r_sub(a.x[2], b.x[2]));
}
/** s·a. */
static inline vec3_t vec3_scale(vec3_t a, real_t s)
{
    return vec3_make(r_mul(a.x[0], s), r_mul(a.x[1], s), r_mul(a.x[2], s));
}
/** a·s + b (the common "accumulate" step). */
static inline vec3_t vec3_mac(vec3_t a, real_t s, vec3_t b)
{
    return vec3_make(r_mac(a.x[0], s, b.x[0]), r_mac(a.x[1], s, b.x[1]), r_mac(a.x[2], s, b.x[2]));
}
/** a·b. */
static inline real_t vec3_dot(vec3_t a, vec3_t b)
{
    return r_mac(a.x[0], b.x[0], r_mac(a.x[1], b.x[1], r_mul(a.x[2], b.x[2])));
}
/** a × b (right-handed). */
static inline vec3_t vec3_cross(vec3_t a, vec3_t b)
{
    return vec3_make(r_sub(r_mul(a.x[1], b.x[2]), r_mul(a.x[2], b.x[1])),
                     r_sub(r_mul(a.x[2], b.x[0]), r_mul(a.x[0], b.x[2])),
                     r_sub(r_mul(a.x[0], b.x[1]), r_mul(a.x[1], b.x[0])));
}
/** Euclidean norm |a|, overflow-safe in the fixed build (scaled by the largest component). */
real_t vec3_norm(vec3_t a);
/** a/|a|; the zero vector is returned unchanged (callers check the norm first when it matters). */
vec3_t vec3_normalize(vec3_t a);

/* ---- 3x3 matrices and rotations --------------------------------------- */

mat3_t mat3_identity(void);
/** A·B. */
mat3_t mat3_mul(const mat3_t *a, const mat3_t *b);
/** Aᵀ·B (relative rotation without forming the transpose). */
mat3_t mat3_tmul(const mat3_t *a, const mat3_t *b);
mat3_t mat3_transpose(const mat3_t *a);
/** A·v. */
vec3_t mat3_mul_vec(const mat3_t *a, vec3_t v);
/** Aᵀ·v. */
vec3_t mat3_tmul_vec(const mat3_t *a, vec3_t v);
/** Column c (0..2) of A; for a rotation, the child frame's axis c in the parent frame. */
static inline vec3_t mat3_col(const mat3_t *a, int c) { return vec3_make(a->m[0][c], a->m[1][c], a->m[2][c]); }
/** The skew matrix [v×] with [v×]·u = v × u. */
mat3_t mat3_skew(vec3_t v);
/** det(A). */
real_t mat3_det(const mat3_t *a);
/** Rotation about the unit axis u by angle rad (Rodrigues); u must be unit length. */
mat3_t rot_from_axis_angle(vec3_t u, real_t angle_rad);
/**
 * Exponential map: the rotation for a rotation vector w (rad; axis w/|w|,
 * angle |w|). |w| may be any value; w = 0 gives the identity.
 */
mat3_t rot_exp(vec3_t w);
/**
 * Logarithm map: the rotation vector w (rad) with rot_exp(w) = R, angle
 * |w| in [0, π]. Accurate near 0 (first-order series) and near π (the axis
 * is taken from the diagonal). R must be a rotation.
 */
vec3_t rot_log(const mat3_t *r);
/**
 * Orientation error of the current orientation R against the desired Rd,
 * both in the same (base) frame: the rotation vector e (rad, base frame)
 * with rot_exp(e)·R = Rd, i.e. e = log(Rd·Rᵀ). Feeding e/Δt as the angular
 * part of a twist turns R towards Rd.
 */
vec3_t rot_error(const mat3_t *rd, const mat3_t *r);

/* ---- rigid frames ---------------------------------------------------------- */

frame_t frame_identity(void);
/** a·b: the child frame b (given in a) expressed in a's parent frame. */
frame_t frame_compose(const frame_t *a, const frame_t *b);
/** The inverse transform: p_child = Rᵀ·(p_parent - p). */
frame_t frame_inverse(const frame_t *f);
/** A point of the child frame in the parent frame: R·p + f.p (m). */
vec3_t frame_apply(const frame_t *f, vec3_t p);
/** A free vector (direction) of the child frame in the parent frame: R·v. */
vec3_t frame_apply_dir(const frame_t *f, vec3_t v);
/**
 * The standard DH link transform Rz(θ)·Tz(d)·Tx(a)·Rx(α) from the sines
 * and cosines of θ and α (the layout of libbarrett's eval_trans_to_prev).
 */
frame_t frame_dh(real_t ct, real_t st, real_t d_m, real_t a_m, real_t ca, real_t sa);

/* ---- dense matrices (mat_t, up to 6x7) ---------------------------------- */

/** Sets rows x cols and zeros the whole storage. Sizes out of range give LINALG_ERR_SIZE and an empty 0x0 matrix. */
linalg_error_t mat_init(mat_t *m, int rows, int cols);
/** The n x n identity (n <= LINALG_MAX_ROWS). */
linalg_error_t mat_identity(mat_t *m, int n);
/** out = A·B (out must not alias A or B). */
linalg_error_t mat_mul(const mat_t *a, const mat_t *b, mat_t *out);
/** out = A·Bᵀ (A·Aᵀ with b = a; out must not alias A or B; out rows, cols <= 6). */
linalg_error_t mat_mul_bt(const mat_t *a, const mat_t *b, mat_t *out);
/** out = Aᵀ (needs A's rows <= LINALG_MAX_COLS and cols <= LINALG_MAX_ROWS). */
linalg_error_t mat_transpose(const mat_t *a, mat_t *out);
/** y = A·x, x of length A.cols, y of length A.rows (y must not alias x). */
void mat_mul_vec(const mat_t *a, const real_t *x, real_t *y);
/** The largest |a_ij - b_ij| over the used block (sizes must match; -1 as real_t otherwise). */
real_t mat_max_abs_diff(const mat_t *a, const mat_t *b);
/** The 1-norm max_j Σ_i |a_ij|. */
real_t mat_norm1(const mat_t *a);

/* ---- LU with partial pivoting (square, n <= 6) ---------------------------- */

#define LU_MAX_N LINALG_MAX_ROWS

/**
 * P·A = L·U of a square matrix (unit lower L and U share lu[][]; perm[i]
 * is the original row now at row i). det = sign·Π u_ii. rcond is the cheap
 * conditioning estimate min|u_ii| / max|u_ii| in [0, 1] (0 = singular);
 * it is not the true reciprocal condition number but tracks it within the
 * growth factor of partial pivoting, which is what a per-cycle threshold
 * needs. norm1 is ‖A‖₁, kept for lu_rcond1().
 */
typedef struct {
    int n;
    real_t lu[LU_MAX_N][LU_MAX_N];
    int perm[LU_MAX_N];
    real_t det;
    real_t rcond;
    real_t norm1;
} lu_t;

/**
 * Factors the square A (A.rows == A.cols <= 6). Returns LINALG_OK, or
 * LINALG_ERR_SINGULAR if a pivot is exactly zero (the factor is then still
 * filled, det = 0, rcond = 0), or LINALG_ERR_SIZE.
 */
linalg_error_t lu_factor(const mat_t *a, lu_t *lu);
/**
 * det(A) of the n x n block of m (n = 1..LU_MAX_N) by the elimination of
 * lu_factor (same partial pivoting, same pivot product), without keeping
 * the factors or the condition estimate: for a determinant alone (the
 * look-ahead's |det J_sq|). m is overwritten. 0 when n is out of range or a
 * pivot vanishes.
 */
real_t linalg_det_inplace(real_t m[LU_MAX_N][LU_MAX_N], int n);

/** Solves A·x = b with a factor from lu_factor (x may alias b). LINALG_ERR_SINGULAR if det == 0. */
linalg_error_t lu_solve(const lu_t *lu, const real_t *b, real_t *x);
/**
 * A better (and 2 solves dearer) conditioning estimate: 1 / (‖A‖₁·est‖A⁻¹‖₁)
 * with one step of Hager's estimator; 0 when singular.
 */
real_t lu_rcond1(const lu_t *lu);
/**
 * Π v[i] for n factors. In the fixed build the factors and the partial
 * product are kept normalised by powers of two, so a product of small
 * numbers (pivots of a nearly singular matrix) keeps its relative precision
 * until the final value; in double/float a plain product.
 */
real_t linalg_product(const real_t *v, int n);
/**
 * The maximal minors of a rows x (rows + 1) matrix (rows <= 6):
 * dets[i] = det(A with column i removed), i = 0..rows. By Cauchy–Binet,
 * det(A·Aᵀ) = Σ dets[i]², so sqrt(det(A·Aᵀ)) = |dets| (linalg_norm) without
 * ever forming A·Aᵀ, whose conditioning is the square of A's — which is what
 * keeps the fixed-point manipulability meaningful near singularities.
 */
linalg_error_t mat_maximal_minors(const mat_t *a, real_t *dets);
/** Euclidean norm of n values, scaled by the largest (no overflow/underflow of the squares). */
real_t linalg_norm(const real_t *v, int n);
/** det(A) of a square matrix through LU (0 for a singular or badly sized matrix). */
real_t mat_det(const mat_t *a);
/**
 * det(A·Aᵀ) for A with rows <= cols (the squared manipulability of a
 * Jacobian). Formed as the product of the LU pivots of A·Aᵀ.
 */
real_t mat_det_aat(const mat_t *a);


#endif /* ARM_LINALG_H */
