#include "scenario_config.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"
#include "kinematics.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "strategy/strategy.h"

typedef struct {
    cfg_error_t *err;
    scenario_t *s;
    unsigned scenario_seen;
    unsigned goal_seen[SCN_MAX_GOALS];
    unsigned body_seen;
    unsigned reach_seen[SCN_MAX_REACHES];
    int n_q_start, n_q_seed;
} loader_t;

enum { SEEN_NAME = 1, SEEN_ROBOT = 2 };
enum { GSEEN_TARGET = 1, GSEEN_SPEED = 2, GSEEN_KIND = 4 };

static int bad(loader_t *L, const char *section, const char *key, const char *value, const char *what)
{
    cfg_error(L->err, section, key, "'%s' is not %s", value, what);
    return 0;
}

static int copy_text(loader_t *L, const char *section, const char *key, const char *value, char *dst, size_t len)
{
    if (strlen(value) >= len) {
        cfg_error(L->err, section, key, "longer than %zu characters", len - 1);
        return 0;
    }
    snprintf(dst, len, "%s", value);
    return 1;
}

static int parse_positive(loader_t *L, const char *section, const char *key, const char *value, double lo, double hi,
                          double *out)
{
    double v;
    if (cfg_parse_double(value, &v) != 0) {
        return bad(L, section, key, value, "a number");
    }
    if (!(v >= lo && v <= hi)) {
        cfg_error(L->err, section, key, "%g outside [%g, %g]", v, lo, hi);
        return 0;
    }
    *out = v;
    return 1;
}


static int handle_scenario(loader_t *L, const char *sec, const char *key, const char *value)
{
    scenario_t *s = L->s;
    if (strcmp(key, "name") == 0) {
        if (value[0] == '\0') {
            cfg_error(L->err, sec, key, "empty");
            return 0;
        }
        L->scenario_seen |= SEEN_NAME;
        return copy_text(L, sec, key, value, s->name, sizeof s->name);
    }
    if (strcmp(key, "paper") == 0) {
        return copy_text(L, sec, key, value, s->paper, sizeof s->paper);
    }
    if (strcmp(key, "robot") == 0) {
        L->scenario_seen |= SEEN_ROBOT;
        return copy_text(L, sec, key, value, s->robot_path, sizeof s->robot_path);
    }
    if (strcmp(key, "controller") == 0) {
        return copy_text(L, sec, key, value, s->controller_path, sizeof s->controller_path);
    }
    if (strcmp(key, "scene") == 0) {
        return copy_text(L, sec, key, value, s->scene_path, sizeof s->scene_path);
    }
    if (strcmp(key, "obstacles_known") == 0) {
        return cfg_parse_bool(value, &s->obstacles_known) == 0 ? 1 : bad(L, sec, key, value, "true or false");
    }
    if (strcmp(key, "mode") == 0) {
        if (strcmp(value, "lockstep") == 0) {
            s->mode = SCN_MODE_LOCKSTEP;
        } else if (strcmp(value, "realtime") == 0) {
            s->mode = SCN_MODE_REALTIME;
        } else {
            return bad(L, sec, key, value, "lockstep or realtime");
        }
        return 1;
    }
    if (strcmp(key, "rate_hz") == 0) {
        return parse_positive(L, sec, key, value, 1.0, 2000.0, &s->rate_hz);
    }
    if (strcmp(key, "settle_s") == 0) {
        return parse_positive(L, sec, key, value, 0.0, 60.0, &s->settle_s);
    }
    if (strcmp(key, "tail_s") == 0) {
        return parse_positive(L, sec, key, value, 0.0, 60.0, &s->tail_s);
    }
    if (strcmp(key, "timeout_s") == 0) {
        return parse_positive(L, sec, key, value, 0.01, 3600.0, &s->timeout_s);
    }
    cfg_error(L->err, sec, key, "unknown key");
    return 0;
}

static int handle_goal(loader_t *L, int idx, const char *sec, const char *key, const char *value)
{
    scn_goal_t *g = &L->s->goal[idx - 1];
    if (idx > L->s->n_goals) {
        L->s->n_goals = idx;
    }
    if (strcmp(key, "kind") == 0) {
        if (strcmp(value, "line") != 0) {
            return bad(L, sec, key, value, "line");
        }
        L->goal_seen[idx - 1] |= GSEEN_KIND;
        return 1;
    }
    if (strcmp(key, "start_m") == 0) {
        g->has_start = true;
        return cfg_parse_vector(value, g->start_m, 3) == 0 ? 1 : bad(L, sec, key, value, "3 numbers x, y, z");
    }
    if (strcmp(key, "target_m") == 0) {
        L->goal_seen[idx - 1] |= GSEEN_TARGET;
        return cfg_parse_vector(value, g->target_m, 3) == 0 ? 1 : bad(L, sec, key, value, "3 numbers x, y, z");
    }
    if (strcmp(key, "speed_m_s") == 0) {
        L->goal_seen[idx - 1] |= GSEEN_SPEED;
        /* only what a speed is here: its limits are the controller file's [goal] (goal_config.h), checked
         * with every other goal's at the controller's intake, so a scenario and an ARM_GOAL meet the same */
        double v;
        if (cfg_parse_double(value, &v) != 0) {
            return bad(L, sec, key, value, "a number");
        }
        if (!(v > 0) || !isfinite(v)) {
            cfg_error(L->err, sec, key, "%g is not a positive speed (m/s; the limits are the controller file's [goal])", v);
            return 0;
        }
        g->speed_m_s = v;
        return 1;
    }
    if (strcmp(key, "loop") == 0) {
        if (strcmp(value, "open") == 0) {
            g->loop = SCN_LOOP_OPEN;
        } else if (strcmp(value, "closed") == 0) {
            g->loop = SCN_LOOP_CLOSED;
        } else {
            return bad(L, sec, key, value, "open or closed");
        }
        return 1;
    }
    if (strcmp(key, "policy") == 0) {
        int p = strategy_policy_find(value);
        if (p >= 0) {
            g->policy = p;
            return 1;
        }
        /* the names in id order, "a, b or c" */
        char names[192] = "";
        int last = -1;
        for (int id = 0; id < STRATEGY_POLICY_MAX; id++) {
            if (strategy_policy_name(id) != NULL) {
                last = id;
            }
        }
        for (int id = 0, k = 0; id < STRATEGY_POLICY_MAX; id++) {
            const char *n = strategy_policy_name(id);
            if (n != NULL) {
                size_t u = strlen(names);
                snprintf(names + u, sizeof names - u, "%s%s", k == 0 ? "" : (id == last ? " or " : ", "), n);
                k++;
            }
        }
        return bad(L, sec, key, value, names);
    }
    if (strcmp(key, "fixed_joint") == 0) {
        long v;
        if (cfg_parse_int(value, &v) != 0 || v < 0 || v > CHAIN_MAX_JOINTS) {
            return bad(L, sec, key, value, "a joint number 0..7 (0 = the controller's)");
        }
        g->fixed_joint = (int)v;
        return 1;
    }
    if (strcmp(key, "sine_amplitude_rad") == 0) {
        return parse_positive(L, sec, key, value, 0.0, 3.2, &g->sine_amplitude_rad);
    }
    if (strcmp(key, "sine_period_s") == 0) {
        return parse_positive(L, sec, key, value, 0.0, 1000.0, &g->sine_period_s);
    }
    cfg_error(L->err, sec, key, "unknown key");
    return 0;
}

enum { BSEEN_BODY = 1, BSEEN_CONSTRAINT = 2, BSEEN_CONTROLLER = 4, BSEEN_PELVIS = 8 };
enum { RSEEN_TARGET = 1, RSEEN_QUAT = 2 };

static int handle_body(loader_t *L, const char *sec, const char *key, const char *value)
{
    scenario_t *s = L->s;
    s->has_body = true;
    static const char *const keys[] = {"body", "constraint", "controller", "pelvis"};
    char *const dst[] = {s->body_path, s->constraint_path, s->body_controller_path, NULL};
    for (int k = 0; k < 4; k++) {
        if (strcmp(key, keys[k]) != 0) {
            continue;
        }
        if (L->body_seen & (1u << k)) {
            cfg_error(L->err, sec, key, "given twice");
            return 0;
        }
        L->body_seen |= 1u << k;
        if (dst[k] != NULL) {
            return copy_text(L, sec, key, value, dst[k], SCN_PATH_LEN);
        }
        if (strcmp(value, "optimise") == 0 || strcmp(value, "fixed") == 0) {
            s->pelvis_optimise = value[0] == 'o';
            return 1;
        }
        return bad(L, sec, key, value, "optimise or fixed");
    }
    cfg_error(L->err, sec, key, "unknown key");
    return 0;
}

static int handle_reach(loader_t *L, int idx, const char *sec, const char *key, const char *value)
{
    scn_reach_t *r = &L->s->reach[idx - 1];
    if (idx > L->s->n_reaches) {
        L->s->n_reaches = idx;
    }
    if (strcmp(key, "target_m") == 0) {
        L->reach_seen[idx - 1] |= RSEEN_TARGET;
        return cfg_parse_vector(value, r->target_m, 3) == 0 ? 1 : bad(L, sec, key, value, "3 numbers x, y, z");
    }
    if (strcmp(key, "target_quat_wxyz") == 0) {
        L->reach_seen[idx - 1] |= RSEEN_QUAT;
        if (cfg_parse_vector(value, r->target_quat_wxyz, 4) != 0) {
            return bad(L, sec, key, value, "4 numbers w, x, y, z");
        }
        double n2 = 0;
        for (int i = 0; i < 4; i++) {
            n2 += r->target_quat_wxyz[i] * r->target_quat_wxyz[i];
        }
        if (!(fabs(n2 - 1.0) < 1e-6)) {
            cfg_error(L->err, sec, key, "not a unit quaternion (norm² %g)", n2);
            return 0;
        }
        return 1;
    }
    if (strcmp(key, "box") == 0) {
        long v;
        if (cfg_parse_int(value, &v) != 0 || v < -1 || v > 100000) {
            return bad(L, sec, key, value, "a box index (-1 = none)");
        }
        r->box = (int)v;
        return 1;
    }
    cfg_error(L->err, sec, key, "unknown key");
    return 0;
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    scenario_t *s = L->s;
    if (L->err->failed) {
        return 1;
    }
    if (strncmp(section, "variant.", 8) == 0) {
        return 1; /* tools/hil's overrides */
    }
    if (strcmp(section, "scenario") == 0) {
        return handle_scenario(L, section, key, value);
    }
    if (strcmp(section, "mount") == 0) {
        s->has_mount = true;
        if (strcmp(key, "base_xyz_m") == 0) {
            return cfg_parse_vector(value, s->base_xyz_m, 3) == 0 ? 1 : bad(L, section, key, value, "3 numbers");
        }
        if (strcmp(key, "base_rpy_rad") == 0) {
            return cfg_parse_vector(value, s->base_rpy_rad, 3) == 0 ? 1 : bad(L, section, key, value, "3 numbers");
        }
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (strcmp(section, "start") == 0) {
        if (strcmp(key, "q_rad") == 0 || strcmp(key, "q_seed_rad") == 0) {
            bool start = strcmp(key, "q_rad") == 0;
            int n = cfg_parse_list(value, start ? s->q_start_rad : s->q_seed_rad, CHAIN_MAX_JOINTS);
            if (n < 1) {
                return bad(L, section, key, value, "1..7 comma-separated angles");
            }
            if (start) {
                s->has_q_start = true;
                L->n_q_start = n;
            } else {
                s->has_q_seed = true;
                L->n_q_seed = n;
            }
            return 1;
        }
        if (strcmp(key, "fixed_joint_rad") == 0) {
            return cfg_parse_double(value, &s->fixed_joint_rad) == 0 ? 1 : bad(L, section, key, value, "a number");
        }
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    int gi = cfg_section_index(section, "goal", SCN_MAX_GOALS);
    if (gi > 0) {
        return handle_goal(L, gi, section, key, value);
    }
    if (strcmp(section, "body") == 0) {
        return handle_body(L, section, key, value);
    }
    int ri = cfg_section_index(section, "reach", SCN_MAX_REACHES);
    if (ri > 0) {
        return handle_reach(L, ri, section, key, value);
    }
    if (strcmp(section, "telemetry") == 0) {
        if (strcmp(key, "status_rate_hz") == 0) {
            return parse_positive(L, section, key, value, 0.1, 2000.0, &s->status_rate_hz);
        }
        if (strcmp(key, "joint_state_decimation") == 0 || strcmp(key, "ground_truth_decimation") == 0) {
            long v;
            if (cfg_parse_int(value, &v) != 0 || v < 1 || v > 100000) {
                return bad(L, section, key, value, "an integer 1..100000");
            }
            if (key[0] == 'j') {
                s->joint_state_decimation = (int)v;
            } else {
                s->ground_truth_decimation = (int)v;
            }
            return 1;
        }
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (strcmp(section, "servo") == 0) {
        double *dst = NULL;
        int *cnt = NULL;
        if (strcmp(key, "kp_nm_rad") == 0) {
            dst = s->servo_kp;
            cnt = &s->n_servo_kp;
        } else if (strcmp(key, "ki_nm_rad_s") == 0) {
            dst = s->servo_ki;
            cnt = &s->n_servo_ki;
        } else if (strcmp(key, "kd_nm_s_rad") == 0) {
            dst = s->servo_kd;
            cnt = &s->n_servo_kd;
        } else {
            cfg_error(L->err, section, key, "unknown key");
            return 0;
        }
        int n = cfg_parse_list(value, dst, CHAIN_MAX_JOINTS);
        if (n < 1) {
            return bad(L, section, key, value, "1..7 comma-separated gains");
        }
        double gmax = dst == s->servo_kp ? SCN_SERVO_KP_MAX : (dst == s->servo_ki ? SCN_SERVO_KI_MAX : SCN_SERVO_KD_MAX);
        for (int i = 0; i < n; i++) {
            if (!(dst[i] >= 0)) {
                cfg_error(L->err, section, key, "gain %d is negative", i + 1);
                return 0;
            }
            if (!(dst[i] <= gmax)) {
                cfg_error(L->err, section, key, "gain %d (%g) above %g (the stated bound, scenario_config.h)", i + 1,
                          dst[i], gmax);
                return 0;
            }
        }
        *cnt = n;
        return 1;
    }
    if (strcmp(section, "controller_set") == 0) {
        const char *dot = strchr(key, '.');
        if (dot == NULL || dot == key || dot[1] == '\0' || (size_t)(dot - key) >= sizeof s->ctl_section[0] ||
            strlen(dot + 1) >= sizeof s->ctl_key[0] || strlen(value) >= sizeof s->ctl_value[0]) {
            cfg_error(L->err, section, key, "expected section.key = value (short names)");
            return 0;
        }
        if (s->n_controller_set >= SCN_MAX_CONTROLLER_SET) {
            cfg_error(L->err, section, key, "more than %d overrides", SCN_MAX_CONTROLLER_SET);
            return 0;
        }
        int k = s->n_controller_set++;
        snprintf(s->ctl_section[k], sizeof s->ctl_section[k], "%.*s", (int)(dot - key), key);
        snprintf(s->ctl_key[k], sizeof s->ctl_key[k], "%s", dot + 1);
        snprintf(s->ctl_value[k], sizeof s->ctl_value[k], "%s", value);
        return 1;
    }
    if (strcmp(section, "sim") == 0) {
        if (strcmp(key, "auto_activate") == 0) {
            return cfg_parse_bool(value, &s->auto_activate) == 0 ? 1 : bad(L, section, key, value, "a boolean");
        }
        if (strcmp(key, "operator_reactivate") == 0) {
            return cfg_parse_bool(value, &s->operator_reactivate) == 0 ? 1 : bad(L, section, key, value, "a boolean");
        }
        if (strcmp(key, "pendant_delay_s") == 0) {
            return parse_positive(L, section, key, value, 0.0, 60.0, &s->pendant_delay_s);
        }
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    cfg_error(L->err, section, key, "unknown section");
    return 0;
}

static void set_defaults(scenario_t *s)
{
    memset(s, 0, sizeof *s);
    s->mode = SCN_MODE_LOCKSTEP;
    s->rate_hz = 500.0;
    s->settle_s = 0.2;
    s->tail_s = 0.2;
    s->timeout_s = 600.0;
    s->status_rate_hz = 50.0;
    s->joint_state_decimation = 1;
    s->ground_truth_decimation = 10;
    s->auto_activate = true;
    s->pendant_delay_s = 0.05;
    for (int i = 0; i < SCN_MAX_GOALS; i++) {
        s->goal[i].loop = SCN_LOOP_CLOSED;
        s->goal[i].policy = strategy_policy_find("fixed");
    }
    for (int i = 0; i < SCN_MAX_REACHES; i++) {
        s->reach[i].box = -1;
    }
}

static int finish(loader_t *L, cfg_error_t *e)
{
    scenario_t *s = L->s;
    if (!(L->scenario_seen & SEEN_NAME)) {
        cfg_error(e, "scenario", "name", "missing");
        return cfg_error_finish(e, 0);
    }
    if (!(L->scenario_seen & SEEN_ROBOT)) {
        cfg_error(e, "scenario", "robot", "missing");
        return cfg_error_finish(e, 0);
    }
    for (int i = 0; i < s->n_goals; i++) {
        char sec[16];
        snprintf(sec, sizeof sec, "goal%d", i + 1);
        if (L->goal_seen[i] == 0 && !s->goal[i].has_start) {
            cfg_error(e, sec, "", "missing (goals must be numbered 1, 2, ... without gaps)");
            return cfg_error_finish(e, 0);
        }
        if (!(L->goal_seen[i] & GSEEN_TARGET)) {
            cfg_error(e, sec, "target_m", "missing");
            return cfg_error_finish(e, 0);
        }
        if (!(L->goal_seen[i] & GSEEN_SPEED)) {
            cfg_error(e, sec, "speed_m_s", "missing");
            return cfg_error_finish(e, 0);
        }
        if (s->goal[i].policy == strategy_policy_find("sine") && !(s->goal[i].sine_period_s > 0.0)) {
            cfg_error(e, sec, "sine_period_s", "policy sine needs a period > 0");
            return cfg_error_finish(e, 0);
        }
    }
    if (s->n_reaches > 0 && !s->has_body) {
        cfg_error(e, "reach1", "target_m", "reaches need a [body] section");
        return cfg_error_finish(e, 0);
    }
    if (s->has_body) {
        static const char *const bkeys[] = {"body", "constraint", "controller", "pelvis"};
        for (int k = 0; k < 4; k++) {
            if (!(L->body_seen & (1u << k))) {
                cfg_error(e, "body", bkeys[k], "missing");
                return cfg_error_finish(e, 0);
            }
        }
        if (s->n_goals > 0) {
            cfg_error(e, "goal1", "kind", "a [body] scenario runs [reachN] sections, not lines");
            return cfg_error_finish(e, 0);
        }
    }
    for (int i = 0; i < s->n_reaches; i++) {
        char sec[16];
        snprintf(sec, sizeof sec, "reach%d", i + 1);
        if (!(L->reach_seen[i] & RSEEN_TARGET)) {
            cfg_error(e, sec, "target_m", "missing (reaches must be numbered 1, 2, ... without gaps)");
            return cfg_error_finish(e, 0);
        }
        if (!(L->reach_seen[i] & RSEEN_QUAT)) {
            cfg_error(e, sec, "target_quat_wxyz", "missing");
            return cfg_error_finish(e, 0);
        }
    }
    if (s->has_q_start && s->has_q_seed) {
        cfg_error(e, "start", "q_seed_rad", "give either q_rad or q_seed_rad, not both");
        return cfg_error_finish(e, 0);
    }
    if (!s->has_q_start && !s->has_q_seed) {
        cfg_error(e, "start", "q_rad", "missing (q_rad, or q_seed_rad with goal1 start_m)");
        return cfg_error_finish(e, 0);
    }
    if (s->has_q_seed && (s->n_goals < 1 || !s->goal[0].has_start)) {
        cfg_error(e, "goal1", "start_m", "needed to solve the start configuration from q_seed_rad");
        return cfg_error_finish(e, 0);
    }
    s->n_q = s->has_q_start ? L->n_q_start : L->n_q_seed;
    return 0;
}

static int load_common(const char *text, const char *path, scenario_t *s, char *err, size_t errlen)
{
    loader_t L;
    cfg_error_t e;
    memset(&L, 0, sizeof L);
    set_defaults(s);
    cfg_error_init(&e, path, err, errlen);
    L.err = &e;
    L.s = s;
    int ret = text ? cfg_ini_parse_string(text, handler, &L, &e) : cfg_ini_parse_file(path, handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    return finish(&L, &e);
}

int scenario_config_load(const char *path, scenario_t *s, char *err, size_t errlen)
{
    return load_common(NULL, path, s, err, errlen);
}

int scenario_config_parse_string(const char *text, const char *name, scenario_t *s, char *err, size_t errlen)
{
    return load_common(text, name, s, err, errlen);
}

int scenario_load_robot(const scenario_t *s, chain_model_t *m, char *err, size_t errlen)
{
    if (robot_config_load(s->robot_path, m, err, errlen) != 0) {
        return -1;
    }
    if (s->has_mount) {
        m->base = robot_config_frame_xyz_rpy(s->base_xyz_m, s->base_rpy_rad);
    }
    if (s->n_q != m->n_joints) {
        snprintf(err, errlen, "scenario %s: [start] has %d joint values, robot %s has %d joints", s->name, s->n_q,
                 m->name, m->n_joints);
        return -1;
    }
    const int counts[3] = {s->n_servo_kp, s->n_servo_ki, s->n_servo_kd};
    static const char *const names[3] = {"kp_nm_rad", "ki_nm_rad_s", "kd_nm_s_rad"};
    for (int k = 0; k < 3; k++) {
        if (counts[k] != 0 && counts[k] != m->n_joints) {
            snprintf(err, errlen, "scenario %s: [servo] %s has %d values, robot %s has %d joints", s->name, names[k],
                     counts[k], m->name, m->n_joints);
            return -1;
        }
    }
    return 0;
}

/* Solves the 3x3 system A x = b by Cramer's rule; returns -1 when singular. */
static int solve3(double A[3][3], const double b[3], double x[3])
{
    double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                 A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    if (fabs(det) < 1e-15) {
        return -1;
    }
    for (int c = 0; c < 3; c++) {
        double M[3][3];
        memcpy(M, A, sizeof M);
        for (int r = 0; r < 3; r++) {
            M[r][c] = b[r];
        }
        x[c] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) /
               det;
    }
    return 0;
}

int scenario_start_configuration(const scenario_t *s, const chain_model_t *m, int default_fixed_joint, double *q,
                                 char *err, size_t errlen)
{
    int n = m->n_joints;
    if (s->n_q != n) {
        snprintf(err, errlen, "scenario %s: [start] has %d joint values, robot has %d", s->name, s->n_q, n);
        return -1;
    }
    if (s->has_q_start) {
        for (int i = 0; i < n; i++) {
            q[i] = s->q_start_rad[i];
        }
        return 0;
    }
    int k = s->goal[0].fixed_joint ? s->goal[0].fixed_joint : default_fixed_joint;
    if (k < 1 || k > n) {
        snprintf(err, errlen, "scenario %s: no fixed joint for the start solution (got %d)", s->name, k);
        return -1;
    }
    for (int i = 0; i < n; i++) {
        q[i] = s->q_seed_rad[i];
    }
    q[k - 1] = s->fixed_joint_rad;
    const double *target = s->goal[0].start_m;
    double lambda2 = 1e-4; /* damping, m^2 */
    double err_norm = 1.0;
    for (int it = 0; it < 200; it++) {
        real_t qr[CHAIN_MAX_JOINTS];
        for (int i = 0; i < n; i++) {
            qr[i] = r_from_double(q[i]);
        }
        kin_state_t ks;
        if (kinematics_compute(m, qr, KIN_REF_TOOL, &ks) != KIN_OK) {
            snprintf(err, errlen, "scenario %s: kinematics failed while solving the start", s->name);
            return -1;
        }
        double e3[3];
        for (int r = 0; r < 3; r++) {
            e3[r] = target[r] - r_to_double(ks.tool.p.x[r]);
        }
        err_norm = sqrt(e3[0] * e3[0] + e3[1] * e3[1] + e3[2] * e3[2]);
        if (err_norm < 1e-7) {
            break;
        }
        /* dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e over the free joints (position rows). */
        double A[3][3] = {{0}};
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) {
                for (int j = 0; j < n; j++) {
                    if (j == k - 1) {
                        continue;
                    }
                    A[r][c] += r_to_double(ks.J.a[r][j]) * r_to_double(ks.J.a[c][j]);
                }
            }
            A[r][r] += lambda2;
        }
        double y[3];
        if (solve3(A, e3, y) != 0) {
            break;
        }
        double step_max = 0.0;
        double dq[CHAIN_MAX_JOINTS] = {0};
        for (int j = 0; j < n; j++) {
            if (j == k - 1) {
                continue;
            }
            for (int r = 0; r < 3; r++) {
                dq[j] += r_to_double(ks.J.a[r][j]) * y[r];
            }
            if (fabs(dq[j]) > step_max) {
                step_max = fabs(dq[j]);
            }
        }
        double scale = step_max > 0.2 ? 0.2 / step_max : 1.0;
        for (int j = 0; j < n; j++) {
            double lo = r_to_double(m->joint[j].q_min_rad), hi = r_to_double(m->joint[j].q_max_rad);
            q[j] += scale * dq[j];
            if (q[j] < lo) {
                q[j] = lo;
            }
            if (q[j] > hi) {
                q[j] = hi;
            }
        }
    }
    if (!(err_norm < 1e-4)) {
        snprintf(err, errlen,
                 "scenario %s: goal1 start_m (%.4f, %.4f, %.4f) m not reachable from q_seed_rad with joint %d at %.4f "
                 "rad (residual %.1f mm)",
                 s->name, target[0], target[1], target[2], k, s->fixed_joint_rad, err_norm * 1e3);
        return -1;
    }
    return 0;
}

const char *scenario_mode_name(scn_mode_t m)
{
    return m == SCN_MODE_REALTIME ? "realtime" : "lockstep";
}

const char *scenario_policy_name(scn_policy_t p)
{
    const char *n = strategy_policy_name(p);
    return n != NULL ? n : "?";
}
