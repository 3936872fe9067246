/*
 * supervisor.h - the controller's state machine (init, idle, hold, active,
 * fault, E-stop), table-driven in the manner of the Crazyflie supervisor.
 *
 * States and what the arm does in each:
 *   INIT    start-up sequence running; no torque.
 *   IDLE    pucks idle (motors brake, torque commands ignored); no torque.
 *   HOLD    torque on: hold the last set-point with gravity compensation.
 *   ACTIVE  torque on: follow the trajectory (strategy hierarchy + square solve).
 *   FAULT   a fault was detected; torque off and pucks idled (safe state). Leaves only by RESET.
 *   ESTOP   emergency stop; torque off and pucks idled. Leaves only by RESET.
 * Every transition is reported with its event and reason so the app can
 * publish it; an event a state does not accept is refused with a reason and
 * changes nothing.
 */
#ifndef ARM_SUPERVISOR_H
#define ARM_SUPERVISOR_H

#include <stdbool.h>
#include <stdint.h>

typedef enum {
    SUP_INIT = 0,
    SUP_IDLE,
    SUP_HOLD,
    SUP_ACTIVE,
    SUP_FAULT,
    SUP_ESTOP,
    SUP_STATE_COUNT
} sup_state_t;

typedef enum {
    SUP_EV_STARTUP_OK = 0, /* start-up sequence completed */
    SUP_EV_STARTUP_FAILED, /* start-up sequence failed (a fault) */
    SUP_EV_ENABLE,         /* operator: enable torque (hold here) */
    SUP_EV_IDLE,           /* operator: idle the arm */
    SUP_EV_GOAL,           /* a valid goal was accepted */
    SUP_EV_GOAL_DONE,      /* the trajectory finished */
    SUP_EV_HOLD,           /* operator or planner: stop and hold */
    SUP_EV_FAULT,          /* any detected fault (code given separately) */
    SUP_EV_ESTOP,          /* operator or safety module E-stop */
    SUP_EV_RESET,          /* operator: clear a fault or E-stop (to IDLE) */
    SUP_EV_COUNT
} sup_event_t;

typedef enum {
    SUP_OK = 0,
    SUP_REFUSED, /* the event is not accepted in the current state */
    SUP_BAD_EVENT,
} sup_result_t;

/** What the current state allows the cycle to do. */
typedef struct {
    bool torque_enabled;     /* servo torques may be sent */
    bool trajectory_enabled; /* the trajectory/hierarchy runs */
    bool pucks_idle;         /* the pucks should be in MODE IDLE */
} sup_output_t;

/** One transition, for telemetry. */
typedef struct {
    sup_state_t from;
    sup_state_t to;
    sup_event_t event;
    int32_t fault_code; /* for SUP_EV_FAULT, else 0 */
    uint32_t cycle;     /* control cycle of the transition */
} sup_transition_t;

typedef struct {
    sup_state_t state;
    int32_t fault_code;     /* the fault that put us in FAULT (0 otherwise) */
    uint32_t n_transitions; /* count since init */
    sup_transition_t last;  /* the most recent transition */
} supervisor_t;

/** Starts in SUP_INIT. */
void supervisor_init(supervisor_t *s);

/**
 * Applies event ev at control cycle `cycle` (fault_code only for
 * SUP_EV_FAULT). Returns SUP_OK and fills *t (if not NULL) when the state
 * changed or the event was accepted in place, SUP_REFUSED when the current
 * state does not accept the event (nothing changes).
 */
sup_result_t supervisor_event(supervisor_t *s, sup_event_t ev, int32_t fault_code, uint32_t cycle,
                              sup_transition_t *t);

/** What the current state allows. */
sup_output_t supervisor_output(const supervisor_t *s);

/** Lower-case name of a state ("init", "idle", "hold", "active", "fault", "estop"). */
const char *supervisor_state_name(sup_state_t st);

/** Lower-case name of an event ("enable", "fault", ...). */
const char *supervisor_event_name(sup_event_t ev);

/** Why an event is refused in a state ("not enabled", ...), or "" if accepted. */
const char *supervisor_refusal_reason(sup_state_t st, sup_event_t ev);

#endif
