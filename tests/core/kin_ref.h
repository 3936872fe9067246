/*
 * kin_ref.h - an independent double-precision reference of the kinematics for
 * the core suites (plain C math, no core code): FK, the geometric Jacobian, a
 * dense determinant/solve, sqrt(det(J·Jᵀ)), the smallest singular value, and
 * a brute-force self-motion probe. The float and fixed-point builds compare
 * against it (finite differences mean nothing at 2^-20 resolution); the
 * double build checks it against finite differences too.
 *
 * Header-only (static inline) so every test binary carries its own copy.
 */
#ifndef ARM_TESTS_KIN_REF_H
#define ARM_TESTS_KIN_REF_H

#include <math.h>
#include <string.h>

#include "chain.h"
#include "scalar_conv.h"

typedef struct {
    double R[3][3];
    double p[3];
} kr_frame_t;

typedef struct {
    int n;
    int wc; /* wrist_center_frame */
    double a[7], alpha[7], d[7], off[7], qmin[7], qmax[7];
    kr_frame_t base, tool;
} kr_model_t;

static inline void kr_from_model(const chain_model_t *m, kr_model_t *k)
{
    k->n = m->n_joints;
    k->wc = m->wrist_center_frame;
    for (int i = 0; i < k->n; i++) {
        k->a[i] = r_to_double(m->joint[i].a_m);
        k->alpha[i] = r_to_double(m->joint[i].alpha_rad);
        k->d[i] = r_to_double(m->joint[i].d_m);
        k->off[i] = r_to_double(m->joint[i].theta_offset_rad);
        k->qmin[i] = r_to_double(m->joint[i].q_min_rad);
        k->qmax[i] = r_to_double(m->joint[i].q_max_rad);
    }
    for (int i = 0; i < 3; i++) {
        k->base.p[i] = r_to_double(m->base.p.x[i]);
        k->tool.p[i] = r_to_double(m->tool.p.x[i]);
        for (int j = 0; j < 3; j++) {
            k->base.R[i][j] = r_to_double(m->base.R.m[i][j]);
            k->tool.R[i][j] = r_to_double(m->tool.R.m[i][j]);
        }
    }
}

static inline kr_frame_t kr_compose(const kr_frame_t *a, const kr_frame_t *b)
{
    kr_frame_t f;
    for (int i = 0; i < 3; i++) {
        f.p[i] = a->p[i];
        for (int j = 0; j < 3; j++) {
            f.R[i][j] = 0;
            for (int k = 0; k < 3; k++) {
                f.R[i][j] += a->R[i][k] * b->R[k][j];
            }
            f.p[i] += a->R[i][j] * b->p[j];
        }
    }
    return f;
}

static inline kr_frame_t kr_dh(double th, double d, double a, double al)
{
    double ct = cos(th), st = sin(th), ca = cos(al), sa = sin(al);
    kr_frame_t f = {{{ct, -st * ca, st * sa}, {st, ct * ca, -ct * sa}, {0, sa, ca}}, {a * ct, a * st, d}};
    return f;
}

/* frames[0..n] (base·...), the tool frame. */
static inline void kr_fk(const kr_model_t *k, const double *q, kr_frame_t *frames, kr_frame_t *tool)
{
    frames[0] = k->base;
    for (int i = 0; i < k->n; i++) {
        kr_frame_t l = kr_dh(q[i] + k->off[i], k->d[i], k->a[i], k->alpha[i]);
        frames[i + 1] = kr_compose(&frames[i], &l);
    }
    *tool = kr_compose(&frames[k->n], &k->tool);
}

static inline void kr_cross(const double *a, const double *b, double *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static inline double kr_dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static inline double kr_norm(const double *a) { return sqrt(kr_dot(a, a)); }

/* J (6 x n) at the tool point (ref_wrist = 0) or the wrist centre (1); also the tool frame and wrist centre. */
static inline void kr_jacobian(const kr_model_t *k, const double *q, int ref_wrist, double J[6][7], kr_frame_t *tool,
                               double *wc)
{
    kr_frame_t fr[8];
    kr_frame_t t;
    kr_fk(k, q, fr, &t);
    double w[3];
    for (int i = 0; i < 3; i++) {
        w[i] = k->wc > 0 ? fr[k->wc].p[i] : t.p[i];
    }
    const double *p = ref_wrist ? w : t.p;
    for (int i = 0; i < k->n; i++) {
        double z[3] = {fr[i].R[0][2], fr[i].R[1][2], fr[i].R[2][2]};
        double r[3] = {p[0] - fr[i].p[0], p[1] - fr[i].p[1], p[2] - fr[i].p[2]};
        double v[3];
        kr_cross(z, r, v);
        for (int j = 0; j < 3; j++) {
            J[j][i] = v[j];
            J[j + 3][i] = z[j];
        }
    }
    if (tool) {
        *tool = t;
    }
    if (wc) {
        memcpy(wc, w, sizeof w);
    }
}

/* det of the n x n A (copied), Gaussian elimination with partial pivoting. */
static inline double kr_det(int n, double A_in[7][7])
{
    double A[7][7];
    memcpy(A, A_in, sizeof A);
    double det = 1;
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++) {
            if (fabs(A[r][c]) > fabs(A[p][c])) {
                p = r;
            }
        }
        if (A[p][c] == 0) {
            return 0;
        }
        if (p != c) {
            for (int j = 0; j < n; j++) {
                double t = A[c][j];
                A[c][j] = A[p][j];
                A[p][j] = t;
            }
            det = -det;
        }
        det *= A[c][c];
        for (int r = c + 1; r < n; r++) {
            double f = A[r][c] / A[c][c];
            for (int j = c; j < n; j++) {
                A[r][j] -= f * A[c][j];
            }
        }
    }
    return det;
}

/* Solves the n x n A·x = b; returns 0 if singular. */
static inline int kr_solve(int n, double A_in[7][7], const double *b_in, double *x)
{
    double A[7][7], b[7];
    memcpy(A, A_in, sizeof A);
    for (int i = 0; i < n; i++) {
        b[i] = b_in[i];
    }
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++) {
            if (fabs(A[r][c]) > fabs(A[p][c])) {
                p = r;
            }
        }
        if (A[p][c] == 0) {
            return 0;
        }
        for (int j = 0; j < n; j++) {
            double t = A[c][j];
            A[c][j] = A[p][j];
            A[p][j] = t;
        }
        double t = b[c];
        b[c] = b[p];
        b[p] = t;
        for (int r = c + 1; r < n; r++) {
            double f = A[r][c] / A[c][c];
            for (int j = c; j < n; j++) {
                A[r][j] -= f * A[c][j];
            }
            b[r] -= f * b[c];
        }
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (int j = i + 1; j < n; j++) {
            s -= A[i][j] * x[j];
        }
        x[i] = s / A[i][i];
    }
    return 1;
}

/* G = J·Jᵀ over the first rows rows (rows <= 6). */
static inline void kr_jjt(int rows, int n, double J[6][7], double G[7][7])
{
    memset(G, 0, sizeof(double) * 49);
    for (int i = 0; i < rows; i++) {
        for (int j = 0; j < rows; j++) {
            for (int c = 0; c < n; c++) {
                G[i][j] += J[i][c] * J[j][c];
            }
        }
    }
}

static inline double kr_sqrt_det_jjt(int rows, int n, double J[6][7])
{
    double G[7][7];
    kr_jjt(rows, n, J, G);
    double d = kr_det(rows, G);
    return d > 0 ? sqrt(d) : 0;
}

/* Smallest eigenvalue of the symmetric rows x rows G (cyclic Jacobi). */
static inline double kr_min_eig(int n, double G_in[7][7])
{
    double A[7][7];
    memcpy(A, G_in, sizeof A);
    for (int sweep = 0; sweep < 60; sweep++) {
        double off = 0;
        for (int p = 0; p < n; p++) {
            for (int q = p + 1; q < n; q++) {
                off += A[p][q] * A[p][q];
            }
        }
        if (off < 1e-30) {
            break;
        }
        for (int p = 0; p < n; p++) {
            for (int q = p + 1; q < n; q++) {
                if (fabs(A[p][q]) < 1e-300) {
                    continue;
                }
                double th = (A[q][q] - A[p][p]) / (2 * A[p][q]);
                double t = (th >= 0 ? 1 : -1) / (fabs(th) + sqrt(th * th + 1));
                double c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < n; k++) {
                    double akp = A[k][p], akq = A[k][q];
                    A[k][p] = c * akp - s * akq;
                    A[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < n; k++) {
                    double apk = A[p][k], aqk = A[q][k];
                    A[p][k] = c * apk - s * aqk;
                    A[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    double m = A[0][0];
    for (int i = 1; i < n; i++) {
        m = fmin(m, A[i][i]);
    }
    return m;
}

/* Smallest singular value of the rows x n J (rows <= n). */
static inline double kr_sigma_min(int rows, int n, double J[6][7])
{
    double G[7][7];
    kr_jjt(rows, n, J, G);
    double e = kr_min_eig(rows, G);
    return e > 0 ? sqrt(e) : 0;
}

/*
 * The null vector of a rows x (rows+1) matrix by signed maximal minors (the
 * generalised cross product): J·nv = 0 exactly in exact arithmetic, smooth in
 * q, defined wherever rank = rows. Normalised; returns its norm before that.
 */
static inline double kr_null_vector(int rows, double J[6][7], double *nv)
{
    int n = rows + 1;
    double s = 0;
    for (int i = 0; i < n; i++) {
        double M[7][7];
        for (int r = 0; r < rows; r++) {
            int c2 = 0;
            for (int c = 0; c < n; c++) {
                if (c != i) {
                    M[r][c2++] = J[r][c];
                }
            }
        }
        nv[i] = ((i % 2) ? -1 : 1) * kr_det(rows, M);
        s += nv[i] * nv[i];
    }
    s = sqrt(s);
    if (s > 0) {
        for (int i = 0; i < n; i++) {
            nv[i] /= s;
        }
    }
    return s;
}

/* Task error (rows entries): position (and orientation, small-angle) of tool t against target t0. */
static inline void kr_task_error(int rows, const kr_frame_t *t0, const kr_frame_t *t, double *e)
{
    for (int i = 0; i < 3; i++) {
        e[i] = t0->p[i] - t->p[i];
    }
    if (rows == 6) {
        /* e_w = ½ Σ_i x_i × x0_i (axes of the current and target rotations) */
        double w[3] = {0, 0, 0};
        for (int c = 0; c < 3; c++) {
            double x[3] = {t->R[0][c], t->R[1][c], t->R[2][c]};
            double x0[3] = {t0->R[0][c], t0->R[1][c], t0->R[2][c]};
            double v[3];
            kr_cross(x, x0, v);
            for (int i = 0; i < 3; i++) {
                w[i] += 0.5 * v[i];
            }
        }
        for (int i = 0; i < 3; i++) {
            e[3 + i] = w[i];
        }
    }
}

/*
 * Brute-force self-motion probe: from q, follow the self-motion (the null
 * vector of the task Jacobian at the tool point, rows = 6 for n = 7, 3 for
 * n = 4) for `steps` steps of `step` rad (joint-space length) in both
 * directions, holding the task with damped Newton corrections, and return
 * the largest smallest-singular-value seen along the way (the start
 * included). Escapable singularities let it grow; inescapable ones keep it
 * near its start.
 */
static inline double kr_selfmotion_sigma_max(const kr_model_t *k, const double *q0, int steps, double step)
{
    int n = k->n;
    int rows = n - 1;
    double J[6][7];
    kr_frame_t t0;
    kr_jacobian(k, q0, 0, J, &t0, NULL);
    double best = kr_sigma_min(rows, n, J);
    for (int dir = -1; dir <= 1; dir += 2) {
        double q[7];
        memcpy(q, q0, sizeof(double) * (size_t)n);
        double prev[7] = {0};
        for (int s = 0; s < steps; s++) {
            kr_frame_t t;
            kr_jacobian(k, q, 0, J, &t, NULL);
            double nv[7];
            kr_null_vector(rows, J, nv);
            double dot = 0;
            for (int i = 0; i < n; i++) {
                dot += nv[i] * prev[i];
            }
            double sg = s == 0 ? dir : (dot < 0 ? -1 : 1); /* keep going the same way */
            for (int i = 0; i < n; i++) {
                nv[i] *= sg;
                prev[i] = nv[i];
                q[i] += step * nv[i];
            }
            /* hold the task: a few damped least-squares corrections */
            for (int it = 0; it < 4; it++) {
                kr_jacobian(k, q, 0, J, &t, NULL);
                double e[6];
                kr_task_error(rows, &t0, &t, e);
                double G[7][7];
                kr_jjt(rows, n, J, G);
                for (int i = 0; i < rows; i++) {
                    G[i][i] += 1e-6;
                }
                double y[7];
                if (!kr_solve(rows, G, e, y)) {
                    break;
                }
                for (int c = 0; c < n; c++) {
                    double dq = 0;
                    for (int r = 0; r < rows; r++) {
                        dq += J[r][c] * y[r];
                    }
                    q[c] += dq;
                }
            }
            kr_jacobian(k, q, 0, J, &t, NULL);
            best = fmax(best, kr_sigma_min(rows, n, J));
        }
    }
    return best;
}

#endif
