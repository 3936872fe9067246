/* Each strategy on a constructed situation, through the full cycle
 * (redundancy_step: hierarchy search + square solve + path scaling), with
 * perfect joint integration (measured = commanded):
 *   MJAC     joint 1 near its limit → the self-motion moves it towards mid-range;
 *   FCC/OA   a torque spike on joint 3 → takes over and yields (moves the
 *            redundant joint with the contact); an obstacle under the elbow
 *            → the elbow moves away from it;
 *   S/JVEM   the 7-DOF WAM approaching a square-Jacobian singularity on a
 *            line: with θ3 held the joint rates would exceed their limits,
 *            with S/JVEM every |θ̇_i| stays under its limit;
 *   IEO      holding a pose, the self-motion lowers the potential energy;
 *   explicit θ3 follows the sine of Policy 2;
 *   escape   near a wrist singularity, the self-motion raises w.
 * The tool pose is held throughout (0.1 mm; fixed point 0.2 mm). */
#include "test_support.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynamics.h"
#include "redundancy.h"
#include "strategy/strategy.h"

#define POSE_TOL TOL(1e-4, 1e-4, 2e-4)

typedef struct {
    double q3_start, q3_end;
    double max_ratio;     /* max_i |q̇_i|/q̇max_i commanded */
    double max_nominal;   /* max of the hierarchy's nominal ratio (θ̇3 unchanged, before scaling) */
    double min_scale;
    double max_pose_err;
    int fired[16];        /* cycles each rule fired */
    int active[STRATEGY_MAX];
    int fails;
    double t_end;
} srun_t;

typedef void (*input_fn)(const chain_model_t *m, const real_t *q, double t, redundancy_input_t *in, void *user);

static srun_t run(const chain_model_t *m, const redundancy_params_t *p, const traj_t *tr, const real_t *q0,
                  double seconds, input_fn fn, void *user, redundancy_state_t *st)
{
    srun_t r;
    memset(&r, 0, sizeof r);
    r.min_scale = 1;
    redundancy_reset(st, m, q0);
    r.q3_start = r_to_double(q0[2]);
    int steps = (int)(seconds / r_to_double(p->period_s) + 0.5);
    for (int k = 0; k < steps; k++) {
        real_t qm[CHAIN_MAX_JOINTS];
        memcpy(qm, st->q_cmd, sizeof qm);
        redundancy_input_t in = {.q_meas = qm};
        if (fn != NULL) {
            fn(m, qm, r_to_double(st->t_s), &in, user);
        }
        redundancy_setpoint_t sp;
        redundancy_telemetry_t tm;
        if (redundancy_step(m, p, tr, st, &in, &sp, &tm) != RED_OK) {
            r.fails++;
            continue;
        }
        r.fired[tm.hier.rule]++;
        r.active[tm.hier.active]++;
        r.max_ratio = fmax(r.max_ratio, r_to_double(strategy_max_velocity_ratio(m, sp.qd)));
        r.max_nominal = fmax(r.max_nominal, r_to_double(tm.hier.velocity_ratio));
        r.min_scale = fmin(r.min_scale, r_to_double(tm.path_scale));
        r.max_pose_err = fmax(r.max_pose_err, r_to_double(tm.pos_error_m));
    }
    r.q3_end = r_to_double(st->q_cmd[2]);
    r.t_end = r_to_double(st->t_s);
    return r;
}

static redundancy_state_t g_st;
static const real_t Q_REG[7] = {R_INIT(0.3), R_INIT(0.6), R_INIT(0.0), R_INIT(1.6), R_INIT(-0.3), R_INIT(0.7), R_INIT(0.2)};

static void setup(chain_model_t *m, redundancy_params_t *p, const real_t *q, traj_t *hold)
{
    ts_load_robot("wam7", m);
    redundancy_params_default(p);
    frame_t f;
    assert_int_equal(kinematics_fk(m, q, &f), KIN_OK);
    assert_int_equal(traj_hold(hold, &f, R(100.0)), TRAJ_OK);
}

static double liegeois(const chain_model_t *m, const real_t *q)
{
    double h = 0;
    for (int i = 0; i < m->n_joints; i++) {
        double lo = r_to_double(m->joint[i].q_min_rad), hi = r_to_double(m->joint[i].q_max_rad);
        double x = (r_to_double(q[i]) - 0.5 * (lo + hi)) / (hi - lo);
        h += x * x;
    }
    return h / (2.0 * m->n_joints);
}

static void test_mjac_leaves_the_limit(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t hold;
    real_t q0[7];
    memcpy(q0, Q_REG, sizeof q0);
    /* joint 1 0.15 rad from its 2.6 rad stop, inside the 0.3 rad MJAC margin (joint 3 itself near its
     * stop would not do: there the square Jacobian's determinant is under the S/JVEM threshold, which
     * ranks first) */
    q0[0] = R(2.45);
    setup(&m, &p, q0, &hold);
    double h0 = liegeois(&m, q0);
    srun_t r = run(&m, &p, &hold, q0, 1.5, NULL, NULL, &g_st);
    double h1 = liegeois(&m, g_st.q_cmd);
    double q1_end = r_to_double(g_st.q_cmd[0]);
    printf("  MJAC: q1 2.4500 -> %.4f rad (q3 %.4f -> %.4f), Liegeois H %.5f -> %.5f, mjac_limit fired %d cycles "
           "(sjvem_det %d, free %d), pose err %.2e m\n",
           q1_end, r.q3_start, r.q3_end, h0, h1, r.fired[HIER_RULE_MJAC_LIMIT], r.fired[HIER_RULE_SJVEM_DET],
           r.fired[HIER_RULE_FREE], r.max_pose_err);
    assert_int_equal(r.fails, 0);
    assert_true(r.fired[HIER_RULE_MJAC_LIMIT] > 0);
    assert_true(q1_end < 2.45 - 0.05);
    assert_true(h1 < h0);
    assert_true(r.max_pose_err <= POSE_TOL);
}

typedef struct {
    double t_on;
    double tau3;
} torque_input_t;

static void torque_spike(const chain_model_t *m, const real_t *q, double t, redundancy_input_t *in, void *user)
{
    (void)m;
    (void)q;
    static real_t tau[7];
    const torque_input_t *ti = user;
    for (int i = 0; i < 7; i++) {
        tau[i] = R_ZERO;
    }
    tau[2] = t >= ti->t_on ? r_from_double(ti->tau3) : R_ZERO;
    in->tau_ext_nm = tau;
}

static void test_fcc_torque_spike(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t hold;
    setup(&m, &p, Q_REG, &hold);
    /* the free tier held so that only the incident moves joint 3 */
    p.free_strategy = strategy_find("hold");
    torque_input_t ti = {0.2, 6.0}; /* 6 N·m external torque on joint 3 from t = 0.2 s (threshold 3) */
    srun_t r = run(&m, &p, &hold, Q_REG, 0.2, torque_spike, &ti, &g_st);
    double q3_before = r_to_double(g_st.q_cmd[2]);
    assert_int_equal(r.fired[HIER_RULE_FCC_TORQUE], 0);
    r = run(&m, &p, &hold, Q_REG, 0.8, torque_spike, &ti, &g_st);
    int fcc = strategy_find("fcc_oa");
    printf("  FCC/OA torque: q3 %.4f (before the spike) -> %.4f rad, fcc_torque fired %d cycles, fcc_oa active %d, "
           "pose err %.2e m\n",
           q3_before, r.q3_end, r.fired[HIER_RULE_FCC_TORQUE], r.active[fcc], r.max_pose_err);
    assert_int_equal(r.fails, 0);
    assert_true(r.fired[HIER_RULE_FCC_TORQUE] >= 290); /* from 0.2 s to 0.8 s: 300 cycles */
    assert_true(r.active[fcc] >= 290);
    assert_true(r.q3_end > q3_before + 0.1); /* yielded in the torque's direction */
    assert_true(r.max_pose_err <= POSE_TOL);
}

/* Two contacts on joint 3: +6 N·m over [0.1, 0.2) s, then, after the first incident's hold has run out,
 * −4.5 N·m over [0.6, 0.65) s (threshold 3 N·m). */
static void two_contacts(const chain_model_t *m, const real_t *q, double t, redundancy_input_t *in, void *user)
{
    (void)m;
    (void)q;
    (void)user;
    static real_t tau[7];
    for (int i = 0; i < 7; i++) {
        tau[i] = R_ZERO;
    }
    tau[2] = (t >= 0.1 && t < 0.2) ? R(6.0) : ((t >= 0.6 && t < 0.65) ? R(-4.5) : R_ZERO);
    in->tau_ext_nm = tau;
}

typedef struct {
    int fired_on;    /* cycles the torque rule fired with the torque over the threshold */
    int held[2];     /* cycles it fired after the first / the second contact's torque was gone */
    int first_off;   /* first cycle after the first contact the rule did not fire (-1 none) */
    double last_held_t[2];
    double q3_at[4]; /* q3 at the end of the first contact, of its hold, at the second contact's end, of its hold */
} hold_run_t;

static hold_run_t run_two_contacts(const chain_model_t *m, const redundancy_params_t *p, const traj_t *tr)
{
    hold_run_t h;
    memset(&h, 0, sizeof h);
    h.first_off = -1;
    redundancy_reset(&g_st, m, Q_REG);
    int steps = (int)(1.0 / r_to_double(p->period_s) + 0.5);
    double hold_s = r_to_double(p->fcc_torque_hold_s);
    for (int k = 0; k < steps; k++) {
        real_t qm[CHAIN_MAX_JOINTS];
        memcpy(qm, g_st.q_cmd, sizeof qm);
        redundancy_input_t in = {.q_meas = qm};
        double t = r_to_double(g_st.t_s);
        two_contacts(m, qm, t, &in, NULL);
        redundancy_setpoint_t sp;
        redundancy_telemetry_t tm;
        assert_int_equal(redundancy_step(m, p, tr, &g_st, &in, &sp, &tm), RED_OK);
        bool on = tm.hier.rule == HIER_RULE_FCC_TORQUE;
        bool torque = !r_is_zero(in.tau_ext_nm[2]);
        double q3 = r_to_double(g_st.q_cmd[2]);
        h.fired_on += on && torque;
        if (on && !torque) {
            int c = t < 0.6 ? 0 : 1;
            h.held[c]++;
            h.last_held_t[c] = t;
        }
        if (!on && t >= 0.2 && t < 0.6 && h.first_off < 0) {
            h.first_off = k;
        }
        if (t < 0.2) {
            h.q3_at[0] = q3;
        }
        if (t < 0.2 + hold_s) {
            h.q3_at[1] = q3;
        }
        if (t < 0.65) {
            h.q3_at[2] = q3;
        }
        if (t < 0.65 + hold_s) {
            h.q3_at[3] = q3;
        }
    }
    return h;
}

/* FCC/OA's memory of a contact: the torque rule stays on for torque_hold_s after the torque dropped, yielding
 * to the incident's peak torque, then releases; a fresh contact re-arms it with its own torque. */
static void test_fcc_torque_hold(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t hold;
    setup(&m, &p, Q_REG, &hold);
    p.free_strategy = strategy_find("hold"); /* only the incident moves joint 3 */
    double dt = r_to_double(p.period_s);
    double hold_s = r_to_double(p.fcc_torque_hold_s);
    int n_hold = (int)(hold_s / dt + 0.5);
    hold_run_t h = run_two_contacts(&m, &p, &hold);
    printf("  FCC/OA hold %.3f s: fired %d cycles over the threshold, held %d / %d cycles after the contacts "
           "(last %.4f / %.4f s), q3 %.4f -> %.4f (first hold), %.4f -> %.4f rad (second hold)\n",
           hold_s, h.fired_on, h.held[0], h.held[1], h.last_held_t[0], h.last_held_t[1], h.q3_at[0], h.q3_at[1],
           h.q3_at[2], h.q3_at[3]);
    assert_true(n_hold >= 50); /* the default holds (config/controllers/default.ini [fcc_oa] torque_hold_s) */
    assert_true(h.fired_on >= (int)(0.15 / dt) - 2);
    /* on for the hold after each contact, then off (±2 cycles: the fixed build's clock) */
    assert_true(abs(h.held[0] - n_hold) <= 2);
    assert_true(abs(h.held[1] - n_hold) <= 2);
    assert_true(h.last_held_t[0] < 0.2 + hold_s + 2 * dt);
    assert_true(h.last_held_t[1] < 0.65 + hold_s + 2 * dt);
    /* held: the self-motion went on yielding in the contact's direction (+ for the first, − for the second:
     * the fresh contact's memory, not the first's larger peak) */
    assert_true(h.q3_at[1] > h.q3_at[0] + 0.02);
    assert_true(h.q3_at[3] < h.q3_at[2] - 0.02);

    /* the stateless rule (hold 0): off the first cycle without the torque, and no yield after it */
    p.fcc_torque_hold_s = R_ZERO;
    hold_run_t z = run_two_contacts(&m, &p, &hold);
    printf("  FCC/OA hold 0: held %d / %d cycles, q3 %.4f -> %.4f rad after the first contact\n", z.held[0],
           z.held[1], z.q3_at[0], z.q3_at[1]);
    assert_int_equal(z.held[0], 0);
    assert_int_equal(z.held[1], 0);
    assert_true(fabs(z.q3_at[1] - z.q3_at[0]) < h.q3_at[1] - h.q3_at[0] - 0.01);
}

/* The yield's acceleration: while the torque rule is on, the fixed joint's rate window is
 * ±fcc_accel_frac·qdd_max·Δt around the last rate (±fixed_accel_frac·qdd_max·Δt otherwise), and the yield
 * (a cost linear in the rate) takes its edge: a link pressed on an obstacle moves off it as fast as the joint
 * can change its rate. */
static void yield_window(const chain_model_t *m, const redundancy_params_t *p, const traj_t *tr, double *w_free,
                         double *w_on, double *step_on)
{
    redundancy_reset(&g_st, m, Q_REG);
    *w_free = *w_on = *step_on = 0;
    double prev = 0;
    for (int k = 0; k < 100; k++) { /* 0.2 s; the torque (6 N·m on joint 3, threshold 3) from 0.1 s */
        real_t qm[CHAIN_MAX_JOINTS];
        memcpy(qm, g_st.q_cmd, sizeof qm);
        real_t tau[CHAIN_MAX_JOINTS] = {R_ZERO};
        tau[2] = k >= 50 ? R(6.0) : R_ZERO;
        redundancy_input_t in = {.q_meas = qm, .tau_ext_nm = tau};
        redundancy_setpoint_t sp;
        redundancy_telemetry_t tm;
        assert_int_equal(redundancy_step(m, p, tr, &g_st, &in, &sp, &tm), RED_OK);
        double w = r_to_double(r_sub(tm.hier.window_hi_rad_s, tm.hier.window_lo_rad_s));
        double rate = r_to_double(tm.hier.theta_rate_rad_s);
        if (tm.hier.rule == HIER_RULE_FCC_TORQUE) {
            *w_on = fmax(*w_on, w);
            *step_on = fmax(*step_on, fabs(rate - prev));
        } else if (k < 50) {
            *w_free = fmax(*w_free, w);
        }
        prev = rate;
    }
}

static void test_fcc_yield_acceleration(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t hold;
    setup(&m, &p, Q_REG, &hold);
    p.free_strategy = strategy_find("hold");
    double dt = r_to_double(p.period_s), qdd = r_to_double(m.joint[2].qdd_max_rad_s2);
    double fixed = r_to_double(p.fixed_accel_frac), fcc = r_to_double(p.fcc_accel_frac);
    double w_free, w_on, step_on;
    yield_window(&m, &p, &hold, &w_free, &w_on, &step_on);
    printf("  FCC/OA yield: rate window %.4f rad/s in free motion, %.4f with the torque rule on (2 a dt: %.4f / "
           "%.4f), largest rate step %.4f rad/s\n", w_free, w_on, 2 * fixed * qdd * dt, 2 * fcc * qdd * dt, step_on);
    assert_true(fcc > fixed); /* the default (config/controllers/default.ini [fcc_oa] accel_frac) */
    assert_near(w_free, 2 * fixed * qdd * dt, 1e-3);
    assert_near(w_on, 2 * fcc * qdd * dt, 1e-3);
    assert_near(step_on, fcc * qdd * dt, 1e-3);
    /* accel_frac = fixed_accel_frac: the incident accelerates no faster than free motion */
    p.fcc_accel_frac = p.fixed_accel_frac;
    yield_window(&m, &p, &hold, &w_free, &w_on, &step_on);
    assert_near(w_on, 2 * fixed * qdd * dt, 1e-3);
    assert_near(step_on, fixed * qdd * dt, 1e-3);
}

typedef struct {
    vec3_t elbow0;
    vec3_t normal;
    double d0;
    proximity_t prox;
} obstacle_t;

static void obstacle_input(const chain_model_t *m, const real_t *q, double t, redundancy_input_t *in, void *user)
{
    (void)t;
    obstacle_t *ob = user;
    kin_state_t ks;
    assert_int_equal(kinematics_compute(m, q, KIN_REF_TOOL, &ks), KIN_OK);
    vec3_t e = ks.frame[3].p; /* the elbow: origin of DH frame 3 */
    ob->prox.link = 3;
    ob->prox.point_m = e;
    ob->prox.normal = ob->normal;
    ob->prox.distance_m = r_add(r_from_double(ob->d0), vec3_dot(ob->normal, vec3_sub(e, ob->elbow0)));
    in->prox = &ob->prox;
    in->n_prox = 1;
}

static void test_fcc_obstacle(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t hold;
    setup(&m, &p, Q_REG, &hold);
    p.free_strategy = strategy_find("hold");
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, Q_REG, KIN_REF_TOOL, &ks), KIN_OK);
    obstacle_t ob;
    ob.elbow0 = ks.frame[3].p;
    /* the obstacle lies on the side the self-motion can leave: along the elbow's self-motion velocity */
    sq_factor_t f;
    assert_int_equal(square_jacobian_factor(&ks.J, 6, 3, R(1e-9), &f), SQ_OK);
    real_t zero[6] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    real_t dir[7];
    assert_int_equal(square_jacobian_solve_factored(&f, R_ONE, zero, dir), SQ_OK);
    ob.normal = vec3_normalize(strategy_point_velocity(&ks, 3, ks.frame[3].p, dir));
    ob.d0 = 0.03;                                   /* 3 cm, under the 5 cm margin */
    srun_t r = run(&m, &p, &hold, Q_REG, 1.0, obstacle_input, &ob, &g_st);
    assert_int_equal(kinematics_compute(&m, g_st.q_cmd, KIN_REF_TOOL, &ks), KIN_OK);
    double rise = r_to_double(vec3_dot(ob.normal, vec3_sub(ks.frame[3].p, ob.elbow0)));
    printf("  FCC/OA obstacle: elbow distance 0.030 -> %.4f m, q3 %.4f -> %.4f rad, fcc_proximity fired %d, pose err "
           "%.2e m\n",
           0.03 + rise, r.q3_start, r.q3_end, r.fired[HIER_RULE_FCC_PROXIMITY], r.max_pose_err);
    assert_int_equal(r.fails, 0);
    assert_true(r.fired[HIER_RULE_FCC_PROXIMITY] > 0);
    /* moved out to the margin (the fuzzy weight fades within ±band/2 of it) */
    assert_true(0.03 + rise >= r_to_double(p.proximity_margin_m) - 0.5 * r_to_double(p.proximity_band_m));
    assert_true(r.max_pose_err <= POSE_TOL);
}

/* The 7-DOF line of test_redundancy_line.c with the orientation of the seed
 * (0.52, 0.45, 0, 1.7, 0, 0.6, 0): its first 38 % leads joint 3-held into a
 * singularity of the square Jacobian. */
static void sjvem_line(chain_model_t *m, traj_t *tr, real_t *q0, double v)
{
    ts_load_robot("wam7", m);
    m->base.p.x[2] = R(0.346);
    real_t seed[7] = {R(0.52), R(0.45), R(0.0), R(1.7), R(0.0), R(0.6), R(0.0)};
    frame_t fs;
    assert_int_equal(kinematics_fk(m, seed, &fs), KIN_OK);
    frame_t a = {fs.R, vec3_make(R(0.52), R(0.30), R(0.67))};
    frame_t b = {fs.R, vec3_make(R(-0.01), R(0.25), R(0.09))};
    for (int i = 0; i < 3; i++) {
        b.p.x[i] = r_add(a.p.x[i], r_mul(R(0.38), r_sub(b.p.x[i], a.p.x[i])));
    }
    assert_int_equal(redundancy_solve_pose(m, 6, 3, &a, seed, 50, R(1e-6), R(1e-5), q0), RED_OK);
    assert_int_equal(traj_line(tr, &a, &b, r_from_double(v), R(0.5), R(1.0), R(1.0), false), TRAJ_OK);
}

static void test_sjvem_keeps_rates_legal(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t tr;
    real_t q0[7];
    sjvem_line(&m, &tr, q0, 0.1);
    redundancy_params_default(&p);
    double dur = r_to_double(traj_duration(&tr));
    /* θ3 held (Policy 1 everywhere) */
    p.mode = HIER_MODE_GEOMETRIC;
    p.default_policy = strategy_find("hold");
    srun_t h = run(&m, &p, &tr, q0, dur + 0.5, NULL, NULL, &g_st);
    double h_done = r_to_double(g_st.path_time_s);
    /* S/JVEM everywhere */
    p.default_policy = strategy_find("sjvem");
    srun_t s = run(&m, &p, &tr, q0, dur + 0.5, NULL, NULL, &g_st);
    double s_done = r_to_double(g_st.path_time_s);
    printf("  S/JVEM: theta3 held -> max |qd_i|/limit needed %.3f (path scaled to alpha %.3f, %.2f of %.2f s of path "
           "done)\n",
           h.max_nominal, h.min_scale, h_done, dur);
    printf("          S/JVEM   -> max |qd_i|/limit %.3f (needed %.3f), alpha_min %.3f, q3 %.3f -> %.3f rad, path %.2f s "
           "done\n",
           s.max_ratio, s.max_nominal, s.min_scale, s.q3_start, s.q3_end, s_done);
    assert_int_equal(h.fails, 0);
    assert_int_equal(s.fails, 0);
    assert_true(h.max_nominal > 1.5);
    assert_true(s.max_ratio <= 1.0);
    /* what the rate held over one cycle would need stays under the limit too (fixed point: one-cycle
     * rounding blips of the nominal solve near the singular region reach 1.4) */
    assert_true(s.max_nominal < TOL(1.0, 1.0, 1.5));
    assert_true(s.min_scale >= 0.9);
    assert_true(s_done >= dur);
    assert_true(s.max_pose_err <= POSE_TOL);
}

static void test_ieo_lowers_potential(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t hold;
    real_t q0[7];
    memcpy(q0, Q_REG, sizeof q0);
    q0[2] = R(1.0); /* the elbow swung sideways: self-motion can lower it */
    setup(&m, &p, q0, &hold);
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, q0, KIN_REF_TOOL, &ks), KIN_OK);
    double u0 = r_to_double(dynamics_potential_energy(&m, &ks));
    srun_t r = run(&m, &p, &hold, q0, 2.0, NULL, NULL, &g_st);
    assert_int_equal(kinematics_compute(&m, g_st.q_cmd, KIN_REF_TOOL, &ks), KIN_OK);
    double u1 = r_to_double(dynamics_potential_energy(&m, &ks));
    int ieo = strategy_find("ieo");
    printf("  IEO: potential %.4f -> %.4f J, q3 %.4f -> %.4f rad, ieo active %d cycles, pose err %.2e m\n", u0, u1,
           r.q3_start, r.q3_end, r.active[ieo], r.max_pose_err);
    assert_int_equal(r.fails, 0);
    assert_true(r.active[ieo] > 900);
    assert_true(u1 < u0 - 0.05);
    assert_true(r.max_pose_err <= POSE_TOL);
}

static void test_explicit_sine(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t hold;
    setup(&m, &p, Q_REG, &hold);
    p.mode = HIER_MODE_GEOMETRIC;
    p.default_policy = strategy_find("explicit");
    double A = r_to_double(p.explicit_amplitude_rad), f = r_to_double(p.explicit_frequency_hz);
    redundancy_reset(&g_st, &m, Q_REG);
    double err_max = 0, pose = 0;
    int steps = (int)(2.0 / f / 0.002);
    for (int k = 0; k < steps; k++) {
        real_t qm[7];
        memcpy(qm, g_st.q_cmd, sizeof qm);
        redundancy_input_t in = {.q_meas = qm};
        redundancy_setpoint_t sp;
        redundancy_telemetry_t tm;
        assert_int_equal(redundancy_step(&m, &p, &hold, &g_st, &in, &sp, &tm), RED_OK);
        double t = r_to_double(tm.t_s) + 0.002;
        double target = r_to_double(Q_REG[2]) + A * sin(2 * M_PI * f * t);
        if (t > 0.5) { /* after the start transient (rate from rest) */
            err_max = fmax(err_max, fabs(r_to_double(sp.q[2]) - target));
        }
        pose = fmax(pose, r_to_double(tm.pos_error_m));
    }
    printf("  explicit: q3 tracks %.2f*sin(2 pi %.2f t) within %.4f rad over 2 periods, pose err %.2e m\n", A, f,
           err_max, pose);
    assert_true(err_max < 0.1 * A);
    assert_true(pose <= POSE_TOL);
}

static void test_escape_raises_manipulability(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t hold;
    real_t q0[7];
    memcpy(q0, Q_REG, sizeof q0);
    q0[5] = R(0.08); /* near the wrist singularity q6 = 0 (z5 ∥ z7) */
    setup(&m, &p, q0, &hold);
    p.mode = HIER_MODE_GEOMETRIC;
    p.default_policy = strategy_find("escape");
    kin_state_t ks;
    sing_measures_t ms0, ms1;
    assert_int_equal(kinematics_compute(&m, q0, KIN_REF_TOOL, &ks), KIN_OK);
    assert_int_equal(singularity_measure(&m, &ks, 3, &ms0), SING_OK);
    srun_t r = run(&m, &p, &hold, q0, 1.0, NULL, NULL, &g_st);
    assert_int_equal(kinematics_compute(&m, g_st.q_cmd, KIN_REF_TOOL, &ks), KIN_OK);
    assert_int_equal(singularity_measure(&m, &ks, 3, &ms1), SING_OK);
    printf("  escape: w %.5f -> %.5f m^3, |q6| %.3f -> %.3f rad, q3 %.4f -> %.4f rad, pose err %.2e m\n",
           r_to_double(ms0.manipulability), r_to_double(ms1.manipulability), r_to_double(q0[5]),
           fabs(r_to_double(g_st.q_cmd[5])), r.q3_start, r.q3_end, r.max_pose_err);
    assert_int_equal(r.fails, 0);
    assert_true(r_to_double(ms1.manipulability) > r_to_double(ms0.manipulability) + 1e-3);
    assert_true(r.max_pose_err <= POSE_TOL);
}

static void test_table(void **state)
{
    (void)state;
    const char *names[] = {"fcc_oa", "sjvem", "mjac", "ieo", "explicit", "hold", "escape"};
    assert_int_equal(strategy_count, 7);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(strategy_find(names[i]), i);
        assert_non_null(strategy_table[i]->cost);
    }
    assert_int_equal(strategy_find("nope"), -1);
    assert_int_equal(strategy_find(NULL), -1);
}

/* FCC/OA with the obstacle NOT placed along the self-motion by construction: 12 random plane
 * normals at 30-70 deg from the elbow's self-motion velocity (either sign, so the strategy must
 * pick the direction: q3 moves one way for half of them and the other way for the rest). Each
 * run must take the elbow away from the obstacle (distance up by >= 1 cm from 3 cm) with q3
 * moving the way n·v says, the pose held. */
static void test_fcc_obstacle_off_axis(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    traj_t hold;
    setup(&m, &p, Q_REG, &hold);
    p.free_strategy = strategy_find("hold");
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, Q_REG, KIN_REF_TOOL, &ks), KIN_OK);
    sq_factor_t f;
    assert_int_equal(square_jacobian_factor(&ks.J, 6, 3, R(1e-9), &f), SQ_OK);
    real_t zero[6] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    real_t dir[7];
    assert_int_equal(square_jacobian_solve_factored(&f, R_ONE, zero, dir), SQ_OK);
    vec3_t v = strategy_point_velocity(&ks, 3, ks.frame[3].p, dir); /* elbow velocity per rad/s of q3 */
    double vn = r_to_double(vec3_norm(v)), vd[3];
    for (int i = 0; i < 3; i++) {
        vd[i] = r_to_double(v.x[i]) / vn;
    }
    ts_rng_t rng;
    ts_rng_seed(&rng, 19);
    int runs = 0, pos = 0, neg = 0;
    double min_rise = 1e9;
    while (runs < 12) {
        double n[3], nn = 0;
        for (int i = 0; i < 3; i++) {
            n[i] = ts_rng_uniform(&rng, -1.0, 1.0);
            nn += n[i] * n[i];
        }
        nn = sqrt(nn);
        double c = 0;
        for (int i = 0; i < 3; i++) {
            n[i] /= nn;
            c += n[i] * vd[i];
        }
        double ang = acos(fabs(c)) * 180.0 / M_PI;
        if (nn > 1.0 || nn < 0.1 || ang < 30.0 || ang > 70.0) {
            continue;
        }
        obstacle_t ob;
        ob.elbow0 = ks.frame[3].p;
        ob.normal = vec3_make(r_from_double(n[0]), r_from_double(n[1]), r_from_double(n[2]));
        ob.d0 = 0.03;
        srun_t r = run(&m, &p, &hold, Q_REG, 1.5, obstacle_input, &ob, &g_st);
        kin_state_t ke;
        assert_int_equal(kinematics_compute(&m, g_st.q_cmd, KIN_REF_TOOL, &ke), KIN_OK);
        double rise = r_to_double(vec3_dot(ob.normal, vec3_sub(ke.frame[3].p, ob.elbow0)));
        double dq3 = r.q3_end - r.q3_start;
        printf("  off-axis obstacle %2d: %4.1f deg from the self-motion (n.v %+.3f), distance 0.030 -> %.4f m, q3 "
               "%+.4f rad, pose err %.2e m\n",
               runs, ang, c, 0.03 + rise, dq3, r.max_pose_err);
        assert_int_equal(r.fails, 0);
        assert_true(r.fired[HIER_RULE_FCC_PROXIMITY] > 0);
        assert_true(rise >= 0.01);
        assert_true(dq3 * c > 0); /* q3 moved the way that takes the elbow away */
        assert_true(r.max_pose_err <= POSE_TOL);
        min_rise = fmin(min_rise, rise);
        pos += c > 0;
        neg += c < 0;
        runs++;
    }
    printf("  off-axis obstacles: %d with n.v > 0, %d with n.v < 0, least rise %.4f m\n", pos, neg, min_rise);
    assert_true(pos >= 3 && neg >= 3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table),
        cmocka_unit_test(test_mjac_leaves_the_limit),
        cmocka_unit_test(test_fcc_torque_spike),
        cmocka_unit_test(test_fcc_torque_hold),
        cmocka_unit_test(test_fcc_yield_acceleration),
        cmocka_unit_test(test_fcc_obstacle),
        cmocka_unit_test(test_fcc_obstacle_off_axis),
        cmocka_unit_test(test_sjvem_keeps_rates_legal),
        cmocka_unit_test(test_ieo_lowers_potential),
        cmocka_unit_test(test_explicit_sine),
        cmocka_unit_test(test_escape_raises_manipulability),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
