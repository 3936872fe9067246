/*
 * sim_test_model.h - an independent plain-double model of a chain_model_t for
 * the simulator's tests: FK, gravity torques and the mass matrix (with the
 * reflected rotor inertias on the diagonal), written from the DH definition
 * without any of sim/world.c's code.
 */
#ifndef SIM_TEST_MODEL_H
#define SIM_TEST_MODEL_H

#include <math.h>
#include <string.h>

#include "chain.h"
#include "scalar_conv.h"

typedef struct {
    double R[3][3];
    double p[3];
} tm_frame_t;

static inline tm_frame_t tm_mul(const tm_frame_t *a, const tm_frame_t *b)
{
    tm_frame_t c;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            c.R[i][j] = a->R[i][0] * b->R[0][j] + a->R[i][1] * b->R[1][j] + a->R[i][2] * b->R[2][j];
        }
        c.p[i] = a->R[i][0] * b->p[0] + a->R[i][1] * b->p[1] + a->R[i][2] * b->p[2] + a->p[i];
    }
    return c;
}

static inline tm_frame_t tm_from(const frame_t *f)
{
    tm_frame_t x;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            x.R[i][j] = r_to_double(f->R.m[i][j]);
        }
        x.p[i] = r_to_double(f->p.x[i]);
    }
    return x;
}

/* Frames 0..n (F[0] = base) at q. */
static inline void tm_fk(const chain_model_t *m, const double *q, tm_frame_t *F)
{
    F[0] = tm_from(&m->base);
    for (int i = 0; i < m->n_joints; i++) {
        const chain_joint_t *j = &m->joint[i];
        double th = q[i] + r_to_double(j->theta_offset_rad), a = r_to_double(j->a_m);
        double al = r_to_double(j->alpha_rad), d = r_to_double(j->d_m);
        double ct = cos(th), st = sin(th), ca = cos(al), sa = sin(al);
        tm_frame_t T = {{{ct, -st * ca, st * sa}, {st, ct * ca, -ct * sa}, {0, sa, ca}}, {a * ct, a * st, d}};
        F[i + 1] = tm_mul(&F[i], &T);
    }
}

static inline void tm_cross(const double *a, const double *b, double *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

/* COM of link k (1-based) in the world, and its inertia about the COM in world axes. */
static inline void tm_link(const chain_model_t *m, const tm_frame_t *F, int k, double *c, double I[3][3])
{
    const chain_joint_t *j = &m->joint[k - 1];
    double cl[3] = {r_to_double(j->com_m.x[0]), r_to_double(j->com_m.x[1]), r_to_double(j->com_m.x[2])};
    const real_t *I6 = j->inertia_kgm2;
    double Il[3][3] = {{r_to_double(I6[0]), r_to_double(I6[3]), r_to_double(I6[4])},
                       {r_to_double(I6[3]), r_to_double(I6[1]), r_to_double(I6[5])},
                       {r_to_double(I6[4]), r_to_double(I6[5]), r_to_double(I6[2])}};
    for (int i = 0; i < 3; i++) {
        c[i] = F[k].p[i] + F[k].R[i][0] * cl[0] + F[k].R[i][1] * cl[1] + F[k].R[i][2] * cl[2];
    }
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) {
            double s = 0;
            for (int u = 0; u < 3; u++) {
                for (int v = 0; v < 3; v++) {
                    s += F[k].R[a][u] * Il[u][v] * F[k].R[b][v];
                }
            }
            I[a][b] = s;
        }
    }
}

/* Holding torques G(q): τ_j = −z_{j-1}·Σ_{k≥j} (c_k − o_{j-1}) × m_k g. */
static inline void tm_gravity(const chain_model_t *m, const double *q, double *G)
{
    tm_frame_t F[CHAIN_MAX_JOINTS + 1];
    tm_fk(m, q, F);
    double g[3] = {r_to_double(m->gravity_m_s2.x[0]), r_to_double(m->gravity_m_s2.x[1]),
                   r_to_double(m->gravity_m_s2.x[2])};
    for (int j = 1; j <= m->n_joints; j++) {
        double z[3] = {F[j - 1].R[0][2], F[j - 1].R[1][2], F[j - 1].R[2][2]}, s = 0;
        for (int k = j; k <= m->n_joints; k++) {
            double c[3], I[3][3], r[3], f[3], t[3];
            tm_link(m, F, k, c, I);
            double mk = r_to_double(m->joint[k - 1].mass_kg);
            for (int i = 0; i < 3; i++) {
                r[i] = c[i] - F[j - 1].p[i];
                f[i] = mk * g[i];
            }
            tm_cross(r, f, t);
            s += z[0] * t[0] + z[1] * t[1] + z[2] * t[2];
        }
        G[j - 1] = -s;
    }
}

/* M(q) (n×n row-major) from the link Jacobians; rotor inertias added on the diagonal if rotor. */
static inline void tm_mass_matrix(const chain_model_t *m, const double *q, int rotor, double *M)
{
    const int n = m->n_joints;
    tm_frame_t F[CHAIN_MAX_JOINTS + 1];
    tm_fk(m, q, F);
    memset(M, 0, sizeof(double) * (size_t)(n * n));
    for (int k = 1; k <= n; k++) {
        double c[3], I[3][3], Jv[CHAIN_MAX_JOINTS][3], Jw[CHAIN_MAX_JOINTS][3];
        tm_link(m, F, k, c, I);
        double mk = r_to_double(m->joint[k - 1].mass_kg);
        for (int j = 0; j < k; j++) {
            double z[3] = {F[j].R[0][2], F[j].R[1][2], F[j].R[2][2]};
            double r[3] = {c[0] - F[j].p[0], c[1] - F[j].p[1], c[2] - F[j].p[2]};
            tm_cross(z, r, Jv[j]);
            memcpy(Jw[j], z, sizeof z);
        }
        for (int a = 0; a < k; a++) {
            for (int b = 0; b < k; b++) {
                double s = mk * (Jv[a][0] * Jv[b][0] + Jv[a][1] * Jv[b][1] + Jv[a][2] * Jv[b][2]);
                for (int u = 0; u < 3; u++) {
                    for (int v = 0; v < 3; v++) {
                        s += Jw[a][u] * I[u][v] * Jw[b][v];
                    }
                }
                M[a * n + b] += s;
            }
        }
    }
    if (rotor) {
        for (int i = 0; i < n; i++) {
            M[i * n + i] += r_to_double(m->joint[i].rotor_inertia_kgm2);
        }
    }
}

/* Solves A x = b by Gaussian elimination with partial pivoting (A, n×n, overwritten). */
static inline void tm_solve(double *A, int n, double *x)
{
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++) {
            if (fabs(A[r * n + c]) > fabs(A[p * n + c])) {
                p = r;
            }
        }
        for (int k = 0; k < n; k++) {
            double t = A[c * n + k];
            A[c * n + k] = A[p * n + k];
            A[p * n + k] = t;
        }
        double t = x[c];
        x[c] = x[p];
        x[p] = t;
        for (int r = c + 1; r < n; r++) {
            double f = A[r * n + c] / A[c * n + c];
            for (int k = c; k < n; k++) {
                A[r * n + k] -= f * A[c * n + k];
            }
            x[r] -= f * x[c];
        }
    }
    for (int r = n - 1; r >= 0; r--) {
        double s = x[r];
        for (int k = r + 1; k < n; k++) {
            s -= A[r * n + k] * x[k];
        }
        x[r] = s / A[r * n + r];
    }
}

#endif
