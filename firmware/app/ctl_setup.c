#include "ctl_setup.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "controller_config.h"
#include "goal_config.h"
#include "ini_patch.h"
#include "observer_config.h"
#include "kinematics.h"
#include "loop_config.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "servo_config.h"

bool ctl_can_is_inproc(const char *name)
{
    return name != NULL && (strcmp(name, "inproc") == 0 || strncmp(name, "inproc:", 7) == 0);
}

/* The controller file with the scenario's [controller_set] patches, into S->P.rp, S->P.goal, S->P.loop and
 * S->P.observer. */
static int load_controller(ctl_setup_t *S, const ctl_args_t *A, char *err, size_t errlen)
{
    const scenario_t *scn = &S->scn;
    const char *ctl_path = A->controller ? A->controller : (S->have_scn && scn->controller_path[0] ? scn->controller_path : NULL);
    if (ctl_path == NULL) {
        return 0;
    }
    /* the file as written first (the reader refuses a NUL, an overlong line, ... on the file's own
       line); then the text with the scenario's overrides, which is what runs */
    if (controller_config_load(ctl_path, &S->P.rp, err, errlen) != 0) {
        return -1;
    }
    size_t cap = 0;
    char *text = ini_patch_read_file(ctl_path, 8192, &cap);
    if (text == NULL) {
        snprintf(err, errlen, "%s: cannot open file", ctl_path);
        return -1;
    }
    for (int k = 0; S->have_scn && k < scn->n_controller_set; k++) {
        if (ini_patch_set(text, cap, scn->ctl_section[k], scn->ctl_key[k], scn->ctl_value[k]) != 0) {
            snprintf(err, errlen, "%s: [controller_set] %s.%s does not fit", A->scenario, scn->ctl_section[k],
                     scn->ctl_key[k]);
            free(text);
            return -1;
        }
    }
    char name[SCN_PATH_LEN + 64];
    snprintf(name, sizeof name, "%s%s", ctl_path,
             S->have_scn && scn->n_controller_set ? " (with the scenario's [controller_set])" : "");
    int cr = controller_config_parse_string(text, name, &S->P.rp, err, errlen);
    if (cr == 0) {
        /* the same text's [goal]: the limits every goal is checked against */
        cr = goal_config_parse_string(text, name, &S->P.goal, err, errlen);
    }
    if (cr == 0) {
        /* and its loop parameters (velocity filter, profiles, admission, faults, enable) */
        cr = loop_config_parse_string(text, name, &S->P.loop, err, errlen);
    }
    if (cr == 0) {
        /* and its [observer]: the momentum observer's gain and rate filter */
        cr = observer_config_parse_string(text, name, &S->P.observer, err, errlen);
    }
    free(text);
    if (cr != 0) {
        return -1;
    }
    if (S->model.n_joints < 6 && S->P.rp.task_dim == 6) {
        /* a 4-DOF arm cannot track a pose: the controller file's task becomes the tool position */
        S->P.rp.task_dim = 3;
    }
    if (redundancy_params_check(&S->model, &S->P.rp) != RED_OK) {
        snprintf(err, errlen, "%s: parameters do not fit robot %s (task_dim %d, fixed joint %d)", ctl_path,
                 S->model.name, S->P.rp.task_dim, S->P.rp.fixed_joint);
        return -1;
    }
    return 0;
}

/* Mode, rate and the bus timing they need. */
static void set_timing(ctl_setup_t *S, const ctl_args_t *A, bool inproc)
{
    const scenario_t *scn = &S->scn;
    S->lockstep = S->have_scn ? scn->mode == SCN_MODE_LOCKSTEP : false;
    if (A->mode != NULL) {
        S->lockstep = strcmp(A->mode, "lockstep") == 0;
    }
    bus_config_t *bus = &S->bus;
    S->P.rate_hz = A->rate_hz > 0 ? A->rate_hz : (S->have_scn ? scn->rate_hz : 1.0 / bus->period_s);
    bus->period_s = 1.0 / S->P.rate_hz;
    if (S->lockstep || inproc) {
        /* the simulator is another process (a VM under TCG) or thread: give start-up replies scheduling time */
        bus->enumerate_timeout_s = fmax(bus->enumerate_timeout_s, 0.05);
        bus->property_timeout_s = fmax(bus->property_timeout_s, 0.05);
    }
    if (!S->lockstep) {
        /* the bus file's figures are for its own period (500 Hz): at another rate the replies must still
         * be due inside the period, and a lost puck still means the same time (not cycles) of silence */
        bus->position_timeout_s = fmin(bus->position_timeout_s, 0.75 * bus->period_s);
        int miss = (int)lround(0.01 * S->P.rate_hz);
        bus->miss_cycles_fault = bus->miss_cycles_fault > miss ? bus->miss_cycles_fault : miss;
    }
    S->max_s = A->duration_s > 0 ? A->duration_s : (S->have_scn ? scn->timeout_s : 1e9);
}

void ctl_setup_lockstep_timing(ctl_setup_t *S, double reply_timeout_s)
{
    if (!S->lockstep) {
        return;
    }
    bus_config_t *bus = &S->bus;
    bus->lockstep = true; /* the torque handshake and the GET MODE's loss on the run's cycles (wam_bus.h) */
    bus->position_timeout_s = reply_timeout_s > 0 ? reply_timeout_s : 1.0;
    bus->position_retries = 0;
    bus->property_timeout_s = 0.2;
    bus->heartbeat_timeout_s = fmax(bus->heartbeat_timeout_s, 5.0);
}

/* The start configuration, the motors' homes and the humanoid's body files. */
static int set_start(ctl_setup_t *S, const ctl_args_t *A, char *err, size_t errlen)
{
    const chain_model_t *m = &S->model;
    if (S->have_scn) {
        if (scenario_start_configuration(&S->scn, m, S->P.rp.fixed_joint, S->q0d, err, errlen) != 0) {
            return -1;
        }
    } else {
        for (int i = 0; i < m->n_joints; i++) {
            S->q0d[i] = r_to_double(m->joint[i].home_rad);
        }
    }
    for (int i = 0; i < m->n_joints; i++) {
        S->q0[i] = r_from_double(S->q0d[i]);
        S->home_all[i] = S->q0[i];
    }
    S->has_body = S->have_scn && S->scn.has_body;
    if (!S->has_body) {
        if (S->bus.n_motors != m->n_joints) {
            snprintf(err, errlen, "%s: the bus has %d motors but the arm %d joints (body drives need a scenario [body])",
                     S->robot_path, S->bus.n_motors, m->n_joints);
            return -1;
        }
        return 0;
    }
    if (body_config_load(S->scn.body_path, &S->wb_body, err, errlen) != 0 ||
        body_constraint_load(S->scn.constraint_path, &S->cons, &S->cons_info, err, errlen) != 0 ||
        app_body_params_load(S->scn.body_controller_path, &S->bp, err, errlen) != 0) {
        return -1;
    }
    if (S->bus.n_motors != m->n_joints + WB_N_VARS) {
        snprintf(err, errlen, "%s: [body] needs %d pelvis drives after the %d arm motors on the bus; the bus has %d motors",
                 A->scenario, WB_N_VARS, m->n_joints, S->bus.n_motors);
        return -1;
    }
    return 0;
}

int ctl_setup_load(ctl_setup_t *S, const ctl_args_t *A, bool inproc, char *err, size_t errlen)
{
    S->have_scn = A->scenario != NULL;
    if (S->have_scn) {
        if (scenario_config_load(A->scenario, &S->scn, err, errlen) != 0 ||
            scenario_load_robot(&S->scn, &S->model, err, errlen) != 0) {
            return -1;
        }
    } else if (robot_config_load(A->robot, &S->model, err, errlen) != 0) {
        return -1;
    }
    S->robot_path = S->have_scn ? S->scn.robot_path : A->robot;
    if (bus_config_load(S->robot_path, &S->bus, err, errlen) != 0) {
        return -1;
    }
    app_params_default(&S->P, &S->model);
    servo_config_t servo;
    if (servo_config_load(S->robot_path, &servo, err, errlen) != 0) {
        return -1;
    }
    if (app_params_set_servo(&S->P, &S->model, &servo) != 0) {
        snprintf(err, errlen, "%s: [servo] is for %d joints, the robot %d", S->robot_path, servo.n, S->model.n_joints);
        return -1;
    }
    if (load_controller(S, A, err, errlen) != 0) {
        return -1;
    }
    for (int i = 0; S->have_scn && i < S->model.n_joints; i++) {
        if (S->scn.n_servo_kp) {
            S->P.gains.kp[i] = r_from_double(S->scn.servo_kp[i]);
        }
        if (S->scn.n_servo_ki) {
            S->P.gains.ki[i] = r_from_double(S->scn.servo_ki[i]);
        }
        if (S->scn.n_servo_kd) {
            S->P.gains.kd[i] = r_from_double(S->scn.servo_kd[i]);
        }
    }
    set_timing(S, A, inproc);
    return set_start(S, A, err, errlen);
}
