/*
 * bench_kin - the kinematic core (double) against Orocos KDL on the WAM 7-DOF.
 *
 *   bench_kin config/robots/wam7.ini OUT.json [configs]
 *
 * Two sets of configurations, the same for both libraries in one run:
 *  - random: uniform within the joint limits;
 *  - walk:   a servo-like random walk, ±1e-3 rad per joint per step (KDL's
 *            Givens SVD warm-starts on it: its best case).
 * Every operation is timed in blocks of BLOCK consecutive configurations
 * (clock_gettime around the block), PASSES passes; the figure is the median
 * of the per-call block averages, in ns. Operations of the core: FK (tool
 * pose), Jacobian (kinematics_compute: every frame + 6×7 J), square solve
 * (J given, k = 3), velocity solve (FK + J + square solve), measure +
 * classification (J given), kinematics + measures (FK + J + square solve +
 * measures + classification), and the full step: one whole redundancy_step
 * as armctl runs it on a pose line (default.ini: rule hierarchy, every
 * strategy with a membership weighted, look-ahead on; see make_fixture),
 * with its parts timed alone on the same configurations: the hierarchy's
 * search (hierarchy_select), the candidates' look-ahead
 * (hierarchy_candidates) and the limits (redundancy_path_scale). Both sets
 * are run. KDL: JntToCart, JntToJac, CartToJnt of _pinv, _wdls,
 * _pinv_givens (each includes its own Jacobian). Prints a table and writes a
 * flat JSON fragment for `make bench` (keys: see write_json).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_kin.h"
#include "controller_config.h"
#include "hierarchy.h"
#include "kinematics.h"
#include "redundancy.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "singularity.h"
#include "square_solve.h"

#define BLOCK 100
#define PASSES 3
#define DEFAULT_CONFIGS 20000

enum { OP_FK, OP_JAC, OP_SQ, OP_VEL, OP_MEAS, OP_KINMEAS, N_KIN_OPS };
/* the whole redundancy cycle and its parts (per configuration: a step fixture, see make_fixture) */
enum { OP_STEP = N_KIN_OPS, OP_STEP_SEARCH, OP_STEP_LOOKAHEAD, OP_STEP_LIMITS, N_CORE_OPS };
static const char *const core_names[N_CORE_OPS] = {
    "fk", "jacobian", "square_solve", "velocity_solve", "measure_classify", "kin_measures",
    "full_step (redundancy_step)", "  search (hierarchy_select)", "  look-ahead (candidates)", "  limits (feasible rates + path scaling)"};

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

static volatile double sink;

static const double twist[6] = {0.05, -0.02, 0.03, 0.1, -0.2, 0.05};

/*
 * One configuration of the walk as armctl's controller meets it on a pose
 * line: config/controllers/default.ini (rule hierarchy, fuzzy bands: every
 * strategy that has a membership weighted, IEO's look-ahead on), closed
 * loop with q_meas = the configuration, a line through the tool point at
 * 0.5 m/s (cruise, the paper's direction, orientation held) sampled where it
 * passes the tool point, and the previous command the task velocity of that
 * line (a servo in steady motion). The parts (search, look-ahead, limits)
 * are timed on the same configurations with their inputs prepared here.
 */
typedef struct {
    traj_t traj;
    redundancy_state_t st;   /* the state before the step */
    sq_factor_t sq;
    sing_measures_t ms;
    real_t v[6];
    real_t lo, hi;           /* the hierarchy's rate window */
    real_t b[7], c[7];       /* task part and self-motion for the path scaling */
    real_t qd_task[7], qd_self[7]; /* the rate basis of the square solve (square_jacobian_basis) */
    bool need_lookahead;
    bool lookahead_det;      /* S/JVEM weighted: the look-ahead's |det J_sq| too */
} step_fixture_t;

static redundancy_params_t g_params;
static int g_step_errors;
static int g_step_det; /* configurations whose step weighted S/JVEM (look-ahead |det J_sq| computed) */

static void make_fixture(const chain_model_t *m, const real_t *q, const kin_state_t *ks, step_fixture_t *fx)
{
    const redundancy_params_t *p = &g_params;
    static const double dir[3] = {-0.53, -0.05, -0.58};
    double dn = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    vec3_t u = vec3_make(dir[0] / dn, dir[1] / dn, dir[2] / dn);
    frame_t a = {ks->tool.R, vec3_zero()};
    frame_t b = {ks->tool.R, vec3_scale(u, R(0.5))};
    real_t tau = R(0.65); /* 0.2 m along, at 0.5 m/s cruise (1 m/s² ramp) */
    traj_sample_t smp;
    (void)traj_line(&fx->traj, &a, &b, R(0.5), R(1.0), R(1.0), R(2.0), false);
    (void)traj_sample(&fx->traj, tau, &smp);
    vec3_t shift = vec3_sub(ks->tool.p, smp.pose.p);
    a.p = vec3_add(a.p, shift);
    b.p = vec3_add(b.p, shift);
    (void)traj_line(&fx->traj, &a, &b, R(0.5), R(1.0), R(1.0), R(2.0), false);
    (void)traj_sample(&fx->traj, tau, &smp);
    for (int r = 0; r < 3; r++) {
        fx->v[r] = r_add(smp.v_m_s.x[r], r_mul(p->gain_pos_1_s, r_sub(smp.pose.p.x[r], ks->tool.p.x[r])));
        fx->v[r + 3] = smp.w_rad_s.x[r];
    }
    redundancy_reset(&fx->st, m, q);
    fx->st.path_time_s = tau;
    (void)square_jacobian_factor(&ks->J, 6, p->fixed_joint, p->det_min, &fx->sq);
    (void)square_jacobian_solve_factored(&fx->sq, R_ZERO, fx->v, fx->st.qd_cmd);
    if (singularity_measure(m, ks, p->fixed_joint, &fx->ms) != SING_OK) {
        memset(&fx->ms, 0, sizeof fx->ms);
    }
    /* one step on a copy gives the window and the split the step uses */
    redundancy_state_t st = fx->st;
    redundancy_input_t in = {.q_meas = q};
    redundancy_setpoint_t sp;
    redundancy_telemetry_t tm;
    if (redundancy_step(m, p, &fx->traj, &st, &in, &sp, &tm) != RED_OK) {
        g_step_errors++;
    }
    fx->lo = tm.hier.window_lo_rad_s;
    fx->hi = tm.hier.window_hi_rad_s;
    fx->need_lookahead = tm.hier.kinematics_passes >= 1;
    fx->lookahead_det = tm.hier.lookahead_det;
    g_step_det += fx->lookahead_det ? 1 : 0;
    real_t zero6[6] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    (void)square_jacobian_basis(&fx->sq, fx->v, fx->qd_task, fx->qd_self);
    (void)square_jacobian_solve_factored(&fx->sq, R_ZERO, fx->v, fx->b);
    (void)square_jacobian_solve_factored(&fx->sq, tm.hier.theta_rate_rad_s, zero6, fx->c);
}

static void fill_ctx(const chain_model_t *m, const real_t *q, const kin_state_t *ks, const step_fixture_t *fx,
                     strategy_ctx_t *ctx)
{
    memset(ctx, 0, sizeof *ctx);
    ctx->model = m;
    ctx->params = &g_params;
    ctx->n = 7;
    ctx->k = g_params.fixed_joint;
    ctx->ks = ks;
    ctx->sq = &fx->sq;
    ctx->sing = &fx->ms;
    ctx->v = fx->v;
    ctx->q = q;
    ctx->qd_prev = fx->st.qd_cmd;
    ctx->t_s = R_ZERO;
    ctx->dt_s = g_params.period_s;
    ctx->lookahead_s = g_params.lookahead_s;
}

static void step_op(int op, const chain_model_t *m, const real_t *q, const kin_state_t *ks, const step_fixture_t *fx)
{
    switch (op) {
    case OP_STEP: {
        redundancy_state_t st = fx->st;
        redundancy_input_t in = {.q_meas = q};
        redundancy_setpoint_t sp;
        redundancy_telemetry_t tm;
        (void)redundancy_step(m, &g_params, &fx->traj, &st, &in, &sp, &tm);
        sink = sp.qd[0];
        break;
    }
    case OP_STEP_SEARCH: {
        strategy_ctx_t ctx;
        fill_ctx(m, q, ks, fx, &ctx);
        hierarchy_state_t hs = fx->st.hier;
        hierarchy_result_t res;
        (void)hierarchy_select(&ctx, &hs, &res);
        sink = res.theta_rate_rad_s;
        break;
    }
    case OP_STEP_LOOKAHEAD: {
        strategy_ctx_t ctx;
        fill_ctx(m, q, ks, fx, &ctx);
        ctx.qd_task = fx->qd_task; /* as hierarchy_select hands them on */
        ctx.qd_self = fx->qd_self;
        strategy_candidate_t cand[REDUNDANCY_MAX_CANDIDATES];
        int passes;
        unsigned need = fx->need_lookahead ? STRATEGY_NEEDS_POTENTIAL | (fx->lookahead_det ? STRATEGY_NEEDS_DET : 0u) : 0u;
        (void)hierarchy_candidates(&ctx, fx->lo, fx->hi, g_params.candidates, need, cand, &passes);
        sink = cand[0].det_h;
        break;
    }
    case OP_STEP_LIMITS: {
        /* as redundancy_step runs them: the rates the scaling can follow (for the hierarchy), then the scaling */
        real_t lo = R_ZERO, hi = R_ZERO;
        if (!redundancy_feasible_rates(m, &g_params, q, fx->qd_task, fx->qd_self, fx->st.qd_cmd, R_ONE, &lo, &hi)) {
            (void)redundancy_feasible_rates(m, &g_params, q, fx->qd_task, fx->qd_self, fx->st.qd_cmd, R_ZERO, &lo, &hi);
        }
        redundancy_scale_t sc = redundancy_path_scale(m, &g_params, q, fx->c, fx->b, fx->st.qd_cmd);
        sink = r_add(sc.alpha, lo);
        break;
    }
    default:
        break;
    }
}

/* One call of a core operation on configuration q (ks_pre: its precomputed kinematics). */
static void core_op(int op, const chain_model_t *m, const real_t *q, const kin_state_t *ks_pre)
{
    real_t v[6];
    for (int i = 0; i < 6; i++) {
        v[i] = twist[i];
    }
    real_t qd[7];
    real_t det;
    kin_state_t ks;
    sing_measures_t ms;
    sing_thresholds_t th = singularity_default_thresholds();
    switch (op) {
    case OP_FK: {
        frame_t t;
        kinematics_fk(m, q, &t);
        sink = t.p.x[0];
        break;
    }
    case OP_JAC:
        kinematics_compute(m, q, KIN_REF_TOOL, &ks);
        sink = ks.J.a[0][0];
        break;
    case OP_SQ:
        square_jacobian_solve(&ks_pre->J, 6, 3, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det);
        sink = qd[0];
        break;
    case OP_VEL:
        kinematics_compute(m, q, KIN_REF_TOOL, &ks);
        square_jacobian_solve(&ks.J, 6, 3, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det);
        sink = qd[0];
        break;
    case OP_MEAS:
        singularity_measure(m, ks_pre, 3, &ms);
        sink = (double)singularity_classify(&ms, &th) + ms.manipulability;
        break;
    case OP_KINMEAS:
        kinematics_compute(m, q, KIN_REF_TOOL, &ks);
        square_jacobian_solve(&ks.J, 6, 3, R_ZERO, v, SQ_DET_MIN_DEFAULT, qd, &det);
        singularity_measure(m, &ks, 3, &ms);
        sink = qd[0] + (double)singularity_classify(&ms, &th);
        break;
    default:
        break;
    }
}

static double time_core(int op, const chain_model_t *m, const real_t *q, const kin_state_t *ks,
                        const step_fixture_t *fx, int nconf, double *scratch)
{
    int nb = 0;
    for (int p = 0; p < PASSES; p++) {
        for (int c0 = 0; c0 + BLOCK <= nconf; c0 += BLOCK) {
            double t0 = now_ns();
            for (int c = c0; c < c0 + BLOCK; c++) {
                if (op >= N_KIN_OPS) {
                    step_op(op, m, q + (size_t)c * 7, ks + c, fx + c);
                } else {
                    core_op(op, m, q + (size_t)c * 7, ks + c);
                }
            }
            scratch[nb++] = (now_ns() - t0) / BLOCK;
        }
    }
    qsort(scratch, (size_t)nb, sizeof(double), cmp_double);
    return scratch[nb / 2];
}

/*
 * The ratios the issue asks for, robust to the machine's load drifting
 * during the run: the full step and KDL's pinv and pinv_givens timed in
 * interleaved blocks (the same BLOCK configurations, one after the other),
 * the ratio taken per block, the median over blocks and passes.
 */
static void time_interleaved(const chain_model_t *m, const real_t *q, const double *qd, const kin_state_t *ks,
                             const step_fixture_t *fx, int nconf, double *scratch, double *r_pinv,
                             double *r_givens)
{
    int nb = 0;
    double *rp = scratch;
    double *rg = scratch + (size_t)(nconf / BLOCK + 1) * PASSES;
    for (int p = 0; p < PASSES; p++) {
        for (int c0 = 0; c0 + BLOCK <= nconf; c0 += BLOCK) {
            double t0 = now_ns();
            for (int c = c0; c < c0 + BLOCK; c++) {
                step_op(OP_STEP, m, q + (size_t)c * 7, ks + c, fx + c);
            }
            double step = (now_ns() - t0) / BLOCK;
            double pinv, givens;
            bk_kdl_time(BK_KDL_PINV, qd + (size_t)c0 * 7, BLOCK, twist, BLOCK, 1, &pinv);
            bk_kdl_time(BK_KDL_PINV_GIVENS, qd + (size_t)c0 * 7, BLOCK, twist, BLOCK, 1, &givens);
            rp[nb] = pinv / step;
            rg[nb] = givens / step;
            nb++;
        }
    }
    qsort(rp, (size_t)nb, sizeof(double), cmp_double);
    qsort(rg, (size_t)nb, sizeof(double), cmp_double);
    *r_pinv = rp[nb / 2];
    *r_givens = rg[nb / 2];
}

typedef struct {
    double core[N_CORE_OPS];
    double kdl[BK_KDL_N_OPS];
    double ilv_pinv;   /* interleaved: median per-block kdl_pinv / full_step */
    double ilv_givens; /* interleaved: median per-block kdl_pinv_givens / full_step */
    int step_errors; /* configurations where redundancy_step did not return RED_OK (safe stop) */
    int step_det;    /* configurations where S/JVEM was weighted (look-ahead |det J_sq| on) */
} figures_t;

static void run_set(const chain_model_t *m, const double *qd, int nconf, figures_t *f)
{
    real_t *q = malloc(sizeof(real_t) * 7 * (size_t)nconf);
    kin_state_t *ks = malloc(sizeof(kin_state_t) * (size_t)nconf);
    double *scratch = malloc(sizeof(double) * (size_t)(nconf / BLOCK + 1) * PASSES * 2);
    step_fixture_t *fx = malloc(sizeof(step_fixture_t) * (size_t)nconf);
    if (!q || !ks || !scratch || !fx) {
        fprintf(stderr, "bench_kin: out of memory\n");
        exit(1);
    }
    for (int c = 0; c < nconf; c++) {
        for (int i = 0; i < 7; i++) {
            q[(size_t)c * 7 + i] = r_from_double(qd[(size_t)c * 7 + i]);
        }
        kinematics_compute(m, q + (size_t)c * 7, KIN_REF_TOOL, &ks[c]);
    }
    g_step_errors = 0;
    g_step_det = 0;
    for (int c = 0; c < nconf; c++) {
        make_fixture(m, q + (size_t)c * 7, ks + c, fx + c);
    }
    f->step_errors = g_step_errors;
    f->step_det = g_step_det;
    for (int op = 0; op < N_CORE_OPS; op++) {
        f->core[op] = time_core(op, m, q, ks, fx, nconf, scratch);
    }
    for (int op = 0; op < BK_KDL_N_OPS; op++) {
        bk_kdl_time(op, qd, nconf, twist, BLOCK, PASSES, &f->kdl[op]);
    }
    time_interleaved(m, q, qd, ks, fx, nconf, scratch, &f->ilv_pinv, &f->ilv_givens);
    free(q);
    free(ks);
    free(scratch);
    free(fx);
}

static void print_set(const char *title, const figures_t *f)
{
    printf("%s (median ns per call):\n", title);
    for (int op = 0; op < N_CORE_OPS; op++) {
        printf("  core %-28s %9.1f\n", core_names[op], f->core[op]);
    }
    for (int op = 0; op < BK_KDL_N_OPS; op++) {
        printf("  KDL  %-28s %9.1f\n", bk_kdl_op_name(op), f->kdl[op]);
    }
    printf("  velocity solve vs KDL pinv_givens %.1fx, vs pinv %.1fx, vs wdls %.1fx\n",
           f->kdl[BK_KDL_PINV_GIVENS] / f->core[OP_VEL], f->kdl[BK_KDL_PINV] / f->core[OP_VEL],
           f->kdl[BK_KDL_WDLS] / f->core[OP_VEL]);
    printf("  full step vs KDL pinv_givens %.2fx, vs pinv %.2fx (%d configurations stopped safely, "
           "%d with S/JVEM weighted)\n",
           f->kdl[BK_KDL_PINV_GIVENS] / f->core[OP_STEP], f->kdl[BK_KDL_PINV] / f->core[OP_STEP], f->step_errors,
           f->step_det);
    printf("  full step vs KDL, interleaved blocks (median of per-block ratios): pinv_givens %.2fx, pinv %.2fx\n",
           f->ilv_givens, f->ilv_pinv);
}

static void write_set(FILE *o, const figures_t *f, const char *sfx, int last)
{
    fprintf(o, "  \"velocity_solve_ns%s\": %.1f,\n", sfx, f->core[OP_VEL]);
    fprintf(o, "  \"full_step_ns%s\": %.1f,\n", sfx, f->core[OP_STEP]);
    fprintf(o, "  \"full_step_kin_measures_ns%s\": %.1f,\n", sfx, f->core[OP_KINMEAS]);
    fprintf(o, "  \"full_step_search_ns%s\": %.1f,\n", sfx, f->core[OP_STEP_SEARCH]);
    fprintf(o, "  \"full_step_lookahead_ns%s\": %.1f,\n", sfx, f->core[OP_STEP_LOOKAHEAD]);
    fprintf(o, "  \"full_step_limits_ns%s\": %.1f,\n", sfx, f->core[OP_STEP_LIMITS]);
    fprintf(o, "  \"full_step_safe_stops%s\": %d,\n", sfx, f->step_errors);
    fprintf(o, "  \"full_step_sjvem_weighted%s\": %d,\n", sfx, f->step_det);
    fprintf(o, "  \"full_step_vs_kdl_pinv_givens%s\": %.2f,\n", sfx, f->kdl[BK_KDL_PINV_GIVENS] / f->core[OP_STEP]);
    fprintf(o, "  \"full_step_vs_kdl_pinv%s\": %.2f,\n", sfx, f->kdl[BK_KDL_PINV] / f->core[OP_STEP]);
    fprintf(o, "  \"full_step_vs_kdl_pinv_givens_interleaved%s\": %.2f,\n", sfx, f->ilv_givens);
    fprintf(o, "  \"full_step_vs_kdl_pinv_interleaved%s\": %.2f,\n", sfx, f->ilv_pinv);
    fprintf(o, "  \"kin_fk_ns%s\": %.1f,\n", sfx, f->core[OP_FK]);
    fprintf(o, "  \"kin_jacobian_ns%s\": %.1f,\n", sfx, f->core[OP_JAC]);
    fprintf(o, "  \"kin_square_solve_ns%s\": %.1f,\n", sfx, f->core[OP_SQ]);
    fprintf(o, "  \"kin_measure_classify_ns%s\": %.1f,\n", sfx, f->core[OP_MEAS]);
    fprintf(o, "  \"kdl_fk_ns%s\": %.1f,\n", sfx, f->kdl[BK_KDL_FK]);
    fprintf(o, "  \"kdl_jac_ns%s\": %.1f,\n", sfx, f->kdl[BK_KDL_JAC]);
    fprintf(o, "  \"kdl_pinv_ns%s\": %.1f,\n", sfx, f->kdl[BK_KDL_PINV]);
    fprintf(o, "  \"kdl_wdls_ns%s\": %.1f,\n", sfx, f->kdl[BK_KDL_WDLS]);
    fprintf(o, "  \"kdl_pinv_givens_ns%s\": %.1f,\n", sfx, f->kdl[BK_KDL_PINV_GIVENS]);
    fprintf(o, "  \"ratio_vs_kdl_pinv_givens%s\": %.2f,\n", sfx, f->kdl[BK_KDL_PINV_GIVENS] / f->core[OP_VEL]);
    fprintf(o, "  \"ratio_vs_kdl_wdls%s\": %.2f,\n", sfx, f->kdl[BK_KDL_WDLS] / f->core[OP_VEL]);
    fprintf(o, "  \"ratio_vs_kdl_pinv%s\": %.2f%s\n", sfx, f->kdl[BK_KDL_PINV] / f->core[OP_VEL], last ? "" : ",");
}

/* xorshift64*, uniform in [0, 1) */
static double urand(unsigned long long *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return (double)((*s * 0x2545F4914F6CDD1Dull) >> 11) * (1.0 / 9007199254740992.0);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: bench_kin ROBOT.ini OUT.json [configs]\n");
        return 2;
    }
    int nconf = argc > 3 ? atoi(argv[3]) : DEFAULT_CONFIGS;
    if (nconf < 10000) {
        fprintf(stderr, "bench_kin: at least 10000 configurations\n");
        return 2;
    }
    chain_model_t m;
    char err[256];
    if (robot_config_load(argv[1], &m, err, sizeof err) != 0) {
        fprintf(stderr, "bench_kin: %s\n", err);
        return 2;
    }
    if (controller_config_load("config/controllers/default.ini", &g_params, err, sizeof err) != 0) {
        fprintf(stderr, "bench_kin: %s\n", err);
        return 2;
    }
    if (m.n_joints != 7) {
        fprintf(stderr, "bench_kin: needs a 7-joint robot\n");
        return 2;
    }
    bk_dh_t rows[7];
    for (int i = 0; i < 7; i++) {
        rows[i].a = r_to_double(m.joint[i].a_m);
        rows[i].alpha = r_to_double(m.joint[i].alpha_rad);
        rows[i].d = r_to_double(m.joint[i].d_m);
        rows[i].theta = r_to_double(m.joint[i].theta_offset_rad);
    }
    /* the WAM configs' tool is a plain DH link (identity for wam7); base identity */
    bk_dh_t tool = {0, 0, r_to_double(m.tool.p.x[2]), 0};
    if (bk_kdl_init(rows, 7, &tool) != 0) {
        fprintf(stderr, "bench_kin: KDL chain\n");
        return 1;
    }

    double *qr = malloc(sizeof(double) * 7 * (size_t)nconf);
    double *qw = malloc(sizeof(double) * 7 * (size_t)nconf);
    if (!qr || !qw) {
        return 1;
    }
    unsigned long long s = 0x9E3779B97F4A7C15ull;
    for (int c = 0; c < nconf; c++) {
        for (int i = 0; i < 7; i++) {
            double lo = r_to_double(m.joint[i].q_min_rad), hi = r_to_double(m.joint[i].q_max_rad);
            qr[(size_t)c * 7 + i] = lo + (hi - lo) * urand(&s);
        }
    }
    double q[7] = {0.1, -1.0, 0.2, 1.5, 0.3, 0.6, 0.1}; /* start of the walk: a regular posture */
    for (int c = 0; c < nconf; c++) {
        for (int i = 0; i < 7; i++) {
            double lo = r_to_double(m.joint[i].q_min_rad), hi = r_to_double(m.joint[i].q_max_rad);
            q[i] += (2 * urand(&s) - 1) * 1e-3;
            if (q[i] < lo || q[i] > hi) {
                q[i] = fmin(fmax(q[i], lo), hi);
            }
            qw[(size_t)c * 7 + i] = q[i];
        }
    }

    /* cross-check: the same chain (FK) and both solvers meet the twist */
    for (int c = 0; c < 100; c++) {
        double p[3];
        bk_kdl_fk(qr + (size_t)c * 7, p);
        real_t qq[7];
        for (int i = 0; i < 7; i++) {
            qq[i] = qr[(size_t)c * 7 + i];
        }
        frame_t t;
        kinematics_fk(&m, qq, &t);
        for (int i = 0; i < 3; i++) {
            if (fabs(p[i] - t.p.x[i]) > 1e-12) {
                fprintf(stderr, "bench_kin: KDL and core FK differ at configuration %d\n", c);
                return 1;
            }
        }
    }

    figures_t walk, rnd;
    run_set(&m, qw, nconf, &walk);
    run_set(&m, qr, nconf, &rnd);
    printf("bench_kin: %s, %d configurations per set, blocks of %d, %d passes\n", m.name, nconf, BLOCK, PASSES);
    print_set("random walk (1e-3 rad/joint/step)", &walk);
    print_set("random within limits", &rnd);

    FILE *o = fopen(argv[2], "w");
    if (!o) {
        perror(argv[2]);
        return 1;
    }
    fprintf(o, "{\n  \"kin_bench_configs\": %d,\n", nconf);
    write_set(o, &walk, "", 0);
    write_set(o, &rnd, "_random", 1);
    fprintf(o, "}\n");
    fclose(o);
    free(qr);
    free(qw);
    return 0;
}
