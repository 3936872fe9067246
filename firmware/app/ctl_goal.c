#include "ctl_goal.h"

#include <stdio.h>
#include <string.h>

void ctl_goal_from_scenario(const scn_goal_t *sg, int id, app_goal_t *g)
{
    memset(g, 0, sizeof *g);
    g->goal_id = id;
    g->has_start = sg->has_start;
    memcpy(g->start_m, sg->start_m, sizeof g->start_m);
    memcpy(g->target_m, sg->target_m, sizeof g->target_m);
    g->speed_m_s = sg->speed_m_s;
    g->loop = sg->loop == SCN_LOOP_OPEN ? APP_LOOP_OPEN : APP_LOOP_CLOSED;
    g->policy = (int)sg->policy;
    g->fixed_joint = sg->fixed_joint;
    g->sine_amplitude_rad = sg->sine_amplitude_rad;
    g->sine_period_s = sg->sine_period_s;
}

int ctl_goal_from_lcm(const armlcm_cartesian_goal_t *m, app_goal_t *g, char *why, size_t len)
{
    memset(g, 0, sizeof *g);
    g->goal_id = m->goal_id;
    if (m->frame != ARMLCM_CARTESIAN_GOAL_T_FRAME_BASE) {
        snprintf(why, len, "goal %d refused: only FRAME_BASE goals are supported", (int)m->goal_id);
        return -1;
    }
    g->hold = m->kind == ARMLCM_CARTESIAN_GOAL_T_KIND_HOLD;
    g->has_start = m->kind == ARMLCM_CARTESIAN_GOAL_T_KIND_LINE;
    for (int i = 0; i < 3; i++) {
        g->start_m[i] = m->start_m[i];
        g->target_m[i] = m->target.position_m[i];
    }
    g->has_orientation = true;
    for (int i = 0; i < 4; i++) {
        g->target_quat_wxyz[i] = m->target.quat_wxyz[i];
    }
    g->speed_m_s = m->speed_m_s;
    g->angular_speed_rad_s = m->angular_speed_rad_s;
    g->loop = m->loop;
    g->policy = m->policy;
    g->fixed_joint = m->fixed_joint < 0 ? 0 : m->fixed_joint + 1;
    g->sine_amplitude_rad = m->sine_amplitude_rad;
    g->sine_period_s = m->sine_period_s;
    return 0;
}

/* An ARM_GOAL message through the controller's own handler (what the loop does with a decoded goal). */
void ctl_goal_handle(ctl_telem_t *T, app_ctl_t *app, ctl_fault_log_t *log, const armlcm_cartesian_goal_t *m,
                     bool *refused)
{
    char why[APP_REASON_LEN];
    app_goal_t g;
    *refused = false;
    if (ctl_goal_from_lcm(m, &g, why, sizeof why) != 0) {
        app_fault_event_t fe = {app->cycle, APP_FAULT_GOAL_REFUSED, 1, g.goal_id, ""};
        snprintf(fe.text, sizeof fe.text, "%s", why);
        ctl_telem_fault(T, app, &fe);
        ctl_fault_log_add(log, app, &fe);
        ctl_telem_traj(T, app, ARMLCM_TRAJECTORY_STATUS_T_STATE_REJECTED, g.goal_id, why);
        app->met.goals_refused++;
        *refused = true;
    } else if (app_ctl_post_goal(app, &g, why, sizeof why) != 0) {
        /* refused by the intake's checks: the goal_refused fault carries the REJECTED status (drain_faults),
         * as it does for a refusal at the end of the sliced admission over the next cycles */
        *refused = true;
    }
}

