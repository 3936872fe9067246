/* Kinematic-only runs (perfect joint integration: measured = commanded) of
 * Lau & Wai's straight line, (52, 30, 67) → (−1, 25, 9) cm in the base frame
 * whose origin is the mounting plate (shoulder 0.346 m above it):
 *   - 4-DOF WAM, joint 3 fixed (position task, 3×3 square Jacobian of joints
 *     1, 2, 4), at 9.186e-3 m/s and 0.5 m/s: the tool stays on the line;
 *   - 7-DOF WAM (pose task, orientation held), hierarchy active: no joint
 *     exceeds its velocity or position limit; the strategy timeline is printed.
 * Tolerances: 0.1 mm (the bound) in double and float for the closed
 * loop; 0.2 mm in fixed point (Q12.20 steps of 1e-6 m/rad accumulate in the
 * joint set-points, the gain pulls them back each cycle). */
#include "test_support.h"

#include <stdio.h>
#include <string.h>

#include "redundancy.h"
#include "strategy/strategy.h"

#define PLATE_TO_SHOULDER_M 0.346

typedef struct {
    double max_dev_m;    /* largest distance of the tool from the line */
    double max_overrun_m; /* largest excursion past the segment's ends */
    double final_err_m;  /* |tool − end| at the end of the run (full runs) */
    double max_vel_ratio; /* max_i |q̇_i| / q̇max_i */
    double min_pos_margin_rad; /* smallest distance to a position limit */
    double min_scale;
    int cycles;
    double t_run_s; /* controller time the run took */
    int max_solves;
    int fails;
    double max_fixed_move_rad; /* max_k |q_fixed(k) − q_fixed(0)| of the set-points (the pseudo-fixed joint) */
    double max_fixed_rate;     /* max_k |q̇_fixed(k)| of the set-points (rad/s) */
} run_t;

static frame_t pose_at(double x, double y, double z, const mat3_t *r)
{
    frame_t f;
    f.R = *r;
    f.p = vec3_make(r_from_double(x), r_from_double(y), r_from_double(z));
    return f;
}

static vec3_t tool_of(const chain_model_t *m, const real_t *q)
{
    frame_t t;
    assert_int_equal(kinematics_fk(m, q, &t), KIN_OK);
    return t.p;
}

/* Runs the line for window_s of motion (0: to the end plus 0.2 s). */
static run_t run_line(const chain_model_t *m, const redundancy_params_t *p, const frame_t *from, const frame_t *to,
                      double speed, double accel, double window_s, const real_t *q0, bool timeline)
{
    traj_t tr;
    assert_int_equal(traj_line(&tr, from, to, r_from_double(speed), r_from_double(accel), R(1.0), R(2.0),
                               p->task_dim == 3),
                     TRAJ_OK);
    double dur = r_to_double(traj_duration(&tr));
    double t_end = window_s > 0 ? window_s : dur + 0.2;
    double dt = r_to_double(p->period_s);
    /* full runs go on until the (possibly slowed) path is done, within 4x its nominal time */
    int steps = (int)((window_s > 0 ? t_end : 4.0 * t_end + 2.0) / dt + 0.5);
    int tail = 0;
    static redundancy_state_t st;
    redundancy_reset(&st, m, q0);
    run_t r = {0, 0, 0, 0, 1e9, 1, 0, 0, 0, 0, 0, 0};
    double p0[3], u[3], len = 0;
    for (int i = 0; i < 3; i++) {
        p0[i] = r_to_double(from->p.x[i]);
        u[i] = r_to_double(to->p.x[i]) - p0[i];
        len += u[i] * u[i];
    }
    len = sqrt(len);
    for (int i = 0; i < 3; i++) {
        u[i] /= len;
    }
    int last_rule = -1, last_active = -1, printed = 0;
    for (int s = 0; s < steps && tail < 100; s++) {
        if (window_s <= 0 && r_to_double(st.path_time_s) >= dur) {
            tail++;
        }
        redundancy_input_t in = {.q_meas = st.q_cmd};
        real_t qm[CHAIN_MAX_JOINTS];
        memcpy(qm, st.q_cmd, sizeof qm);
        in.q_meas = qm;
        redundancy_setpoint_t sp;
        redundancy_telemetry_t tm;
        redundancy_error_t e = redundancy_step(m, p, &tr, &st, &in, &sp, &tm);
        if (e != RED_OK) {
            if (r.fails == 0) {
                printf("    t=%7.3f s  first failure: %s (det %.3g, w %.3g)\n", r_to_double(tm.t_s),
                       redundancy_strerror(e), r_to_double(tm.det_square), r_to_double(tm.manipulability));
            }
            r.fails++;
            continue;
        }
        r.cycles++;
        if (tm.hier.solves > r.max_solves) {
            r.max_solves = tm.hier.solves;
        }
        r.min_scale = fmin(r.min_scale, r_to_double(tm.path_scale));
        {
            int fj = p->fixed_joint - 1;
            r.max_fixed_move_rad = fmax(r.max_fixed_move_rad, fabs(r_to_double(sp.q[fj]) - r_to_double(q0[fj])));
            r.max_fixed_rate = fmax(r.max_fixed_rate, fabs(r_to_double(sp.qd[fj])));
        }
        vec3_t tp = tool_of(m, sp.q);
        double d[3], along = 0, dev = 0;
        for (int i = 0; i < 3; i++) {
            d[i] = r_to_double(tp.x[i]) - p0[i];
            along += d[i] * u[i];
        }
        for (int i = 0; i < 3; i++) {
            double perp = d[i] - along * u[i];
            dev += perp * perp;
        }
        r.max_dev_m = fmax(r.max_dev_m, sqrt(dev));
        r.max_overrun_m = fmax(r.max_overrun_m, fmax(-along, along - len));
        for (int i = 0; i < m->n_joints; i++) {
            double ratio = fabs(r_to_double(sp.qd[i])) / r_to_double(m->joint[i].qd_max_rad_s);
            r.max_vel_ratio = fmax(r.max_vel_ratio, ratio);
            double q = r_to_double(sp.q[i]);
            double margin = fmin(q - r_to_double(m->joint[i].q_min_rad), r_to_double(m->joint[i].q_max_rad) - q);
            r.min_pos_margin_rad = fmin(r.min_pos_margin_rad, margin);
        }
        bool scale_event = timeline && r_to_double(tm.path_scale) < 0.5 && s % 100 == 0;
        if (timeline && printed < 40 &&
            ((int)tm.hier.rule != last_rule || tm.hier.active != last_active || scale_event)) {
            printed++;
            printf("    t=%7.3f s  rule=%-14s active=%-8s w=%.2f  theta_pre=%+.4f rad  v_ratio=%.2f det=%.4f "
                   "w_manip=%.4f alpha=%.3f\n",
                   r_to_double(tm.t_s), hierarchy_rule_name(tm.hier.rule), strategy_table[tm.hier.active]->name,
                   r_to_double(tm.hier.weight[tm.hier.active]), r_to_double(tm.theta_pre_rad),
                   r_to_double(tm.hier.velocity_ratio), r_to_double(tm.hier.det_square),
                   r_to_double(tm.manipulability), r_to_double(tm.path_scale));
            if (scale_event) {
                printf("      (alpha set by joint %d, reason %d; window %.4f..%.4f rad/s, chosen %.4f, q =",
                       tm.scale_joint, (int)tm.scale_reason, r_to_double(tm.hier.window_lo_rad_s),
                       r_to_double(tm.hier.window_hi_rad_s), r_to_double(tm.hier.theta_rate_rad_s));
                for (int i = 0; i < m->n_joints; i++) {
                    printf(" %.3f", r_to_double(sp.q[i]));
                }
                printf(")\n");
            }
            last_rule = (int)tm.hier.rule;
            last_active = tm.hier.active;
        }
    }
    r.t_run_s = r_to_double(st.t_s);
    vec3_t tp = tool_of(m, st.q_cmd);
    double fe = 0;
    for (int i = 0; i < 3; i++) {
        double x = r_to_double(tp.x[i]) - r_to_double(to->p.x[i]);
        fe += x * x;
    }
    r.final_err_m = sqrt(fe);
    return r;
}

/* "θ3 never moved": |Δθ3| and |θ̇3| of every set-point within rounding of 0 */
#define THETA3_TOL TOL(1e-12, 1e-7, 1e-6)

static void wam4_setup(chain_model_t *m, redundancy_params_t *p, real_t *q0, frame_t *from, frame_t *to)
{
    ts_load_robot("wam4", m);
    m->base.p.x[2] = r_from_double(PLATE_TO_SHOULDER_M);
    redundancy_params_default(p);
    p->task_dim = 3;
    p->fixed_joint = 3;
    /* joint 3 fixed, as in the paper's experiment: Policy 1 everywhere */
    p->mode = HIER_MODE_GEOMETRIC;
    p->n_regions = 0;
    p->default_policy = strategy_find("hold");
    mat3_t I = mat3_identity();
    *from = pose_at(0.52, 0.30, 0.67, &I);
    *to = pose_at(-0.01, 0.25, 0.09, &I);
    real_t seed[4] = {R(0.52), R(0.3), R(0.0), R(1.2)};
    assert_int_equal(redundancy_solve_pose(m, 3, 3, from, seed, 50, R(1e-6), R(1.0), q0), RED_OK);
}

static void report(const char *name, const run_t *r)
{
    printf("  %-34s cycles=%6d dev_max=%.4f mm overrun=%.4f mm final=%.4f mm v_ratio_max=%.3f "
           "alpha_min=%.3f solves/cycle=%d fails=%d run=%.2f s\n",
           name, r->cycles, r->max_dev_m * 1e3, r->max_overrun_m * 1e3, r->final_err_m * 1e3, r->max_vel_ratio,
           r->min_scale, r->max_solves, r->fails, r->t_run_s);
}

static void test_wam4_line_fast(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    real_t q0[4];
    frame_t from, to;
    wam4_setup(&m, &p, q0, &from, &to);
    printf("  q0 = %.4f %.4f %.4f %.4f rad\n", r_to_double(q0[0]), r_to_double(q0[1]), r_to_double(q0[2]),
           r_to_double(q0[3]));
    double tol = TOL(1e-4, 1e-4, 2e-4);
    run_t r = run_line(&m, &p, &from, &to, 0.5, 1.0, 0, q0, false);
    report("wam4 closed loop 0.5 m/s", &r);
    assert_int_equal(r.fails, 0);
    /* Policy 1 (hold) everywhere: θ3 never moved in the closed loop either (to rounding: measured
     * 1.1e-18 rad in double, 0 in fixed point; a real motion of the hold is >= 1e-6 rad per cycle) */
    printf("  closed loop theta3: max |q3 - q3(0)| %.3e rad, max |q3 rate| %.3e rad/s\n", r.max_fixed_move_rad,
           r.max_fixed_rate);
    assert_true(r.max_fixed_move_rad <= THETA3_TOL);
    assert_true(r.max_fixed_rate <= THETA3_TOL);
    assert_true(r.max_dev_m <= tol);
    assert_true(r.max_overrun_m <= tol);
    assert_true(r.final_err_m <= tol);
    /* the paper's scheme with joint 3 truly fixed: θ3 never moved */
    p.scheme = SCHEME_OPEN_LOOP;
    r = run_line(&m, &p, &from, &to, 0.5, 1.0, 0, q0, false);
    report("wam4 open loop 0.5 m/s", &r);
    assert_int_equal(r.fails, 0);
    printf("  theta3: max |q3 - q3(0)| %.3e rad, max |q3 rate| %.3e rad/s\n", r.max_fixed_move_rad, r.max_fixed_rate);
    assert_true(r.max_fixed_move_rad <= THETA3_TOL);
    assert_true(r.max_fixed_rate <= THETA3_TOL);
    /* Euler drift of the pure open loop (no feedback): bounded, reported */
    assert_true(r.max_dev_m <= TOL(2e-3, 2e-3, 5e-3));
}

static void test_wam4_line_slow(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    real_t q0[4];
    frame_t from, to;
    wam4_setup(&m, &p, q0, &from, &to);
    double tol = TOL(1e-4, 1e-4, 2e-4);
    /* the full 85.7 s run (42 956 cycles) in every build: ~1 s even in fixed point */
    double window = 0.0;
    run_t r = run_line(&m, &p, &from, &to, 9.186e-3, 1.0, window, q0, false);
    report(window > 0 ? "wam4 closed loop 9.186e-3 m/s (10 s)" : "wam4 closed loop 9.186e-3 m/s (full)", &r);
    assert_int_equal(r.fails, 0);
    assert_true(r.max_fixed_move_rad <= THETA3_TOL); /* θ3 held through all 42 956 cycles */
    assert_true(r.max_dev_m <= tol);
    assert_true(r.max_overrun_m <= tol);
    if (window == 0) {
        assert_true(r.final_err_m <= tol);
    }
    p.scheme = SCHEME_OPEN_LOOP;
    r = run_line(&m, &p, &from, &to, 9.186e-3, 1.0, window > 0 ? window : 0, q0, false);
    report("wam4 open loop 9.186e-3 m/s", &r);
    assert_true(r.max_dev_m <= TOL(1e-4, 1e-3, 5e-3));
}

static void wam7_setup(chain_model_t *m, redundancy_params_t *p, real_t *q0, frame_t *from, frame_t *to)
{
    ts_load_robot("wam7", m);
    m->base.p.x[2] = r_from_double(PLATE_TO_SHOULDER_M);
    redundancy_params_default(p);
    /* the tool orientation of this seed keeps the whole line inside the joint limits (with
     * q5 = 0, q6 = 0.6 the end of the line needs q4 > 3.1 and q6 < -1.6: the motion stalls at the limits) */
    real_t seed[7] = {R(0.52), R(0.45), R(0.0), R(1.7), R(-1.2), R(1.2), R(0.0)};
    frame_t fs;
    assert_int_equal(kinematics_fk(m, seed, &fs), KIN_OK);
    *from = pose_at(0.52, 0.30, 0.67, &fs.R);
    *to = pose_at(-0.01, 0.25, 0.09, &fs.R);
    assert_int_equal(redundancy_solve_pose(m, 6, 3, from, seed, 50, R(1e-6), R(1e-5), q0), RED_OK);
}

static void test_wam7_line_hierarchy(void **state)
{
    (void)state;
    chain_model_t m;
    redundancy_params_t p;
    real_t q0[7];
    frame_t from, to;
    wam7_setup(&m, &p, q0, &from, &to);
    printf("  q0 =");
    for (int i = 0; i < 7; i++) {
        printf(" %.4f", r_to_double(q0[i]));
    }
    printf(" rad\n");
    double speeds[2] = {0.5, 9.186e-3};
    /* the slow run: all 85.7 s in double and float, the first 30 s in the slower fixed and asan builds */
    double slow_window = TOL(0.0, 0.0, 30.0);
#if defined(__SANITIZE_ADDRESS__)
    slow_window = 30.0;
#endif
    for (int s = 0; s < 2; s++) {
        double window = s == 0 ? 0.0 : slow_window;
        printf("  timeline at %.4g m/s%s:\n", speeds[s], window > 0 ? " (first 30 s)" : "");
        run_t r = run_line(&m, &p, &from, &to, speeds[s], 1.0, window, q0, true);
        report(s == 0 ? "wam7 hierarchy 0.5 m/s" : "wam7 hierarchy 9.186e-3 m/s", &r);
        assert_int_equal(r.fails, 0);
        assert_true(r.max_vel_ratio <= 1.0 + TOL(1e-9, 1e-5, 1e-4));
        assert_true(r.min_pos_margin_rad >= 0.0);
        assert_true(r.max_dev_m <= TOL(1e-4, 1e-4, 2e-4));
        if (window == 0) {
            assert_true(r.final_err_m <= TOL(1e-4, 1e-4, 2e-4));
        }
    }
}

/* redundancy_feasible_rates against brute force: for random configurations, task parts a, self-motions s
 * and last commands near some α0·a + θ0·s, every rate it returns lets redundancy_path_scale meet every
 * bound without a fallback (its ends and 9 rates between), and a scan of 2001 rates across the fixed
 * joint's reach finds no such rate more than 2 window/2^6 outside it (nor any when it returns none): the
 * brute force is path_scale itself. */
static void test_feasible_rates_brute_force(void **state)
{
    (void)state;
    chain_model_t m;
    ts_load_robot("wam7", &m);
    redundancy_params_t p;
    redundancy_params_default(&p);
    p.limit_position_margin_rad = R(0.05);
    unsigned seed = 12345u;
    int bounded = 0, whole = 0, none = 0;
    for (int trial = 0; trial < 300; trial++) {
        real_t q[7], a[7], sv[7], prev[7];
        for (int i = 0; i < 7; i++) {
            double lo = r_to_double(m.joint[i].q_min_rad), hi = r_to_double(m.joint[i].q_max_rad);
            seed = seed * 1103515245u + 12345u;
            q[i] = r_from_double(lo + (hi - lo) * ((seed >> 8) & 0xffff) / 65535.0);
            seed = seed * 1103515245u + 12345u;
            a[i] = r_from_double(1.2 * (((seed >> 8) & 0xffff) / 32767.5 - 1.0));
            seed = seed * 1103515245u + 12345u;
            sv[i] = r_from_double(1.5 * (((seed >> 8) & 0xffff) / 32767.5 - 1.0));
        }
        int k = p.fixed_joint;
        a[k - 1] = R_ZERO;
        sv[k - 1] = R_ONE;
        /* the last command: some α0·a + θ0·s, off by up to 0.03 rad/s per joint (a cycle's change of a, s) */
        seed = seed * 1103515245u + 12345u;
        double alpha0 = ((seed >> 8) & 0xffff) / 65535.0;
        seed = seed * 1103515245u + 12345u;
        double theta0 = 0.6 * (((seed >> 8) & 0xffff) / 32767.5 - 1.0);
        for (int i = 0; i < 7; i++) {
            seed = seed * 1103515245u + 12345u;
            double off = (trial % 3 == 0 ? 0.002 : 0.03) * (((seed >> 8) & 0xffff) / 32767.5 - 1.0);
            prev[i] = r_from_double(alpha0 * r_to_double(a[i]) + theta0 * r_to_double(sv[i]) + off);
        }
        prev[k - 1] = r_from_double(theta0);
        real_t lo, hi;
        bool ok = redundancy_feasible_rates(&m, &p, q, a, sv, prev, R_ONE, &lo, &hi);
        /* path_scale at a rate: no fallback (no accel violation, the self-motion unscaled) */
        double kmin = -5, kmax = 5;
        int n_scan = 2000, found_out = 0;
        double w = 0;
        {
            double da = r_to_double(p.limit_accel_frac) * r_to_double(m.joint[k - 1].qdd_max_rad_s2) *
                        r_to_double(p.period_s);
            kmin = r_to_double(prev[k - 1]) - da;
            kmax = r_to_double(prev[k - 1]) + da;
            w = kmax - kmin;
        }
        for (int j = 0; j <= n_scan; j++) {
            double rate = kmin + (kmax - kmin) * j / n_scan;
            real_t c[7], b[7];
            for (int i = 0; i < 7; i++) {
                c[i] = r_mul(r_from_double(rate), sv[i]);
                b[i] = a[i];
            }
            c[k - 1] = r_from_double(rate);
            redundancy_scale_t sc = redundancy_path_scale(&m, &p, q, c, b, prev);
            bool good = !sc.accel_violation && r_ge(sc.self_scale, R_ONE);
            double tol = 2 * w / 64 + TOL(1e-9, 1e-5, 4e-5); /* 6 bisection steps per end */
            if (good && (!ok || rate < r_to_double(lo) - tol || rate > r_to_double(hi) + tol)) {
                found_out++;
            }
        }
        assert_int_equal(found_out, 0);
        if (!ok) {
            none++;
            continue;
        }
        for (int j = 0; j <= 10; j++) {
            real_t rate = r_add(lo, r_mul(r_sub(hi, lo), r_from_double(j / 10.0)));
            real_t c[7], b[7];
            for (int i = 0; i < 7; i++) {
                c[i] = r_mul(rate, sv[i]);
                b[i] = a[i];
            }
            c[k - 1] = rate;
            redundancy_scale_t sc = redundancy_path_scale(&m, &p, q, c, b, prev);
            assert_false(sc.accel_violation);
            assert_true(r_ge(sc.self_scale, R_ONE));
        }
        if (r_to_double(hi) - r_to_double(lo) >= w - 1e-9) {
            whole++;
        } else {
            bounded++;
        }
    }
    printf("  feasible rates: %d trials the whole window, %d bounded inside it, %d none\n", whole, bounded, none);
    assert_true(whole >= 5 && bounded >= 20 && none >= 5); /* the random draws exercise every case */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wam4_line_fast),
        cmocka_unit_test(test_wam4_line_slow),
        cmocka_unit_test(test_wam7_line_hierarchy),
        cmocka_unit_test(test_feasible_rates_brute_force),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
