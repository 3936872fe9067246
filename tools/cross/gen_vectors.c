/*
 * gen_vectors.c - writes the Cortex-M test-vector set (tests/target/cm_vectors.h)
 * as C source for one scalar type, from the host double build of the core.
 *
 *   gen_vectors --scalar fixed|float|double [--robot config/robots/wam7.ini]
 *               [--corrupt] -o out.c
 *
 * Every input is chosen here, every expected output is computed here in
 * double (libm for the scalar primitives, the double core for the rest), and
 * everything is written already converted to the target's type: Q12.20 raw
 * integers (rounded to nearest, saturated) for fixed, float literals for
 * float. The image then converts nothing at run time, so the fixed-point
 * image contains no floating-point operation at all.
 *
 * Tolerances are absolute and derived from the target type's resolution:
 *  - scalar primitives: 8·ε·(1 + |f| + |∂f/∂a| + |∂f/∂b|) in fixed point
 *    (ε = 2^-20 absolute: inputs and result are rounded to the grid), and
 *    8·ε·(max(1,|f|) + |∂f/∂a|·|a| + |∂f/∂b|·|b|) in floating point
 *    (ε = 2^-23 relative);
 *  - FK and Jacobian: fixed 2e-5 (~20 grid steps over 7 frame products; 3e-6
 *    observed), float 2e-6 (~17 ulps of 1; 2e-7 observed);
 *  - square solve: the first-order bound of the perturbed system,
 *    |δq̇| ≤ ‖J_sq⁻¹‖∞·(tol_J·‖q̇‖₁ + ε), |δdet| ≤ |det|·Σ|J_sq⁻¹|·tol_J, × 2;
 *  - redundancy_step runs (closed loop, so grid errors do not accumulate
 *    without bound): position set-points within 2e-4 rad in fixed point (the
 *    host test's 0.2 mm bound is of the same order), 2e-5 rad in float; rates
 *    within max(10·tol_q, 4 candidate spacings of the fixed joint's rate
 *    window), since the search's argmin can move by a spacing on a near-tie.
 * --corrupt changes one expected value (the x of the first FK vector's tool
 * position, by 1 mm, 50 times the fixed tolerance) so the runner must fail.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "chain_model.h"
#include "kinematics.h"
#include "redundancy.h"
#include "robot_config.h"
#include "square_solve.h"

/* The model is written field by field: a new chain_joint_t field must be added below. */
_Static_assert(sizeof(chain_joint_t) == 21 * sizeof(real_t), "chain_joint_t changed: update gen_vectors.c emit_model()");

typedef enum { GV_FIXED, GV_FLOAT, GV_DOUBLE } gv_scalar_t;

static gv_scalar_t gv_type;
static FILE *gv_out;

static double gv_eps(void)
{
    return gv_type == GV_FIXED ? 1.0 / 1048576.0 : (gv_type == GV_FLOAT ? 1.1920929e-7 : 2.220446049250313e-16);
}

/* One real_t initialiser in the target's representation. */
static void emit_real(double x)
{
    if (gv_type == GV_FIXED) {
        double s = x * 1048576.0;
        long raw;
        if (!(s == s) || s >= 2147483647.0) {
            raw = 2147483647L;
        } else if (s <= -2147483647.0) {
            raw = -2147483647L;
        } else {
            raw = (long)(s >= 0 ? s + 0.5 : s - 0.5);
        }
        fprintf(gv_out, "{%ld}", raw);
    } else if (gv_type == GV_FLOAT) {
        fprintf(gv_out, "%.8ef", (double)(float)x);
    } else {
        fprintf(gv_out, "%.17g", x);
    }
}

static void emit_reals(const double *x, int n)
{
    fputc('{', gv_out);
    for (int i = 0; i < n; i++) {
        if (i) {
            fputc(',', gv_out);
        }
        emit_real(x[i]);
    }
    fputc('}', gv_out);
}

static void emit_vec3(const vec3_t *v)
{
    double d[3] = {v->x[0], v->x[1], v->x[2]};
    fputs("{.x=", gv_out);
    emit_reals(d, 3);
    fputc('}', gv_out);
}

static void emit_frame(const frame_t *f)
{
    fputs("{.R={.m={", gv_out);
    for (int r = 0; r < 3; r++) {
        double row[3] = {f->R.m[r][0], f->R.m[r][1], f->R.m[r][2]};
        if (r) {
            fputc(',', gv_out);
        }
        emit_reals(row, 3);
    }
    fputs("}},.p=", gv_out);
    emit_vec3(&f->p);
    fputc('}', gv_out);
}

static void emit_model(const chain_model_t *m)
{
    fprintf(gv_out, "{.name=\"%s\",.n_joints=%d,.base=", m->name, m->n_joints);
    emit_frame(&m->base);
    fputs(",.tool=", gv_out);
    emit_frame(&m->tool);
    fputs(",.gravity_m_s2=", gv_out);
    emit_vec3(&m->gravity_m_s2);
    fprintf(gv_out, ",.wrist_center_frame=%d,.joint={\n", m->wrist_center_frame);
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        const chain_joint_t *j = &m->joint[i];
        fputs("  {.a_m=", gv_out);
        emit_real(j->a_m);
        fputs(",.alpha_rad=", gv_out);
        emit_real(j->alpha_rad);
        fputs(",.d_m=", gv_out);
        emit_real(j->d_m);
        fputs(",.theta_offset_rad=", gv_out);
        emit_real(j->theta_offset_rad);
        fputs(",.q_min_rad=", gv_out);
        emit_real(j->q_min_rad);
        fputs(",.q_max_rad=", gv_out);
        emit_real(j->q_max_rad);
        fputs(",.qd_max_rad_s=", gv_out);
        emit_real(j->qd_max_rad_s);
        fputs(",.qdd_max_rad_s2=", gv_out);
        emit_real(j->qdd_max_rad_s2);
        fputs(",.tau_max_nm=", gv_out);
        emit_real(j->tau_max_nm);
        fputs(",.mass_kg=", gv_out);
        emit_real(j->mass_kg);
        fputs(",.com_m=", gv_out);
        emit_vec3(&j->com_m);
        fputs(",.inertia_kgm2=", gv_out);
        double in[6];
        for (int k = 0; k < 6; k++) {
            in[k] = j->inertia_kgm2[k];
        }
        emit_reals(in, 6);
        fputs(",.rotor_inertia_kgm2=", gv_out);
        emit_real(j->rotor_inertia_kgm2);
        fputs(",.home_rad=", gv_out);
        emit_real(j->home_rad);
        fputs("},\n", gv_out);
    }
    fputs("}}", gv_out);
}

/* xorshift64*: the same vectors on every host. */
static uint64_t gv_rng = 0x9E3779B97F4A7C15ull;
static double gv_uniform(double lo, double hi)
{
    gv_rng ^= gv_rng >> 12;
    gv_rng ^= gv_rng << 25;
    gv_rng ^= gv_rng >> 27;
    uint64_t r = gv_rng * 2685821657736338717ull;
    return lo + (hi - lo) * ((double)(r >> 11) / 9007199254740992.0);
}

/* ---- scalar primitives ---------------------------------------------------- */

static const char *const op_enum[] = {"CMV_OP_SIN",  "CMV_OP_COS",   "CMV_OP_ATAN2",   "CMV_OP_SQRT", "CMV_OP_MUL",
                                      "CMV_OP_DIV",  "CMV_OP_HYPOT", "CMV_OP_WRAP_PI", "CMV_OP_ACOS"};

/* Value and partial derivatives of op at (a, b). */
static double op_eval(int op, double a, double b, double *fa, double *fb)
{
    *fa = 0;
    *fb = 0;
    switch (op) {
    case 0: *fa = cos(a); return sin(a);
    case 1: *fa = -sin(a); return cos(a);
    case 2: {
        double r2 = a * a + b * b;
        *fa = b / r2;
        *fb = -a / r2;
        return atan2(a, b);
    }
    case 3: *fa = 0.5 / sqrt(a); return sqrt(a);
    case 4: *fa = b; *fb = a; return a * b;
    case 5: *fa = 1 / b; *fb = -a / (b * b); return a / b;
    case 6: {
        double h = hypot(a, b);
        *fa = a / h;
        *fb = b / h;
        return h;
    }
    case 7: {
        double t = a - 2 * M_PI * floor((a + M_PI) / (2 * M_PI));
        *fa = 1;
        return t <= -M_PI ? t + 2 * M_PI : t;
    }
    default: *fa = 1 / sqrt(1 - a * a); return acos(a);
    }
}

static int n_scalar;
static void emit_scalar(int op, double a, double b)
{
    /* what the target actually receives: the inputs rounded to its grid */
    double fa, fb;
    double f = op_eval(op, a, b, &fa, &fb);
    double e = gv_eps();
    double tol = gv_type == GV_FIXED ? 8 * e * (1 + fabs(f) + fabs(fa) + fabs(fb))
                                     : 8 * e * (fmax(1, fabs(f)) + fabs(fa * a) + fabs(fb * b));
    fprintf(gv_out, "  {%s,", op_enum[op]);
    emit_real(a);
    fputc(',', gv_out);
    emit_real(b);
    fputc(',', gv_out);
    emit_real(f);
    fputc(',', gv_out);
    emit_real(tol);
    fprintf(gv_out, "}, /* %.9g %.9g -> %.12g */\n", a, b, f);
    n_scalar++;
}

static void gen_scalar(void)
{
    fputs("static const cmv_scalar_t scalar_vec[] = {\n", gv_out);
    const double special[] = {0, M_PI / 2, -M_PI / 2, M_PI, -M_PI, 1e-3, 3.0};
    for (size_t i = 0; i < sizeof special / sizeof special[0]; i++) {
        emit_scalar(0, special[i], 0);
        emit_scalar(1, special[i], 0);
    }
    for (int i = 0; i < 12; i++) {
        emit_scalar(0, gv_uniform(-7, 7), 0);
        emit_scalar(1, gv_uniform(-7, 7), 0);
        emit_scalar(2, gv_uniform(-2, 2), gv_uniform(-2, 2));
        emit_scalar(3, exp(gv_uniform(log(1e-2), log(1000))), 0);
        emit_scalar(4, gv_uniform(-40, 40), gv_uniform(-40, 40));
        double b = gv_uniform(0.25, 10) * (i % 2 ? -1 : 1);
        emit_scalar(5, gv_uniform(-10, 10), b);
        emit_scalar(6, gv_uniform(-30, 30), gv_uniform(-30, 30));
        double w;
        do { /* stay clear of the ±π seam, where one grid step flips the result by 2π */
            w = gv_uniform(-20, 20);
        } while (fabs(remainder(w - M_PI, 2 * M_PI)) < 1e-3);
        emit_scalar(7, w, 0);
        emit_scalar(8, gv_uniform(-0.99, 0.99), 0);
    }
    emit_scalar(2, 0, -1); /* atan2(0, -1) = π: the closed end of (-π, π] */
    emit_scalar(2, 1, 0);
    emit_scalar(2, -1, 0);
    fputs("};\n\n", gv_out);
}

/* ---- chain_validate ------------------------------------------------------- */

static int n_validate;
static void emit_validate(const char *what, const chain_model_t *m)
{
    chain_error_where_t where = {0, NULL};
    chain_error_t e = chain_validate(m, &where);
    fprintf(gv_out, "  {\"%s\",", what);
    emit_model(m);
    fprintf(gv_out, ",%d,%d}, /* %s, joint %d */\n", (int)e, where.joint, chain_strerror(e), where.joint);
    n_validate++;
}

static void gen_validate(const chain_model_t *m0)
{
    chain_model_t m;
    fputs("static const cmv_validate_t validate_vec[] = {\n", gv_out);
    emit_validate("as loaded", m0);
    m = *m0;
    m.joint[2].q_min_rad = m.joint[2].q_max_rad + 0.1;
    emit_validate("joint 3 q_min > q_max", &m);
    m = *m0;
    m.joint[4].mass_kg = -1.0;
    emit_validate("joint 5 negative mass", &m);
    m = *m0;
    m.joint[1].home_rad = m.joint[1].q_max_rad + 0.5;
    emit_validate("joint 2 home beyond q_max", &m);
    m = *m0;
    m.joint[6].qd_max_rad_s = 0.0;
    emit_validate("joint 7 zero velocity limit", &m);
    m = *m0;
    m.tool.R.m[0][0] = 1.1;
    emit_validate("tool rotation not orthonormal", &m);
    m = *m0;
    m.n_joints = CHAIN_MAX_JOINTS + 1;
    emit_validate("too many joints", &m);
    fputs("};\n\n", gv_out);
}

/* ---- kinematics ----------------------------------------------------------- */

static double tol_kin(void) { return gv_type == GV_FIXED ? 2e-5 : (gv_type == GV_FLOAT ? 2e-6 : 1e-12); }

/* q rounded to the target grid, so the expected values belong to the exact input the target sees. */
static double gv_round(double x)
{
    if (gv_type == GV_FIXED) {
        return round(x * 1048576.0) / 1048576.0;
    }
    return gv_type == GV_FLOAT ? (double)(float)x : x;
}

static void random_q(const chain_model_t *m, double *q)
{
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        q[i] = 0;
    }
    for (int i = 0; i < m->n_joints; i++) {
        q[i] = gv_round(gv_uniform(m->joint[i].q_min_rad + 0.05, m->joint[i].q_max_rad - 0.05));
    }
}

static int n_kin;
static void emit_kin(const chain_model_t *m, const double *q, int corrupt)
{
    kin_state_t ks;
    real_t qr[CHAIN_MAX_JOINTS];
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        qr[i] = q[i];
    }
    if (kinematics_compute(m, qr, KIN_REF_TOOL, &ks) != KIN_OK) {
        fprintf(stderr, "gen_vectors: kinematics_compute failed\n");
        exit(1);
    }
    double p[3] = {ks.tool.p.x[0] + (corrupt ? 1e-3 : 0), ks.tool.p.x[1], ks.tool.p.x[2]};
    fputs("  {", gv_out);
    emit_reals(q, CHAIN_MAX_JOINTS);
    fputc(',', gv_out);
    emit_reals(p, 3);
    fputs(",{", gv_out);
    for (int r = 0; r < 3; r++) {
        double row[3] = {ks.tool.R.m[r][0], ks.tool.R.m[r][1], ks.tool.R.m[r][2]};
        fputs(r ? "," : "", gv_out);
        emit_reals(row, 3);
    }
    fputs("},{", gv_out);
    for (int r = 0; r < 6; r++) {
        double row[CHAIN_MAX_JOINTS] = {0};
        for (int c = 0; c < m->n_joints; c++) {
            row[c] = ks.J.a[r][c];
        }
        fputs(r ? "," : "", gv_out);
        emit_reals(row, CHAIN_MAX_JOINTS);
    }
    fputs("},", gv_out);
    emit_real(tol_kin());
    fputc(',', gv_out);
    emit_real(tol_kin());
    fputc(',', gv_out);
    emit_real(tol_kin());
    fprintf(gv_out, "},%s\n", corrupt ? " /* CORRUPTED: tool_p.x + 1 mm */" : "");
    n_kin++;
}

static void gen_kin(const chain_model_t *m, int corrupt)
{
    double q[CHAIN_MAX_JOINTS] = {0};
    fputs("static const cmv_kin_t kin_vec[] = {\n", gv_out);
    emit_kin(m, q, 0); /* the zero configuration: the arm straight up */
    for (int i = 0; i < m->n_joints; i++) {
        q[i] = gv_round(m->joint[i].home_rad);
    }
    emit_kin(m, q, 0);
    for (int v = 0; v < 8; v++) {
        random_q(m, q);
        emit_kin(m, q, corrupt && v == 0);
    }
    fputs("};\n\n", gv_out);
}

/* ---- square solve --------------------------------------------------------- */

static int n_square;

/* Tries one square solve; writes a vector when well conditioned (or when
 * want_singular and det is exactly 0 in double). Returns 1 when written. */
static int emit_square(const chain_model_t *m, const double *q, int k, int want_singular)
{
    kin_state_t ks;
    real_t qr[CHAIN_MAX_JOINTS];
    for (int i = 0; i < CHAIN_MAX_JOINTS; i++) {
        qr[i] = q[i];
    }
    if (kinematics_compute(m, qr, KIN_REF_TOOL, &ks) != KIN_OK) {
        return 0;
    }
    double v[6];
    for (int i = 0; i < 6; i++) {
        v[i] = gv_round(gv_uniform(-0.1, 0.1));
    }
    double qdot_k = gv_round(gv_uniform(-0.2, 0.2));
    real_t vr[6], qd[CHAIN_MAX_JOINTS] = {0}, det = 0;
    for (int i = 0; i < 6; i++) {
        vr[i] = v[i];
    }
    sq_status_t st = square_jacobian_solve(&ks.J, 6, k, qdot_k, vr, SQ_DET_MIN_DEFAULT, qd, &det);
    double inv_inf = 0, inv_sum = 0, qd1 = 0;
    if (want_singular) {
        if (st != SQ_SINGULAR || fabs(det) > 1e-12) {
            return 0;
        }
    } else {
        if (st != SQ_OK || fabs(det) < 1e-3) {
            return 0;
        }
        /* ‖J_sq⁻¹‖∞ and Σ|J_sq⁻¹| from the factor's LU, one column per unit vector */
        sq_factor_t f;
        if (square_jacobian_factor(&ks.J, 6, k, SQ_DET_MIN_DEFAULT, &f) != SQ_OK) {
            return 0;
        }
        double rows[6] = {0};
        for (int c = 0; c < 6; c++) {
            real_t e[6] = {0}, x[6];
            e[c] = 1;
            lu_solve(&f.lu, e, x);
            for (int r = 0; r < 6; r++) {
                rows[r] += fabs(x[r]);
                inv_sum += fabs(x[r]);
            }
        }
        for (int r = 0; r < 6; r++) {
            inv_inf = fmax(inv_inf, rows[r]);
        }
        if (inv_inf > 50) {
            return 0; /* ill-conditioned: a fixed-point result would say more about the grid than the code */
        }
        for (int i = 0; i < m->n_joints; i++) {
            qd1 += fabs(qd[i]);
        }
    }
    double tol_qdot = 2 * inv_inf * (tol_kin() * qd1 + gv_eps());
    double tol_det = 2 * fabs(det) * inv_sum * tol_kin() + 8 * gv_eps();
    double qdd[CHAIN_MAX_JOINTS] = {0};
    for (int i = 0; i < m->n_joints; i++) {
        qdd[i] = qd[i];
    }
    fputs("  {", gv_out);
    emit_reals(q, CHAIN_MAX_JOINTS);
    fprintf(gv_out, ",6,%d,", k);
    emit_real(qdot_k);
    fputc(',', gv_out);
    emit_reals(v, 6);
    fprintf(gv_out, ",%d,", (int)st);
    emit_reals(qdd, CHAIN_MAX_JOINTS);
    fputc(',', gv_out);
    emit_real(det);
    fputc(',', gv_out);
    emit_real(want_singular ? 0 : tol_qdot);
    fputc(',', gv_out);
    emit_real(tol_det);
    double det_d = det;
    fprintf(gv_out, "}, /* k=%d det=%.6g |Jsq^-1|inf=%.3g */\n", k, det_d, inv_inf);
    n_square++;
    return 1;
}

static void gen_square(const chain_model_t *m)
{
    double q[CHAIN_MAX_JOINTS] = {0};
    fputs("static const cmv_square_t square_vec[] = {\n", gv_out);
    for (int k = 1; k <= m->n_joints; k++) {
        for (int tries = 0; tries < 200; tries++) {
            random_q(m, q);
            if (emit_square(m, q, k, 0)) {
                break;
            }
        }
    }
    for (int extra = 0; extra < 4;) {
        random_q(m, q);
        extra += emit_square(m, q, 3, 0);
    }
    /* q = 0: axes 1 and 3 coincide, so any J_sq holding both columns is exactly singular */
    double q0[CHAIN_MAX_JOINTS] = {0};
    if (!emit_square(m, q0, 4, 1)) {
        fprintf(stderr, "gen_vectors: note: no exactly singular square-solve vector at q = 0\n");
    }
    fputs("};\n\n", gv_out);
}

/* ---- redundancy_step: the full control cycle ------------------------------ */

static int n_red;
static void emit_red(const chain_model_t *m, const double *q0, const double *dp, double speed, int cycles)
{
    redundancy_params_t p;
    redundancy_params_default(&p);
    real_t qr[CHAIN_MAX_JOINTS] = {0};
    for (int i = 0; i < m->n_joints; i++) {
        qr[i] = q0[i];
    }
    frame_t from, to;
    if (kinematics_fk(m, qr, &from) != KIN_OK) {
        fprintf(stderr, "gen_vectors: kinematics_fk failed\n");
        exit(1);
    }
    /* both poses as the target will hold them */
    for (int r = 0; r < 3; r++) {
        from.p.x[r] = gv_round(from.p.x[r]);
        for (int c = 0; c < 3; c++) {
            from.R.m[r][c] = gv_round(from.R.m[r][c]);
        }
    }
    to = from;
    for (int r = 0; r < 3; r++) {
        to.p.x[r] = gv_round(from.p.x[r] + dp[r]);
    }
    const double a = 0.5, w = 1.0, alpha = 2.0;
    traj_t tr;
    if (traj_line(&tr, &from, &to, gv_round(speed), a, w, alpha, p.task_dim == 3) != TRAJ_OK) {
        fprintf(stderr, "gen_vectors: traj_line failed\n");
        exit(1);
    }
    static redundancy_state_t st;
    redundancy_reset(&st, m, qr);
    redundancy_setpoint_t sp;
    memset(&sp, 0, sizeof sp);
    int status = RED_OK;
    for (int c = 0; c < cycles; c++) {
        real_t qm[CHAIN_MAX_JOINTS];
        memcpy(qm, st.q_cmd, sizeof qm);
        redundancy_input_t in = {.q_meas = qm};
        redundancy_error_t e = redundancy_step(m, &p, &tr, &st, &in, &sp, NULL);
        if (e != RED_OK) {
            status = (int)e;
        }
    }
    double q[CHAIN_MAX_JOINTS] = {0}, qd[CHAIN_MAX_JOINTS] = {0};
    for (int i = 0; i < m->n_joints; i++) {
        q[i] = sp.q[i];
        qd[i] = sp.qd[i];
    }
    double tol_q = gv_type == GV_FIXED ? 2e-4 : (gv_type == GV_FLOAT ? 2e-5 : 1e-10);
    /* the rates also carry the hierarchy's choice of θ̇_k: its argmin over the
     * candidate rates may move by up to one candidate spacing between scalar
     * types (a near-tie of two costs), and the other joints follow it */
    int kf = p.fixed_joint - 1;
    double spacing = 2 * p.fixed_accel_frac * m->joint[kf].qdd_max_rad_s2 * p.period_s / (p.candidates - 1);
    double tol_qd = fmax(tol_q * 10, 4 * spacing);
    fputs("  {", gv_out);
    emit_reals(q0, CHAIN_MAX_JOINTS);
    fputc(',', gv_out);
    emit_frame(&from);
    fputc(',', gv_out);
    emit_frame(&to);
    fputc(',', gv_out);
    emit_real(speed);
    fputc(',', gv_out);
    emit_real(a);
    fputc(',', gv_out);
    emit_real(w);
    fputc(',', gv_out);
    emit_real(alpha);
    fprintf(gv_out, ",%d,%d,", cycles, status);
    emit_reals(q, CHAIN_MAX_JOINTS);
    fputc(',', gv_out);
    emit_reals(qd, CHAIN_MAX_JOINTS);
    fputc(',', gv_out);
    emit_real(tol_q);
    fputc(',', gv_out);
    emit_real(tol_qd);
    fprintf(gv_out, "}, /* %d cycles, tol_qd %.3g, status %s */\n", cycles, tol_qd, redundancy_strerror((redundancy_error_t)status));
    n_red++;
}

static void gen_red(const chain_model_t *m)
{
    fputs("static const cmv_redundancy_t red_vec[] = {\n", gv_out);
    double q0[CHAIN_MAX_JOINTS] = {0.1, 0.6, -0.2, 1.6, 0.3, 0.4, -0.2};
    const double dp1[3] = {0.10, 0.05, -0.08};
    emit_red(m, q0, dp1, 0.2, 40);
    double q1[CHAIN_MAX_JOINTS] = {-0.4, 1.0, 0.5, 1.2, -0.6, -0.3, 0.8};
    const double dp2[3] = {-0.05, 0.12, 0.06};
    emit_red(m, q1, dp2, 0.3, 60);
    fputs("};\n\n", gv_out);
}

int main(int argc, char **argv)
{
    const char *robot = "config/robots/wam7.ini";
    const char *out = NULL;
    const char *scalar = NULL;
    int corrupt = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--scalar") && i + 1 < argc) {
            scalar = argv[++i];
        } else if (!strcmp(argv[i], "--robot") && i + 1 < argc) {
            robot = argv[++i];
        } else if (!strcmp(argv[i], "-o") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(argv[i], "--corrupt")) {
            corrupt = 1;
        } else {
            fprintf(stderr, "usage: %s --scalar fixed|float|double [--robot INI] [--corrupt] -o OUT.c\n", argv[0]);
            return 2;
        }
    }
    const char *real_name;
    if (scalar && !strcmp(scalar, "fixed")) {
        gv_type = GV_FIXED;
        real_name = "fixed-q12.20";
    } else if (scalar && !strcmp(scalar, "float")) {
        gv_type = GV_FLOAT;
        real_name = "float";
    } else if (scalar && !strcmp(scalar, "double")) {
        gv_type = GV_DOUBLE;
        real_name = "double";
    } else {
        fprintf(stderr, "gen_vectors: --scalar fixed|float|double is required\n");
        return 2;
    }
    if (!out) {
        fprintf(stderr, "gen_vectors: -o OUT.c is required\n");
        return 2;
    }
    chain_model_t m;
    char err[256];
    if (robot_config_load(robot, &m, err, sizeof err) != 0) {
        fprintf(stderr, "gen_vectors: %s\n", err);
        return 1;
    }
    char tmp[1024];
    snprintf(tmp, sizeof tmp, "%s.tmp", out);
    gv_out = fopen(tmp, "w");
    if (!gv_out) {
        perror(tmp);
        return 1;
    }
    fprintf(gv_out, "/* Generated by tools/cross/gen_vectors.c from %s for %s%s. Do not edit. */\n", robot, real_name,
            corrupt ? " (CORRUPTED on purpose)" : "");
    fputs("#include \"cm_vectors.h\"\n\n", gv_out);
    fputs("static const chain_model_t model = ", gv_out);
    emit_model(&m);
    fputs(";\n\n", gv_out);
    gen_scalar();
    gen_validate(&m);
    gen_kin(&m, corrupt);
    gen_square(&m);
    gen_red(&m);
    fprintf(gv_out,
            "const cmv_set_t cmv_set = {\"%s\", \"%s\", %d, &model, scalar_vec, %d, validate_vec, %d, kin_vec, %d, "
            "square_vec, %d, red_vec, %d};\n",
            m.name, real_name, corrupt, n_scalar, n_validate, n_kin, n_square, n_red);
    if (fclose(gv_out) != 0 || rename(tmp, out) != 0) {
        perror(out);
        return 1;
    }
    return 0;
}
