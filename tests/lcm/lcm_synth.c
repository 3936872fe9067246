/*
 * lcm_synth - a synthetic controller + simulator run published through
 * lcm_link, for the LCM tests, the plots and the lcm-spy screenshot while the
 * real programs are being written. NOT the controller: the kinematics here is
 * a small stand-alone copy of the 4-DOF WAM's DH table (config/robots/wam4.ini,
 * shoulder 0.346 m above the mounting plate) with a damped 3x3 position solve
 * holding joint 3 at theta_pre, just enough for credible data.
 *
 * The tool follows the Lau & Wai line (52, 30, 67) -> (-1, 25, 9) cm at a
 * trapezoidal speed; theta_pre follows a sine in the second half (the paper's
 * Policy 2), and the "strategy" telemetry blends accordingly.
 *
 * usage: lcm_synth [--lcm-url=URL] [--rate HZ] [--speed M_S] [--pace F]
 *                  [--loop] [--no-setpoints] [--expect DIR] [--cycles N]
 *   --pace F    wall-clock pacing factor: 1 real time, 2 twice as fast (default 1)
 *   --loop      run the line back and forth until killed (lcm-spy screenshot)
 *   --expect D  write D/ARM_JOINT_STATE.expected.csv: the values published, for the log test
 */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lcm_link.h"

#define NJ 4
#define PI 3.14159265358979323846

typedef struct {
    double a, alpha, d;
} dh_t;
/* config/robots/wam4.ini [joint1..4] and [tool] */
static const dh_t dh[NJ] = {{0, -PI / 2, 0}, {0, PI / 2, 0}, {0.045, -PI / 2, 0.55}, {-0.045, PI / 2, 0}};
static const double tool_d = 0.36, base_z = 0.346;

typedef double mat4[4][4];

static void mat_mul(mat4 a, mat4 b, mat4 out)
{
    mat4 r;
    int i, j, k;
    for (i = 0; i < 4; i++) {
        for (j = 0; j < 4; j++) {
            r[i][j] = 0;
            for (k = 0; k < 4; k++) {
                r[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    memcpy(out, r, sizeof r);
}

static void dh_mat(double th, double a, double alpha, double d, mat4 m)
{
    double ct = cos(th), st = sin(th), ca = cos(alpha), sa = sin(alpha);
    mat4 t = {{ct, -st * ca, st * sa, a * ct}, {st, ct * ca, -ct * sa, a * st}, {0, sa, ca, d}, {0, 0, 0, 1}};
    memcpy(m, t, sizeof t);
}

/* Frames 0..NJ and the tool (NJ+1), world = mounting plate. */
static void fk(const double q[NJ], mat4 frames[NJ + 2])
{
    mat4 t = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, base_z}, {0, 0, 0, 1}}, step;
    int i;
    memcpy(frames[0], t, sizeof t);
    for (i = 0; i < NJ; i++) {
        dh_mat(q[i], dh[i].a, dh[i].alpha, dh[i].d, step);
        mat_mul(frames[i], step, frames[i + 1]);
    }
    dh_mat(0, 0, 0, tool_d, step);
    mat_mul(frames[NJ], step, frames[NJ + 1]);
}

static void tool_pos(const double q[NJ], double p[3])
{
    mat4 f[NJ + 2];
    fk(q, f);
    p[0] = f[NJ + 1][0][3];
    p[1] = f[NJ + 1][1][3];
    p[2] = f[NJ + 1][2][3];
}

static void to_pose(mat4 m, armlcm_pose_t *p)
{
    double tr = m[0][0] + m[1][1] + m[2][2], w, x, y, z, n;
    p->position_m[0] = m[0][3];
    p->position_m[1] = m[1][3];
    p->position_m[2] = m[2][3];
    if (tr > 0) {
        double s = sqrt(tr + 1.0) * 2;
        w = 0.25 * s;
        x = (m[2][1] - m[1][2]) / s;
        y = (m[0][2] - m[2][0]) / s;
        z = (m[1][0] - m[0][1]) / s;
    } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
        double s = sqrt(1.0 + m[0][0] - m[1][1] - m[2][2]) * 2;
        w = (m[2][1] - m[1][2]) / s;
        x = 0.25 * s;
        y = (m[0][1] + m[1][0]) / s;
        z = (m[0][2] + m[2][0]) / s;
    } else if (m[1][1] > m[2][2]) {
        double s = sqrt(1.0 + m[1][1] - m[0][0] - m[2][2]) * 2;
        w = (m[0][2] - m[2][0]) / s;
        x = (m[0][1] + m[1][0]) / s;
        y = 0.25 * s;
        z = (m[1][2] + m[2][1]) / s;
    } else {
        double s = sqrt(1.0 + m[2][2] - m[0][0] - m[1][1]) * 2;
        w = (m[1][0] - m[0][1]) / s;
        x = (m[0][2] + m[2][0]) / s;
        y = (m[1][2] + m[2][1]) / s;
        z = 0.25 * s;
    }
    n = sqrt(w * w + x * x + y * y + z * z);
    p->quat_wxyz[0] = w / n;
    p->quat_wxyz[1] = x / n;
    p->quat_wxyz[2] = y / n;
    p->quat_wxyz[3] = z / n;
}

static double det3(double m[3][3])
{
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

/* One damped Newton step of joints 1, 2, 4 towards p_des with joint 3 held; returns det of the square Jacobian. */
static double solve_step(double q[NJ], const double p_des[3])
{
    static const int free_j[3] = {0, 1, 3};
    double p[3], J[3][3], A[3][3], e[3], dq[3], d;
    int i, k, c;
    tool_pos(q, p);
    for (k = 0; k < 3; k++) {
        double qh[NJ], ph[3];
        memcpy(qh, q, sizeof qh);
        qh[free_j[k]] += 1e-6;
        tool_pos(qh, ph);
        for (i = 0; i < 3; i++) {
            J[i][k] = (ph[i] - p[i]) / 1e-6;
        }
    }
    for (i = 0; i < 3; i++) {
        e[i] = p_des[i] - p[i];
    }
    d = det3(J);
    /* (J^T J + l I) dq = J^T e, by Cramer's rule */
    for (i = 0; i < 3; i++) {
        for (k = 0; k < 3; k++) {
            A[i][k] = (i == k) ? 1e-6 : 0;
            for (c = 0; c < 3; c++) {
                A[i][k] += J[c][i] * J[c][k];
            }
        }
    }
    {
        double b[3], dA = det3(A);
        for (i = 0; i < 3; i++) {
            b[i] = 0;
            for (c = 0; c < 3; c++) {
                b[i] += J[c][i] * e[c];
            }
        }
        for (k = 0; k < 3; k++) {
            double M[3][3];
            memcpy(M, A, sizeof M);
            for (i = 0; i < 3; i++) {
                M[i][k] = b[i];
            }
            dq[k] = det3(M) / dA;
        }
    }
    for (k = 0; k < 3; k++) {
        q[free_j[k]] += dq[k];
    }
    return d;
}

static volatile sig_atomic_t stop_flag;
static void on_signal(int s)
{
    (void)s;
    stop_flag = 1;
}

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void publish_scene(lcm_link_t *L, int64_t utime)
{
    armlcm_obstacle_t o[3];
    armlcm_scene_t s = {.utime = utime, .scene_id = 1, .n_obstacles = 3, .obstacles = o};
    static const double qid[4] = {1, 0, 0, 0};
    memset(o, 0, sizeof o);
    o[0] = (armlcm_obstacle_t){.id = 1, .kind = ARMLCM_OBSTACLE_T_KIND_OBSTACLE, .shape = ARMLCM_OBSTACLE_T_SHAPE_BOX,
                               .pose = {{0.55, -0.25, 0.15}, {0}}, .size_m = {0.3, 0.2, 0.3}};
    o[1] = (armlcm_obstacle_t){.id = 2, .kind = ARMLCM_OBSTACLE_T_KIND_OBSTACLE, .shape = ARMLCM_OBSTACLE_T_SHAPE_CYLINDER,
                               .pose = {{0.1, 0.55, 0.3}, {0}}, .size_m = {0.05, 0.6, 0}};
    o[2] = (armlcm_obstacle_t){.id = 3, .kind = ARMLCM_OBSTACLE_T_KIND_DEBRIS, .shape = ARMLCM_OBSTACLE_T_SHAPE_SPHERE,
                               .pose = {{0.35, 0.0, 0.05}, {0}}, .size_m = {0.05, 0, 0}, .mass_kg = 0.4};
    for (int i = 0; i < 3; i++) {
        memcpy(o[i].pose.quat_wxyz, qid, sizeof qid);
    }
    lcm_link_post(L, LCM_CH_SCENE, &s);
}

int main(int argc, char **argv)
{
    lcm_link_config_t cfg;
    lcm_link_t *L;
    lcm_link_err_t e;
    double rate = 500, speed = 0.5, accel = 1.0, pace = 1.0;
    int loop = 0, setpoints = 1, i;
    long max_cycles = -1;
    const char *expect_dir = NULL;
    FILE *expect = NULL;
    static const double p0[3] = {0.52, 0.30, 0.67}, p1[3] = {-0.01, 0.25, 0.09};
    double q[NJ] = {0.5, -1.0, 0.0, 1.5}, qprev[NJ], tau[NJ] = {0}, L_line, t_total, t_acc;
    double weights[6] = {0};
    struct timespec next;
    int64_t cycle;
    long published_js = 0;
    int64_t start_us = wall_us();

    lcm_link_config_default(&cfg);
    for (i = 1; i < argc; i++) {
        if (strncmp(argv[i], "--lcm-url=", 10) == 0) {
            snprintf(cfg.url, sizeof cfg.url, "%s", argv[i] + 10);
        } else if (strcmp(argv[i], "--rate") == 0 && i + 1 < argc) {
            rate = atof(argv[++i]);
        } else if (strcmp(argv[i], "--speed") == 0 && i + 1 < argc) {
            speed = atof(argv[++i]);
        } else if (strcmp(argv[i], "--pace") == 0 && i + 1 < argc) {
            pace = atof(argv[++i]);
        } else if (strcmp(argv[i], "--cycles") == 0 && i + 1 < argc) {
            max_cycles = atol(argv[++i]);
        } else if (strcmp(argv[i], "--expect") == 0 && i + 1 < argc) {
            expect_dir = argv[++i];
        } else if (strcmp(argv[i], "--loop") == 0) {
            loop = 1;
        } else if (strcmp(argv[i], "--no-setpoints") == 0) {
            setpoints = 0;
        } else {
            fprintf(stderr, "usage: lcm_synth [--lcm-url=URL] [--rate HZ] [--speed M_S] [--pace F] [--loop] "
                            "[--no-setpoints] [--expect DIR] [--cycles N]\n");
            return 2;
        }
    }
    if (!(rate >= 10 && rate <= 2000) || !(speed > 0 && speed <= 2) || !(pace > 0 && pace <= 100)) {
        fprintf(stderr, "lcm_synth: --rate in [10, 2000] Hz, --speed in (0, 2] m/s, --pace in (0, 100]\n");
        return 2;
    }
    cfg.control_rate_hz = rate;
    cfg.subscribe = 0;
    cfg.n_joints = NJ;
    cfg.tx_queue_slots = 256;
    if ((e = lcm_link_open(&L, &cfg)) != LCM_LINK_OK) {
        fprintf(stderr, "lcm_synth: %s (url %s)\n", lcm_link_strerror(e), cfg.url);
        return 1;
    }
    if (expect_dir) {
        char path[512];
        snprintf(path, sizeof path, "%s/ARM_JOINT_STATE.expected.csv", expect_dir);
        expect = fopen(path, "w");
        if (!expect) {
            perror(path);
            return 1;
        }
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);

    /* start on the line: converge the position solve at t = 0 */
    for (i = 0; i < 200; i++) {
        solve_step(q, p0);
    }
    memcpy(qprev, q, sizeof q);
    L_line = sqrt((p1[0] - p0[0]) * (p1[0] - p0[0]) + (p1[1] - p0[1]) * (p1[1] - p0[1]) + (p1[2] - p0[2]) * (p1[2] - p0[2]));
    t_acc = speed / accel;
    t_total = L_line / speed + t_acc;
    clock_gettime(CLOCK_MONOTONIC, &next);
    publish_scene(L, wall_us());

    for (cycle = 0; !stop_flag; cycle++) {
        double dt = 1.0 / rate, t = (double)cycle * dt, tl, s, p_des[3], qd[NJ], det = 0, theta_pre, manip;
        int64_t now = start_us + (int64_t)llround(t * 1e6); /* simulated time, anchored at the start */
        int dir = 0, j, active;
        mat4 frames[NJ + 2];
        if (max_cycles >= 0 && cycle >= max_cycles) {
            break;
        }
        if (!loop && t > t_total + 0.3) {
            break;
        }
        /* path parameter s(t) in metres: trapezoid; --loop runs it back and forth */
        tl = loop ? fmod(t, 2 * (t_total + 0.3)) : t;
        if (tl > t_total + 0.3) {
            tl -= t_total + 0.3;
            dir = 1;
        }
        if (tl < t_acc) {
            s = 0.5 * accel * tl * tl;
        } else if (tl < t_total - t_acc) {
            s = 0.5 * accel * t_acc * t_acc + speed * (tl - t_acc);
        } else if (tl < t_total) {
            double r = t_total - tl;
            s = L_line - 0.5 * accel * r * r;
        } else {
            s = L_line;
        }
        for (j = 0; j < 3; j++) {
            double a = dir ? p1[j] : p0[j], b = dir ? p0[j] : p1[j];
            p_des[j] = a + (b - a) * s / L_line;
        }
        /* theta_pre: held (Policy 1) in the first half, sine (Policy 2) in the second */
        active = s / L_line < 0.5 ? ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_FIXED : ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_EXPLICIT;
        theta_pre = s / L_line < 0.5 ? 0.0 : 0.25 * sin(2 * PI * (s / L_line - 0.5) * 2);
        q[2] = theta_pre;
        for (i = 0; i < 3; i++) {
            det = solve_step(q, p_des);
        }
        for (j = 0; j < NJ; j++) {
            qd[j] = (q[j] - qprev[j]) / dt;
            tau[j] = 2.0 * sin(q[j]) + 0.1 * qd[j];
        }
        memcpy(qprev, q, sizeof q);
        fk(q, frames);
        {
            /* manipulability of the position Jacobian of the 3 free joints */
            manip = fabs(det);
        }
        if (lcm_link_joint_state_due(L, cycle)) {
            armlcm_joint_state_t js = {.utime = now, .cycle = cycle, .n_joints = NJ, .position_rad = q,
                                       .velocity_rad_s = qd, .torque_nm = tau};
            if (lcm_link_post_joint_state(L, &js) == LCM_LINK_OK) {
                published_js++;
                if (expect) {
                    fprintf(expect, "%lld,%lld,%d", (long long)js.utime, (long long)js.cycle, NJ);
                    for (j = 0; j < NJ; j++) {
                        fprintf(expect, ",%.17g", q[j]);
                    }
                    for (j = 0; j < NJ; j++) {
                        fprintf(expect, ",%.17g", qd[j]);
                    }
                    fprintf(expect, "\n");
                }
            }
        }
        if (setpoints) {
            double acc[NJ] = {0};
            armlcm_joint_setpoint_t sp = {.utime = now, .cycle = cycle, .n_joints = NJ, .position_rad = q,
                                          .velocity_rad_s = qd, .acceleration_rad_s2 = acc, .torque_nm = tau};
            lcm_link_post_joint_setpoint(L, &sp);
        }
        if (lcm_link_status_due(L, cycle)) {
            armlcm_controller_status_t st;
            armlcm_trajectory_status_t ts;
            armlcm_sim_ground_truth_t gt;
            armlcm_pose_t links[NJ + 1];
            double zeros[NJ] = {0}, w_fixed = active == ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_FIXED ? 1 : 0;
            double blend = fmin(1.0, fmax(0.0, (s / L_line - 0.45) / 0.1)); /* fuzzy band around the border */
            lcm_link_stats_buf_t sb;
            memset(&st, 0, sizeof st);
            weights[ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_FIXED] = 1 - blend;
            weights[ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_EXPLICIT] = blend;
            (void)w_fixed;
            st.utime = now;
            st.cycle = cycle;
            st.robot = (char *)(uintptr_t)"wam4 (lcm_synth)";
            st.state = ARMLCM_CONTROLLER_STATUS_T_STATE_ACTIVE;
            st.previous_state = ARMLCM_CONTROLLER_STATUS_T_STATE_HOLD;
            st.state_reason = (char *)(uintptr_t)"goal 1 accepted (synthetic run)";
            st.goal_id = 1;
            st.strategy.active_strategy = (int8_t)(blend >= 0.5 ? ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_EXPLICIT
                                                                : ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_FIXED);
            st.strategy.n_strategies = 6;
            st.strategy.blend_weight = weights;
            st.strategy.fixed_joint = 2;
            st.strategy.theta_pre_rad = theta_pre;
            st.strategy.rule_fired = ARMLCM_STRATEGY_TELEMETRY_T_RULE_REGION;
            st.strategy.rule_joint = -1;
            st.strategy.rule_value = s / L_line;
            st.strategy.rule_threshold = 0.5;
            st.strategy.candidates_evaluated = 1;
            st.strategy.determinant = det;
            st.strategy.manipulability = manip;
            st.strategy.singularity_class = manip < 0.02 ? ARMLCM_SINGULARITY_T_CLASS_ESCAPABLE : ARMLCM_SINGULARITY_T_CLASS_REGULAR;
            st.strategy.path_scaling = 1.0;
            st.singularity.singularity_class = st.strategy.singularity_class;
            st.singularity.manipulability = manip;
            st.singularity.det_position_block = det;
            st.singularity.distance_to_singular = manip;
            st.timing.period_target_us = 1e6 / rate;
            st.timing.period_last_us = 1e6 / rate;
            st.timing.period_min_us = st.timing.period_mean_us = st.timing.period_max_us = 1e6 / rate;
            st.timing.cycles = cycle;
            st.can.frames_tx = cycle * 2;
            st.can.frames_rx = cycle * 4;
            st.can.bus_load = 0.42;
            lcm_link_fill_stats(L, &st.lcm, &sb);
            lcm_link_post_status(L, &st);

            memset(&ts, 0, sizeof ts);
            ts.utime = now;
            ts.goal_id = 1;
            ts.state = tl < t_total ? ARMLCM_TRAJECTORY_STATUS_T_STATE_RUNNING : ARMLCM_TRAJECTORY_STATUS_T_STATE_DONE;
            ts.progress = s / L_line;
            ts.time_s = tl;
            ts.duration_s = t_total;
            ts.path_length_m = L_line;
            ts.desired.position_m[0] = p_des[0];
            ts.desired.position_m[1] = p_des[1];
            ts.desired.position_m[2] = p_des[2];
            ts.desired.quat_wxyz[0] = 1;
            to_pose(frames[NJ + 1], &ts.actual);
            ts.position_error_m = sqrt(pow(ts.actual.position_m[0] - p_des[0], 2) + pow(ts.actual.position_m[1] - p_des[1], 2) +
                                       pow(ts.actual.position_m[2] - p_des[2], 2));
            ts.reason = (char *)(uintptr_t)"";
            lcm_link_post_traj_status(L, &ts);

            memset(&gt, 0, sizeof gt);
            gt.utime = now;
            gt.sim_time_s = t;
            gt.real_time_factor = pace;
            gt.n_links = NJ + 1;
            for (j = 0; j <= NJ; j++) {
                to_pose(frames[j], &links[j]);
            }
            gt.link_pose = links;
            to_pose(frames[NJ + 1], &gt.tool_pose);
            gt.pelvis_pose.quat_wxyz[0] = 1;
            gt.n_joints = NJ;
            gt.position_rad = q;
            gt.velocity_rad_s = qd;
            gt.applied_torque_nm = tau;
            gt.external_torque_nm = zeros;
            gt.n_contacts = 0;
            lcm_link_post_ground_truth(L, &gt);
        }
        if (cycle % (int64_t)rate == 0) {
            publish_scene(L, now);
        }
        {
            /* absolute-time pacing */
            long ns = (long)(1e9 / (rate * pace));
            next.tv_nsec += ns;
            while (next.tv_nsec >= 1000000000) {
                next.tv_nsec -= 1000000000;
                next.tv_sec++;
            }
            clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
        }
    }
    {
        armlcm_fault_t f = {.utime = wall_us(), .cycle = cycle, .code = 0, .severity = ARMLCM_FAULT_T_SEVERITY_INFO,
                            .active = 0, .source = (char *)(uintptr_t)"lcm_synth",
                            .text = (char *)(uintptr_t)"synthetic run finished"};
        lcm_link_post_fault(L, &f);
    }
    lcm_link_flush(L, 3000);
    {
        lcm_link_tx_counts_t tc;
        lcm_link_tx_counts(L, &tc);
        printf("lcm_synth: %lld cycles, joint_state %ld, posted %lld, published %lld, dropped %lld, errors %lld\n",
               (long long)cycle, published_js, (long long)tc.tx_posted, (long long)tc.tx_published,
               (long long)tc.tx_dropped_full, (long long)tc.tx_errors);
    }
    if (expect) {
        fclose(expect);
    }
    lcm_link_close(L);
    return 0;
}
