/* tests/app/test_app_body.c - the humanoid's whole-body layer (firmware/app/app_body.c) on an ideal
 * plant (arm joints and pelvis drives at last cycle's set-points): its config file's errors, the
 * zeroing home, and one debris reach whose target lies outside the shell at the nominal pelvis:
 * refused for the arm alone, reached after the pelvis optimisation moved the shoulder. Issue 19: a
 * fault recovered inside the sequence (the next reach runs), ARM_PELVIS_CMD's validation, limit and
 * status, and the pelvis re-solved during a reach that nears the inescapable stretch. Issue 17: the
 * torso's proximities to FCC/OA from the collision model by libccd. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app_body.h"
#include "app_ctl.h"
#include "app_fixture.h"
#include "body_config.h"
#include "kinematics.h"
#include "scenario_config.h"
#include "test_support.h"

/* reach 1 of pile 1 (seed 1) as tools/hubo_targets.py writes it: 0.795 m from the shoulder's wrist
 * reach at the nominal pelvis, beyond the shell's 0.6875 m */
static const char *const scn_text =
    "[scenario]\nname = h\nrobot = config/robots/hubo_arm.ini\nrate_hz = 200\n"
    "[start]\nq_rad = 0.6, -0.25, 0, -2.0, 0, 0.9, 0\n"
    "[body]\nbody = config/robots/hubo_body.ini\nconstraint = config/robots/hubo_constraint.ini\n"
    "controller = config/controllers/hubo_whole_body.ini\npelvis = %s\n"
    "[reach1]\ntarget_m = 0.613355, -0.537169, 0.635186\n"
    "target_quat_wxyz = 0.060831675, 0.990756608, 0.025108766, 0.118618717\nbox = 8\n";

static void run(bool optimise, app_reach_result_t *res, double *h0)
{
    char text[2048], err[512];
    snprintf(text, sizeof text, scn_text, optimise ? "optimise" : "fixed");
    static scenario_t s;
    static chain_model_t m;
    if (scenario_config_parse_string(text, "h.ini", &s, err, sizeof err) != 0 ||
        scenario_load_robot(&s, &m, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    static wb_body_t body;
    static pelvis_constraint_t cons;
    static app_body_params_t bp;
    body_constraint_info_t info;
    if (body_config_load(s.body_path, &body, err, sizeof err) != 0 ||
        body_constraint_load(s.constraint_path, &cons, &info, err, sizeof err) != 0 ||
        app_body_params_load(s.body_controller_path, &bp, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    static app_params_t p;
    app_params_default(&p, &m);
    app_fixture_servo(&p, &m, s.robot_path);
    p.rate_hz = 200;
    p.rp.gain_pos_1_s = R(10.0);
    real_t q[CHAIN_MAX_JOINTS];
    for (int i = 0; i < 7; i++) {
        q[i] = r_from_double(s.q_start_rad[i]);
    }
    static app_ctl_t a;
    static app_body_t b;
    static app_obstacles_t self;
    if (app_ctl_init(&a, &m, &p, q, err, sizeof err) != 0 ||
        app_body_init(&b, &bp, &body, &cons, info.epsilon_m3, &s, q, 0.1, err, sizeof err) != 0 ||
        app_obstacles_init(&self, "config/robots/hubo_arm_collision.ini", &m, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    app_body_set_self_collision(&b, &self);
    real_t mount[WB_N_VARS];
    app_body_home_mount(&b, mount);
    *h0 = r_to_double(mount[WB_Z]);
    assert_int_equal(app_ctl_event(&a, SUP_EV_STARTUP_OK, APP_FAULT_NONE, "test"), 0);
    assert_int_equal(app_ctl_request_enable(&a, "test"), 0);
    app_ctl_set_pucks_torque(&a, APP_TORQUE_CONFIRMED, "test: pucks in torque mode");
    for (int c = 0; c < 200 * 40 && !app_body_done(&b); c++) {
        app_cycle_out_t out;
        app_ctl_cycle(&a, q, true, &out);
        real_t eff[WB_N_VARS];
        app_body_cycle(&b, &a, mount, 0.005, eff);
        memcpy(q, a.q_sp, sizeof q); /* the ideal plant */
        for (int i = 0; i < WB_N_VARS; i++) {
            mount[i] = r_from_double(b.u_sp[i] + (i == WB_Z ? *h0 : 0.0));
        }
        a.faults_n = 0;
        a.trans_n = 0;
    }
    assert_true(app_body_done(&b));
    *res = b.res[0];
}

static void test_reach_needs_the_pelvis(void **state)
{
    (void)state;
    app_reach_result_t fixed, opt;
    double h0;
    run(false, &fixed, &h0);
    assert_near(h0, 0.806971, 1e-5); /* the nominal stance: the pelvis drives' zeroing home */
    assert_int_equal(fixed.outcome, BODY_REACH_FAILED);
    assert_non_null(strstr(fixed.reason, "out of reach"));
    assert_false(fixed.pelvis_moved);
    assert_near(fixed.r_target_m, 0.7948, 5e-4);
    run(true, &opt, &h0);
    if (opt.outcome != BODY_REACH_OK) {
        fail_msg("with the pelvis: %s (%s)", app_reach_outcome_name(opt.outcome), opt.reason);
    }
    assert_true(opt.pelvis_moved);
    assert_int_equal(opt.opt_status, PELVIS_OPT_OK);
    assert_true(opt.r_final_m <= 0.6875 + 1e-4 && opt.r_final_m > 0.6);
    assert_true(opt.pos_err_m < 0.005 && opt.rot_err_rad < 0.02);
    assert_int_equal(opt.singular_cycles, 0);
    assert_true(opt.min_upper_arm_m3 > 0.25 * 0.02);
    assert_true(opt.shoulder_shift_m > 0.05 && opt.shoulder_shift_m < 0.3);
}

static void expect_params_error(const char *from, const char *to, const char *needle)
{
    char path[64];
    ts_write_variant("config/controllers/hubo_whole_body.ini", from, to, path);
    app_body_params_t bp;
    char err[512];
    int rc = app_body_params_load(path, &bp, err, sizeof err);
    unlink(path);
    assert_int_equal(rc, -1);
    if (strstr(err, needle) == NULL || strstr(err, path) == NULL) {
        fail_msg("error '%s' lacks '%s' or the file name", err, needle);
    }
}

static void test_params_errors(void **state)
{
    (void)state;
    app_body_params_t bp;
    char err[512];
    if (app_body_params_load("config/controllers/hubo_whole_body.ini", &bp, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_near(bp.feedforward[WB_Z], 443.4, 1e-9);
    assert_near(bp.approach_m, 0.10, 0);
    expect_params_error("kd = 2000", "kd = soft", "[pelvis_servo] kd: 'soft, 2000, 2000, 50' is not 4 numbers");
    expect_params_error("move_min_s = 1.5", "move_min_s = -1", "[pelvis_motion] move_min_s: entry 1 (-1) outside");
    expect_params_error("tol_pos_m = 0.005", "tol_pos_mm = 5", "[reach] tol_pos_mm: unknown key");
    expect_params_error("tol_pos_m = 0.005", "", "[reach] tol_pos_m: missing");
    expect_params_error("[reach]", "[reaching]", "[reaching] speed_m_s: unknown section");
}

/* Two reaches of the target above (pelvis = optimise); a controller fault injected while the arm
 * reaches for the first. The layer must recover as an operator would (reset, enable, home) and run
 * the second: the first fails with the fault's text, the second is reached. */
static const char *const scn_two =
    "[reach2]\ntarget_m = 0.613355, -0.537169, 0.635186\n"
    "target_quat_wxyz = 0.060831675, 0.990756608, 0.025108766, 0.118618717\nbox = 8\n";

typedef struct {
    app_ctl_t a;
    app_body_t b;
    chain_model_t m;
    scenario_t s;
    double h0;
    real_t q[CHAIN_MAX_JOINTS];
    real_t mount[WB_N_VARS];
    bool pucks_idle; /* what the controller asked of the pucks last cycle (the bus answers in the next) */
    bool module_idle; /* the safety module idles the pucks: no torque mode until the operator activates */
    int torque_timeouts; /* enables that met pucks the module idles (the bus's handshake timeout) */
} rig_t;

static double g_plan_before_reach = 1.0; /* app_body_params_t.plan_before_reach for the next rig_setup */

static void rig_setup_parsed(rig_t *r);

static void rig_setup(rig_t *r, const char *extra, const char *pelvis)
{
    char text[4096], err[512];
    snprintf(text, sizeof text, scn_text, pelvis);
    strncat(text, extra, sizeof text - strlen(text) - 1);
    if (scenario_config_parse_string(text, "h.ini", &r->s, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    rig_setup_parsed(r);
}

/* The rest of the set-up once r->s holds the parsed scenario. */
static void rig_setup_parsed(rig_t *r)
{
    char err[512];
    if (scenario_load_robot(&r->s, &r->m, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    static wb_body_t body;
    static pelvis_constraint_t cons;
    static app_body_params_t bp;
    body_constraint_info_t info;
    if (body_config_load(r->s.body_path, &body, err, sizeof err) != 0 ||
        body_constraint_load(r->s.constraint_path, &cons, &info, err, sizeof err) != 0 ||
        app_body_params_load(r->s.body_controller_path, &bp, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    bp.plan_before_reach = g_plan_before_reach;
    static app_params_t p;
    app_params_default(&p, &r->m);
    app_fixture_servo(&p, &r->m, r->s.robot_path);
    p.rate_hz = 200;
    p.rp.gain_pos_1_s = R(10.0);
    for (int i = 0; i < 7; i++) {
        r->q[i] = r_from_double(r->s.q_start_rad[i]);
    }
    static app_obstacles_t self;
    if (app_ctl_init(&r->a, &r->m, &p, r->q, err, sizeof err) != 0 ||
        app_body_init(&r->b, &bp, &body, &cons, info.epsilon_m3, &r->s, r->q, 0.1, err, sizeof err) != 0 ||
        app_obstacles_init(&self, "config/robots/hubo_arm_collision.ini", &r->m, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    app_body_set_self_collision(&r->b, &self);
    app_body_home_mount(&r->b, r->mount);
    r->h0 = r_to_double(r->mount[WB_Z]);
    assert_int_equal(app_ctl_event(&r->a, SUP_EV_STARTUP_OK, APP_FAULT_NONE, "test"), 0);
    assert_int_equal(app_ctl_request_enable(&r->a, "test"), 0);
    r->pucks_idle = false; /* enable asked: the pucks switch to torque and confirm by the next cycle */
}

static void rig_cycle(rig_t *r)
{
    app_cycle_out_t out;
    /* the bus as wam_bus reports it: the pucks in the mode the controller asked for last cycle */
    app_torque_t ts = r->pucks_idle                            ? APP_TORQUE_OFF
                      : r->module_idle && r->a.enable_pending ? APP_TORQUE_TIMEOUT
                                                              : APP_TORQUE_CONFIRMED;
    r->torque_timeouts += ts == APP_TORQUE_TIMEOUT ? 1 : 0;
    app_ctl_set_pucks_torque(&r->a, ts, "rig: pucks");
    app_ctl_cycle(&r->a, r->q, true, &out);
    r->pucks_idle = out.pucks_idle;
    real_t eff[WB_N_VARS];
    app_body_cycle(&r->b, &r->a, r->mount, 0.005, eff);
    if (out.torque_enabled) {
        memcpy(r->q, r->a.q_sp, sizeof r->q); /* the ideal plant (braked without torque) */
    }
    for (int i = 0; i < WB_N_VARS; i++) {
        r->mount[i] = r_from_double(r->b.u_sp[i] + (i == WB_Z ? r->h0 : 0.0));
    }
    r->a.faults_n = 0;
    r->a.trans_n = 0;
}

static void test_fault_recovered_next_reach_runs(void **state)
{
    (void)state;
    static rig_t r;
    rig_setup(&r, scn_two, "optimise");
    int injected = 0, arm_cycles = 0;
    for (int c = 0; c < 200 * 90 && !app_body_done(&r.b); c++) {
        if (r.b.idx == 0 && r.b.phase == BODY_PH_ARM && ++arm_cycles == 100 && !injected) {
            assert_int_equal(app_ctl_event(&r.a, SUP_EV_FAULT, APP_FAULT_TRACKING, "test: injected tracking fault"), 0);
            injected = 1;
        }
        rig_cycle(&r);
    }
    assert_true(injected);
    assert_true(app_body_done(&r.b));
    const app_reach_result_t *r0 = &r.b.res[0], *r1 = &r.b.res[1];
    print_message("fault recovery: reach 1 %s (%s), recovered %d; reach 2 run %d %s (%.2f mm); recoveries %d, "
                  "state %s\n",
                  app_reach_outcome_name(r0->outcome), r0->reason, r0->fault_recovered, r1->run,
                  app_reach_outcome_name(r1->outcome), r1->pos_err_m * 1e3, r.b.recoveries,
                  supervisor_state_name(r.a.sup.state));
    assert_int_equal(r0->outcome, BODY_REACH_FAILED);
    assert_non_null(strstr(r0->reason, "injected tracking fault"));
    assert_true(r0->fault_recovered);
    assert_int_equal(r.b.recoveries, 1);
    assert_true(r1->run);
    assert_int_equal(r1->outcome, BODY_REACH_OK);
    assert_int_equal(r.a.sup.state, SUP_HOLD);
}

/* The safety module idles the pucks during reach 1 (its velocity fault); the operator activates it
 * again 1 s later ([sim] operator_reactivate). The recovery resets at once but enables only after the
 * activate (the module's TORQUE broadcast): an enable into pucks the module idles would meet the
 * handshake's timeout, and whether one was still pending at the activate decided the recovery. */
static void test_recovery_enables_after_the_activate(void **state)
{
    (void)state;
    static rig_t r;
    rig_setup(&r, scn_two, "optimise");
    int arm_cycles = 0, idle_cycle = -1, enable_cycle = -1, idle_after_reset = 0;
    for (int c = 0; c < 200 * 90 && !app_body_done(&r.b); c++) {
        if (idle_cycle < 0 && r.b.idx == 0 && r.b.phase == BODY_PH_ARM && ++arm_cycles == 100) {
            app_ctl_set_safety(&r.a, APP_SAFETY_IDLED, "test: safety module idled the pucks (velocity fault)");
            r.module_idle = true;
            idle_cycle = c;
        }
        if (idle_cycle >= 0 && r.module_idle && c == idle_cycle + 200) {
            app_ctl_set_safety(&r.a, APP_SAFETY_OK, "test: operator activate");
            r.module_idle = false;
        }
        rig_cycle(&r);
        if (r.module_idle && idle_cycle >= 0 && c > idle_cycle + 2) {
            idle_after_reset += r.a.sup.state == SUP_IDLE ? 1 : 0;
        }
        if (idle_cycle >= 0 && enable_cycle < 0 && c > idle_cycle + 2 && r.a.sup.state != SUP_IDLE) {
            enable_cycle = c; /* HOLD, and ACTIVE in the same cycle: the joint move home */
        }
    }
    print_message("recovery: idled at cycle %d, enabled again at %d, %d handshake timeouts, recoveries %d, reach 2 %s\n",
                  idle_cycle, enable_cycle, r.torque_timeouts, r.b.recoveries, app_reach_outcome_name(r.b.res[1].outcome));
    assert_true(idle_cycle >= 0);
    assert_int_equal(r.torque_timeouts, 0);         /* no enable while the module idled the pucks */
    assert_int_equal(idle_after_reset, 200 - 3);    /* reset at once, then IDLE until the activate */
    assert_true(enable_cycle > idle_cycle + 200 && enable_cycle <= idle_cycle + 202); /* right after the activate */
    assert_int_equal(r.b.recoveries, 1);
    assert_true(r.b.res[0].fault_recovered);
    assert_true(r.b.res[1].run);
    assert_int_equal(r.b.res[1].outcome, BODY_REACH_OK);
}

/* A reach's lines go through the sliced admission like any goal (issue 16): the line is posted and
 * nothing moves in the cycle that posts it (BODY_PH_ADMIT, the controller admitting); the arm phase
 * starts once the verdict is in, with the line running and the second one queued behind it. */
static void test_reach_waits_for_admission(void **state)
{
    (void)state;
    static rig_t r;
    rig_setup(&r, scn_two, "optimise");
    int c = 0, admit_cycles = 0;
    while (c++ < 200 * 30 && r.b.phase != BODY_PH_ADMIT) {
        rig_cycle(&r);
    }
    assert_int_equal(r.b.phase, BODY_PH_ADMIT);
    assert_true(r.a.admitting);
    assert_false(r.a.moving);
    assert_int_equal(r.a.adm_goal.goal_id, 1000); /* the approach point's line first */
    char why[APP_REASON_LEN];
    assert_int_equal(app_ctl_goal_verdict(&r.a, 1000, why, sizeof why), APP_VERDICT_PENDING);
    while (r.b.phase == BODY_PH_ADMIT && admit_cycles < 200) {
        assert_false(r.a.moving && r.a.goal.goal_id != 1000);
        rig_cycle(&r);
        admit_cycles++;
    }
    print_message("reach 1: the approach line admitted in %d cycles (%u IK iterations)\n", admit_cycles,
                  (unsigned)r.a.met.admission_ik_iterations_last);
    assert_int_equal(r.b.phase, BODY_PH_ARM);
    assert_true(r.a.moving);
    assert_int_equal(r.a.goal.goal_id, 1000);
    assert_int_equal(r.a.queue_n, 1);
    assert_int_equal(r.a.queue[0].goal_id, 1001);
    assert_true(r.a.met.admission_cycles_max <= (uint32_t)admit_cycles);
}

/* ARM_PELVIS_CMD: refused while the sequence runs and for bad input; taken after it, limited to
 * the command's rate, and reported in the whole-body status. */
static void test_pelvis_command(void **state)
{
    (void)state;
    static rig_t r;
    rig_setup(&r, "", "fixed");
    char why[APP_REASON_LEN];
    app_pelvis_cmd_t c;
    memset(&c, 0, sizeof c);
    c.command_id = 7;
    c.mode = BODY_PCMD_TARGET;
    c.target_u[WB_X] = 0.03;
    c.max_speed_m_s = 0.02;
    c.max_angular_speed_rad_s = 0.4;
    assert_int_equal(app_body_pelvis_command(&r.b, &r.a, &c, why, sizeof why), -1);
    assert_non_null(strstr(why, "sequence"));
    for (int k = 0; k < 200 * 40 && !app_body_done(&r.b); k++) {
        rig_cycle(&r);
    }
    assert_true(app_body_done(&r.b));
    app_pelvis_cmd_t bad = c;
    bad.target_u[WB_Y] = NAN;
    assert_int_equal(app_body_pelvis_command(&r.b, &r.a, &bad, why, sizeof why), -1);
    assert_non_null(strstr(why, "not finite"));
    bad = c;
    bad.max_speed_m_s = 3;
    assert_int_equal(app_body_pelvis_command(&r.b, &r.a, &bad, why, sizeof why), -1);
    assert_non_null(strstr(why, "speed"));
    bad = c;
    bad.mode = 5;
    assert_int_equal(app_body_pelvis_command(&r.b, &r.a, &bad, why, sizeof why), -1);
    bad = c;
    bad.target_u[WB_X] = 5.0;
    assert_int_equal(app_body_pelvis_command(&r.b, &r.a, &bad, why, sizeof why), -1);
    assert_non_null(strstr(why, "limits"));
    assert_int_equal(app_body_pelvis_command(&r.b, &r.a, &c, why, sizeof why), 0);
    /* limited: 3 cm at 0.02 m/s peak (not v_max's 0.1) takes 1.875 * 0.03 / 0.02 = 2.81 s */
    assert_near(r.b.mv_T, 1.875 * 0.03 / 0.02, 1e-9);
    double vmax = 0, prev = r.b.u_sp[WB_X];
    for (int k = 0; k < 200 * 4; k++) {
        rig_cycle(&r);
        vmax = fmax(vmax, fabs(r.b.u_sp[WB_X] - prev) / 0.005);
        prev = r.b.u_sp[WB_X];
    }
    app_body_status_t st;
    app_body_status(&r.b, &st);
    print_message("pelvis command: peak rate %.4f m/s (limit 0.02), x %.4f m, status id %d state %d\n", vmax,
                  st.u_actual[WB_X], st.command_id, st.optimiser_state);
    assert_true(vmax <= 0.02 * 1.001);
    assert_near(st.u_actual[WB_X], 0.03, 1e-6);
    assert_near(st.u_target[WB_X], 0.03, 1e-12);
    assert_int_equal(st.command_id, 7);
    assert_int_equal(st.mode, BODY_PCMD_TARGET);
    assert_int_equal(st.optimiser_state, 3);
}

/* The pelvis during the reach (issue 19): a target the arm alone reaches, ending near the stretch
 * (tools/hubo_reach --singular-targets 1 --seed 1 --pile 0: r 0.6934 m, upper-arm measure 0.0036 m³
 * at the nominal pelvis). Fixed pelvis: reached through the singularity. pelvis = optimise with no
 * optimisation before the reach (plan_before_reach = 0): the measure falls under 0.5·ε mid-reach,
 * the pelvis is re-solved and moves, and the reach ends clear of it. */
static void test_pelvis_moves_during_the_reach(void **state)
{
    (void)state;
    const char *tgt = "target_m = 0.718172, -0.501791, 0.924194\n"
                      "target_quat_wxyz = 0.601794218, 0.675652100, 0.356173051, 0.233406762\n";
    static rig_t r;
    app_reach_result_t res[2];
    g_plan_before_reach = 0.0;
    for (int k = 0; k < 2; k++) {
        /* scn_text with this target as reach1 */
        static char text[2048], full[2048];
        snprintf(text, sizeof text, "%s", scn_text);
        char *cut = strstr(text, "[reach1]");
        snprintf(cut, sizeof text - (size_t)(cut - text), "[reach1]\n%s", tgt);
        snprintf(full, sizeof full, text, k == 0 ? "fixed" : "optimise");
        char err[512];
        if (scenario_config_parse_string(full, "h.ini", &r.s, err, sizeof err) != 0) {
            fail_msg("%s", err);
        }
        rig_setup_parsed(&r);
        for (int c = 0; c < 200 * 60 && !app_body_done(&r.b); c++) {
            rig_cycle(&r);
        }
        assert_true(app_body_done(&r.b));
        res[k] = r.b.res[0];
        print_message("%s: %s (%s), min upper-arm measure %.4f m^3, singular cycles %d, react moves %d, r %.4f -> "
                      "%.4f m, %.2f mm\n",
                      k ? "pelvis during the reach" : "arm alone", app_reach_outcome_name(res[k].outcome), res[k].reason,
                      res[k].min_upper_arm_m3, res[k].singular_cycles, res[k].react_moves, res[k].r_target_m,
                      res[k].r_final_m, res[k].pos_err_m * 1e3);
    }
    g_plan_before_reach = 1.0;
    assert_int_equal(res[0].outcome, BODY_REACH_SINGULAR);
    assert_true(res[0].min_upper_arm_m3 < 0.25 * 0.02);
    assert_int_equal(res[0].react_moves, 0);
    assert_int_equal(res[1].outcome, BODY_REACH_OK);
    assert_true(res[1].react_moves >= 1);
    assert_true(res[1].pelvis_moved);
    assert_true(res[1].min_upper_arm_m3 >= 0.25 * 0.02);
    assert_true(res[1].r_final_m < 0.6875);
}

/* Distance from point c to the torso box of config/robots/hubo_arm_collision.ini [shape7] (centre
 * (0, 0.242, -0.206) m, half sizes (0.125, 0.15, 0.225) m, axis-aligned in the arm's base frame), in
 * closed form: the reference the libccd path is checked against. */
static double torso_point_distance(const double c[3])
{
    const double o[3] = {0, 0.242, -0.206}, h[3] = {0.125, 0.15, 0.225};
    double d2 = 0;
    for (int i = 0; i < 3; i++) {
        double x = fabs(c[i] - o[i]) - h[i];
        d2 += x > 0 ? x * x : 0;
    }
    return sqrt(d2);
}

/* The least distance of the segment a-b (a capsule's axis) to the torso, by 4001 samples, less radius. */
static double torso_capsule_distance(const double a[3], const double b[3], double radius)
{
    double best = 1e9;
    for (int k = 0; k <= 4000; k++) {
        double t = k / 4000.0, c[3];
        for (int i = 0; i < 3; i++) {
            c[i] = a[i] + t * (b[i] - a[i]);
        }
        best = fmin(best, torso_point_distance(c));
    }
    return best - radius;
}

/* A point of link frame f (DH) in the base frame. */
static void frame_point(const frame_t *f, double x, double y, double z, double out[3])
{
    for (int i = 0; i < 3; i++) {
        out[i] = r_to_double(f->p.x[i]) + r_to_double(f->R.m[i][0]) * x + r_to_double(f->R.m[i][1]) * y +
                 r_to_double(f->R.m[i][2]) * z;
    }
}

/* Issue 17: the torso on the libccd path. The proximities the layer hands to FCC/OA are the collision
 * model's link shapes against its base-fixed torso box (app_obstacles, libccd), at the measured arm: at a
 * pose with the hand 22 mm in front of the torso's corner and the upper arm 42 mm beside it, each is the
 * closed-form capsule/sphere-box distance. (The hand to the tool point is in the model: the box code
 * this replaced saw link 7 only as a sphere at the wrist centre, 87 mm away here.) */
static void test_torso_proximities_by_libccd(void **state)
{
    (void)state;
    static rig_t r;
    rig_setup(&r, "", "fixed");
    const double q[7] = {0.162, -1.392, 1.138, -2.577, -1.21, -0.945, 0.534};
    for (int i = 0; i < 7; i++) {
        r.q[i] = r_from_double(q[i]);
    }
    app_cycle_out_t out;
    app_ctl_cycle(&r.a, r.q, true, &out);
    real_t eff[WB_N_VARS];
    app_body_cycle(&r.b, &r.a, r.mount, 0.005, eff);
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&r.m, r.q, KIN_REF_TOOL, &ks), KIN_OK);
    /* the references, from the model's shapes in their DH frames (hubo_arm_collision.ini) */
    double a[3], b[3], c[3], tool[3];
    frame_point(&ks.frame[3], -0.035, -0.35, 0, a);
    frame_point(&ks.frame[3], -0.035, 0, 0, b);
    frame_point(&ks.frame[3], 0, 0, 0, c);
    double upper = fmin(torso_capsule_distance(a, b, 0.05), torso_capsule_distance(b, c, 0.05));
    frame_point(&ks.frame[7], 0, 0, 0, a);
    frame_point(&ks.frame[7], 0, 0, -0.16, tool);
    double hand = fmin(torso_capsule_distance(a, tool, 0.045), torso_point_distance(tool) - 0.05);
    frame_point(&ks.frame[5], 0, -0.34, 0, a);
    frame_point(&ks.frame[5], 0, 0, 0, b);
    double forearm = torso_capsule_distance(a, b, 0.04);
    double got[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    print_message("torso proximities (libccd):");
    for (int k = 0; k < r.a.n_prox; k++) {
        const proximity_t *p = &r.a.prox[k];
        assert_true(p->link >= 1 && p->link <= 7);
        got[p->link] = r_to_double(p->distance_m);
        print_message(" link %d %.4f m", p->link, got[p->link]);
        /* the normal points from the torso to the link: the link's witness point lies outside the box */
        double w[3] = {r_to_double(p->point_m.x[0]), r_to_double(p->point_m.x[1]), r_to_double(p->point_m.x[2])};
        double nrm = 0;
        for (int i = 0; i < 3; i++) {
            nrm += r_to_double(p->normal.x[i]) * r_to_double(p->normal.x[i]);
        }
        assert_near(nrm, 1.0, 1e-9);
        assert_near(torso_point_distance(w), got[p->link], 1e-5);
        if (k > 0) {
            assert_true(r_to_double(r.a.prox[k - 1].distance_m) <= got[p->link]); /* nearest first */
        }
    }
    print_message("; reference: hand %.4f, upper arm %.4f, forearm %.4f m\n", hand, upper, forearm);
    assert_near(hand, 0.0224, 5e-4); /* the pose's own figures, computed apart (tools: numpy FK) */
    assert_near(upper, 0.042, 1e-3);
    assert_near(got[7], hand, 1e-5);
    assert_near(got[3], upper, 1e-5);
    assert_near(got[5], forearm, 1e-5);
    assert_near(r_to_double(r.a.prox[0].distance_m), hand, 1e-5);
    assert_int_equal(r.a.prox[0].link, 7);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_params_errors),
        cmocka_unit_test(test_torso_proximities_by_libccd),
        cmocka_unit_test(test_reach_needs_the_pelvis),
        cmocka_unit_test(test_fault_recovered_next_reach_runs),
        cmocka_unit_test(test_recovery_enables_after_the_activate),
        cmocka_unit_test(test_reach_waits_for_admission),
        cmocka_unit_test(test_pelvis_command),
        cmocka_unit_test(test_pelvis_moves_during_the_reach),
    };
    return cmocka_run_group_tests_name("app_body", tests, NULL, NULL);
}
