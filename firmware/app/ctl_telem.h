/*
 * ctl_telem.h - the controller's LCM telemetry: the mapping from the controller's state
 * (app_ctl_t, the loop timing, the Puck bus) to the LCM types, and their publishing through
 * lcm_link (never blocks: a full queue drops and counts). Times are the control time in µs.
 */
#ifndef ARM_CTL_TELEM_H
#define ARM_CTL_TELEM_H

#include <stdint.h>

#include "app_ctl.h"
#include "can.h"
#include "lcm_link.h"
#include "rt.h"
#include "wam_bus.h"

typedef struct {
    lcm_link_t *link;
    armlcm_controller_status_t st;
    double weights[ARMLCM_STRATEGY_TELEMETRY_T_MAX_STRATEGIES];
    lcm_link_stats_buf_t lbuf;
    char robot[CHAIN_NAME_LEN];
    char reason[APP_REASON_LEN];
} ctl_telem_t;

/** supervisor state -> controller_status_t STATE_*. */
int8_t ctl_telem_state(sup_state_t s);
/**
 * strategy table index -> strategy_telemetry_t STRATEGY_*, the telemetry_id the strategy declares (NONE
 * when out of the table or the id is outside 0..MAX_STRATEGIES-1).
 */
int8_t ctl_telem_strategy(int idx);
/** The n_strategies the status carries: the largest declared telemetry id + 1. */
int ctl_telem_n_strategies(void);
/** hierarchy rule -> strategy_telemetry_t RULE_* (a trigger's rule: the id its strategy declares). */
int8_t ctl_telem_rule(hierarchy_rule_t r);
/** The RULE_* of one cycle's decision (a plug-in's rule through h->rule_def). */
int8_t ctl_telem_rule_of(const hierarchy_result_t *h);
/**
 * can_stats_t BUS_*: the worse of the Puck link's status (FAULT = bus-off, DEGRADED = warning) and
 * the CAN endpoint's error state (can_get_state).
 */
int8_t ctl_telem_bus_state(wam_link_status_t link, can_state_t can);

/** ARM_STATUS: state, strategy, timing (rs), CAN (wb, bus_load 0..1) and LCM counters. */
void ctl_telem_status(ctl_telem_t *T, const app_ctl_t *a, const rt_stats_t *rs, const wam_bus_t *wb,
                      double bus_load);
/** ARM_JOINT_STATE and ARM_JOINT_SETPOINT. */
void ctl_telem_joint_state(ctl_telem_t *T, const app_ctl_t *a);
/** ARM_TRAJ_STATUS of goal goal_id in state (trajectory_status_t STATE_*), with reason. */
void ctl_telem_traj(ctl_telem_t *T, const app_ctl_t *a, int state, int32_t goal_id, const char *reason);
/** ARM_FAULT of fault event fe. */
void ctl_telem_fault(ctl_telem_t *T, const app_ctl_t *a, const app_fault_event_t *fe);

#endif
