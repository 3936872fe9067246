/* The controller state machine: every accepted and refused transition. */
#include "test_support.h"

#include <string.h>

#include "supervisor.h"

static void test_normal_sequence(void **state)
{
    (void)state;
    supervisor_t s;
    sup_transition_t t;
    supervisor_init(&s);
    assert_int_equal(s.state, SUP_INIT);
    assert_false(supervisor_output(&s).torque_enabled);
    assert_int_equal(supervisor_event(&s, SUP_EV_GOAL, 0, 1, &t), SUP_REFUSED);
    assert_int_equal(supervisor_event(&s, SUP_EV_STARTUP_OK, 0, 2, &t), SUP_OK);
    assert_int_equal(t.from, SUP_INIT);
    assert_int_equal(t.to, SUP_IDLE);
    assert_int_equal(t.cycle, 2);
    assert_int_equal(supervisor_event(&s, SUP_EV_GOAL, 0, 3, &t), SUP_REFUSED);
    assert_string_equal(supervisor_refusal_reason(s.state, SUP_EV_GOAL), "arm not enabled (send enable first)");
    assert_int_equal(supervisor_event(&s, SUP_EV_ENABLE, 0, 4, &t), SUP_OK);
    assert_int_equal(s.state, SUP_HOLD);
    assert_true(supervisor_output(&s).torque_enabled);
    assert_false(supervisor_output(&s).trajectory_enabled);
    assert_int_equal(supervisor_event(&s, SUP_EV_GOAL, 0, 5, &t), SUP_OK);
    assert_int_equal(s.state, SUP_ACTIVE);
    assert_true(supervisor_output(&s).trajectory_enabled);
    assert_int_equal(supervisor_event(&s, SUP_EV_GOAL_DONE, 0, 6, &t), SUP_OK);
    assert_int_equal(s.state, SUP_HOLD);
    assert_int_equal(supervisor_event(&s, SUP_EV_IDLE, 0, 7, &t), SUP_OK);
    assert_int_equal(s.state, SUP_IDLE);
    assert_true(supervisor_output(&s).pucks_idle);
    assert_int_equal(s.n_transitions, 5);
}

static void test_fault_and_estop_latch(void **state)
{
    (void)state;
    supervisor_t s;
    sup_transition_t t;
    supervisor_init(&s);
    supervisor_event(&s, SUP_EV_STARTUP_OK, 0, 0, NULL);
    supervisor_event(&s, SUP_EV_ENABLE, 0, 0, NULL);
    supervisor_event(&s, SUP_EV_GOAL, 0, 0, NULL);
    assert_int_equal(supervisor_event(&s, SUP_EV_FAULT, 42, 10, &t), SUP_OK);
    assert_int_equal(s.state, SUP_FAULT);
    assert_int_equal(s.fault_code, 42);
    assert_int_equal(t.fault_code, 42);
    sup_output_t o = supervisor_output(&s);
    assert_false(o.torque_enabled);
    assert_true(o.pucks_idle);
    /* nothing but reset or estop leaves FAULT; a second fault keeps the first code */
    assert_int_equal(supervisor_event(&s, SUP_EV_ENABLE, 0, 11, &t), SUP_REFUSED);
    assert_int_equal(supervisor_event(&s, SUP_EV_GOAL, 0, 11, &t), SUP_REFUSED);
    assert_int_equal(supervisor_event(&s, SUP_EV_FAULT, 7, 12, &t), SUP_OK);
    assert_int_equal(s.fault_code, 42);
    assert_int_equal(supervisor_event(&s, SUP_EV_ESTOP, 0, 13, &t), SUP_OK);
    assert_int_equal(s.state, SUP_ESTOP);
    assert_int_equal(supervisor_event(&s, SUP_EV_FAULT, 1, 14, &t), SUP_REFUSED);
    assert_int_equal(supervisor_event(&s, SUP_EV_ENABLE, 0, 14, &t), SUP_REFUSED);
    assert_int_equal(supervisor_event(&s, SUP_EV_RESET, 0, 15, &t), SUP_OK);
    assert_int_equal(s.state, SUP_IDLE);
    assert_int_equal(s.fault_code, 0);
    assert_int_equal(supervisor_event(&s, (sup_event_t)99, 0, 16, &t), SUP_BAD_EVENT);
}

static void test_every_state_reaches_estop(void **state)
{
    (void)state;
    for (int st = 0; st < SUP_STATE_COUNT; st++) {
        supervisor_t s;
        supervisor_init(&s);
        s.state = (sup_state_t)st;
        assert_int_equal(supervisor_event(&s, SUP_EV_ESTOP, 0, 0, NULL), SUP_OK);
        assert_int_equal(s.state, SUP_ESTOP);
        assert_true(strlen(supervisor_state_name((sup_state_t)st)) > 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_normal_sequence),
        cmocka_unit_test(test_fault_and_estop_latch),
        cmocka_unit_test(test_every_state_reaches_estop),
    };
    return cmocka_run_group_tests_name("supervisor_" REAL_NAME, tests, NULL, NULL);
}
