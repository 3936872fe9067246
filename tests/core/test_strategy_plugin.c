/* A strategy added as a plug-in (docs/redundancy.md, "Adding a strategy"): the test-only strategy
 * "probe" (strategy_probe.c) is registered through the same table as the firmware's strategies, by
 * one line in the test build of the table (strategy_table_probe.c). Checked: its config keys [probe]
 * are read and range-checked (a bad value refused with file, section, key and range), its defaults
 * and the core's check come from its declaration, the hierarchy takes its trigger in its tier and
 * order (after the incident tier and MJAC, before S/JVEM's velocity line, never in geometric mode),
 * and its telemetry id, rule name and goal policy are the declared ones. Every check fails when the
 * table line is removed (strategy_find("probe") < 0). */
#include "test_support.h"

#include <stdio.h>
#include <string.h>

#include "controller_config.h"
#include "redundancy.h"
#include "strategy/strategy.h"

static const real_t Q_REG[7] = {R_INIT(0.3), R_INIT(0.6), R_INIT(0.0), R_INIT(1.6), R_INIT(-0.3), R_INIT(0.7), R_INIT(0.2)};

static int probe(void)
{
    int i = strategy_find("probe");
    assert_true(i >= 0); /* registered through the table */
    return i;
}

static void test_registered(void **state)
{
    (void)state;
    int i = probe();
    assert_int_equal(i, strategy_count - 1); /* appended after the firmware's seven */
    assert_int_equal(strategy_count, 8);
    const strategy_t *s = strategy_table[i];
    assert_int_equal(s->tier, STRATEGY_TIER_PREVENTION);
    assert_int_equal(s->telemetry_id, 7); /* its own strategy_telemetry_t id, next to ESCAPE = 6 */
    for (int k = 0; k < i; k++) {
        assert_true(strategy_table[k]->telemetry_id != s->telemetry_id);
    }
    int bad = -2;
    assert_true(strategy_table_check(&bad)); /* its declaration is well-formed, its ids unique */
    assert_int_equal(bad, -1);
    /* the one policy enumeration takes its name from the table */
    assert_int_equal(strategy_policy_find("probe"), 8);
    assert_string_equal(strategy_policy_name(8), "probe");
    assert_int_equal(strategy_policy_strategy(8), i);
    /* the hierarchy's lines in order: incident (fcc_oa), then prevention by order: sjvem 10, mjac 20,
     * probe 25, sjvem 30, escape 40 */
    hierarchy_state_t h;
    hierarchy_reset(&h);
    static const char *const order[] = {"fcc_oa", "sjvem", "mjac", "probe", "sjvem", "escape"};
    assert_int_equal(h.n_lines, 6);
    for (int l = 0; l < h.n_lines; l++) {
        assert_string_equal(strategy_table[h.line[l].strategy]->name, order[l]);
    }
}

static void test_defaults_and_check(void **state)
{
    (void)state;
    int i = probe();
    chain_model_t m;
    ts_load_robot("wam7", &m);
    redundancy_params_t p;
    redundancy_params_default(&p);
    assert_near(r_to_double(p.strategy_param[i][0]), 0.01, REAL_EPSILON);
    assert_near(r_to_double(p.strategy_param[i][1]), 3.0, REAL_EPSILON);
    assert_near(r_to_double(p.strategy_param[i][2]), 0.0, 0);
    assert_int_equal(redundancy_params_check(&m, &p), RED_OK);
    int bad = -2;
    assert_true(strategy_params_check(&p, m.n_joints, &bad));
    assert_int_equal(bad, -1);
    /* out of its declared range [-0.5, 0.5]: the core refuses the parameters, naming the strategy */
    p.strategy_param[i][0] = R(0.75);
    assert_int_equal(redundancy_params_check(&m, &p), RED_ERR_BAD_INPUT);
    assert_false(strategy_params_check(&p, m.n_joints, &bad));
    assert_int_equal(bad, i);
    p.strategy_param[i][0] = R(-0.5); /* the bound itself is inside */
    assert_int_equal(redundancy_params_check(&m, &p), RED_OK);
    p.strategy_param[i][2] = R(-0.01); /* band_rad >= 0 */
    assert_int_equal(redundancy_params_check(&m, &p), RED_ERR_BAD_INPUT);
}

static void expect_error(const char *text, const char *msg)
{
    redundancy_params_t p;
    char err[256];
    assert_int_equal(controller_config_parse_string(text, "probe.ini", &p, err, sizeof err), -1);
    printf("  refused: %s\n", err);
    assert_non_null(strstr(err, msg));
}

static void test_config_keys(void **state)
{
    (void)state;
    int i = probe();
    redundancy_params_t p;
    char err[256];
    const char *text = "[probe]\nrate_rad_s = -0.2\ntrigger_rad = 0.5\nband_rad = 0.1\n[sjvem]\ndet_weight = 4\n";
    assert_int_equal(controller_config_parse_string(text, "probe.ini", &p, err, sizeof err), 0);
    assert_near(r_to_double(p.strategy_param[i][0]), -0.2, REAL_EPSILON);
    assert_near(r_to_double(p.strategy_param[i][1]), 0.5, REAL_EPSILON);
    assert_near(r_to_double(p.strategy_param[i][2]), 0.1, REAL_EPSILON);
    assert_near(r_to_double(p.sjvem_det_weight), 4.0, REAL_EPSILON); /* the named fields beside it */
    expect_error("[probe]\nrate_rad_s = 0.9\n", "probe.ini:2: [probe] rate_rad_s: '0.9' must be in [-0.5, 0.5]");
    expect_error("[probe]\nband_rad = -1\n", "[probe] band_rad: '-1' must be >= 0");
    expect_error("[probe]\ntrigger_rad = x\n", "[probe] trigger_rad: 'x' is not a number");
    expect_error("[probe]\nrate_rad_s = 0.1\nrate_rad_s = 0.2\n", "[probe] rate_rad_s: given twice");
    expect_error("[probe]\ngain = 1\n", "[probe] gain: unknown key");
    expect_error("[hierarchy]\nfree_strategy = nothing\n", "(fcc_oa sjvem mjac ieo explicit hold escape probe)");
    /* its name is a strategy the hierarchy keys take */
    assert_int_equal(controller_config_parse_string("[hierarchy]\nfree_strategy = probe\n", "probe.ini", &p, err,
                                                    sizeof err),
                     0);
    assert_int_equal(p.free_strategy, i);
}

typedef struct {
    int cycles;
    int probe_fired;   /* cycles the probe's crisp rule fired */
    int probe_active;  /* cycles it had the largest weight */
    int mjac_fired;
    int fcc_fired;
    double probe_weight_max;
    double theta_rate_last;
    int fails;
} prun_t;

/* 0.3 s holding the pose at Q_REG (θ3 = 0), tau3 (N·m) on joint 3 as the external torque. */
static prun_t run(const redundancy_params_t *p, double tau3)
{
    chain_model_t m;
    ts_load_robot("wam7", &m);
    frame_t f;
    traj_t hold;
    assert_int_equal(kinematics_fk(&m, Q_REG, &f), KIN_OK);
    assert_int_equal(traj_hold(&hold, &f, R(100.0)), TRAJ_OK);
    assert_int_equal(redundancy_params_check(&m, p), RED_OK);
    static redundancy_state_t st;
    redundancy_reset(&st, &m, Q_REG);
    int i = probe();
    prun_t r;
    memset(&r, 0, sizeof r);
    real_t tau[7] = {R_INIT(0.0), R_INIT(0.0), R_INIT(0.0), R_INIT(0.0), R_INIT(0.0), R_INIT(0.0), R_INIT(0.0)};
    tau[2] = r_from_double(tau3);
    for (int k = 0; k < 150; k++) {
        real_t qm[CHAIN_MAX_JOINTS];
        memcpy(qm, st.q_cmd, sizeof qm);
        redundancy_input_t in = {.q_meas = qm, .tau_ext_nm = tau};
        redundancy_setpoint_t sp;
        redundancy_telemetry_t tm;
        if (redundancy_step(&m, p, &hold, &st, &in, &sp, &tm) != RED_OK) {
            r.fails++;
            continue;
        }
        r.cycles++;
        if (tm.hier.rule == HIER_RULE_PLUGIN) {
            assert_non_null(tm.hier.rule_def);
            assert_string_equal(tm.hier.rule_def->name, "probe_angle");
            assert_int_equal(tm.hier.rule_def->telemetry_rule, 5);
            assert_int_equal(tm.hier.rule_strategy, i);
            r.probe_fired++;
        }
        r.mjac_fired += tm.hier.rule == HIER_RULE_MJAC_LIMIT;
        r.fcc_fired += tm.hier.rule == HIER_RULE_FCC_TORQUE;
        r.probe_active += tm.hier.active == i;
        r.probe_weight_max = fmax(r.probe_weight_max, r_to_double(tm.hier.weight[i]));
        r.theta_rate_last = r_to_double(tm.hier.theta_rate_rad_s);
    }
    return r;
}

static void test_tier_in_the_hierarchy(void **state)
{
    (void)state;
    int i = probe();
    redundancy_params_t p;
    redundancy_params_default(&p);
    p.strategy_param[i][0] = R(0.05); /* the rate the probe asks for (rad/s) */

    /* default trigger 3 rad: θ3 = 0 never exceeds it, the probe takes no weight */
    prun_t r = run(&p, 0.0);
    printf("  trigger 3 rad: probe fired %d, weight max %.3f, θ̇3 %.4f rad/s\n", r.probe_fired, r.probe_weight_max,
           r.theta_rate_last);
    assert_int_equal(r.fails, 0);
    assert_int_equal(r.probe_fired, 0);
    assert_near(r.probe_weight_max, 0.0, 0);

    /* trigger under θ3: its line fires and, the tiers above it quiet, it takes the whole weight and
     * drives the fixed joint at its rate */
    p.strategy_param[i][1] = R(-0.5);
    r = run(&p, 0.0);
    printf("  trigger -0.5 rad: probe fired %d/%d, active %d, weight max %.3f, θ̇3 %.4f rad/s\n", r.probe_fired,
           r.cycles, r.probe_active, r.probe_weight_max, r.theta_rate_last);
    assert_int_equal(r.fails, 0);
    assert_int_equal(r.probe_fired, r.cycles);
    assert_int_equal(r.probe_active, r.cycles);
    assert_near(r.probe_weight_max, 1.0, 0);
    assert_near(r.theta_rate_last, 0.05, TOL(1e-6, 1e-4, 2e-3));

    /* MJAC's line (order 20) ranks before the probe's (25): with every joint inside MJAC's margin,
     * MJAC takes the weight */
    redundancy_params_t pm = p;
    pm.mjac_margin_rad = R(3.0);
    pm.mjac_band_rad = R_ZERO;
    r = run(&pm, 0.0);
    printf("  with MJAC firing: mjac fired %d, probe fired %d, probe weight max %.3f\n", r.mjac_fired, r.probe_fired,
           r.probe_weight_max);
    assert_int_equal(r.mjac_fired, r.cycles);
    assert_int_equal(r.probe_fired, 0);
    assert_near(r.probe_weight_max, 0.0, 0);

    /* the incident tier ranks before the whole prevention tier */
    redundancy_params_t pt = p;
    pt.torque_band_nm = R_ZERO;
    r = run(&pt, 6.0); /* 6 N·m on joint 3, threshold 3 N·m */
    printf("  with a torque incident: fcc fired %d, probe fired %d, probe weight max %.3f\n", r.fcc_fired,
           r.probe_fired, r.probe_weight_max);
    assert_int_equal(r.fcc_fired, r.cycles);
    assert_int_equal(r.probe_fired, 0);
    assert_near(r.probe_weight_max, 0.0, 0);

    /* geometric mode weighs the incident tier and the regions only */
    redundancy_params_t pg = p;
    pg.mode = HIER_MODE_GEOMETRIC;
    r = run(&pg, 0.0);
    assert_int_equal(r.probe_fired, 0);
    assert_near(r.probe_weight_max, 0.0, 0);

    /* as a region's default policy it is weighed like any policy */
    pg.default_policy = i;
    r = run(&pg, 0.0);
    printf("  default policy (geometric): probe active %d/%d, θ̇3 %.4f rad/s\n", r.probe_active, r.cycles,
           r.theta_rate_last);
    assert_int_equal(r.probe_active, r.cycles);
    assert_near(r.theta_rate_last, 0.05, TOL(1e-6, 1e-4, 2e-3));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_registered),
        cmocka_unit_test(test_defaults_and_check),
        cmocka_unit_test(test_config_keys),
        cmocka_unit_test(test_tier_in_the_hierarchy),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
