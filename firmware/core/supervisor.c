#include "supervisor.h"

#define X (-1) /* refused */

/* next[state][event]; X = refused. FAULT and ESTOP reach every state's row. */
static const int8_t next_state[SUP_STATE_COUNT][SUP_EV_COUNT] = {
    /*            STARTUP_OK STARTUP_FAILED ENABLE    IDLE      GOAL        GOAL_DONE HOLD      FAULT      ESTOP      RESET */
    [SUP_INIT] = {SUP_IDLE, SUP_FAULT, X, X, X, X, X, SUP_FAULT, SUP_ESTOP, X},
    [SUP_IDLE] = {X, X, SUP_HOLD, SUP_IDLE, X, X, X, SUP_FAULT, SUP_ESTOP, SUP_IDLE},
    [SUP_HOLD] = {X, X, SUP_HOLD, SUP_IDLE, SUP_ACTIVE, X, SUP_HOLD, SUP_FAULT, SUP_ESTOP, X},
    [SUP_ACTIVE] = {X, X, X, SUP_IDLE, SUP_ACTIVE, SUP_HOLD, SUP_HOLD, SUP_FAULT, SUP_ESTOP, X},
    [SUP_FAULT] = {X, X, X, X, X, X, X, SUP_FAULT, SUP_ESTOP, SUP_IDLE},
    [SUP_ESTOP] = {X, X, X, X, X, X, X, X, SUP_ESTOP, SUP_IDLE},
};

static const char *const state_names[SUP_STATE_COUNT] = {"init", "idle", "hold", "active", "fault", "estop"};
static const char *const event_names[SUP_EV_COUNT] = {"startup_ok", "startup_failed", "enable", "idle", "goal",
                                                      "goal_done",  "hold",           "fault",  "estop", "reset"};

_Static_assert(sizeof state_names / sizeof state_names[0] == SUP_STATE_COUNT, "state names match the states");
_Static_assert(sizeof event_names / sizeof event_names[0] == SUP_EV_COUNT, "event names match the events");

void supervisor_init(supervisor_t *s)
{
    s->state = SUP_INIT;
    s->fault_code = 0;
    s->n_transitions = 0;
    s->last.from = SUP_INIT;
    s->last.to = SUP_INIT;
    s->last.event = SUP_EV_COUNT;
    s->last.fault_code = 0;
    s->last.cycle = 0;
}

sup_result_t supervisor_event(supervisor_t *s, sup_event_t ev, int32_t fault_code, uint32_t cycle,
                              sup_transition_t *t)
{
    if ((unsigned)ev >= (unsigned)SUP_EV_COUNT || (unsigned)s->state >= (unsigned)SUP_STATE_COUNT) {
        return SUP_BAD_EVENT;
    }
    int nx = next_state[s->state][ev];
    if (nx == X) {
        return SUP_REFUSED;
    }
    sup_transition_t tr;
    tr.from = s->state;
    tr.to = (sup_state_t)nx;
    tr.event = ev;
    tr.fault_code = ev == SUP_EV_FAULT || ev == SUP_EV_STARTUP_FAILED ? fault_code : 0;
    tr.cycle = cycle;
    if (tr.to == SUP_FAULT && s->state != SUP_FAULT) {
        s->fault_code = tr.fault_code;
    } else if (tr.to != SUP_FAULT) {
        s->fault_code = 0;
    }
    s->state = tr.to;
    s->n_transitions++;
    s->last = tr;
    if (t) {
        *t = tr;
    }
    return SUP_OK;
}

sup_output_t supervisor_output(const supervisor_t *s)
{
    sup_output_t o = {false, false, true};
    if (s->state == SUP_HOLD || s->state == SUP_ACTIVE) {
        o.torque_enabled = true;
        o.pucks_idle = false;
        o.trajectory_enabled = s->state == SUP_ACTIVE;
    }
    return o;
}

const char *supervisor_state_name(sup_state_t st)
{
    return (unsigned)st < (unsigned)SUP_STATE_COUNT ? state_names[st] : "unknown";
}

const char *supervisor_event_name(sup_event_t ev)
{
    return (unsigned)ev < (unsigned)SUP_EV_COUNT ? event_names[ev] : "unknown";
}

const char *supervisor_refusal_reason(sup_state_t st, sup_event_t ev)
{
    if ((unsigned)st >= (unsigned)SUP_STATE_COUNT || (unsigned)ev >= (unsigned)SUP_EV_COUNT) {
        return "unknown state or event";
    }
    if (next_state[st][ev] != X) {
        return "";
    }
    switch (st) {
    case SUP_INIT:
        return "start-up sequence not finished";
    case SUP_IDLE:
        return ev == SUP_EV_GOAL ? "arm not enabled (send enable first)" : "not accepted while idle";
    case SUP_HOLD:
        return "not accepted while holding";
    case SUP_ACTIVE:
        return "not accepted while a trajectory runs";
    case SUP_FAULT:
        return "in fault: reset first";
    case SUP_ESTOP:
        return "E-stop: reset first";
    default:
        return "refused";
    }
}
