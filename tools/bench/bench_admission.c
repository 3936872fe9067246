/*
 * bench_admission - the control cycle's work while a goal is being admitted (issue 16): the
 * controller's per-cycle logic (app_ctl_cycle) against an ideal plant at 1 kHz, the goal posted with
 * app_ctl_post_goal, every cycle timed until the verdict; the worst goals of the fault scenarios
 * (fault_goal_unreachable: a point beyond the arm; fault_goal_joint_limit: a policy-fixed line whose
 * joint path meets a limit, 200 samples) and a long reachable line on the 7-DOF WAM, next to the
 * cycle with no goal (hold). Each goal is run 5 times; the runs are deterministic (the same work in
 * cycle k every time), so cycle k's work is the fastest of its 5 timings: a hypervisor stall (this
 * machine loses milliseconds even in an idle loop) then shows in one repetition, not in the figure.
 *
 *   bench_admission OUT.json
 *
 * Keys: goal_admission_cycle_us_max (the largest cycle's work while admitting, any goal),
 * goal_admission_cycle_us_p50, goal_admission_hold_cycle_us_max (no admission, same run),
 * goal_admission_cycles_<goal> (cycles until the verdict), goal_admission_work_per_cycle.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app_ctl.h"
#include "kinematics.h"
#include "scalar_conv.h"
#include "scenario_config.h"

static double now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec * 1e-3;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

typedef struct {
    const char *name;
    const char *scenario;
    double target[3];
    int policy;
    bool expect_refused;
} goal_case_t;

static app_ctl_t ctl;
static chain_model_t model;
static real_t q[CHAIN_MAX_JOINTS];

static int setup(const char *scenario)
{
    scenario_t s;
    char err[512];
    double q0[CHAIN_MAX_JOINTS];
    if (scenario_config_load(scenario, &s, err, sizeof err) != 0 || scenario_load_robot(&s, &model, err, sizeof err) != 0 ||
        scenario_start_configuration(&s, &model, 3, q0, err, sizeof err) != 0) {
        fprintf(stderr, "bench_admission: %s\n", err);
        return -1;
    }
    app_params_t p;
    app_params_default(&p, &model);
    servo_config_t servo;
    if (servo_config_load(s.robot_path, &servo, err, sizeof err) != 0) {
        fprintf(stderr, "bench_admission: %s\n", err);
        return -1;
    }
    if (app_params_set_servo(&p, &model, &servo) != 0) {
        fprintf(stderr, "bench_admission: %s: [servo] is not for %d joints\n", s.robot_path, model.n_joints);
        return -1;
    }
    p.rate_hz = 1000.0;
    p.rp.period_s = R(0.001);
    for (int i = 0; i < model.n_joints; i++) {
        q[i] = r_from_double(q0[i]);
    }
    if (app_ctl_init(&ctl, &model, &p, q, err, sizeof err) != 0) {
        fprintf(stderr, "bench_admission: %s\n", err);
        return -1;
    }
    (void)app_ctl_event(&ctl, SUP_EV_STARTUP_OK, APP_FAULT_NONE, "bench");
    if (app_ctl_command(&ctl, APP_CMD_ENABLE, "bench") != 0) {
        fprintf(stderr, "bench_admission: enable refused\n");
        return -1;
    }
    /* the pucks' MODE = torque confirmed (the bus's answer, wam_bus): the next cycle reaches HOLD */
    app_ctl_set_pucks_torque(&ctl, APP_TORQUE_CONFIRMED, "bench: pucks in torque mode");
    return 0;
}

static double cycle_us(void)
{
    app_cycle_out_t out;
    double t0 = now_us();
    app_ctl_cycle(&ctl, q, true, &out);
    double t1 = now_us();
    memcpy(q, ctl.q_sp, sizeof(real_t) * (size_t)model.n_joints);
    return t1 - t0;
}

#define MAX_SAMPLES 200000

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: bench_admission OUT.json\n");
        return 2;
    }
    static const goal_case_t cases[] = {
        /* the fault scenarios' goals, from their start (the lau_wai_line start pose, 4-DOF WAM) */
        {"unreachable", "config/scenarios/lau_wai_line.ini", {0.143, 0.085, 0.221}, APP_POLICY_FIXED, true},
        {"joint_limit", "config/scenarios/lau_wai_line.ini", {NAN, NAN, NAN}, APP_POLICY_FIXED, true},
        {"long_line_wam7", "config/scenarios/wam7_square_singular_approach.ini", {0.10, 0.55, 0.55}, APP_POLICY_HIERARCHY, false},
    };
#define REPS 5
#define MAX_CYCLES 20000
    static double per[REPS][MAX_CYCLES];
    static double hper[REPS][200];
    static double samples[MAX_SAMPLES];
    static double hold[MAX_SAMPLES];
    int ns = 0, nh = 0;
    double worst = 0;
    int cycles_of[3] = {0, 0, 0};
    for (int c = 0; c < 3; c++) {
        int ncyc = -1;
        for (int rep = 0; rep < REPS; rep++) {
            if (setup(cases[c].scenario) != 0) {
                return 1;
            }
            for (int k = 0; k < 200; k++) {
                hper[rep][k] = cycle_us();
            }
            app_goal_t g;
            memset(&g, 0, sizeof g);
            g.goal_id = 900 + c;
            memcpy(g.target_m, cases[c].target, sizeof g.target_m);
            if (isnan(g.target_m[0])) {
                /* as armctl's fault_goal_joint_limit: the tool swung about the base's z axis to 0.25 rad
                 * past joint 1's upper limit, same radius and height */
                frame_t t;
                (void)kinematics_fk(&model, ctl.q_sp, &t);
                double x = r_to_double(t.p.x[0]), y = r_to_double(t.p.x[1]), r = hypot(x, y);
                double az = r_to_double(model.joint[0].q_max_rad) + 0.25;
                g.target_m[0] = r * cos(az);
                g.target_m[1] = r * sin(az);
                g.target_m[2] = r_to_double(t.p.x[2]);
            }
            g.speed_m_s = 0.1;
            g.loop = APP_LOOP_CLOSED;
            g.policy = cases[c].policy;
            g.fixed_joint = 3;
            char why[APP_REASON_LEN];
            if (app_ctl_post_goal(&ctl, &g, why, sizeof why) != 0) {
                fprintf(stderr, "bench_admission: %s refused at once: %s\n", cases[c].name, why);
                return 1;
            }
            int n = 0;
            while (ctl.admitting && n < MAX_CYCLES) {
                per[rep][n++] = cycle_us();
            }
            if (ctl.admitting || (ncyc >= 0 && n != ncyc)) {
                fprintf(stderr, "bench_admission: %s: %d cycles, not deterministic or not done\n", cases[c].name, n);
                return 1;
            }
            ncyc = n;
            bool refused = !ctl.moving;
            if (refused != cases[c].expect_refused) {
                fprintf(stderr, "bench_admission: %s was %s, expected otherwise\n", cases[c].name,
                        refused ? "refused" : "accepted");
                return 1;
            }
            cycles_of[c] = n;
        }
        for (int k = 0; k < ncyc; k++) {
            double m = per[0][k];
            for (int rep = 1; rep < REPS; rep++) {
                m = fmin(m, per[rep][k]);
            }
            worst = fmax(worst, m);
            if (ns < MAX_SAMPLES) {
                samples[ns++] = m;
            }
        }
        for (int k = 0; k < 200; k++) {
            double m = hper[0][k];
            for (int rep = 1; rep < REPS; rep++) {
                m = fmin(m, hper[rep][k]);
            }
            hold[nh++] = m;
        }
    }
    qsort(samples, (size_t)ns, sizeof samples[0], cmp_d);
    qsort(hold, (size_t)nh, sizeof hold[0], cmp_d);
    FILE *f = fopen(argv[1], "w");
    if (f == NULL) {
        perror(argv[1]);
        return 1;
    }
    fprintf(f, "{\n  \"goal_admission_cycle_us_max\": %.2f,\n  \"goal_admission_cycle_us_p50\": %.2f,\n", worst,
            samples[ns / 2]);
    fprintf(f, "  \"goal_admission_hold_cycle_us_max\": %.2f,\n  \"goal_admission_hold_cycle_us_p50\": %.2f,\n",
            hold[nh - 1], hold[nh / 2]);
    fprintf(f, "  \"goal_admission_work_per_cycle\": %u,\n", (unsigned)ctl.p.loop.admission_work_per_cycle);
    for (int c = 0; c < 3; c++) {
        fprintf(f, "  \"goal_admission_cycles_%s\": %d%s\n", cases[c].name, cycles_of[c], c < 2 ? "," : "");
    }
    fprintf(f, "}\n");
    fclose(f);
    printf("bench_admission: while admitting max %.1f us, p50 %.1f us; holding max %.1f us, p50 %.1f us; "
           "cycles to the verdict: unreachable %d, joint limit %d, long line %d (%u work units a cycle)\n",
           worst, samples[ns / 2], hold[nh - 1], hold[nh / 2], cycles_of[0], cycles_of[1], cycles_of[2],
           (unsigned)ctl.p.loop.admission_work_per_cycle);
    return 0;
}
