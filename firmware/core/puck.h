/*
 * puck.h - the Barrett Puck CAN protocol: bus IDs, property frames, position
 * replies, packed torques, property tables, and the WAM's joint <-> motor
 * <-> puck transforms. Pure encode/decode: no I/O, no state outside the
 * caller's structs.
 *
 * Sources (see ../../../shared/reference/wam.md §3-4): Barrett CANbus
 * specification (WAM manual D1001 p.46-48), libbarrett 1.2.4 puck.h,
 * motor_puck(-inl).h, property_list.cpp, low_level_wam-inl.h.
 *
 * Bus IDs are 11-bit standard IDs laid out [G FFFFF TTTTT]: G (0x400) marks a
 * group destination, FFFFF the sender's node ID (host = 0), TTTTT the
 * destination node ID or group number.
 *
 * Integer parts (frames, property tables, saturation) never use real_t; the
 * transforms use real_t and keep every intermediate inside the Q12.20 range
 * (counts are split into whole revolutions and a 20-bit fraction first).
 */
#ifndef ARM_PUCK_H
#define ARM_PUCK_H

#include <stdbool.h>
#include <stdint.h>

#include "scalar.h"

/**
 * A classical CAN frame: 11-bit ID, 0..8 data bytes. The CAN contract (firmware/hal/can.h) owns this
 * type; the core repeats the identical definition under the same guard so that it needs no hal header
 * (tests/hal/test_can_contract.c checks the two agree).
 */
#ifndef ARM_CAN_FRAME_T
#define ARM_CAN_FRAME_T
typedef struct arm_can_frame {
    uint32_t id;     /* 11-bit standard identifier */
    uint8_t dlc;     /* data length, 0..8 */
    uint8_t data[8]; /* payload; bytes past dlc are zero */
} can_frame_t;
#endif

/* ---- IDs and groups ------------------------------------------------------ */

#define PUCK_GROUP_FLAG 0x400u /* G bit: destination is a group */
#define PUCK_FROM_MASK 0x3E0u  /* sender node ID, bits 9..5 */
#define PUCK_TO_MASK 0x41Fu    /* G bit + destination, bits 4..0 */
#define PUCK_HOST_ID 0
#define PUCK_MAX_NODE 31
#define PUCK_SAFETY_ID 10 /* the WAM safety module */

/* Group destinations (0x400 | group number), libbarrett puck_group.h. */
#define PUCK_GRP_WHOLE_BUS 0x400u      /* everything but the safety puck (GRPA = 0) */
#define PUCK_GRP_LOWER_WAM 0x401u      /* packed torques, pucks 1-4 (GRPB = 1) */
#define PUCK_GRP_UPPER_WAM 0x402u      /* packed torques, pucks 5-7 (GRPB = 2) */
#define PUCK_GRP_MOTOR_POSITION 0x403u /* pucks answer GET P here */
#define PUCK_GRP_WAM 0x404u            /* pucks 1-7 (GRPC = 4): GET P, SET MODE */
#define PUCK_GRP_HAND 0x405u           /* BarrettHand pucks 11-14 */
#define PUCK_GRP_OTHER 0x406u          /* pucks answer other GETs here */
#define PUCK_GRP_SECONDARY_POS 0x407u  /* secondary encoder replies */
#define PUCK_GRP_PELVIS 0x40Du         /* project choice: packed torques of the humanoid's pelvis drives (GRPB = 13) */

/** Bus ID of a frame from node `from` to node or group `to` (0x400 | g). */
uint32_t puck_bus_id(int from, uint32_t to);
/** Sender node ID (0..31) of a bus ID. */
int puck_id_from(uint32_t bus_id);
/** Destination field (node ID, or 0x400 | group) of a bus ID. */
uint32_t puck_id_to(uint32_t bus_id);
/** True when the destination is a group. */
bool puck_id_is_group(uint32_t bus_id);

/* ---- values -------------------------------------------------------------- */

/** Motor puck MODE values. */
typedef enum {
    PUCK_MODE_IDLE = 0, /* ignores torque commands, brakes */
    PUCK_MODE_DUTY = 1,
    PUCK_MODE_TORQUE = 2,
    PUCK_MODE_PID = 3,
    PUCK_MODE_VELOCITY = 4,
    PUCK_MODE_TRAPEZOIDAL = 5,
} puck_mode_t;

/** Puck STAT values. */
typedef enum {
    PUCK_STAT_RESET = 0, /* in the monitor (bootloader): answers STAT, VERS, ROLE only */
    PUCK_STAT_ERR = 1,
    PUCK_STAT_READY = 2,
} puck_stat_t;

/** Safety module MODE values. */
typedef enum {
    SAFETY_MODE_ESTOP = 0,
    SAFETY_MODE_IDLE = 1,
    SAFETY_MODE_ACTIVE = 2,
} safety_mode_t;

/** ROLE & 0x1F values. */
typedef enum {
    PUCK_ROLE_TATER = 0, /* WAM motor puck */
    PUCK_ROLE_GIMBALS = 1,
    PUCK_ROLE_SAFETY = 2,
    PUCK_ROLE_WRAPTOR = 3,
    PUCK_ROLE_TRIGGER = 4,
    PUCK_ROLE_BHAND = 5,
    PUCK_ROLE_FORCE = 6,
} puck_role_t;
#define PUCK_ROLE_MASK 0x1F
#define PUCK_ROLE_MAG_ENC_ON_SERIAL 0x100 /* option bit set on WAM pucks */

#define PUCK_MIN_VERS_MOTOR 175 /* first motor firmware of the table below */
#define PUCK_MIN_VERS_SAFETY 61 /* first safety firmware of the table below */
#define PUCK_MAX_TORQUE 8191    /* packed-torque saturation, puck counts (14-bit signed) */
#define PUCK_DEFAULT_IPNM 2700  /* libbarrett Puck::DEFAULT_IPNM, counts per N·m */
#define PUCK_POS_BITS 22        /* position replies: 22-bit two's complement */
#define PUCK_POS_MAX ((int32_t)0x1FFFFF)
#define PUCK_POS_MIN ((int32_t)-0x200000)
#define PUCK_IFAULT_DEFAULT 5 /* libbarrett VELOCITY_FAULT_HISTORY_BUFFER_SIZE */

/* ---- properties ---------------------------------------------------------- */

/**
 * Properties by name, independent of firmware. A property's bus code comes
 * from the table of the puck's firmware (puck_prop_code).
 */
typedef enum {
    PUCK_P_VERS, PUCK_P_ROLE, PUCK_P_SN, PUCK_P_ID, PUCK_P_ERROR, PUCK_P_STAT, PUCK_P_ADDR,
    PUCK_P_VALUE, PUCK_P_MODE, PUCK_P_TEMP, PUCK_P_PTEMP, PUCK_P_OTEMP, PUCK_P_BAUD, PUCK_P_LOCK,
    PUCK_P_DIG0, PUCK_P_DIG1, PUCK_P_FET0, PUCK_P_FET1, PUCK_P_ANA0, PUCK_P_ANA1, PUCK_P_THERM,
    PUCK_P_VBUS, PUCK_P_IMOTOR, PUCK_P_VLOGIC, PUCK_P_ILOGIC, PUCK_P_SG, PUCK_P_GRPA, PUCK_P_GRPB,
    PUCK_P_GRPC, PUCK_P_CMD, PUCK_P_SAVE, PUCK_P_LOAD, PUCK_P_DEF, PUCK_P_FIND, PUCK_P_X0, PUCK_P_X1,
    PUCK_P_X2, PUCK_P_X3, PUCK_P_X4, PUCK_P_X5, PUCK_P_X6, PUCK_P_X7,
    /* motor firmware >= 175 */
    PUCK_P_T, PUCK_P_MT, PUCK_P_V, PUCK_P_MV, PUCK_P_MCV, PUCK_P_MOV, PUCK_P_P, PUCK_P_DP, PUCK_P_E,
    PUCK_P_OT, PUCK_P_CT, PUCK_P_M, PUCK_P_DS, PUCK_P_MOFST, PUCK_P_IOFST, PUCK_P_UPSECS, PUCK_P_OD,
    PUCK_P_MDS, PUCK_P_MECH, PUCK_P_CTS, PUCK_P_PIDX, PUCK_P_HSG, PUCK_P_LSG, PUCK_P_IVEL,
    PUCK_P_IOFF, PUCK_P_MPE, PUCK_P_HOLD, PUCK_P_TSTOP, PUCK_P_KP, PUCK_P_KD, PUCK_P_KI,
    PUCK_P_ACCEL, PUCK_P_TENST, PUCK_P_TENSO, PUCK_P_JIDX, PUCK_P_IPNM, PUCK_P_HALLS, PUCK_P_HALLH,
    PUCK_P_POLES, PUCK_P_IKP, PUCK_P_IKI, PUCK_P_IKCOR, PUCK_P_EN, PUCK_P_JP, PUCK_P_JOFST,
    PUCK_P_TIE, PUCK_P_ECMAX, PUCK_P_ECMIN, PUCK_P_LFLAGS, PUCK_P_LCTC, PUCK_P_LCVC, PUCK_P_TACT,
    PUCK_P_TACTID, PUCK_P_IHIT,
    /* safety firmware >= 61 */
    PUCK_P_ZERO, PUCK_P_PEN, PUCK_P_SAFE, PUCK_P_VL1, PUCK_P_VL2, PUCK_P_TL1, PUCK_P_TL2,
    PUCK_P_VOLTL1, PUCK_P_VOLTL2, PUCK_P_VOLTH1, PUCK_P_VOLTH2, PUCK_P_PWR, PUCK_P_MAXPWR,
    PUCK_P_IFAULT, PUCK_P_VNOM,
    PUCK_P_COUNT
} puck_prop_t;

/** A property table: the codes of one firmware family. */
typedef enum {
    PUCK_TABLE_MOTOR_175 = 0, /* motor puck, VERS >= 175 */
    PUCK_TABLE_SAFETY_61 = 1, /* safety puck, VERS >= 61 */
    PUCK_TABLE_COUNT
} puck_table_t;

/** One row of a property table: a property and its 7-bit bus code. */
typedef struct {
    puck_prop_t prop;
    const char *name;
    uint8_t code;
} puck_prop_entry_t;

/** The rows of a table (*n set to their count); NULL for an invalid table. */
const puck_prop_entry_t *puck_table_entries(puck_table_t t, int *n);
/** Bus code (0..127) of prop in table t, or -1 when that firmware lacks it. */
int puck_prop_code(puck_table_t t, puck_prop_t prop);
/** Property with bus code `code` in table t, or -1 when the code is unused. */
int puck_prop_from_code(puck_table_t t, int code);
/** Upper-case name of a property ("TL1"); "?" for an invalid one. */
const char *puck_prop_name(puck_prop_t prop);
/** Name of a table ("motor>=175"). */
const char *puck_table_name(puck_table_t t);

/* ---- errors -------------------------------------------------------------- */

typedef enum {
    PUCK_OK = 0,
    PUCK_E_ARG,       /* an argument outside its domain (node ID, property code, ...) */
    PUCK_E_RANGE,     /* a value that does not fit the field (22-bit position, ...) */
    PUCK_E_FORMAT,    /* a frame whose length or bytes break the protocol */
    PUCK_E_NOT_MINE,  /* a well-formed frame of another kind */
    PUCK_E_FIRMWARE,  /* a role/firmware version without a supported table */
    PUCK_E_SINGULAR,  /* a transmission matrix that cannot be inverted */
    PUCK_E_SATURATED, /* a value was clamped (reported, the frame is still valid) */
} puck_err_t;

const char *puck_strerror(puck_err_t e);

/** True for the roles libbarrett's Puck::updateRole calls motor pucks: TATER, BHAND, WRAPTOR (ROLE & 0x1F). */
bool puck_role_is_motor(int32_t role);

/**
 * Table for a puck of the given ROLE and VERS: motor pucks (puck_role_is_motor)
 * need VERS >= 175, the safety puck VERS >= 61; anything else (GIMBALS, FORCE,
 * older firmware) is PUCK_E_FIRMWARE.
 */
puck_err_t puck_table_for(int32_t role, int32_t vers, puck_table_t *out);

/* ---- property frames ----------------------------------------------------- */

/** GET: host -> `to` (node or 0x400|group), DLC 1, [code]. */
puck_err_t puck_encode_get(can_frame_t *f, uint32_t to, int code);
/**
 * SET: host (or `from`) -> `to`, DLC 6, [0x80|code, 0, v0, v1, v2, v3], value
 * little-endian as libbarrett sends it.
 */
puck_err_t puck_encode_set(can_frame_t *f, int from, uint32_t to, int code, int32_t value);
/** Reply to a GET from node `from` on group 6 (0x406): DLC 6, laid out like a SET. */
puck_err_t puck_encode_reply(can_frame_t *f, int from, int code, int32_t value);

/** A decoded GET or SET request (the receiving puck's view). */
typedef struct {
    int from;      /* sender node ID */
    uint32_t to;   /* destination node ID or 0x400|group */
    bool is_set;   /* SET (true) or GET */
    int code;      /* property bus code, 0..127 */
    int32_t value; /* SET value, sign-extended from the last byte; 0 for GET */
} puck_request_t;

/**
 * Decodes a GET (DLC 1) or SET (DLC 4..6, second byte 0) to a node or group
 * (not a reply group 0x403/0x406/0x407, not packed torques). PUCK_E_NOT_MINE
 * for other frame kinds, PUCK_E_FORMAT for a broken request.
 */
puck_err_t puck_decode_request(const can_frame_t *f, puck_request_t *r);

/**
 * Decodes a property reply (to group 0x406, DLC 4 or 6, byte 1 = 0, bit 7 of
 * byte 0 set), as libbarrett's StandardParser: value sign-extended from the
 * top byte. *from = sender node, *code = property bus code.
 */
puck_err_t puck_decode_reply(const can_frame_t *f, int *from, int *code, int32_t *value);

/* ---- positions ----------------------------------------------------------- */

/** GET P to the whole WAM: ID 0x404, DLC 1, [0x30]. */
void puck_encode_get_position(can_frame_t *f);
/**
 * Position reply of node `node`: ID (node<<5)|0x403, DLC 3, 22-bit big-endian
 * two's complement [00MMMMMM][mmmmmmmm][LLLLLLLL]. PUCK_E_RANGE when counts is
 * outside [-2^21, 2^21).
 */
puck_err_t puck_encode_position(can_frame_t *f, int node, int32_t counts);
/**
 * The two forms of a position reply seen in public host code:
 *   PUCK_POS_FORM_LIBBARRETT  [00MMMMMM] ... as puck_encode_position (libbarrett 1.2.4 never looks at
 *                             bits 7-6 of byte 0: MotorPuck::twentyTwoBit2 masks it with 0x3F);
 *   PUCK_POS_FORM_SET         [10MMMMMM] ... a SET-style frame with bit 7 of byte 0 set, the form
 *                             btclient, the older C libbarrett and sawBarrett expect.
 */
typedef enum {
    PUCK_POS_FORM_LIBBARRETT = 0,
    PUCK_POS_FORM_SET = 1,
} puck_pos_form_t;

/** puck_encode_position in either form (PUCK_E_ARG for an unknown form). */
puck_err_t puck_encode_position_form(can_frame_t *f, int node, int32_t counts, puck_pos_form_t form);

/**
 * Decodes a position reply (DLC 3, or 6 with a secondary encoder, ignored) as libbarrett does: byte 0
 * masked with 0x3F, so both forms (and any bits 7-6) decode; 22-bit two's complement. PUCK_E_FORMAT
 * only for another DLC.
 */
puck_err_t puck_decode_position(const can_frame_t *f, int *node, int32_t *counts);

/* ---- packed torques ------------------------------------------------------ */

/** v saturated to ±PUCK_MAX_TORQUE. */
int32_t puck_torque_saturate(int32_t v);
/**
 * Packed torques to `group` (0x401, 0x402, or the humanoid's 0x40D): DLC 8, [0xAA] then four 14-bit
 * two's-complement values, MSB first (slot i = puck with PIDX i+1). Values are
 * saturated to ±8191; returns PUCK_E_SATURATED when any was (frame still valid).
 */
puck_err_t puck_encode_torques(can_frame_t *f, uint32_t group, const int32_t v[4]);
/** Decodes a packed-torque frame into its four slots (counts) and its group. */
puck_err_t puck_decode_torques(const can_frame_t *f, uint32_t *group, int32_t v[4]);

/* ---- transmissions (real_t) ---------------------------------------------- */

/* The WAM has 7 motors; the humanoid bus adds the 4 pelvis drives (docs/can.md "Node IDs"). */
#define PUCK_MAX_MOTORS 11

/**
 * The WAM's joint <-> motor maps (libbarrett LowLevelWam):
 *   motor angle  mp = j2mp·jp (rad),   jp = m2jp·mp,   m2jp = inv(j2mp)
 *   motor torque mt = j2mt·jt (N·m),   j2mt = m2jpᵀ,   jt = j2mpᵀ·mt
 *   puck counts  p = mp·CTS/2π,        puck torque pt = mt·IPNM
 * j2mp carries the shoulder (motors 2-3) and wrist (motors 5-6) differentials.
 */
typedef struct {
    int n;                                          /* joints = motors, 1..PUCK_MAX_MOTORS */
    real_t j2mp[PUCK_MAX_MOTORS][PUCK_MAX_MOTORS];  /* motor rad per joint rad */
    real_t m2jp[PUCK_MAX_MOTORS][PUCK_MAX_MOTORS];  /* joint rad per motor rad */
    int32_t cts[PUCK_MAX_MOTORS];                   /* encoder counts per motor revolution */
    int32_t ipnm[PUCK_MAX_MOTORS];                  /* puck torque counts per motor N·m */
    real_t ipnm_q13[PUCK_MAX_MOTORS];               /* ipnm / 8192 (in range for Q12.20) */
} puck_transmission_t;

/**
 * Fills t from j2mp (row-major n×n), CTS and IPNM per motor; computes m2jp
 * by Gauss-Jordan elimination. PUCK_E_ARG for n outside 1..PUCK_MAX_MOTORS or CTS/IPNM
 * outside 1..2^20, PUCK_E_SINGULAR for a singular j2mp.
 */
puck_err_t puck_transmission_init(puck_transmission_t *t, int n, const real_t *j2mp, const int32_t *cts,
                                  const int32_t *ipnm);
/** Replaces CTS and IPNM of motor i (as read from the puck). */
puck_err_t puck_transmission_set_motor(puck_transmission_t *t, int i, int32_t cts, int32_t ipnm);

/** mp = j2mp·jp (rad). */
void puck_j2mp(const puck_transmission_t *t, const real_t *jp, real_t *mp);
/** jp = m2jp·mp (rad). */
void puck_m2jp(const puck_transmission_t *t, const real_t *mp, real_t *jp);
/** mt = j2mt·jt = m2jpᵀ·jt (N·m). */
void puck_j2mt(const puck_transmission_t *t, const real_t *jt, real_t *mt);
/** jt = j2mpᵀ·mt (N·m): the joint torques motor torques mt produce. */
void puck_m2jt(const puck_transmission_t *t, const real_t *mt, real_t *jt);

/** Motor angle (rad) of an encoder reading `counts` at `cts` counts/rev. */
real_t puck_counts_to_rad(int32_t counts, int32_t cts);
/** floor(mp·cts/2π): encoder counts of motor angle mp (rad), |mp| < 2048. */
int32_t puck_rad_to_counts(real_t mp, int32_t cts);

/** jp = p2jp·p: joint angles (rad) of puck positions p (counts). */
void puck_p2jp(const puck_transmission_t *t, const int32_t *p, real_t *jp);
/** p = floor(j2pp·jp): puck counts of joint angles jp (rad), as libbarrett zeroes. */
void puck_j2pp(const puck_transmission_t *t, const real_t *jp, int32_t *p);
/**
 * pt = round(diag(IPNM)·j2mt·jt): puck torques (counts) of joint torques jt
 * (N·m), saturated to ±8191. Returns the number of saturated motors.
 */
int puck_j2pt(const puck_transmission_t *t, const real_t *jt, int32_t *pt);
/** jt = j2mpᵀ·(pt/IPNM): joint torques (N·m) puck torques pt (counts) produce. */
void puck_pt2jt(const puck_transmission_t *t, const int32_t *pt, real_t *jt);

#endif
