/*
 * armsim - the simulated robot for HIL runs: the ODE world built from the
 * same robot config as the controller, the emulated pucks and safety module
 * on SocketCAN (vcan0), ground truth on LCM, the pendant (E-stop, idle,
 * activate) from LCM operator commands. See sim_node.h for the clocks.
 *
 *   armsim --scenario FILE [--can vcan0] [--mode lockstep|realtime]
 *          [--lcm-url URL | --no-lcm] [--summary FILE.json] [--ready-file FILE]
 *          [--idle-exit S] [--sim-config FILE] [--fault KEY=VALUE ...]
 *   armsim --help   (every option with a one-line description: OPTS below; an unknown option or a
 *                    bad value is refused with its line, exit 2)
 *
 * It runs until SIGINT/SIGTERM or until no frame has arrived for --idle-exit
 * seconds (default 3) after the controller started stepping it; then it
 * writes the summary (bus load, ground-truth path error, safety faults).
 *
 * --fault KEY=VALUE (repeatable; sim_fault_parse in sim_node.h, docs/faults.md) injects a fault on
 * the robot's side of the bus; sim_stop=1 makes armsim kill itself with SIGKILL at start_s
 * (the simulator dies mid-motion: no summary, no clean-up, exactly as kill -9).
 */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bus_config.h"
#include "debris.h"
#include "can.h"
#include "kinematics.h"
#include "lcm_link.h"
#include "robot_config.h"
#include "scalar_conv.h"
#include "scenario_config.h"
#include "sim_node.h"

static volatile sig_atomic_t g_stop;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

typedef struct {
    lcm_link_t *link;
    int decimation;
    uint64_t wall0_us;
    sim_snapshot_t snap;
    armlcm_pose_t links[SIM_MAX_BODIES];
    armlcm_contact_t contacts[ARMLCM_SIM_GROUND_TRUTH_T_MAX_CONTACTS];
    uint64_t posted;
} gt_pub_t;

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* Rotation matrix (row-major) to a unit quaternion w, x, y, z. */
static void quat_of(const double R[9], double q[4])
{
    double tr = R[0] + R[4] + R[8];
    if (tr > 0) {
        double s = sqrt(tr + 1.0) * 2;
        q[0] = 0.25 * s;
        q[1] = (R[7] - R[5]) / s;
        q[2] = (R[2] - R[6]) / s;
        q[3] = (R[3] - R[1]) / s;
    } else if (R[0] > R[4] && R[0] > R[8]) {
        double s = sqrt(1.0 + R[0] - R[4] - R[8]) * 2;
        q[0] = (R[7] - R[5]) / s;
        q[1] = 0.25 * s;
        q[2] = (R[1] + R[3]) / s;
        q[3] = (R[2] + R[6]) / s;
    } else if (R[4] > R[8]) {
        double s = sqrt(1.0 + R[4] - R[0] - R[8]) * 2;
        q[0] = (R[2] - R[6]) / s;
        q[1] = (R[1] + R[3]) / s;
        q[2] = 0.25 * s;
        q[3] = (R[5] + R[7]) / s;
    } else {
        double s = sqrt(1.0 + R[8] - R[0] - R[4]) * 2;
        q[0] = (R[3] - R[1]) / s;
        q[1] = (R[2] + R[6]) / s;
        q[2] = (R[5] + R[7]) / s;
        q[3] = 0.25 * s;
    }
}

static void pose_of(const double p[3], const double R[9], armlcm_pose_t *o)
{
    memcpy(o->position_m, p, sizeof o->position_m);
    quat_of(R, o->quat_wxyz);
}

static void on_step(void *user, sim_node_t *sn)
{
    gt_pub_t *g = user;
    if (g->link == NULL || g->decimation <= 0 || sn->steps % (uint64_t)g->decimation != 0) {
        return;
    }
    sim_snapshot_t *s = &g->snap;
    sim_node_snapshot(sn, s);
    armlcm_sim_ground_truth_t m;
    memset(&m, 0, sizeof m);
    m.utime = (int64_t)llround(s->t_s * 1e6);
    m.sim_time_s = s->t_s;
    double wall = (double)(wall_us() - (int64_t)g->wall0_us) * 1e-6;
    m.real_time_factor = wall > 0 ? s->t_s / wall : 0;
    int nl = s->n_links < ARMLCM_SIM_GROUND_TRUTH_T_MAX_LINKS ? s->n_links : ARMLCM_SIM_GROUND_TRUTH_T_MAX_LINKS;
    for (int i = 0; i < nl; i++) {
        pose_of(s->link_p_m[i], s->link_R[i], &g->links[i]);
    }
    m.n_links = (int8_t)nl;
    m.link_pose = g->links;
    pose_of(s->tool_p_m, s->tool_R, &m.tool_pose);
    m.pelvis_pose.quat_wxyz[0] = 1;
    m.n_joints = (int8_t)s->n_joints;
    m.position_rad = s->q;
    m.velocity_rad_s = s->qd;
    m.applied_torque_nm = s->tau_applied;
    m.external_torque_nm = s->tau_ext;
    int nc = s->n_contacts < ARMLCM_SIM_GROUND_TRUTH_T_MAX_CONTACTS ? s->n_contacts
                                                                     : ARMLCM_SIM_GROUND_TRUTH_T_MAX_CONTACTS;
    for (int i = 0; i < nc; i++) {
        const sim_contact_t *c = &s->contact[i];
        armlcm_contact_t *o = &g->contacts[i];
        memset(o, 0, sizeof *o);
        o->link = (int8_t)(c->a_kind == SIM_TOUCH_LINK ? c->a_index + 1 : (c->b_kind == SIM_TOUCH_LINK ? c->b_index + 1 : 0));
        o->obstacle_id = c->b_kind == SIM_TOUCH_OBJECT ? c->b_index : (c->a_kind == SIM_TOUCH_OBJECT ? c->a_index : -1);
        memcpy(o->position_m, c->pos_m, sizeof o->position_m);
        memcpy(o->normal, c->normal, sizeof o->normal);
        o->depth_m = c->depth_m;
        memcpy(o->force_n, c->force_n, sizeof o->force_n);
    }
    m.n_contacts = (int8_t)nc;
    m.contacts = g->contacts;
    if (lcm_link_post_ground_truth(g->link, &m) == LCM_LINK_OK) {
        g->posted++;
    }
}

/*
 * --dump-objects: the world exactly as a run starts it (the same calls in the same order, so the
 * settled debris is bit-identical to the run's), written as JSON for the experiment's target
 * picker (tools/hubo_targets.py): object sizes (from the scene and the seeded generator, in the
 * world's object order) and poses, and the tool pose, all in the world frame.
 */
static int dump_objects(const chain_model_t *m, const sim_config_t *scfg, const sim_scene_t *scene, const double *q0,
                        const char *path)
{
    char err[512] = "";
    double q[SIM_MAX_JOINTS];
    memcpy(q, q0, sizeof q);
    sim_world_t *w = sim_world_create(m, scfg, err, sizeof err);
    if (w == NULL) {
        fprintf(stderr, "armsim: %s\n", err);
        return 3;
    }
    if (scfg->pelvis.enabled) {
        for (int k = 0; k < SIM_PELVIS_DOF; k++) {
            q[m->n_joints + k] = scfg->pelvis.home[k];
        }
    }
    if (sim_world_set_q(w, q) != 0 || (scene != NULL && sim_world_load_scene(w, scene, err, sizeof err) != 0)) {
        fprintf(stderr, "armsim: %s\n", err[0] ? err : "start configuration outside the joint limits");
        sim_world_destroy(w);
        return 3;
    }
    static sim_object_t obj[SIM_MAX_OBJECTS];
    int n_obj = 0;
    if (scene != NULL) {
        for (int k = 0; k < scene->n_objects && n_obj < SIM_MAX_OBJECTS; k++) {
            obj[n_obj++] = scene->object[k];
        }
        if (scene->debris.enabled) {
            int nd = sim_debris_generate(&scene->debris, obj + n_obj, SIM_MAX_OBJECTS - n_obj);
            n_obj += nd > 0 ? nd : 0;
        }
    }
    static sim_snapshot_t ss;
    sim_world_snapshot(w, &ss);
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        fprintf(stderr, "armsim: %s: %s\n", path, strerror(errno));
        sim_world_destroy(w);
        return 3;
    }
    fprintf(f, "{\n  \"tool_p_m\": [%.9f, %.9f, %.9f],\n  \"tool_R\": [", ss.tool_p_m[0], ss.tool_p_m[1], ss.tool_p_m[2]);
    for (int i = 0; i < 9; i++) {
        fprintf(f, "%s%.9f", i ? ", " : "", ss.tool_R[i]);
    }
    fprintf(f, "],\n  \"objects\": [\n");
    int n = ss.n_objects < n_obj ? ss.n_objects : n_obj;
    for (int k = 0; k < n; k++) {
        fprintf(f, "    {\"name\": \"%s\", \"shape\": %d, \"static\": %s, \"size_m\": [%.6f, %.6f, %.6f], "
                   "\"p_m\": [%.9f, %.9f, %.9f], \"R\": [",
                obj[k].name, (int)obj[k].shape, obj[k].mass_kg == 0 ? "true" : "false", obj[k].size_m[0],
                obj[k].size_m[1], obj[k].size_m[2], ss.object_p_m[k][0], ss.object_p_m[k][1], ss.object_p_m[k][2]);
        for (int i = 0; i < 9; i++) {
            fprintf(f, "%s%.9f", i ? ", " : "", ss.object_R[k][i]);
        }
        fprintf(f, "]}%s\n", k + 1 < n ? "," : "");
    }
    fprintf(f, "  ]\n}\n");
    fclose(f);
    sim_world_destroy(w);
    return ss.n_objects == n_obj ? 0 : 3;
}

/* armsim's options: name, its value (NULL: a flag) and a one-line description (--help). */
typedef struct {
    const char *name;
    const char *value;
    const char *help;
} opt_t;
static const opt_t OPTS[] = {
    {"--scenario", "FILE", "the scenario (config/scenarios/*.ini): robot, start, mount, scene, [sim] settings"},
    {"--can", "IFACE", "the SocketCAN interface the emulated pucks answer on (default: the robot config's interface, vcan0)"},
    {"--mode", "lockstep|realtime", "lockstep: the CAN traffic is the clock; realtime: the wall clock (default: the scenario's)"},
    {"--lcm-url", "URL", "the LCM bus for SIM_GROUND_TRUTH and the pendant's operator commands (default: LCM's, $LCM_DEFAULT_URL)"},
    {"--no-lcm", NULL, "publish nothing on LCM"},
    {"--summary", "FILE.json", "write the run's summary (ground truth, CAN load, safety faults) to FILE at exit"},
    {"--ready-file", "FILE", "create FILE once the pucks listen on CAN (tools/hil waits for it)"},
    {"--idle-exit", "S", "once stepped, exit when no CAN frame has arrived for S > 0 seconds (default 3)"},
    {"--sim-config", "FILE", "the simulator's parameters (default config/sim/<robot>.ini, built-in defaults without it)"},
    {"--fault", "KEY=VALUE", "inject a simulator fault (repeatable, at most 16; docs/faults.md)"},
    {"--dump-objects", "FILE.json", "build the world (scene, debris settled), write objects and tool pose to FILE, exit"},
    {"--help", NULL, "print this and exit"},
};
#define N_OPTS ((int)(sizeof OPTS / sizeof OPTS[0]))

static void opt_line(FILE *f, const opt_t *o)
{
    char head[48];
    snprintf(head, sizeof head, "%s%s%s", o->name, o->value ? " " : "", o->value ? o->value : "");
    fprintf(f, "  %-32s %s\n", head, o->help);
}

/* The description line of option name (for refusing it), nothing when it is not an option. */
static void opt_refuse(const char *name)
{
    for (int i = 0; i < N_OPTS; i++) {
        if (strcmp(OPTS[i].name, name) == 0) {
            opt_line(stderr, &OPTS[i]);
            return;
        }
    }
    fprintf(stderr, "  (armsim --help lists the options)\n");
}

static void usage(FILE *f)
{
    fprintf(f, "usage: armsim --scenario FILE [OPTIONS]\n"
               "The simulated robot: the ODE world and the emulated Barrett pucks on CAN (docs/hil.md).\n");
    for (int i = 0; i < N_OPTS; i++) {
        opt_line(f, &OPTS[i]);
    }
}

int main(int argc, char **argv)
{
    const char *scenario = NULL, *ifname = NULL, *mode = NULL, *url = NULL, *summary = NULL, *ready = NULL;
    const char *simcfg = NULL, *dump = NULL;
    bool no_lcm = false;
    double idle_exit = 3.0;
    const char *faults[16];
    int n_faults = 0;
    for (int i = 1; i < argc; i++) {
        const char *k = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(k, "--help") == 0 || strcmp(k, "-h") == 0) {
            usage(stdout);
            return 0;
        }
        if (strcmp(k, "--no-lcm") == 0) {
            no_lcm = true;
            continue;
        }
        const opt_t *o = NULL;
        for (int j = 0; j < N_OPTS; j++) {
            if (strcmp(OPTS[j].name, k) == 0) {
                o = &OPTS[j];
            }
        }
        if (o == NULL) {
            fprintf(stderr, "armsim: unknown option '%s'\n", k);
            opt_refuse(k);
            return 2;
        }
        if (v == NULL) {
            fprintf(stderr, "armsim: %s needs a value\n", k);
            opt_refuse(k);
            return 2;
        }
        if (strcmp(k, "--scenario") == 0) {
            scenario = v;
        } else if (strcmp(k, "--can") == 0) {
            ifname = v;
        } else if (strcmp(k, "--mode") == 0) {
            if (strcmp(v, "lockstep") != 0 && strcmp(v, "realtime") != 0) {
                fprintf(stderr, "armsim: --mode: '%s' is not lockstep or realtime\n", v);
                opt_refuse(k);
                return 2;
            }
            mode = v;
        } else if (strcmp(k, "--lcm-url") == 0) {
            url = v;
        } else if (strcmp(k, "--summary") == 0) {
            summary = v;
        } else if (strcmp(k, "--ready-file") == 0) {
            ready = v;
        } else if (strcmp(k, "--dump-objects") == 0) {
            dump = v;
        } else if (strcmp(k, "--sim-config") == 0) {
            simcfg = v;
        } else if (strcmp(k, "--idle-exit") == 0) {
            char *end;
            idle_exit = strtod(v, &end);
            if (end == v || *end != '\0' || !isfinite(idle_exit) || idle_exit <= 0) {
                fprintf(stderr, "armsim: --idle-exit: '%s' is not a number of seconds > 0\n", v);
                opt_refuse(k);
                return 2;
            }
        } else if (strcmp(k, "--fault") == 0) {
            if (n_faults >= 16) {
                fprintf(stderr, "armsim: at most 16 --fault options\n");
                opt_refuse(k);
                return 2;
            }
            faults[n_faults++] = v;
        }
        i++;
    }
    if (scenario == NULL) {
        fprintf(stderr, "armsim: --scenario FILE is needed\n");
        usage(stderr);
        return 2;
    }
    char err[512];
    static scenario_t scn;
    static chain_model_t model;
    static bus_config_t bus;
    static sim_config_t scfg;
    if (scenario_config_load(scenario, &scn, err, sizeof err) != 0 ||
        scenario_load_robot(&scn, &model, err, sizeof err) != 0 ||
        bus_config_load(scn.robot_path, &bus, err, sizeof err) != 0) {
        fprintf(stderr, "armsim: %s\n", err);
        return 2;
    }
    char scpath[300];
    snprintf(scpath, sizeof scpath, "%s", simcfg ? simcfg : "");
    if (simcfg == NULL) {
        snprintf(scpath, sizeof scpath, "config/sim/%s.ini", model.name);
    }
    FILE *tf = fopen(scpath, "r");
    if (tf) {
        fclose(tf);
        if (sim_config_load(scpath, model.n_joints, &scfg, err, sizeof err) != 0) {
            fprintf(stderr, "armsim: %s\n", err);
            return 2;
        }
    } else if (simcfg) {
        fprintf(stderr, "armsim: %s: cannot open file\n", simcfg);
        return 2;
    } else {
        sim_config_defaults(&scfg, model.n_joints);
    }
    bool lockstep = scn.mode == SCN_MODE_LOCKSTEP;
    if (mode) {
        if (strcmp(mode, "lockstep") == 0) {
            lockstep = true;
        } else if (strcmp(mode, "realtime") == 0) {
            lockstep = false;
        } else {
            fprintf(stderr, "armsim: --mode: '%s' is not lockstep or realtime\n", mode);
            return 2;
        }
    }
    /* the default fixed joint for solving the start: the controller's (3 in every shipped config) */
    double q0[SIM_MAX_JOINTS] = {0};
    if (scenario_start_configuration(&scn, &model, 3, q0, err, sizeof err) != 0) {
        fprintf(stderr, "armsim: %s\n", err);
        return 2;
    }
    static sim_scene_t scene;
    if (scn.scene_path[0] && sim_scene_load(scn.scene_path, &scene, err, sizeof err) != 0) {
        fprintf(stderr, "armsim: %s\n", err);
        return 2;
    }
    if (dump != NULL) {
        return dump_objects(&model, &scfg, scn.scene_path[0] ? &scene : NULL, q0, dump);
    }
    if (lockstep) {
        bus.heartbeat_timeout_s = fmax(bus.heartbeat_timeout_s, 5.0);
    }
    static can_if_t can;
    const char *dev = ifname ? ifname : bus.interface;
    can_err_t ce = can_socketcan_open(&can, dev, err, sizeof err);
    if (ce != CAN_OK) {
        fprintf(stderr, "armsim: CAN %s: %s\n", dev, err[0] ? err : can_strerror(ce));
        return 3;
    }
    static gt_pub_t gp;
    lcm_link_config_t lc;
    lcm_link_config_default(&lc);
    if (no_lcm) {
        lc.url[0] = '\0';
    } else if (url) {
        snprintf(lc.url, sizeof lc.url, "%s", url);
    }
    lc.control_rate_hz = scn.rate_hz;
    lc.subscribe = LCM_LINK_SUB(LCM_CH_OPERATOR_CMD);
    lc.n_joints = model.n_joints;
    lc.tx_queue_slots = 256;
    lcm_link_err_t le = lcm_link_open(&gp.link, &lc);
    if (le != LCM_LINK_OK) {
        fprintf(stderr, "armsim: LCM: %s\n", lcm_link_strerror(le));
        return 4;
    }
    gp.decimation = scn.ground_truth_decimation;
    gp.wall0_us = (uint64_t)wall_us();

    static sim_node_t sn;
    sn.m = &model;
    sn.bus = &bus;
    sn.scfg = &scfg;
    sn.period_s = 1.0 / scn.rate_hz;
    sn.lockstep = lockstep;
    sn.auto_activate = scn.auto_activate;
    sn.operator_reactivate = scn.operator_reactivate;
    memcpy(sn.q0, q0, sizeof q0);
    sn.scene = scn.scene_path[0] ? &scene : NULL;
    sn.on_step = on_step;
    sn.on_step_user = &gp;
    sn.fault.start_step = -1;
    for (int k = 0; k < n_faults; k++) {
        int fr = sim_fault_parse(&sn.fault, faults[k], scn.rate_hz, err, sizeof err);
        if (fr != 0) {
            fprintf(stderr, "armsim: --fault %s: %s\n", faults[k], fr > 0 ? "not a simulator fault key" : err);
            return 2;
        }
    }
    {
        real_t qr[CHAIN_MAX_JOINTS];
        for (int i = 0; i < model.n_joints; i++) {
            qr[i] = r_from_double(q0[i]);
        }
        frame_t f0;
        kinematics_fk(&model, qr, &f0);
        double prev[3] = {r_to_double(f0.p.x[0]), r_to_double(f0.p.x[1]), r_to_double(f0.p.x[2])};
        for (int gi = 0; gi < scn.n_goals && gi < SIM_NODE_MAX_SEGMENTS; gi++) {
            const double *a0 = scn.goal[gi].has_start ? scn.goal[gi].start_m : prev;
            memcpy(sn.seg_a[gi], a0, sizeof prev);
            memcpy(sn.seg_b[gi], scn.goal[gi].target_m, sizeof prev);
            memcpy(prev, scn.goal[gi].target_m, sizeof prev);
            sn.n_segments = gi + 1;
        }
    }
    if (sim_node_init(&sn, &can, err, sizeof err) != 0) {
        fprintf(stderr, "armsim: %s\n", err);
        return 3;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    if (ready) {
        FILE *rf = fopen(ready, "w");
        if (rf) {
            fprintf(rf, "ready\n");
            fclose(rf);
        }
    }
    fprintf(stderr, "armsim: %s on %s (%s, %.0f Hz), waiting for the controller\n", model.name, dev,
            lockstep ? "lockstep" : "realtime", scn.rate_hz);
    while (!g_stop) {
        sim_node_run(&sn, 20000);
        if (sn.stopped) {
            fprintf(stderr, "armsim: fault injection: killing myself (SIGKILL) after world step %lld\n",
                    (long long)sn.steps);
            fflush(stderr);
            raise(SIGKILL);
        }
        lcm_link_rx_msg_t msg;
        while (lcm_link_rx_pop(gp.link, &msg)) {
            if (msg.channel != LCM_CH_OPERATOR_CMD) {
                continue;
            }
            switch (msg.u.op.command) {
            case ARMLCM_OPERATOR_COMMAND_T_CMD_ESTOP:
                safety_module_estop(&sn.pk.sm);
                fprintf(stderr, "armsim: pendant E-stop (from %s)\n", msg.u.op.source);
                break;
            case ARMLCM_OPERATOR_COMMAND_T_CMD_RESET:
            case ARMLCM_OPERATOR_COMMAND_T_CMD_IDLE:
                safety_module_idle(&sn.pk.sm, sn.t_us);
                break;
            case ARMLCM_OPERATOR_COMMAND_T_CMD_ENABLE:
                (void)safety_module_activate(&sn.pk.sm, sn.t_us);
                break;
            default:
                break;
            }
        }
        if (sn.stepping && (double)(wall_us() - sn.last_rx_wall_us) * 1e-6 > idle_exit) {
            fprintf(stderr, "armsim: no CAN traffic for %.1f s: the controller is gone\n", idle_exit);
            break;
        }
    }
    fprintf(stderr, "armsim: %llu steps, %.3f s simulated, bus load %.1f %%, ground truth path max %.3f mm\n",
            (unsigned long long)sn.steps, sim_world_time(sn.w), sn.load_n ? 100.0 * sn.load_sum / (double)sn.load_n : 0.0,
            sn.gt_path_max_m * 1e3);
    if (summary) {
        FILE *f = fopen(summary, "w");
        if (f) {
            fprintf(f, "{\n  \"can_transport\": \"socketcan:%s\",\n  \"ground_truth_published\": %llu,\n", dev,
                    (unsigned long long)gp.posted);
            sim_node_write_json(&sn, f);
            fprintf(f, "}\n");
            fclose(f);
        }
    }
    lcm_link_flush(gp.link, 500);
    lcm_link_close(gp.link);
    sim_node_close(&sn);
    can_close(&can);
    return 0;
}
