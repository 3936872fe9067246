#include "ctl_fault.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ctl_args.h"

void ctl_fault_init(ctl_fault_t *cf, ctl_fault_seen_t *seen)
{
    memset(cf, 0, sizeof *cf);
    cf->start_cycle = -1;
    seen->inject_cycle = -1;
    seen->first_fault_cycle = -1;
    seen->first_fault_state = 0;
    seen->link_first_miss_cycle = -1;
    seen->safe_cycle = -1;
    seen->refused_goal_cycle = -1;
}

static bool key_is(const char *kv, size_t kl, const char *name) { return strlen(name) == kl && strncmp(kv, name, kl) == 0; }

int ctl_fault_parse(ctl_fault_t *cf, const char *kv, double rate_hz, char *err, size_t errlen)
{
    const char *eq = strchr(kv, '=');
    if (eq == NULL) {
        snprintf(err, errlen, "fault '%s' is not key=value", kv);
        return -1;
    }
    size_t kl = (size_t)(eq - kv);
    const char *v = eq + 1;
    double x = 0;
    bool num = ctl_parse_double(v, -1e300, 1e300, &x) == 0;
    if (key_is(kv, kl, "start_s")) {
        if (!num || x < 0) {
            snprintf(err, errlen, "fault start_s = '%s': not a time >= 0 s", v);
            return -1;
        }
        cf->start_cycle = (int64_t)llround(x * rate_hz);
        if (cf->start_cycle < 1) {
            cf->start_cycle = 1;
        }
        return 2; /* shared with the simulator */
    }
    if (key_is(kv, kl, "estop") || key_is(kv, kl, "ctl_kill")) {
        if (!num || (x != 0 && x != 1)) {
            snprintf(err, errlen, "fault %.*s = '%s': not 0 or 1", (int)kl, kv, v);
            return -1;
        }
        if (key_is(kv, kl, "estop")) {
            cf->estop = x != 0;
        } else {
            cf->kill = x != 0;
        }
        cf->any_ctl_key = true;
        return 0;
    }
    if (key_is(kv, kl, "ctl_stall_s")) {
        if (!num || !(x > 0 && x <= 1)) {
            snprintf(err, errlen, "fault ctl_stall_s = '%s': not in (0, 1] s", v);
            return -1;
        }
        cf->stall_s = x;
        cf->any_ctl_key = true;
        return 0;
    }
    if (key_is(kv, kl, "reply_timeout_s")) {
        if (!num || !(x >= 1e-4 && x <= 10)) {
            snprintf(err, errlen, "fault reply_timeout_s = '%s': not in [1e-4, 10] s", v);
            return -1;
        }
        cf->reply_timeout_s = x;
        return 0;
    }
    if (key_is(kv, kl, "goal")) {
        static const char *const names[] = {"", "nan", "inf", "out_of_workspace", "unreachable", "joint_limit"};
        for (int i = 1; i < 6; i++) {
            if (strcmp(v, names[i]) == 0) {
                cf->goal = (ctl_fi_goal_t)i;
                cf->any_ctl_key = true;
                return 0;
            }
        }
        snprintf(err, errlen, "fault goal = '%s': not nan, inf, out_of_workspace, unreachable or joint_limit", v);
        return -1;
    }
    return 1;
}

void ctl_fault_bad_goal(ctl_fi_goal_t kind, const double tool_p[3], double q1_max_rad, armlcm_cartesian_goal_t *m)
{
    memset(m, 0, sizeof *m);
    m->goal_id = 900 + (int)kind;
    m->kind = ARMLCM_CARTESIAN_GOAL_T_KIND_POSE;
    m->frame = ARMLCM_CARTESIAN_GOAL_T_FRAME_BASE;
    m->speed_m_s = 0.1;
    m->loop = ARMLCM_CARTESIAN_GOAL_T_LOOP_CLOSED;
    m->fixed_joint = ARMLCM_CARTESIAN_GOAL_T_FIXED_JOINT_AUTO;
    m->policy = ARMLCM_CARTESIAN_GOAL_T_POLICY_FIXED;
    m->target.quat_wxyz[0] = 1;
    for (int i = 0; i < 3; i++) {
        m->target.position_m[i] = tool_p[i];
    }
    switch (kind) {
    case CTL_FI_GOAL_NAN:
        m->target.position_m[0] = NAN;
        break;
    case CTL_FI_GOAL_INF:
        m->target.position_m[2] = INFINITY;
        break;
    case CTL_FI_GOAL_OUT_OF_WORKSPACE:
        /* 3 m from the shoulder: beyond every arm's reach (the WAM's is ~1 m) */
        m->target.position_m[0] = 3.0;
        m->target.position_m[1] = 0.0;
        m->target.position_m[2] = 0.5;
        break;
    case CTL_FI_GOAL_JOINT_LIMIT: {
        /* the tool point swung about the base's z axis (joint 1, the base yaw) to 0.25 rad past joint 1's
         * upper limit, same radius and height: reachable with the other joints' help (the reach check
         * passes), but the line, with the fixed joint held (policy fixed), drives joint 1 into its limit */
        double r = hypot(tool_p[0], tool_p[1]);
        double az = q1_max_rad + 0.25;
        m->target.position_m[0] = r * cos(az);
        m->target.position_m[1] = r * sin(az);
        break;
    }
    default:
        /* inside the reach sphere but through the base: no configuration within the joint limits */
        m->target.position_m[0] = 0.0;
        m->target.position_m[1] = 0.0;
        m->target.position_m[2] = 0.05;
        break;
    }
}
