#include <stddef.h>
#include "square_solve.h"

const char *square_solve_strerror(sq_status_t s)
{
    switch (s) {
    case SQ_OK:
        return "ok";
    case SQ_SINGULAR:
        return "singular";
    case SQ_BAD_INPUT:
        return "bad input";
    }
    return "unknown square-solve status";
}

static bool task_ok(int task_dim) { return task_dim == 3 || task_dim == 6; }

sq_status_t square_jacobian_factor(const mat_t *j, int task_dim, int k, real_t det_min, sq_factor_t *f)
{
    if (f == NULL) {
        return SQ_BAD_INPUT;
    }
    f->status = SQ_BAD_INPUT;
    f->det = R_ZERO;
    f->n = 0;
    f->lu.n = 0;
    f->lu.det = R_ZERO;
    if (j == NULL || !task_ok(task_dim) || j->rows < task_dim || j->cols < 1 || j->cols > LINALG_MAX_COLS) {
        return SQ_BAD_INPUT;
    }
    int n = j->cols;
    int extra = n - task_dim;
    if (!((extra == 1 && k >= 1 && k <= n) || (extra == 0 && k == 0))) {
        return SQ_BAD_INPUT;
    }
    mat_t sq;
    sq.rows = task_dim;
    sq.cols = task_dim;
    for (int r = 0; r < task_dim; r++) {
        int c = 0;
        f->jk[r] = R_ZERO;
        for (int i = 0; i < n; i++) {
            real_t v = j->a[r][i];
            if (!r_isfinite(v)) {
                return SQ_BAD_INPUT;
            }
            if (i == k - 1) {
                f->jk[r] = v;
            } else {
                sq.a[r][c++] = v;
            }
        }
    }
    f->n = n;
    f->task_dim = task_dim;
    f->k = k;
    linalg_error_t e = lu_factor(&sq, &f->lu);
    f->det = f->lu.det;
    if (e != LINALG_OK || r_lt(r_abs(f->det), det_min)) {
        f->status = SQ_SINGULAR;
        return SQ_SINGULAR;
    }
    f->status = SQ_OK;
    return SQ_OK;
}

static void zero_qdot(real_t *qdot, int n)
{
    for (int i = 0; i < n; i++) {
        qdot[i] = R_ZERO;
    }
}

sq_status_t square_jacobian_solve_factored(const sq_factor_t *f, real_t qdot_k, const real_t *v, real_t *qdot)
{
    if (f == NULL || qdot == NULL) {
        return SQ_BAD_INPUT;
    }
    if (f->status != SQ_OK) {
        zero_qdot(qdot, f->n);
        return f->status;
    }
    if (v == NULL || !r_isfinite(qdot_k)) {
        zero_qdot(qdot, f->n);
        return SQ_BAD_INPUT;
    }
    real_t rhs[6];
    for (int r = 0; r < f->task_dim; r++) {
        if (!r_isfinite(v[r])) {
            zero_qdot(qdot, f->n);
            return SQ_BAD_INPUT;
        }
        rhs[r] = r_sub(v[r], r_mul(f->jk[r], qdot_k));
    }
    if (lu_solve(&f->lu, rhs, rhs) != LINALG_OK) {
        zero_qdot(qdot, f->n);
        return SQ_SINGULAR;
    }
    int c = 0;
    for (int i = 0; i < f->n; i++) {
        qdot[i] = i == f->k - 1 ? qdot_k : rhs[c++];
    }
    return SQ_OK;
}

sq_status_t square_jacobian_solve(const mat_t *j, int task_dim, int k, real_t qdot_k, const real_t *v, real_t det_min,
                                  real_t *qdot, real_t *det_out)
{
    sq_factor_t f;
    sq_status_t s = square_jacobian_factor(j, task_dim, k, det_min, &f);
    if (det_out != NULL) {
        *det_out = s == SQ_BAD_INPUT ? R_ZERO : f.det;
    }
    if (s == SQ_BAD_INPUT) {
        if (qdot != NULL && j != NULL && j->cols >= 1 && j->cols <= LINALG_MAX_COLS) {
            zero_qdot(qdot, j->cols);
        }
        return s;
    }
    return square_jacobian_solve_factored(&f, qdot_k, v, qdot);
}

sq_status_t square_jacobian_basis(const sq_factor_t *f, const real_t *v, real_t *qd_task, real_t *qd_self)
{
    if (f == NULL || qd_task == NULL || qd_self == NULL) {
        return SQ_BAD_INPUT;
    }
    real_t zero[6] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    sq_status_t s = square_jacobian_solve_factored(f, R_ZERO, v, qd_task);
    sq_status_t t = square_jacobian_solve_factored(f, R_ONE, zero, qd_self);
    if (s != SQ_OK || t != SQ_OK) {
        zero_qdot(qd_task, f->n);
        zero_qdot(qd_self, f->n);
        return s != SQ_OK ? s : t;
    }
    return SQ_OK;
}

real_t square_jacobian_det(const mat_t *j, const mat_t *jd, const mat_t *jdd, real_t eps, int task_dim, int k)
{
    if (j == NULL || !task_ok(task_dim) || j->rows < task_dim || j->cols != task_dim + 1 || k < 1 || k > j->cols) {
        return R_ZERO;
    }
    real_t half_e2 = r_mul(R(0.5), r_mul(eps, eps));
    int col[LU_MAX_N] = {0};
    for (int c = 0, i = 0; i < j->cols && c < LU_MAX_N; i++) {
        if (i != k - 1) {
            col[c++] = i;
        }
    }
    real_t m[LU_MAX_N][LU_MAX_N];
    for (int r = 0; r < task_dim; r++) {
        for (int c = 0; c < task_dim; c++) {
            m[r][c] = j->a[r][col[c]];
        }
    }
    if (jd != NULL) {
        for (int r = 0; r < task_dim; r++) {
            for (int c = 0; c < task_dim; c++) {
                m[r][c] = r_mac(jd->a[r][col[c]], eps, m[r][c]);
            }
        }
    }
    if (jdd != NULL) {
        for (int r = 0; r < task_dim; r++) {
            for (int c = 0; c < task_dim; c++) {
                m[r][c] = r_mac(jdd->a[r][col[c]], half_e2, m[r][c]);
            }
        }
    }
    return linalg_det_inplace(m, task_dim);
}
