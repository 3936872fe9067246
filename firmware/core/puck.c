#include "puck.h"

#include <stddef.h>

/* Property tables from libbarrett 1.2.4 src/products/property_list.cpp
 * (wam.md §4.4). Codes 0-41 are the same in every firmware family
 * (motor >= 175, safety >= 61). */
#define PUCK_PROPS_COMMON_0_41 \
    {PUCK_P_VERS, "VERS", 0}, \
    {PUCK_P_ROLE, "ROLE", 1}, \
    {PUCK_P_SN, "SN", 2}, \
    {PUCK_P_ID, "ID", 3}, \
    {PUCK_P_ERROR, "ERROR", 4}, \
    {PUCK_P_STAT, "STAT", 5}, \
    {PUCK_P_ADDR, "ADDR", 6}, \
    {PUCK_P_VALUE, "VALUE", 7}, \
    {PUCK_P_MODE, "MODE", 8}, \
    {PUCK_P_TEMP, "TEMP", 9}, \
    {PUCK_P_PTEMP, "PTEMP", 10}, \
    {PUCK_P_OTEMP, "OTEMP", 11}, \
    {PUCK_P_BAUD, "BAUD", 12}, \
    {PUCK_P_LOCK, "LOCK", 13}, \
    {PUCK_P_DIG0, "DIG0", 14}, \
    {PUCK_P_DIG1, "DIG1", 15}, \
    {PUCK_P_FET0, "FET0", 16}, \
    {PUCK_P_FET1, "FET1", 17}, \
    {PUCK_P_ANA0, "ANA0", 18}, \
    {PUCK_P_ANA1, "ANA1", 19}, \
    {PUCK_P_THERM, "THERM", 20}, \
    {PUCK_P_VBUS, "VBUS", 21}, \
    {PUCK_P_IMOTOR, "IMOTOR", 22}, \
    {PUCK_P_VLOGIC, "VLOGIC", 23}, \
    {PUCK_P_ILOGIC, "ILOGIC", 24}, \
    {PUCK_P_SG, "SG", 25}, \
    {PUCK_P_GRPA, "GRPA", 26}, \
    {PUCK_P_GRPB, "GRPB", 27}, \
    {PUCK_P_GRPC, "GRPC", 28}, \
    {PUCK_P_CMD, "CMD", 29}, \
    {PUCK_P_SAVE, "SAVE", 30}, \
    {PUCK_P_LOAD, "LOAD", 31}, \
    {PUCK_P_DEF, "DEF", 32}, \
    {PUCK_P_FIND, "FIND", 33}, \
    {PUCK_P_X0, "X0", 34}, \
    {PUCK_P_X1, "X1", 35}, \
    {PUCK_P_X2, "X2", 36}, \
    {PUCK_P_X3, "X3", 37}, \
    {PUCK_P_X4, "X4", 38}, \
    {PUCK_P_X5, "X5", 39}, \
    {PUCK_P_X6, "X6", 40}, \
    {PUCK_P_X7, "X7", 41},

static const puck_prop_entry_t puck_table_motor_175[] = {
    PUCK_PROPS_COMMON_0_41
    {PUCK_P_T, "T", 42},
    {PUCK_P_MT, "MT", 43},
    {PUCK_P_V, "V", 44},
    {PUCK_P_MV, "MV", 45},
    {PUCK_P_MCV, "MCV", 46},
    {PUCK_P_MOV, "MOV", 47},
    {PUCK_P_P, "P", 48},
    {PUCK_P_DP, "DP", 50},
    {PUCK_P_E, "E", 52},
    {PUCK_P_OT, "OT", 54},
    {PUCK_P_CT, "CT", 56},
    {PUCK_P_M, "M", 58},
    {PUCK_P_DS, "DS", 60},
    {PUCK_P_MOFST, "MOFST", 61},
    {PUCK_P_IOFST, "IOFST", 62},
    {PUCK_P_UPSECS, "UPSECS", 63},
    {PUCK_P_OD, "OD", 64},
    {PUCK_P_MDS, "MDS", 65},
    {PUCK_P_MECH, "MECH", 66},
    {PUCK_P_CTS, "CTS", 68},
    {PUCK_P_PIDX, "PIDX", 70},
    {PUCK_P_HSG, "HSG", 71},
    {PUCK_P_LSG, "LSG", 72},
    {PUCK_P_IVEL, "IVEL", 73},
    {PUCK_P_IOFF, "IOFF", 74},
    {PUCK_P_MPE, "MPE", 76},
    {PUCK_P_HOLD, "HOLD", 77},
    {PUCK_P_TSTOP, "TSTOP", 78},
    {PUCK_P_KP, "KP", 79},
    {PUCK_P_KD, "KD", 80},
    {PUCK_P_KI, "KI", 81},
    {PUCK_P_ACCEL, "ACCEL", 82},
    {PUCK_P_TENST, "TENST", 83},
    {PUCK_P_TENSO, "TENSO", 84},
    {PUCK_P_JIDX, "JIDX", 85},
    {PUCK_P_IPNM, "IPNM", 86},
    {PUCK_P_HALLS, "HALLS", 87},
    {PUCK_P_HALLH, "HALLH", 88},
    {PUCK_P_POLES, "POLES", 90},
    {PUCK_P_IKP, "IKP", 91},
    {PUCK_P_IKI, "IKI", 92},
    {PUCK_P_IKCOR, "IKCOR", 93},
    {PUCK_P_EN, "EN", 94},
    {PUCK_P_JP, "JP", 96},
    {PUCK_P_JOFST, "JOFST", 98},
    {PUCK_P_TIE, "TIE", 100},
    {PUCK_P_ECMAX, "ECMAX", 101},
    {PUCK_P_ECMIN, "ECMIN", 102},
    {PUCK_P_LFLAGS, "LFLAGS", 103},
    {PUCK_P_LCTC, "LCTC", 104},
    {PUCK_P_LCVC, "LCVC", 105},
    {PUCK_P_TACT, "TACT", 106},
    {PUCK_P_TACTID, "TACTID", 107},
    {PUCK_P_IHIT, "IHIT", 108},
};
static const puck_prop_entry_t puck_table_safety_61[] = {
    PUCK_PROPS_COMMON_0_41
    {PUCK_P_ZERO, "ZERO", 42},
    {PUCK_P_PEN, "PEN", 43},
    {PUCK_P_SAFE, "SAFE", 44},
    {PUCK_P_VL1, "VL1", 45},
    {PUCK_P_VL2, "VL2", 46},
    {PUCK_P_TL1, "TL1", 47},
    {PUCK_P_TL2, "TL2", 48},
    {PUCK_P_VOLTL1, "VOLTL1", 49},
    {PUCK_P_VOLTL2, "VOLTL2", 50},
    {PUCK_P_VOLTH1, "VOLTH1", 51},
    {PUCK_P_VOLTH2, "VOLTH2", 52},
    {PUCK_P_PWR, "PWR", 53},
    {PUCK_P_MAXPWR, "MAXPWR", 54},
    {PUCK_P_IFAULT, "IFAULT", 55},
    {PUCK_P_VNOM, "VNOM", 56},
};
static const char *const puck_prop_names[PUCK_P_COUNT] = {
    "VERS", "ROLE", "SN", "ID", "ERROR", "STAT", "ADDR", "VALUE", "MODE", "TEMP", "PTEMP", "OTEMP",
    "BAUD", "LOCK", "DIG0", "DIG1", "FET0", "FET1", "ANA0", "ANA1", "THERM", "VBUS", "IMOTOR",
    "VLOGIC", "ILOGIC", "SG", "GRPA", "GRPB", "GRPC", "CMD", "SAVE", "LOAD", "DEF", "FIND", "X0",
    "X1", "X2", "X3", "X4", "X5", "X6", "X7", "T", "MT", "V", "MV", "MCV", "MOV", "P", "DP", "E",
    "OT", "CT", "M", "DS", "MOFST", "IOFST", "UPSECS", "OD", "MDS", "MECH", "CTS", "PIDX", "HSG",
    "LSG", "IVEL", "IOFF", "MPE", "HOLD", "TSTOP", "KP", "KD", "KI", "ACCEL", "TENST", "TENSO",
    "JIDX", "IPNM", "HALLS", "HALLH", "POLES", "IKP", "IKI", "IKCOR", "EN", "JP", "JOFST", "TIE",
    "ECMAX", "ECMIN", "LFLAGS", "LCTC", "LCVC", "TACT", "TACTID", "IHIT", "ZERO", "PEN", "SAFE",
    "VL1", "VL2", "TL1", "TL2", "VOLTL1", "VOLTL2", "VOLTH1", "VOLTH2", "PWR", "MAXPWR", "IFAULT",
    "VNOM",
};

#define N_MOTOR_175 (int)(sizeof puck_table_motor_175 / sizeof puck_table_motor_175[0])
#define N_SAFETY_61 (int)(sizeof puck_table_safety_61 / sizeof puck_table_safety_61[0])

const puck_prop_entry_t *puck_table_entries(puck_table_t t, int *n)
{
    switch (t) {
    case PUCK_TABLE_MOTOR_175:
        *n = N_MOTOR_175;
        return puck_table_motor_175;
    case PUCK_TABLE_SAFETY_61:
        *n = N_SAFETY_61;
        return puck_table_safety_61;
    default:
        *n = 0;
        return NULL;
    }
}

int puck_prop_code(puck_table_t t, puck_prop_t prop)
{
    int n;
    const puck_prop_entry_t *e = puck_table_entries(t, &n);
    for (int i = 0; i < n; i++) {
        if (e[i].prop == prop) {
            return e[i].code;
        }
    }
    return -1;
}

int puck_prop_from_code(puck_table_t t, int code)
{
    int n;
    const puck_prop_entry_t *e = puck_table_entries(t, &n);
    for (int i = 0; i < n; i++) {
        if (e[i].code == code) {
            return (int)e[i].prop;
        }
    }
    return -1;
}

const char *puck_prop_name(puck_prop_t prop)
{
    if ((unsigned)prop >= (unsigned)PUCK_P_COUNT) {
        return "?";
    }
    return puck_prop_names[prop];
}

const char *puck_table_name(puck_table_t t)
{
    switch (t) {
    case PUCK_TABLE_MOTOR_175:
        return "motor>=175";
    case PUCK_TABLE_SAFETY_61:
        return "safety>=61";
    default:
        return "?";
    }
}

const char *puck_strerror(puck_err_t e)
{
    switch (e) {
    case PUCK_OK:
        return "ok";
    case PUCK_E_ARG:
        return "argument out of its domain";
    case PUCK_E_RANGE:
        return "value does not fit its field";
    case PUCK_E_FORMAT:
        return "frame breaks the Puck protocol";
    case PUCK_E_NOT_MINE:
        return "frame of another kind";
    case PUCK_E_FIRMWARE:
        return "unsupported puck role or firmware version";
    case PUCK_E_SINGULAR:
        return "transmission matrix is singular";
    case PUCK_E_SATURATED:
        return "value saturated";
    }
    return "unknown puck error";
}

bool puck_role_is_motor(int32_t role)
{
    int r = (int)(role & PUCK_ROLE_MASK);
    return r == PUCK_ROLE_TATER || r == PUCK_ROLE_BHAND || r == PUCK_ROLE_WRAPTOR;
}

puck_err_t puck_table_for(int32_t role, int32_t vers, puck_table_t *out)
{
    int r = (int)(role & PUCK_ROLE_MASK);
    if (puck_role_is_motor(role)) {
        if (vers < PUCK_MIN_VERS_MOTOR) {
            return PUCK_E_FIRMWARE;
        }
        *out = PUCK_TABLE_MOTOR_175;
        return PUCK_OK;
    }
    if (r == PUCK_ROLE_SAFETY) {
        if (vers < PUCK_MIN_VERS_SAFETY) {
            return PUCK_E_FIRMWARE;
        }
        *out = PUCK_TABLE_SAFETY_61;
        return PUCK_OK;
    }
    return PUCK_E_FIRMWARE;
}

/* ---- IDs ----------------------------------------------------------------- */

uint32_t puck_bus_id(int from, uint32_t to)
{
    return (to & PUCK_TO_MASK) | (((uint32_t)from & 0x1Fu) << 5);
}

int puck_id_from(uint32_t bus_id) { return (int)((bus_id & PUCK_FROM_MASK) >> 5); }

uint32_t puck_id_to(uint32_t bus_id) { return bus_id & PUCK_TO_MASK; }

bool puck_id_is_group(uint32_t bus_id) { return (bus_id & PUCK_GROUP_FLAG) != 0; }

static void frame_clear(can_frame_t *f, uint32_t id, uint8_t dlc)
{
    f->id = id;
    f->dlc = dlc;
    for (int i = 0; i < 8; i++) {
        f->data[i] = 0;
    }
}

static bool to_valid(uint32_t to)
{
    return (to & ~PUCK_TO_MASK) == 0;
}

/* ---- property frames ----------------------------------------------------- */

puck_err_t puck_encode_get(can_frame_t *f, uint32_t to, int code)
{
    if (code < 0 || code > 127 || !to_valid(to)) {
        return PUCK_E_ARG;
    }
    frame_clear(f, puck_bus_id(PUCK_HOST_ID, to), 1);
    f->data[0] = (uint8_t)code;
    return PUCK_OK;
}

static void put_value(can_frame_t *f, int code, int32_t value)
{
    uint32_t u = (uint32_t)value;
    f->data[0] = (uint8_t)(0x80u | (uint32_t)code);
    f->data[1] = 0;
    f->data[2] = (uint8_t)(u & 0xFFu);
    f->data[3] = (uint8_t)((u >> 8) & 0xFFu);
    f->data[4] = (uint8_t)((u >> 16) & 0xFFu);
    f->data[5] = (uint8_t)((u >> 24) & 0xFFu);
}

puck_err_t puck_encode_set(can_frame_t *f, int from, uint32_t to, int code, int32_t value)
{
    if (code < 0 || code > 127 || from < 0 || from > PUCK_MAX_NODE || !to_valid(to)) {
        return PUCK_E_ARG;
    }
    frame_clear(f, puck_bus_id(from, to), 6);
    put_value(f, code, value);
    return PUCK_OK;
}

puck_err_t puck_encode_reply(can_frame_t *f, int from, int code, int32_t value)
{
    if (code < 0 || code > 127 || from < 1 || from > PUCK_MAX_NODE) {
        return PUCK_E_ARG;
    }
    frame_clear(f, puck_bus_id(from, PUCK_GRP_OTHER), 6);
    put_value(f, code, value);
    return PUCK_OK;
}

/* Little-endian value in bytes 2..dlc-1, sign-extended from the top byte. */
static int32_t get_value(const can_frame_t *f)
{
    uint32_t u = (f->data[f->dlc - 1] & 0x80u) ? 0xFFFFFFFFu : 0u;
    for (int i = (int)f->dlc - 1; i >= 2; i--) {
        u = (u << 8) | f->data[i];
    }
    return (int32_t)u;
}

static bool is_reply_group(uint32_t to)
{
    return to == PUCK_GRP_MOTOR_POSITION || to == PUCK_GRP_OTHER || to == PUCK_GRP_SECONDARY_POS;
}

puck_err_t puck_decode_request(const can_frame_t *f, puck_request_t *r)
{
    uint32_t to = puck_id_to(f->id);
    if (f->id > 0x7FFu || is_reply_group(to) || f->dlc < 1 || f->dlc > 8) {
        return PUCK_E_NOT_MINE;
    }
    r->from = puck_id_from(f->id);
    r->to = to;
    r->code = f->data[0] & 0x7F;
    r->is_set = (f->data[0] & 0x80u) != 0;
    r->value = 0;
    if (!r->is_set) {
        return f->dlc == 1 ? PUCK_OK : PUCK_E_FORMAT;
    }
    if (f->dlc == 8 && r->code == 42) {
        return PUCK_E_NOT_MINE; /* packed torques (0xAA, DLC 8) */
    }
    if (f->dlc < 4 || f->dlc > 6 || f->data[1] != 0) {
        return PUCK_E_FORMAT;
    }
    r->value = get_value(f);
    return PUCK_OK;
}

puck_err_t puck_decode_reply(const can_frame_t *f, int *from, int *code, int32_t *value)
{
    if (f->id > 0x7FFu || puck_id_to(f->id) != PUCK_GRP_OTHER) {
        return PUCK_E_NOT_MINE;
    }
    if ((f->dlc != 4 && f->dlc != 6) || f->data[1] != 0 || (f->data[0] & 0x80u) == 0) {
        return PUCK_E_FORMAT;
    }
    *from = puck_id_from(f->id);
    *code = f->data[0] & 0x7F;
    *value = get_value(f);
    return PUCK_OK;
}

/* ---- positions ----------------------------------------------------------- */

void puck_encode_get_position(can_frame_t *f)
{
    frame_clear(f, PUCK_GRP_WAM, 1);
    f->data[0] = 48; /* P, motor firmware >= 175 */
}

puck_err_t puck_encode_position(can_frame_t *f, int node, int32_t counts)
{
    if (node < 1 || node > PUCK_MAX_NODE) {
        return PUCK_E_ARG;
    }
    if (counts > PUCK_POS_MAX || counts < PUCK_POS_MIN) {
        return PUCK_E_RANGE;
    }
    uint32_t u = (uint32_t)counts & 0x3FFFFFu;
    frame_clear(f, puck_bus_id(node, PUCK_GRP_MOTOR_POSITION), 3);
    f->data[0] = (uint8_t)((u >> 16) & 0x3Fu);
    f->data[1] = (uint8_t)((u >> 8) & 0xFFu);
    f->data[2] = (uint8_t)(u & 0xFFu);
    return PUCK_OK;
}

puck_err_t puck_encode_position_form(can_frame_t *f, int node, int32_t counts, puck_pos_form_t form)
{
    if (form != PUCK_POS_FORM_LIBBARRETT && form != PUCK_POS_FORM_SET) {
        return PUCK_E_ARG;
    }
    puck_err_t e = puck_encode_position(f, node, counts);
    if (e == PUCK_OK && form == PUCK_POS_FORM_SET) {
        f->data[0] |= 0x80u;
    }
    return e;
}

puck_err_t puck_decode_position(const can_frame_t *f, int *node, int32_t *counts)
{
    if (f->id > 0x7FFu || puck_id_to(f->id) != PUCK_GRP_MOTOR_POSITION) {
        return PUCK_E_NOT_MINE;
    }
    if (f->dlc != 3 && f->dlc != 6) {
        return PUCK_E_FORMAT;
    }
    /* libbarrett MotorPuck::twentyTwoBit2: bits 7-6 of byte 0 are not part of the value (0 from
     * libbarrett-era firmware, bit 7 set in the SET-style form older hosts expect) */
    uint32_t u = (((uint32_t)f->data[0] & 0x3Fu) << 16) | ((uint32_t)f->data[1] << 8) | f->data[2];
    if (u & 0x200000u) {
        u |= 0xFFC00000u; /* sign-extend the 22-bit value */
    }
    *node = puck_id_from(f->id);
    *counts = (int32_t)u;
    return PUCK_OK;
}

/* ---- packed torques ------------------------------------------------------ */

int32_t puck_torque_saturate(int32_t v)
{
    if (v > PUCK_MAX_TORQUE) {
        return PUCK_MAX_TORQUE;
    }
    if (v < -PUCK_MAX_TORQUE) {
        return -PUCK_MAX_TORQUE;
    }
    return v;
}

puck_err_t puck_encode_torques(can_frame_t *f, uint32_t group, const int32_t v[4])
{
    if (group != PUCK_GRP_LOWER_WAM && group != PUCK_GRP_UPPER_WAM && group != PUCK_GRP_PELVIS) {
        return PUCK_E_ARG;
    }
    bool sat = false;
    uint32_t u[4];
    for (int i = 0; i < 4; i++) {
        int32_t s = puck_torque_saturate(v[i]);
        sat = sat || s != v[i];
        u[i] = (uint32_t)s & 0x3FFFu;
    }
    frame_clear(f, group, 8);
    f->data[0] = 0x80u | 42u; /* SET T: 0xAA */
    f->data[1] = (uint8_t)(u[0] >> 6);
    f->data[2] = (uint8_t)(((u[0] << 2) & 0xFCu) | ((u[1] >> 12) & 0x03u));
    f->data[3] = (uint8_t)((u[1] >> 4) & 0xFFu);
    f->data[4] = (uint8_t)(((u[1] << 4) & 0xF0u) | ((u[2] >> 10) & 0x0Fu));
    f->data[5] = (uint8_t)((u[2] >> 2) & 0xFFu);
    f->data[6] = (uint8_t)(((u[2] << 6) & 0xC0u) | ((u[3] >> 8) & 0x3Fu));
    f->data[7] = (uint8_t)(u[3] & 0xFFu);
    return sat ? PUCK_E_SATURATED : PUCK_OK;
}

puck_err_t puck_decode_torques(const can_frame_t *f, uint32_t *group, int32_t v[4])
{
    uint32_t to = puck_id_to(f->id);
    if (f->id > 0x7FFu || !puck_id_is_group(f->id) || f->dlc != 8 || f->data[0] != (0x80u | 42u)) {
        return PUCK_E_NOT_MINE;
    }
    const uint8_t *d = f->data;
    uint32_t u[4];
    u[0] = ((uint32_t)d[1] << 6) | ((uint32_t)d[2] >> 2);
    u[1] = (((uint32_t)d[2] & 0x03u) << 12) | ((uint32_t)d[3] << 4) | ((uint32_t)d[4] >> 4);
    u[2] = (((uint32_t)d[4] & 0x0Fu) << 10) | ((uint32_t)d[5] << 2) | ((uint32_t)d[6] >> 6);
    u[3] = (((uint32_t)d[6] & 0x3Fu) << 8) | (uint32_t)d[7];
    for (int i = 0; i < 4; i++) {
        uint32_t x = u[i] & 0x3FFFu;
        if (x & 0x2000u) {
            x |= 0xFFFFC000u; /* sign-extend 14 bits */
        }
        v[i] = (int32_t)x;
    }
    *group = to;
    return PUCK_OK;
}

/* ---- transmissions ------------------------------------------------------- */

/* v·2^-20 for 0 <= v < 2^20, built from two 10-bit halves so no operand
 * leaves the Q12.20 range. */
static real_t q20_to_real(int32_t v)
{
    return r_add(r_mul(r_from_int(v / 1024), R(1.0 / 1024.0)), r_mul(r_from_int(v % 1024), R(1.0 / 1048576.0)));
}

/* v·2^-13 for |v| < 2^21 (torque counts in units of 8192). */
static real_t q13_to_real(int32_t v)
{
    return r_add(r_mul(r_from_int(v / 1024), R(1.0 / 8.0)), r_mul(r_from_int(v % 1024), R(1.0 / 8192.0)));
}

puck_err_t puck_transmission_set_motor(puck_transmission_t *t, int i, int32_t cts, int32_t ipnm)
{
    if (i < 0 || i >= t->n || cts < 1 || cts > (1 << 20) || ipnm < 1 || ipnm > (1 << 20)) {
        return PUCK_E_ARG;
    }
    t->cts[i] = cts;
    t->ipnm[i] = ipnm;
    t->ipnm_q13[i] = q13_to_real(ipnm);
    return PUCK_OK;
}

puck_err_t puck_transmission_init(puck_transmission_t *t, int n, const real_t *j2mp, const int32_t *cts,
                                  const int32_t *ipnm)
{
    if (n < 1 || n > PUCK_MAX_MOTORS) {
        return PUCK_E_ARG;
    }
    t->n = n;
    real_t a[PUCK_MAX_MOTORS][2 * PUCK_MAX_MOTORS];
    for (int i = 0; i < PUCK_MAX_MOTORS; i++) {
        for (int j = 0; j < PUCK_MAX_MOTORS; j++) {
            t->j2mp[i][j] = (i < n && j < n) ? j2mp[i * n + j] : R_ZERO;
            t->m2jp[i][j] = R_ZERO;
        }
        t->cts[i] = 0;
        t->ipnm[i] = 0;
        t->ipnm_q13[i] = R_ZERO;
    }
    for (int i = 0; i < n; i++) {
        puck_err_t e = puck_transmission_set_motor(t, i, cts[i], ipnm[i]);
        if (e != PUCK_OK) {
            return e;
        }
    }
    /* Gauss-Jordan with partial pivoting on [j2mp | I]. */
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) {
            a[i][j] = t->j2mp[i][j];
            a[i][n + j] = i == j ? R_ONE : R_ZERO;
        }
    }
    for (int c = 0; c < n; c++) {
        int p = c;
        for (int r = c + 1; r < n; r++) {
            if (r_gt(r_abs(a[r][c]), r_abs(a[p][c]))) {
                p = r;
            }
        }
        if (r_lt(r_abs(a[p][c]), R(1e-4))) {
            return PUCK_E_SINGULAR;
        }
        if (p != c) {
            for (int j = 0; j < 2 * n; j++) {
                real_t tmp = a[c][j];
                a[c][j] = a[p][j];
                a[p][j] = tmp;
            }
        }
        real_t piv = a[c][c];
        for (int j = 0; j < 2 * n; j++) {
            a[c][j] = r_div(a[c][j], piv);
        }
        for (int r = 0; r < n; r++) {
            if (r == c || r_is_zero(a[r][c])) {
                continue;
            }
            real_t fct = a[r][c];
            for (int j = 0; j < 2 * n; j++) {
                a[r][j] = r_sub(a[r][j], r_mul(fct, a[c][j]));
            }
        }
    }
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) {
            t->m2jp[i][j] = a[i][n + j];
        }
    }
    return PUCK_OK;
}

void puck_j2mp(const puck_transmission_t *t, const real_t *jp, real_t *mp)
{
    for (int i = 0; i < t->n; i++) {
        real_t s = R_ZERO;
        for (int j = 0; j < t->n; j++) {
            s = r_mac(t->j2mp[i][j], jp[j], s);
        }
        mp[i] = s;
    }
}

void puck_m2jp(const puck_transmission_t *t, const real_t *mp, real_t *jp)
{
    for (int i = 0; i < t->n; i++) {
        real_t s = R_ZERO;
        for (int j = 0; j < t->n; j++) {
            s = r_mac(t->m2jp[i][j], mp[j], s);
        }
        jp[i] = s;
    }
}

void puck_j2mt(const puck_transmission_t *t, const real_t *jt, real_t *mt)
{
    for (int i = 0; i < t->n; i++) {
        real_t s = R_ZERO;
        for (int j = 0; j < t->n; j++) {
            s = r_mac(t->m2jp[j][i], jt[j], s);
        }
        mt[i] = s;
    }
}

void puck_m2jt(const puck_transmission_t *t, const real_t *mt, real_t *jt)
{
    for (int i = 0; i < t->n; i++) {
        real_t s = R_ZERO;
        for (int j = 0; j < t->n; j++) {
            s = r_mac(t->j2mp[j][i], mt[j], s);
        }
        jt[i] = s;
    }
}

real_t puck_counts_to_rad(int32_t counts, int32_t cts)
{
    if (cts < 1) {
        return R_ZERO;
    }
    /* counts = rev·cts + rem with 0 <= rem < cts (floor division). */
    int32_t rev = counts / cts;
    int32_t rem = counts % cts;
    if (rem < 0) {
        rem += cts;
        rev -= 1;
    }
    int64_t q = (((int64_t)rem << 20) + cts / 2) / cts; /* rem/cts in units of 2^-20 */
    real_t frac = q >= (1 << 20) ? R_ONE : q20_to_real((int32_t)q);
    return r_mul(r_add(r_from_int(rev), frac), R_TWO_PI);
}

int32_t puck_rad_to_counts(real_t mp, int32_t cts)
{
    if (cts < 1) {
        return 0;
    }
    real_t revs = r_div(mp, R_TWO_PI);
    int32_t rev = r_floor_int(revs);
    real_t f = r_sub(revs, r_from_int(rev)); /* [0, 1) */
    real_t f10 = r_mul(f, R(1024.0));
    int32_t hi = r_floor_int(f10);
    int32_t lo = r_floor_int(r_mul(r_sub(f10, r_from_int(hi)), R(1024.0)));
    int64_t frac20 = (int64_t)hi * 1024 + lo; /* f in units of 2^-20 */
    int64_t c = (int64_t)rev * cts + ((frac20 * cts) >> 20);
    if (c > INT32_MAX) {
        return INT32_MAX;
    }
    if (c < INT32_MIN) {
        return INT32_MIN;
    }
    return (int32_t)c;
}

void puck_p2jp(const puck_transmission_t *t, const int32_t *p, real_t *jp)
{
    real_t mp[PUCK_MAX_MOTORS];
    for (int i = 0; i < t->n; i++) {
        mp[i] = puck_counts_to_rad(p[i], t->cts[i]);
    }
    puck_m2jp(t, mp, jp);
}

void puck_j2pp(const puck_transmission_t *t, const real_t *jp, int32_t *p)
{
    real_t mp[PUCK_MAX_MOTORS];
    puck_j2mp(t, jp, mp);
    for (int i = 0; i < t->n; i++) {
        p[i] = puck_rad_to_counts(mp[i], t->cts[i]);
    }
}

int puck_j2pt(const puck_transmission_t *t, const real_t *jt, int32_t *pt)
{
    real_t mt[PUCK_MAX_MOTORS];
    int nsat = 0;
    puck_j2mt(t, jt, mt);
    for (int i = 0; i < t->n; i++) {
        /* y = pt/8192 stays within ±1 after the clamp, so y·1024 is in range. */
        real_t y = r_mul(mt[i], t->ipnm_q13[i]);
        real_t lim = R(8191.0 / 8192.0);
        if (r_gt(y, lim) || r_lt(y, r_neg(lim))) {
            nsat++;
            pt[i] = r_gt(y, R_ZERO) ? PUCK_MAX_TORQUE : -PUCK_MAX_TORQUE;
            continue;
        }
        real_t y10 = r_mul(y, R(1024.0));
        int32_t hi = r_floor_int(y10);
        int32_t lo = r_floor_int(r_add(r_mul(r_sub(y10, r_from_int(hi)), R(8.0)), R(0.5)));
        pt[i] = puck_torque_saturate(hi * 8 + lo);
    }
    return nsat;
}

void puck_pt2jt(const puck_transmission_t *t, const int32_t *pt, real_t *jt)
{
    real_t mt[PUCK_MAX_MOTORS];
    for (int i = 0; i < t->n; i++) {
        mt[i] = r_is_zero(t->ipnm_q13[i]) ? R_ZERO : r_div(q13_to_real(puck_torque_saturate(pt[i])), t->ipnm_q13[i]);
    }
    puck_m2jt(t, mt, jt);
}
