#include "sim_plant.h"

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "can_inproc.h"
#include "kinematics.h"
#include "rt.h"
#include "scalar_conv.h"
#include "sim_node.h"

static struct {
    can_inproc_bus_t *bus;
    can_if_t can;     /* the robot's endpoint */
    bool can_open;
    sim_node_t node;
    sim_config_t scfg;
    sim_scene_t scene;
    const char *truth_trace; /* where close writes the per-period ground truth, NULL: none */
    int rt_priority;  /* > 0: SCHED_FIFO at this priority (the real robot's pucks do not wait for the OS) */
    int cpu;          /* >= 0: pinned to this CPU (realtime) */
    bool lockstep;
    pthread_t thread;
    bool running;
    bool inited;      /* sim_node_init done */
    atomic_int stop;
    atomic_int ready;
} P;

/* The registry's "inproc:" backend: the controller's endpoint on this process's bus. */
static can_err_t open_inproc(can_if_t *c, const char *arg, char *err, int errlen)
{
    (void)arg;
    if (P.bus == NULL) {
        snprintf(err, (size_t)errlen, "inproc: the in-process robot is not prepared");
        return CAN_E_NO_DEVICE;
    }
    can_err_t e = can_inproc_open(c, P.bus, "armctl");
    if (e != CAN_OK) {
        snprintf(err, (size_t)errlen, "inproc: %s", can_strerror(e));
    }
    return e;
}

static const can_backend_t inproc_backend = {"inproc", "(no argument): the in-process simulated robot's bus",
                                             open_inproc};

static int fault_key(const char *kv, double rate_hz, char *err, size_t errlen)
{
    sim_fault_t f;
    memset(&f, 0, sizeof f);
    f.start_step = -1;
    return sim_fault_parse(&f, kv, rate_hz, err, errlen);
}

/* The commanded polyline (ground-truth path error): the scenario's goals from the start point. */
static void set_segments(sim_node_t *sn, const ctl_plant_env_t *env)
{
    const scenario_t *scn = env->scn;
    real_t q0[CHAIN_MAX_JOINTS];
    for (int i = 0; i < env->m->n_joints; i++) {
        q0[i] = r_from_double(env->q0[i]);
    }
    double prev[3];
    frame_t tf0;
    kinematics_fk(env->m, q0, &tf0);
    for (int i = 0; i < 3; i++) {
        prev[i] = r_to_double(tf0.p.x[i]);
    }
    for (int gi = 0; gi < scn->n_goals && gi < SIM_NODE_MAX_SEGMENTS; gi++) {
        const double *a0 = scn->goal[gi].has_start ? scn->goal[gi].start_m : prev;
        memcpy(sn->seg_a[gi], a0, sizeof prev);
        memcpy(sn->seg_b[gi], scn->goal[gi].target_m, sizeof prev);
        memcpy(prev, scn->goal[gi].target_m, sizeof prev);
        sn->n_segments = gi + 1;
    }
}

/* Configs, the faults, the bus; the backend registered. */
static int prepare(const ctl_plant_env_t *env, char *err, size_t errlen)
{
    sim_node_t *sn = &P.node;
    sn->fault.start_step = -1;
    for (int k = 0; k < env->n_faults; k++) {
        if (sim_fault_parse(&sn->fault, env->faults[k], env->rate_hz, err, errlen) == -1) {
            return -1;
        }
    }
    char scpath[300];
    snprintf(scpath, sizeof scpath, env->sim_config ? "%s" : "config/sim/%s.ini",
             env->sim_config ? env->sim_config : env->m->name);
    FILE *tf = fopen(scpath, "r");
    if (tf) {
        fclose(tf);
        if (sim_config_load(scpath, env->m->n_joints, &P.scfg, err, errlen) != 0) {
            return -1;
        }
    } else {
        sim_config_defaults(&P.scfg, env->m->n_joints);
    }
    if (env->scn != NULL && env->scn->scene_path[0]) {
        if (sim_scene_load(env->scn->scene_path, &P.scene, err, errlen) != 0) {
            return -1;
        }
        sn->scene = &P.scene;
    }
    sn->m = env->m;
    sn->bus = env->bus;
    sn->scfg = &P.scfg;
    sn->period_s = 1.0 / env->rate_hz;
    sn->lockstep = env->lockstep;
    sn->auto_activate = env->scn ? env->scn->auto_activate : true;
    sn->operator_reactivate = env->scn ? env->scn->operator_reactivate : false;
    memcpy(sn->q0, env->q0, sizeof(double) * (size_t)env->m->n_joints);
    if (env->scn != NULL) {
        set_segments(sn, env);
    }
    P.truth_trace = env->truth_trace;
    if (P.truth_trace != NULL) {
        /* one row per period of the longest run, allocated before it starts (as the controller's trace) */
        double rows = fmin(env->max_s > 0 ? env->max_s : 3600.0, 3600.0) * env->rate_hz + 16;
        if (sim_node_truth_alloc(sn, (size_t)fmin(rows, 2e6)) != 0) {
            snprintf(err, errlen, "cannot allocate the ground-truth series");
            return -1;
        }
    }
    P.rt_priority = env->rt_priority;
    P.cpu = env->cpu;
    P.lockstep = env->lockstep;
    P.bus = can_inproc_bus_create();
    if (P.bus == NULL) {
        snprintf(err, errlen, "cannot create the in-process CAN bus");
        return -1;
    }
    can_err_t e = can_register_backend(&inproc_backend);
    if (e != CAN_OK) {
        snprintf(err, errlen, "cannot register the inproc CAN backend: %s", can_strerror(e));
        return -1;
    }
    return 0;
}

static void *plant_main(void *arg)
{
    (void)arg;
    if (!(rt_thread_setup(P.rt_priority, P.cpu) & 2)) { /* best effort, like rt_setup */
        P.cpu = -1;                                        /* not pinned (the report says so) */
    }
    atomic_store(&P.ready, 1);
    while (!atomic_load(&P.stop)) {
        sim_node_run(&P.node, 20000);
        if (P.node.stopped) {
            /* fault sim_stop: the robot's side of the bus is dead from here on */
            struct timespec ts = {0, 1000000};
            nanosleep(&ts, NULL);
        }
    }
    if (!P.node.stopped) {
        (void)sim_node_drain(&P.node); /* the controller's last frames, in every run (sim_node.h) */
    }
    return NULL;
}

/* The robot's endpoint, the world, the thread. */
static int start(char *err, size_t errlen)
{
    if (can_inproc_open(&P.can, P.bus, "plant") != CAN_OK) {
        snprintf(err, errlen, "cannot open the robot's end of the in-process CAN bus");
        return -1;
    }
    P.can_open = true;
    if (sim_node_init(&P.node, &P.can, err, errlen) != 0) {
        return -1;
    }
    P.inited = true;
    if (!P.lockstep) {
        can_inproc_set_batch(&P.can, true);
    }
    if (pthread_create(&P.thread, NULL, plant_main, NULL) != 0) {
        snprintf(err, errlen, "cannot start the plant thread");
        return -1;
    }
    P.running = true;
    /* the start-up's first GET STAT must not wait for this thread to be scheduled */
    for (int k = 0; k < 2000 && !atomic_load(&P.ready); k++) {
        struct timespec ts = {0, 1000000};
        nanosleep(&ts, NULL);
    }
    return 0;
}

static double bus_load(void) { return P.node.load_n ? P.node.load_sum / (double)P.node.load_n : 0; }

static int cpu(void) { return P.cpu; }

static void stop(void)
{
    if (P.running) {
        atomic_store(&P.stop, 1);
        pthread_join(P.thread, NULL);
        P.running = false;
    }
}

static void write_json(FILE *f) { sim_node_write_json(&P.node, f); }

static void close_plant(void)
{
    stop();
    if (P.truth_trace != NULL && sim_node_truth_write(&P.node, P.truth_trace) != 0) {
        fprintf(stderr, "armhil: cannot write %s\n", P.truth_trace);
    }
    if (P.inited) {
        sim_node_close(&P.node);
        P.inited = false;
    }
    if (P.can_open) {
        can_close(&P.can);
        P.can_open = false;
    }
}

const ctl_plant_t sim_plant = {"inproc", fault_key, prepare, start, bus_load, cpu, stop, write_json, close_plant};
