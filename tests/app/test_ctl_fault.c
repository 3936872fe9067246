/* tests/app/test_ctl_fault.c - the controller's fault injection keys and bad goals
 * (firmware/app/ctl_fault.c), and the telemetry's mapping of states to the LCM enums
 * (firmware/app/ctl_telem.c). */
#include <math.h>
#include <string.h>

#include "ctl_fault.h"
#include "ctl_telem.h"
#include "test_support.h"

static void test_fault_keys(void **state)
{
    (void)state;
    ctl_fault_t cf;
    ctl_fault_seen_t seen;
    char err[200];
    ctl_fault_init(&cf, &seen);
    assert_int_equal(cf.start_cycle, -1);
    assert_int_equal(seen.first_fault_cycle, -1);
    assert_int_equal(ctl_fault_parse(&cf, "start_s=1.5", 500, err, sizeof err), 2);
    assert_int_equal(cf.start_cycle, 750);
    assert_int_equal(ctl_fault_parse(&cf, "start_s=0", 500, err, sizeof err), 2);
    assert_int_equal(cf.start_cycle, 1);
    assert_int_equal(ctl_fault_parse(&cf, "estop=1", 500, err, sizeof err), 0);
    assert_true(cf.estop && cf.any_ctl_key);
    assert_int_equal(ctl_fault_parse(&cf, "ctl_kill=1", 500, err, sizeof err), 0);
    assert_true(cf.kill);
    assert_int_equal(ctl_fault_parse(&cf, "goal=joint_limit", 500, err, sizeof err), 0);
    assert_int_equal(cf.goal, CTL_FI_GOAL_JOINT_LIMIT);
    assert_int_equal(ctl_fault_parse(&cf, "reply_timeout_s=0.01", 500, err, sizeof err), 0);
    assert_near(cf.reply_timeout_s, 0.01, 0);
    assert_int_equal(ctl_fault_parse(&cf, "ctl_stall_s=0.03", 500, err, sizeof err), 0);
    assert_near(cf.stall_s, 0.03, 0);
    /* the simulator's keys are not the controller's */
    assert_int_equal(ctl_fault_parse(&cf, "can_drop_pct=5", 500, err, sizeof err), 1);
    /* bad values */
    assert_int_equal(ctl_fault_parse(&cf, "estop=2", 500, err, sizeof err), -1);
    assert_non_null(strstr(err, "estop"));
    assert_int_equal(ctl_fault_parse(&cf, "start_s=-1", 500, err, sizeof err), -1);
    assert_int_equal(ctl_fault_parse(&cf, "start_s=0x1", 500, err, sizeof err), -1);
    assert_int_equal(ctl_fault_parse(&cf, "goal=far", 500, err, sizeof err), -1);
    assert_int_equal(ctl_fault_parse(&cf, "reply_timeout_s=20", 500, err, sizeof err), -1);
    assert_int_equal(ctl_fault_parse(&cf, "estop", 500, err, sizeof err), -1);
    assert_int_equal(ctl_fault_parse(&cf, "ctl_stall_s=0", 500, err, sizeof err), -1);
    assert_int_equal(ctl_fault_parse(&cf, "ctl_stall_s=2", 500, err, sizeof err), -1);
    assert_non_null(strstr(err, "ctl_stall_s"));
    assert_int_equal(ctl_fault_parse(&cf, "ctl_stall_s=nan", 500, err, sizeof err), -1);
}

static void test_bad_goals(void **state)
{
    (void)state;
    const double tool[3] = {0.3, 0.4, 0.5};
    armlcm_cartesian_goal_t m;
    ctl_fault_bad_goal(CTL_FI_GOAL_NAN, tool, 2.6, &m);
    assert_true(isnan(m.target.position_m[0]));
    assert_int_equal(m.goal_id, 901);
    ctl_fault_bad_goal(CTL_FI_GOAL_INF, tool, 2.6, &m);
    assert_true(isinf(m.target.position_m[2]));
    ctl_fault_bad_goal(CTL_FI_GOAL_OUT_OF_WORKSPACE, tool, 2.6, &m);
    assert_near(m.target.position_m[0], 3.0, 0);
    ctl_fault_bad_goal(CTL_FI_GOAL_UNREACHABLE, tool, 2.6, &m);
    assert_near(hypot(m.target.position_m[0], m.target.position_m[1]), 0, 0);
    /* joint limit: same radius and height, azimuth 0.25 rad past joint 1's limit */
    ctl_fault_bad_goal(CTL_FI_GOAL_JOINT_LIMIT, tool, 2.6, &m);
    assert_near(hypot(m.target.position_m[0], m.target.position_m[1]), 0.5, 1e-12);
    assert_near(atan2(m.target.position_m[1], m.target.position_m[0]), 2.85, 1e-12);
    assert_near(m.target.position_m[2], 0.5, 0);
    assert_near(m.speed_m_s, 0.1, 0);
    assert_int_equal(m.frame, ARMLCM_CARTESIAN_GOAL_T_FRAME_BASE);
}

static void test_telemetry_mapping(void **state)
{
    (void)state;
    assert_int_equal(ctl_telem_state(SUP_HOLD), ARMLCM_CONTROLLER_STATUS_T_STATE_HOLD);
    assert_int_equal(ctl_telem_state(SUP_ESTOP), ARMLCM_CONTROLLER_STATUS_T_STATE_ESTOP);
    assert_int_equal(ctl_telem_strategy(-1), ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_NONE);
    assert_int_equal(ctl_telem_rule(HIER_RULE_MJAC_LIMIT), ARMLCM_STRATEGY_TELEMETRY_T_RULE_JOINT_LIMIT);
    /* each strategy's declared telemetry id is the LCM type's (escape no longer reported as S/JVEM) */
    assert_int_equal(ctl_telem_strategy(strategy_find("fcc_oa")), ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_FCC_OA);
    assert_int_equal(ctl_telem_strategy(strategy_find("sjvem")), ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_SJVEM);
    assert_int_equal(ctl_telem_strategy(strategy_find("mjac")), ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_MJAC);
    assert_int_equal(ctl_telem_strategy(strategy_find("ieo")), ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_IEO);
    assert_int_equal(ctl_telem_strategy(strategy_find("explicit")), ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_EXPLICIT);
    assert_int_equal(ctl_telem_strategy(strategy_find("hold")), ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_FIXED);
    assert_int_equal(ctl_telem_strategy(strategy_find("escape")), ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_ESCAPE);
    assert_int_equal(ctl_telem_n_strategies(), ARMLCM_STRATEGY_TELEMETRY_T_STRATEGY_ESCAPE + 1);
    assert_int_equal(ctl_telem_rule(HIER_RULE_ESCAPE), ARMLCM_STRATEGY_TELEMETRY_T_RULE_SINGULARITY);
    assert_int_equal(ctl_telem_rule(HIER_RULE_FCC_PROXIMITY), ARMLCM_STRATEGY_TELEMETRY_T_RULE_OBSTACLE);
    assert_int_equal(ctl_telem_rule(HIER_RULE_DEFAULT_POLICY), ARMLCM_STRATEGY_TELEMETRY_T_RULE_REGION);
    /* the one policy enumeration: names from the table, ids those of cartesian_goal_t */
    static const struct {
        const char *name;
        int id;
    } pol[] = {
        {"hierarchy", ARMLCM_CARTESIAN_GOAL_T_POLICY_HIERARCHY},
        {"fixed", ARMLCM_CARTESIAN_GOAL_T_POLICY_FIXED},
        {"sine", ARMLCM_CARTESIAN_GOAL_T_POLICY_SINE},
        {"regions", ARMLCM_CARTESIAN_GOAL_T_POLICY_REGIONS},
        {"fcc_oa", ARMLCM_CARTESIAN_GOAL_T_POLICY_FCC_OA},
        {"sjvem", ARMLCM_CARTESIAN_GOAL_T_POLICY_SJVEM},
        {"mjac", ARMLCM_CARTESIAN_GOAL_T_POLICY_MJAC},
        {"ieo", ARMLCM_CARTESIAN_GOAL_T_POLICY_IEO},
    };
    for (unsigned i = 0; i < sizeof pol / sizeof pol[0]; i++) {
        assert_int_equal(strategy_policy_find(pol[i].name), pol[i].id);
        assert_string_equal(strategy_policy_name(pol[i].id), pol[i].name);
    }
    assert_int_equal(APP_POLICY_HIERARCHY, ARMLCM_CARTESIAN_GOAL_T_POLICY_HIERARCHY);
    assert_int_equal(APP_POLICY_FIXED, strategy_policy_find("fixed"));
    assert_int_equal(APP_POLICY_SINE, strategy_policy_find("sine"));
    assert_int_equal(APP_POLICY_REGIONS, ARMLCM_CARTESIAN_GOAL_T_POLICY_REGIONS);
    assert_int_equal(strategy_policy_strategy(APP_POLICY_FIXED), strategy_find("hold"));
    assert_int_equal(strategy_policy_strategy(APP_POLICY_SINE), strategy_find("explicit"));
    assert_int_equal(strategy_policy_strategy(APP_POLICY_HIERARCHY), -1);
    assert_int_equal(strategy_policy_find("escape"), -1); /* not a goal policy */
    assert_null(strategy_policy_name(8));
    /* the bus state: the worse of the Puck link and the CAN controller's error state */
    assert_int_equal(ctl_telem_bus_state(WAM_LINK_OK, CAN_STATE_ERROR_ACTIVE), ARMLCM_CAN_STATS_T_BUS_ACTIVE);
    assert_int_equal(ctl_telem_bus_state(WAM_LINK_OK, CAN_STATE_ERROR_WARNING), ARMLCM_CAN_STATS_T_BUS_WARNING);
    assert_int_equal(ctl_telem_bus_state(WAM_LINK_OK, CAN_STATE_ERROR_PASSIVE), ARMLCM_CAN_STATS_T_BUS_PASSIVE);
    assert_int_equal(ctl_telem_bus_state(WAM_LINK_DEGRADED, CAN_STATE_ERROR_PASSIVE), ARMLCM_CAN_STATS_T_BUS_PASSIVE);
    assert_int_equal(ctl_telem_bus_state(WAM_LINK_OK, CAN_STATE_BUS_OFF), ARMLCM_CAN_STATS_T_BUS_OFF);
    assert_int_equal(ctl_telem_bus_state(WAM_LINK_FAULT, CAN_STATE_ERROR_ACTIVE), ARMLCM_CAN_STATS_T_BUS_OFF);
    assert_int_equal(ctl_telem_bus_state(WAM_LINK_DEGRADED, CAN_STATE_ERROR_ACTIVE), ARMLCM_CAN_STATS_T_BUS_WARNING);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fault_keys),
        cmocka_unit_test(test_bad_goals),
        cmocka_unit_test(test_telemetry_mapping),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
