/*
 * lcm_link.h - the LCM hand-over off the real-time path.
 *
 * LCM's publish is not real-time safe (it mallocs, takes locks and makes
 * system calls: lcm-proj/lcm#54), so the control cycle never calls
 * lcm_publish or lcm_handle. Instead:
 *
 *   control thread --post--> [tx ring, SPSC] --> publisher thread --> lcm_publish
 *   LCM receive thread --> validate --> [rx ring, SPSC] --pop--> control thread
 *
 * Both rings are bounded single-producer/single-consumer queues (C11 atomics,
 * fixed capacity from the config, storage allocated once at open). A full
 * ring drops the message and counts it; nothing ever blocks the producer.
 * lcm_link_post_* encode into a preallocated slot (the generated encoders do
 * not allocate); lcm_link_rx_pop copies a fixed-size, already validated
 * message out. Neither allocates nor makes a system call.
 *
 * Every inbound message is checked on its wire bytes (armlcm_wire's aw_check:
 * length, fingerprint, counts, strings, NaN/inf, enums, ranges) and then for
 * meaning (scenes, pelvis commands: unit quaternions, positive speeds, sizes; a
 * goal's meaning is the controller's intake, goal_config.h); rejections are
 * counted per channel and reason and reported by lcm_link_fill_stats() for
 * the controller status. A rejected message changes nothing else.
 *
 * Channel names and rates: docs/lcm.md. Threads: exactly one thread may call
 * the post_* functions (the producer of the tx ring) and exactly one may call
 * lcm_link_rx_pop (the consumer of the rx ring); lcm_link_inject is called by
 * the receive thread (or by a test/fuzzer when the link runs offline).
 */
#ifndef ARM_LCM_LINK_H
#define ARM_LCM_LINK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "lcmtypes/armlcm_cartesian_goal_t.h"
#include "lcmtypes/armlcm_controller_status_t.h"
#include "lcmtypes/armlcm_fault_t.h"
#include "lcmtypes/armlcm_joint_setpoint_t.h"
#include "lcmtypes/armlcm_joint_state_t.h"
#include "lcmtypes/armlcm_lcm_link_stats_t.h"
#include "lcmtypes/armlcm_operator_command_t.h"
#include "lcmtypes/armlcm_pelvis_command_t.h"
#include "lcmtypes/armlcm_scene_t.h"
#include "lcmtypes/armlcm_sim_ground_truth_t.h"
#include "lcmtypes/armlcm_trajectory_status_t.h"
#include "lcmtypes/armlcm_whole_body_status_t.h"
#include "lcmtypes/armlcm_wire.h"

/** LCM's default group with TTL 0: traffic never leaves the host. */
#define LCM_LINK_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"
#define LCM_LINK_URL_LEN 256
#define LCM_LINK_SOURCE_LEN 32
/** Largest queue the config may ask for [slots]. */
#define LCM_LINK_MAX_SLOTS 65536

/** The documented channels (docs/lcm.md); each carries one type. */
typedef enum {
    LCM_CH_STATUS = 0,       /* controller_status_t, controller -> */
    LCM_CH_JOINT_STATE,      /* joint_state_t, controller -> */
    LCM_CH_JOINT_SETPOINT,   /* joint_setpoint_t, controller -> */
    LCM_CH_TRAJ_STATUS,      /* trajectory_status_t, controller -> */
    LCM_CH_FAULT,            /* fault_t, controller/simulator -> */
    LCM_CH_WHOLE_BODY,       /* whole_body_status_t, controller -> */
    LCM_CH_GROUND_TRUTH,     /* sim_ground_truth_t, simulator -> */
    LCM_CH_GOAL,             /* cartesian_goal_t, -> controller */
    LCM_CH_OPERATOR_CMD,     /* operator_command_t, -> controller, simulator */
    LCM_CH_SCENE,            /* scene_t, -> controller, simulator */
    LCM_CH_PELVIS_CMD,       /* pelvis_command_t, -> controller */
    LCM_CH_COUNT
} lcm_link_channel_t;

/** Bit for lcm_link_config_t.subscribe. */
#define LCM_LINK_SUB(ch) (1u << (unsigned)(ch))
/** The controller's inbound channels. */
#define LCM_LINK_SUB_CONTROLLER \
    (LCM_LINK_SUB(LCM_CH_GOAL) | LCM_LINK_SUB(LCM_CH_OPERATOR_CMD) | LCM_LINK_SUB(LCM_CH_SCENE) | \
     LCM_LINK_SUB(LCM_CH_PELVIS_CMD))

typedef enum {
    LCM_LINK_OK = 0,
    LCM_LINK_ERR_ARG,      /* bad argument or config value */
    LCM_LINK_ERR_NOMEM,    /* could not allocate the queues at open */
    LCM_LINK_ERR_LCM,      /* lcm_create or subscribe failed (no multicast route?) */
    LCM_LINK_ERR_THREAD,   /* could not start a thread */
    LCM_LINK_ERR_FULL,     /* the queue was full: dropped and counted */
    LCM_LINK_ERR_ENCODE,   /* the message does not fit a slot or failed to encode */
    LCM_LINK_ERR_CHANNEL   /* the channel does not carry this type / is not subscribed */
} lcm_link_err_t;

/** Text of an lcm_link_err_t. */
const char *lcm_link_strerror(lcm_link_err_t e);

typedef struct {
    char url[LCM_LINK_URL_LEN];   /* provider URL; "" = offline (no LCM, no threads: tests) */
    int tx_queue_slots;           /* outbound ring capacity [messages] */
    int rx_queue_slots;           /* inbound ring capacity [messages] */
    double control_rate_hz;       /* rate the post/due functions are called at [Hz] */
    double status_rate_hz;        /* controller status rate [Hz] */
    int joint_state_decimation;   /* joint state every N control cycles [cycles] */
    unsigned subscribe;           /* LCM_LINK_SUB bits of the inbound channels */
    int n_joints;                 /* joints of the arm [count] */
    double max_pelvis_speed_m_s;  /* a pelvis command faster than this is rejected [m/s] */
} lcm_link_config_t;

/**
 * Fills the defaults: URL from LCM_DEFAULT_URL or LCM_LINK_DEFAULT_URL,
 * 64 tx / 16 rx slots, 500 Hz control, 50 Hz status, joint state every
 * cycle, the controller's subscriptions, 7 joints, 0.5 m/s pelvis.
 */
void lcm_link_config_default(lcm_link_config_t *c);

/**
 * Applies one key of an [lcm] config section (url, tx_queue_slots,
 * rx_queue_slots, status_rate_hz, joint_state_decimation,
 * max_pelvis_speed_m_s). Returns 0, or -1 with a
 * message in msg (unknown key, or a value that does not parse / is out of range).
 */
int lcm_link_config_key(lcm_link_config_t *c, const char *key, const char *value, char *msg, size_t msglen);

/** LCM_DEFAULT_URL from the environment if set and non-empty, else LCM_LINK_DEFAULT_URL. */
const char *lcm_link_default_url(void);

/** The channel's name, e.g. "ARM_STATUS"; NULL for an invalid channel. */
const char *lcm_link_channel_name(lcm_link_channel_t ch);

/** The channel with this name, or LCM_CH_COUNT. */
lcm_link_channel_t lcm_link_channel_by_name(const char *name);

/** The type a channel carries. */
const aw_type_t *lcm_link_channel_type(lcm_link_channel_t ch);

/** An operator command as queued (the string copied into fixed storage). */
typedef struct {
    int64_t utime;
    int32_t seq;
    int8_t command;                   /* ARMLCM_OPERATOR_COMMAND_T_CMD_* */
    char source[LCM_LINK_SOURCE_LEN];
} lcm_link_operator_t;

/** A scene as queued (obstacles in fixed storage). */
typedef struct {
    int64_t utime;
    int32_t scene_id;
    int n_obstacles;
    armlcm_obstacle_t obstacles[ARMLCM_SCENE_T_MAX_OBSTACLES];
} lcm_link_scene_t;

/** One validated inbound message. */
typedef struct {
    lcm_link_channel_t channel;   /* GOAL, OPERATOR_CMD, SCENE or PELVIS_CMD */
    int64_t recv_utime;           /* when the receive thread got it [us, CLOCK_REALTIME] */
    union {
        armlcm_cartesian_goal_t goal;
        lcm_link_operator_t op;
        lcm_link_scene_t scene;
        armlcm_pelvis_command_t pelvis;
    } u;
} lcm_link_rx_msg_t;

typedef struct lcm_link lcm_link_t;

/**
 * Validates cfg, allocates both rings, creates the LCM instance, subscribes
 * and starts the publisher and receive threads (none when cfg->url is "").
 */
lcm_link_err_t lcm_link_open(lcm_link_t **out, const lcm_link_config_t *cfg);

/** Stops the threads (publishing what is queued first), frees everything. NULL is fine. */
void lcm_link_close(lcm_link_t *link);

/** True when the control cycle `cycle` should build and post a status (status_rate_hz). */
bool lcm_link_status_due(const lcm_link_t *link, int64_t cycle);

/** True when the cycle should post joint state (joint_state_decimation). */
bool lcm_link_joint_state_due(const lcm_link_t *link, int64_t cycle);

/** Control cycles per status message [cycles]. */
int lcm_link_status_decimation(const lcm_link_t *link);

/**
 * Encodes msg (of the channel's type) into a free tx slot; the publisher
 * thread publishes it. Returns LCM_LINK_ERR_FULL (counted) when the ring is
 * full. Real-time safe: no allocation, no lock, no system call.
 */
lcm_link_err_t lcm_link_post(lcm_link_t *link, lcm_link_channel_t ch, const void *msg);

lcm_link_err_t lcm_link_post_status(lcm_link_t *link, const armlcm_controller_status_t *m);
lcm_link_err_t lcm_link_post_joint_state(lcm_link_t *link, const armlcm_joint_state_t *m);
lcm_link_err_t lcm_link_post_joint_setpoint(lcm_link_t *link, const armlcm_joint_setpoint_t *m);
lcm_link_err_t lcm_link_post_traj_status(lcm_link_t *link, const armlcm_trajectory_status_t *m);
lcm_link_err_t lcm_link_post_fault(lcm_link_t *link, const armlcm_fault_t *m);
lcm_link_err_t lcm_link_post_whole_body(lcm_link_t *link, const armlcm_whole_body_status_t *m);
lcm_link_err_t lcm_link_post_ground_truth(lcm_link_t *link, const armlcm_sim_ground_truth_t *m);

/** Takes the oldest validated inbound message; false when there is none. Real-time safe. */
bool lcm_link_rx_pop(lcm_link_t *link, lcm_link_rx_msg_t *out);

/**
 * The receive path for one raw message: counts it, checks it (wire + meaning)
 * and queues it, or counts the rejection. Returns AW_OK or the reason.
 * Called by the LCM receive thread; offline links let tests and fuzzers call it.
 * A channel that is not subscribed is ignored (AW_OK, not counted).
 */
aw_reason_t lcm_link_inject(lcm_link_t *link, const char *channel, const void *data, int len);

/** Semantic check of a decoded scene (sizes, quaternions, unique ids). */
aw_reason_t lcm_link_check_scene(const armlcm_scene_t *s);
/** Semantic check of a decoded pelvis command. */
aw_reason_t lcm_link_check_pelvis(const lcm_link_config_t *c, const armlcm_pelvis_command_t *p);

/** Inbound counters of one channel (a snapshot). */
typedef struct {
    int64_t received;
    int64_t accepted;
    int64_t rejected[AW_N_REASONS];
} lcm_link_channel_counts_t;

/** Snapshot of one channel's inbound counters. */
void lcm_link_channel_counts(const lcm_link_t *link, lcm_link_channel_t ch, lcm_link_channel_counts_t *out);

/** Storage lcm_link_fill_stats points the status' lcm field into. */
typedef struct {
    armlcm_lcm_channel_stats_t channels[ARMLCM_LCM_LINK_STATS_T_MAX_CHANNELS];
} lcm_link_stats_buf_t;

/**
 * Fills the lcm part of the controller status with the link's counters:
 * tx counts, queue depth and, per subscribed channel, received / accepted /
 * rejected by reason. out->channels points into buf. Real-time safe.
 */
void lcm_link_fill_stats(const lcm_link_t *link, armlcm_lcm_link_stats_t *out, lcm_link_stats_buf_t *buf);

/** Totals for tests: messages posted, published, dropped (full), errors. */
typedef struct {
    int64_t tx_posted, tx_published, tx_dropped_full, tx_errors, rx_dropped_full;
} lcm_link_tx_counts_t;
void lcm_link_tx_counts(const lcm_link_t *link, lcm_link_tx_counts_t *out);

/** Blocks (not for the control thread) until the tx ring is empty or timeout_ms passed. Returns true if empty. */
bool lcm_link_flush(lcm_link_t *link, int timeout_ms);

#endif
