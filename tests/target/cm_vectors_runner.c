/*
 * cm_vectors_runner.c - checks the generated vector set (cm_vectors.h) with
 * the target's own core, on the target (Cortex-M under qemu-system-arm).
 *
 * Prints one line per failed vector and a summary per kind (count, failures,
 * worst error as a fraction of its tolerance in per mille) over semihosting,
 * and returns 0 when every vector passed, 1 when any failed, 2 when the set
 * does not belong to this build (wrong scalar type, empty). main's return
 * value becomes qemu's exit status (newlib rdimon exit -> SYS_EXIT_EXTENDED).
 *
 * Only real_t operations from scalar.h (and integer printing): the
 * fixed-point image must not contain any floating-point code.
 */
#include <stdint.h>
#include <string.h>

#include "cm_vectors.h"
#include "kinematics.h"
#include "redundancy.h"
#include "scalar.h"
#include "semihost.h"
#include "square_solve.h"

/* Result of one kind of vector. */
typedef struct {
    const char *kind;
    int n;
    int failed;
    int32_t worst_permille; /* max over checks of 1000·|err|/tol */
} cmr_tally_t;

/* A real as an integer number of nano-units, for printing only. */
static int64_t cmr_nano(real_t x)
{
#if defined(REAL_FIXED)
    return ((int64_t)r_to_raw(x) * 1000000000) / 1048576;
#else
    real_t c = r_clamp(x, R(-9.0e9), R(9.0e9));
    return (int64_t)r_mul(c, R(1.0e9));
#endif
}

/* 1000·|err|/tol, saturated at 1e6; tol == 0 means "exact". Split into
 * whole and fractional parts so the fixed build never leaves its range. */
static int32_t cmr_permille(real_t err, real_t tol)
{
    if (r_is_zero(tol)) {
        return r_is_zero(err) ? 0 : 1000000;
    }
    real_t ratio = r_div(err, tol);
    int32_t whole = r_floor_int(ratio);
    if (whole >= 1000) {
        return 1000000;
    }
    real_t frac = r_sub(ratio, r_from_int(whole));
    return whole * 1000 + r_floor_int(r_mul(frac, R(1000.0)));
}

static void cmr_report(const char *kind, int idx, const char *what, real_t got, real_t want, real_t tol)
{
    semihost_puts("FAIL ");
    semihost_puts(kind);
    semihost_puts("[");
    semihost_put_int(idx);
    semihost_puts("] ");
    semihost_puts(what);
    semihost_puts(": got ");
    semihost_put_int(cmr_nano(got));
    semihost_puts("e-9 want ");
    semihost_put_int(cmr_nano(want));
    semihost_puts("e-9 tol ");
    semihost_put_int(cmr_nano(tol));
    semihost_puts("e-9\n");
}

/* One comparison; returns 1 when it fails. */
static int cmr_check(cmr_tally_t *t, int idx, const char *what, real_t got, real_t want, real_t tol)
{
    real_t err = r_abs(r_sub(got, want));
    int32_t pm = cmr_permille(err, tol);
    if (pm > t->worst_permille) {
        t->worst_permille = pm;
    }
    if (!r_isfinite(got) || r_gt(err, tol)) {
        cmr_report(t->kind, idx, what, got, want, tol);
        return 1;
    }
    return 0;
}

static int cmr_check_int(const cmr_tally_t *t, int idx, const char *what, int got, int want)
{
    if (got != want) {
        semihost_puts("FAIL ");
        semihost_puts(t->kind);
        semihost_puts("[");
        semihost_put_int(idx);
        semihost_puts("] ");
        semihost_puts(what);
        semihost_puts(": got ");
        semihost_put_int(got);
        semihost_puts(" want ");
        semihost_put_int(want);
        semihost_puts("\n");
        return 1;
    }
    return 0;
}

static real_t cmr_scalar_op(int op, real_t a, real_t b)
{
    switch (op) {
    case CMV_OP_SIN: return r_sin(a);
    case CMV_OP_COS: return r_cos(a);
    case CMV_OP_ATAN2: return r_atan2(a, b);
    case CMV_OP_SQRT: return r_sqrt(a);
    case CMV_OP_MUL: return r_mul(a, b);
    case CMV_OP_DIV: return r_div(a, b);
    case CMV_OP_HYPOT: return r_hypot(a, b);
    case CMV_OP_WRAP_PI: return r_wrap_pi(a);
    case CMV_OP_ACOS: return r_acos(a);
    default: return R_ZERO;
    }
}

static const char *const cmr_op_name[CMV_OP_COUNT] = {"sin", "cos", "atan2", "sqrt", "mul", "div", "hypot", "wrap_pi", "acos"};

static void cmr_scalars(const cmv_set_t *s, cmr_tally_t *t)
{
    for (int i = 0; i < s->n_scalar; i++) {
        const cmv_scalar_t *v = &s->scalar_vec[i];
        const char *name = (v->op >= 0 && v->op < CMV_OP_COUNT) ? cmr_op_name[v->op] : "?";
        t->failed += cmr_check(t, i, name, cmr_scalar_op(v->op, v->a, v->b), v->want, v->tol);
        t->n++;
    }
}

static void cmr_validate(const cmv_set_t *s, cmr_tally_t *t)
{
    for (int i = 0; i < s->n_validate; i++) {
        const cmv_validate_t *v = &s->validate_vec[i];
        chain_error_where_t where = {0, NULL};
        int e = (int)chain_validate(&v->model, &where);
        int bad = cmr_check_int(t, i, v->what, e, v->want_error);
        bad |= cmr_check_int(t, i, "where.joint", where.joint, v->want_joint);
        t->failed += bad;
        t->n++;
    }
}

static void cmr_kin(const cmv_set_t *s, cmr_tally_t *t)
{
    static const char *const pn[3] = {"tool.p.x", "tool.p.y", "tool.p.z"};
    for (int i = 0; i < s->n_kin; i++) {
        const cmv_kin_t *v = &s->kin_vec[i];
        kin_state_t ks;
        int bad = cmr_check_int(t, i, "kinematics_compute", (int)kinematics_compute(s->model, v->q, KIN_REF_TOOL, &ks),
                                (int)KIN_OK);
        if (!bad) {
            for (int a = 0; a < 3; a++) {
                bad |= cmr_check(t, i, pn[a], ks.tool.p.x[a], v->tool_p[a], v->tol_p);
                for (int b = 0; b < 3; b++) {
                    bad |= cmr_check(t, i, "tool.R", ks.tool.R.m[a][b], v->tool_R[a][b], v->tol_R);
                }
            }
            for (int r = 0; r < 6; r++) {
                for (int c = 0; c < s->model->n_joints; c++) {
                    bad |= cmr_check(t, i, "J", ks.J.a[r][c], v->J[r][c], v->tol_J);
                }
            }
        }
        t->failed += bad;
        t->n++;
    }
}

static void cmr_square(const cmv_set_t *s, cmr_tally_t *t)
{
    for (int i = 0; i < s->n_square; i++) {
        const cmv_square_t *v = &s->square_vec[i];
        kin_state_t ks;
        real_t qd[CHAIN_MAX_JOINTS];
        real_t det = R_ZERO;
        int bad = cmr_check_int(t, i, "kinematics_compute", (int)kinematics_compute(s->model, v->q, KIN_REF_TOOL, &ks),
                                (int)KIN_OK);
        if (!bad) {
            int st = (int)square_jacobian_solve(&ks.J, v->task_dim, v->k, v->qdot_k, v->v, SQ_DET_MIN_DEFAULT, qd, &det);
            bad |= cmr_check_int(t, i, "square_jacobian_solve status", st, v->want_status);
            if (!bad && v->want_status == (int)SQ_OK) {
                for (int j = 0; j < s->model->n_joints; j++) {
                    bad |= cmr_check(t, i, "qdot", qd[j], v->qdot[j], v->tol_qdot);
                }
                bad |= cmr_check(t, i, "det", det, v->det, v->tol_det);
            }
        }
        t->failed += bad;
        t->n++;
    }
}

static void cmr_red(const cmv_set_t *s, cmr_tally_t *t)
{
    static redundancy_params_t p;
    static redundancy_state_t st;
    redundancy_params_default(&p);
    for (int i = 0; i < s->n_red; i++) {
        const cmv_redundancy_t *v = &s->red_vec[i];
        traj_t tr;
        int bad = cmr_check_int(t, i, "traj_line",
                                (int)traj_line(&tr, &v->from, &v->to, v->v_m_s, v->a_m_s2, v->w_rad_s, v->alpha_rad_s2,
                                               p.task_dim == 3),
                                (int)TRAJ_OK);
        if (bad) {
            t->failed++;
            t->n++;
            continue;
        }
        redundancy_reset(&st, s->model, v->q0);
        redundancy_setpoint_t sp;
        memset(&sp, 0, sizeof sp);
        int status = (int)RED_OK;
        for (int c = 0; c < v->cycles; c++) {
            real_t qm[CHAIN_MAX_JOINTS];
            memcpy(qm, st.q_cmd, sizeof qm);
            redundancy_input_t in = {.q_meas = qm};
            redundancy_error_t e = redundancy_step(s->model, &p, &tr, &st, &in, &sp, NULL);
            if (e != RED_OK) {
                status = (int)e;
            }
        }
        bad |= cmr_check_int(t, i, "redundancy_step status", status, v->want_status);
        for (int j = 0; j < s->model->n_joints && !bad; j++) {
            bad |= cmr_check(t, i, "set-point q", sp.q[j], v->q[j], v->tol_q);
            bad |= cmr_check(t, i, "set-point qd", sp.qd[j], v->qd[j], v->tol_qd);
        }
        t->failed += bad;
        t->n++;
    }
}

static void cmr_summary(const cmr_tally_t *t)
{
    semihost_puts(t->failed ? "FAIL " : "ok   ");
    semihost_puts(t->kind);
    semihost_puts(": ");
    semihost_put_int(t->n - t->failed);
    semihost_puts("/");
    semihost_put_int(t->n);
    semihost_puts(" vectors, worst error ");
    semihost_put_int(t->worst_permille);
    semihost_puts(" permille of tolerance\n");
}

int main(void)
{
    const cmv_set_t *s = &cmv_set;
    semihost_puts("core-vectors: ");
    semihost_puts(REAL_NAME);
    semihost_puts(" build, ");
    semihost_puts(s->robot);
    semihost_puts(s->corrupted ? " (set corrupted on purpose)\n" : "\n");
    if (strcmp(s->scalar, REAL_NAME) != 0) {
        semihost_puts("core-vectors: the vector set was generated for ");
        semihost_puts(s->scalar);
        semihost_puts("\n");
        return 2;
    }
    cmr_tally_t t[5] = {{"scalar", 0, 0, 0},
                        {"chain_validate", 0, 0, 0},
                        {"kinematics", 0, 0, 0},
                        {"square_solve", 0, 0, 0},
                        {"redundancy_step", 0, 0, 0}};
    cmr_scalars(s, &t[0]);
    cmr_validate(s, &t[1]);
    cmr_kin(s, &t[2]);
    cmr_square(s, &t[3]);
    cmr_red(s, &t[4]);
    int n = 0, failed = 0;
    for (int i = 0; i < 5; i++) {
        cmr_summary(&t[i]);
        n += t[i].n;
        failed += t[i].failed;
    }
    semihost_puts("core-vectors: ");
    semihost_put_int(n - failed);
    semihost_puts(" of ");
    semihost_put_int(n);
    semihost_puts(" vectors passed\n");
    if (n == 0) {
        return 2;
    }
    return failed ? 1 : 0;
}
