/*
 * ctl_goal.h - goals into the controller: a scenario's goal or an ARM_GOAL message as an app_goal_t,
 * and an ARM_GOAL through the controller's handler (refusals published as ARM_FAULT and
 * ARM_TRAJ_STATUS REJECTED).
 */
#ifndef ARM_CTL_GOAL_H
#define ARM_CTL_GOAL_H

#include <stdbool.h>
#include <stddef.h>

#include "app_ctl.h"
#include "ctl_report.h"
#include "ctl_telem.h"
#include "scenario_config.h"

/** Scenario goal sg as goal number id. */
void ctl_goal_from_scenario(const scn_goal_t *sg, int id, app_goal_t *g);
/** An ARM_GOAL as an app_goal_t; -1 with the reason in why when the controller cannot take its frame. */
int ctl_goal_from_lcm(const armlcm_cartesian_goal_t *m, app_goal_t *g, char *why, size_t len);
/**
 * Hands ARM_GOAL m to app (app_ctl_post_goal: its cheap checks now, the admission in slices over the
 * next cycles, never unbounded work in this call); *refused says whether it was refused at once. Every
 * refusal, now or when its admission ends, is published (ARM_FAULT, ARM_TRAJ_STATUS REJECTED) from the
 * goal_refused fault by the loop's fault drain.
 */
void ctl_goal_handle(ctl_telem_t *T, app_ctl_t *app, ctl_fault_log_t *log, const armlcm_cartesian_goal_t *m,
                     bool *refused);

#endif
