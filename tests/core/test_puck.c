/* Bit-exact Puck protocol vectors (WAM manual p.47-48, Barrett safety wiki),
 * property tables, packed torques, and the WAM transmissions. */
#include <stdlib.h>
#include <string.h>

#include "bus_time.h"
#include "puck.h"
#include "test_support.h"

static void assert_bytes(const can_frame_t *f, uint32_t id, const uint8_t *b, int n)
{
    assert_int_equal(f->id, id);
    assert_int_equal(f->dlc, n);
    for (int i = 0; i < n; i++) {
        if (f->data[i] != b[i]) {
            fail_msg("byte %d: 0x%02X, expected 0x%02X", i, f->data[i], b[i]);
        }
    }
}

static void test_bus_ids(void **state)
{
    (void)state;
    assert_int_equal(puck_bus_id(0, 5), 0x005);
    assert_int_equal(puck_bus_id(5, PUCK_GRP_MOTOR_POSITION), 0x4A3);
    assert_int_equal(puck_bus_id(10, PUCK_GRP_WHOLE_BUS), 0x540); /* the safety broadcast libbarrett drops */
    assert_int_equal(puck_id_from(0x4A3), 5);
    assert_int_equal(puck_id_to(0x4A3), 0x403);
    assert_true(puck_id_is_group(0x4A3));
    assert_false(puck_id_is_group(0x00A));
    assert_int_equal(puck_id_from(0x00A), 0);
}

static void test_manual_position_vectors(void **state)
{
    (void)state;
    can_frame_t f;
    static const uint8_t p5[3] = {0x00, 0x00, 0x02};
    static const uint8_t p7[3] = {0x3F, 0xFF, 0xFE};
    assert_int_equal(puck_encode_position(&f, 5, 2), PUCK_OK);
    assert_bytes(&f, 0x4A3, p5, 3);
    assert_int_equal(puck_encode_position(&f, 7, -2), PUCK_OK);
    assert_bytes(&f, 0x4E3, p7, 3);
    int node;
    int32_t c;
    assert_int_equal(puck_decode_position(&f, &node, &c), PUCK_OK);
    assert_int_equal(node, 7);
    assert_int_equal(c, -2);
    /* the 22-bit ends */
    assert_int_equal(puck_encode_position(&f, 1, PUCK_POS_MAX), PUCK_OK);
    assert_int_equal(puck_decode_position(&f, &node, &c), PUCK_OK);
    assert_int_equal(c, 0x1FFFFF);
    assert_int_equal(puck_encode_position(&f, 1, PUCK_POS_MIN), PUCK_OK);
    assert_int_equal(f.data[0], 0x20);
    assert_int_equal(puck_decode_position(&f, &node, &c), PUCK_OK);
    assert_int_equal(c, -0x200000);
    assert_int_equal(puck_encode_position(&f, 1, PUCK_POS_MAX + 1), PUCK_E_RANGE);
    assert_int_equal(puck_encode_position(&f, 0, 0), PUCK_E_ARG);
    /* broken replies: only the length breaks the protocol (libbarrett CombinedPositionParser) */
    can_frame_t bad = {.id = 0x4A3, .dlc = 4, .data = {0}};
    assert_int_equal(puck_decode_position(&bad, &node, &c), PUCK_E_FORMAT);
    bad.dlc = 3;
    bad.id = 0x4A6;
    assert_int_equal(puck_decode_position(&bad, &node, &c), PUCK_E_NOT_MINE);
}

/* Both reply forms decode to the same counts: libbarrett's [00MMMMMM] and the SET-style [10MMMMMM]
 * (btclient, the older C libbarrett, sawBarrett); bits 7-6 are masked as libbarrett's twentyTwoBit2 does. */
static void test_position_reply_forms(void **state)
{
    (void)state;
    static const int32_t counts[6] = {0, 2, -2, PUCK_POS_MAX, PUCK_POS_MIN, -123456};
    for (int k = 0; k < 6; k++) {
        can_frame_t lb, st;
        assert_int_equal(puck_encode_position_form(&lb, 5, counts[k], PUCK_POS_FORM_LIBBARRETT), PUCK_OK);
        assert_int_equal(puck_encode_position_form(&st, 5, counts[k], PUCK_POS_FORM_SET), PUCK_OK);
        assert_int_equal(lb.data[0] & 0xC0, 0x00);
        assert_int_equal(st.data[0] & 0xC0, 0x80);
        assert_int_equal(st.data[0] & 0x3F, lb.data[0]);
        assert_memory_equal(&st.data[1], &lb.data[1], 2);
        int node;
        int32_t c;
        assert_int_equal(puck_decode_position(&lb, &node, &c), PUCK_OK);
        assert_int_equal(node, 5);
        assert_int_equal(c, counts[k]);
        assert_int_equal(puck_decode_position(&st, &node, &c), PUCK_OK);
        assert_int_equal(node, 5);
        assert_int_equal(c, counts[k]);
    }
    /* the vectors: puck 7 at -2 in the SET-style form is BF FF FE; puck 5 at 2 is 80 00 02 */
    can_frame_t f;
    static const uint8_t p7[3] = {0xBF, 0xFF, 0xFE};
    static const uint8_t p5[3] = {0x80, 0x00, 0x02};
    assert_int_equal(puck_encode_position_form(&f, 7, -2, PUCK_POS_FORM_SET), PUCK_OK);
    assert_bytes(&f, 0x4E3, p7, 3);
    assert_int_equal(puck_encode_position_form(&f, 5, 2, PUCK_POS_FORM_SET), PUCK_OK);
    assert_bytes(&f, 0x4A3, p5, 3);
    /* any bits 7-6 (0x40, 0xC0 too): masked, the 22-bit value decides */
    static const uint8_t tops[4] = {0x00, 0x40, 0x80, 0xC0};
    for (int k = 0; k < 4; k++) {
        can_frame_t g = {.id = 0x4A3, .dlc = 3, .data = {(uint8_t)(tops[k] | 0x20), 0x00, 0x01}};
        int node;
        int32_t c;
        assert_int_equal(puck_decode_position(&g, &node, &c), PUCK_OK);
        assert_int_equal(c, -0x200000 + 1);
        g.dlc = 6; /* with a secondary encoder: its three bytes are ignored */
        assert_int_equal(puck_decode_position(&g, &node, &c), PUCK_OK);
        assert_int_equal(c, -0x200000 + 1);
    }
    assert_int_equal(puck_encode_position_form(&f, 5, 0, (puck_pos_form_t)2), PUCK_E_ARG);
    assert_int_equal(puck_encode_position_form(&f, 5, PUCK_POS_MAX + 1, PUCK_POS_FORM_SET), PUCK_E_RANGE);
}

static void test_set_tl1_vector(void **state)
{
    (void)state;
    can_frame_t f;
    int code = puck_prop_code(PUCK_TABLE_SAFETY_61, PUCK_P_TL1);
    assert_int_equal(code, 47);
    assert_int_equal(puck_encode_set(&f, PUCK_HOST_ID, PUCK_SAFETY_ID, code, 4731), PUCK_OK);
    static const uint8_t want[4] = {0xAF, 0x00, 0x7B, 0x12};
    assert_int_equal(f.id, 0x00A);
    for (int i = 0; i < 4; i++) {
        assert_int_equal(f.data[i], want[i]);
    }
    assert_int_equal(f.dlc, 6); /* libbarrett sends 6 bytes, upper value bytes 0 */
    assert_int_equal(f.data[4], 0);
    assert_int_equal(f.data[5], 0);
    /* the puck's view of it, also in the manual's 4-byte form */
    puck_request_t r;
    assert_int_equal(puck_decode_request(&f, &r), PUCK_OK);
    assert_true(r.is_set);
    assert_int_equal(r.code, 47);
    assert_int_equal(r.value, 4731);
    assert_int_equal(r.to, 10);
    f.dlc = 4;
    assert_int_equal(puck_decode_request(&f, &r), PUCK_OK);
    assert_int_equal(r.value, 4731);
    /* GET P = [0x30] to 0x404, GET STAT to puck 3 */
    puck_encode_get_position(&f);
    assert_int_equal(f.id, 0x404);
    assert_int_equal(f.dlc, 1);
    assert_int_equal(f.data[0], 0x30);
    assert_int_equal(puck_encode_get(&f, 3, 5), PUCK_OK);
    assert_int_equal(f.id, 0x003);
    assert_int_equal(f.data[0], 0x05);
    assert_int_equal(puck_decode_request(&f, &r), PUCK_OK);
    assert_false(r.is_set);
    assert_int_equal(puck_encode_get(&f, 3, 128), PUCK_E_ARG);
    assert_int_equal(puck_encode_get(&f, 0x800, 5), PUCK_E_ARG);
}

static void test_reply_sign_extension(void **state)
{
    (void)state;
    can_frame_t f;
    int from, code;
    int32_t v;
    assert_int_equal(puck_encode_reply(&f, 4, 86, 17474), PUCK_OK);
    assert_int_equal(f.id, (4u << 5) | 0x406u);
    assert_int_equal(puck_decode_reply(&f, &from, &code, &v), PUCK_OK);
    assert_int_equal(from, 4);
    assert_int_equal(code, 86);
    assert_int_equal(v, 17474);
    assert_int_equal(puck_encode_reply(&f, 4, 48, -123456), PUCK_OK);
    assert_int_equal(puck_decode_reply(&f, &from, &code, &v), PUCK_OK);
    assert_int_equal(v, -123456);
    /* 4-byte reply: sign from byte 3 */
    can_frame_t g = {.id = 0x4C6, .dlc = 4, .data = {0x85, 0x00, 0xFE, 0xFF}};
    assert_int_equal(puck_decode_reply(&g, &from, &code, &v), PUCK_OK);
    assert_int_equal(from, 6);
    assert_int_equal(code, 5);
    assert_int_equal(v, -2);
    g.data[1] = 1; /* libbarrett's parser rejects byte 1 != 0 */
    assert_int_equal(puck_decode_reply(&g, &from, &code, &v), PUCK_E_FORMAT);
    g.data[1] = 0;
    g.dlc = 5;
    assert_int_equal(puck_decode_reply(&g, &from, &code, &v), PUCK_E_FORMAT);
}

static void test_packed_torques(void **state)
{
    (void)state;
    can_frame_t f;
    int32_t in[4] = {8191, -8191, 1, -1};
    int32_t out[4];
    uint32_t g;
    assert_int_equal(puck_encode_torques(&f, PUCK_GRP_LOWER_WAM, in), PUCK_OK);
    assert_int_equal(f.id, 0x401);
    assert_int_equal(f.dlc, 8);
    assert_int_equal(f.data[0], 0xAA);
    /* 8191 = 01 1111 1111 1111, -8191 = 10 0000 0000 0001 */
    assert_int_equal(f.data[1], 0x7F);
    assert_int_equal(f.data[2], 0xFE);
    assert_int_equal(f.data[3], 0x00);
    assert_int_equal(f.data[4], 0x10);
    assert_int_equal(puck_decode_torques(&f, &g, out), PUCK_OK);
    assert_int_equal(g, 0x401);
    for (int i = 0; i < 4; i++) {
        assert_int_equal(out[i], in[i]);
    }
    /* saturation beyond ±8191 */
    int32_t big[4] = {20000, -9000, 8192, -8192};
    assert_int_equal(puck_encode_torques(&f, PUCK_GRP_UPPER_WAM, big), PUCK_E_SATURATED);
    assert_int_equal(f.id, 0x402);
    assert_int_equal(puck_decode_torques(&f, &g, out), PUCK_OK);
    assert_int_equal(out[0], 8191);
    assert_int_equal(out[1], -8191);
    assert_int_equal(out[2], 8191);
    assert_int_equal(out[3], -8191);
    /* exhaustive round trip of one slot, others random */
    ts_rng_t rng;
    ts_rng_seed(&rng, 6);
    for (int32_t v = -8191; v <= 8191; v += 7) {
        int32_t s[4];
        int slot = (int)(ts_rng_uniform(&rng, 0, 4));
        for (int i = 0; i < 4; i++) {
            s[i] = (int32_t)ts_rng_uniform(&rng, -8191, 8191);
        }
        s[slot] = v;
        assert_int_equal(puck_encode_torques(&f, PUCK_GRP_LOWER_WAM, s), PUCK_OK);
        assert_int_equal(puck_decode_torques(&f, &g, out), PUCK_OK);
        for (int i = 0; i < 4; i++) {
            assert_int_equal(out[i], s[i]);
        }
    }
    assert_int_equal(puck_encode_torques(&f, 0x404, in), PUCK_E_ARG);
    /* a packed torque frame is not a property request */
    puck_request_t r;
    assert_int_equal(puck_encode_torques(&f, PUCK_GRP_LOWER_WAM, in), PUCK_OK);
    assert_int_equal(puck_decode_request(&f, &r), PUCK_E_NOT_MINE);
}

static const struct { puck_table_t t; const char *name; int code; } expected_codes[] = {
    {PUCK_TABLE_MOTOR_175, "VERS", 0},
    {PUCK_TABLE_MOTOR_175, "ROLE", 1},
    {PUCK_TABLE_MOTOR_175, "SN", 2},
    {PUCK_TABLE_MOTOR_175, "ID", 3},
    {PUCK_TABLE_MOTOR_175, "ERROR", 4},
    {PUCK_TABLE_MOTOR_175, "STAT", 5},
    {PUCK_TABLE_MOTOR_175, "ADDR", 6},
    {PUCK_TABLE_MOTOR_175, "VALUE", 7},
    {PUCK_TABLE_MOTOR_175, "MODE", 8},
    {PUCK_TABLE_MOTOR_175, "TEMP", 9},
    {PUCK_TABLE_MOTOR_175, "PTEMP", 10},
    {PUCK_TABLE_MOTOR_175, "OTEMP", 11},
    {PUCK_TABLE_MOTOR_175, "BAUD", 12},
    {PUCK_TABLE_MOTOR_175, "LOCK", 13},
    {PUCK_TABLE_MOTOR_175, "DIG0", 14},
    {PUCK_TABLE_MOTOR_175, "DIG1", 15},
    {PUCK_TABLE_MOTOR_175, "FET0", 16},
    {PUCK_TABLE_MOTOR_175, "FET1", 17},
    {PUCK_TABLE_MOTOR_175, "ANA0", 18},
    {PUCK_TABLE_MOTOR_175, "ANA1", 19},
    {PUCK_TABLE_MOTOR_175, "THERM", 20},
    {PUCK_TABLE_MOTOR_175, "VBUS", 21},
    {PUCK_TABLE_MOTOR_175, "IMOTOR", 22},
    {PUCK_TABLE_MOTOR_175, "VLOGIC", 23},
    {PUCK_TABLE_MOTOR_175, "ILOGIC", 24},
    {PUCK_TABLE_MOTOR_175, "SG", 25},
    {PUCK_TABLE_MOTOR_175, "GRPA", 26},
    {PUCK_TABLE_MOTOR_175, "GRPB", 27},
    {PUCK_TABLE_MOTOR_175, "GRPC", 28},
    {PUCK_TABLE_MOTOR_175, "CMD", 29},
    {PUCK_TABLE_MOTOR_175, "SAVE", 30},
    {PUCK_TABLE_MOTOR_175, "LOAD", 31},
    {PUCK_TABLE_MOTOR_175, "DEF", 32},
    {PUCK_TABLE_MOTOR_175, "FIND", 33},
    {PUCK_TABLE_MOTOR_175, "X0", 34},
    {PUCK_TABLE_MOTOR_175, "X1", 35},
    {PUCK_TABLE_MOTOR_175, "X2", 36},
    {PUCK_TABLE_MOTOR_175, "X3", 37},
    {PUCK_TABLE_MOTOR_175, "X4", 38},
    {PUCK_TABLE_MOTOR_175, "X5", 39},
    {PUCK_TABLE_MOTOR_175, "X6", 40},
    {PUCK_TABLE_MOTOR_175, "X7", 41},
    {PUCK_TABLE_MOTOR_175, "T", 42},
    {PUCK_TABLE_MOTOR_175, "MT", 43},
    {PUCK_TABLE_MOTOR_175, "V", 44},
    {PUCK_TABLE_MOTOR_175, "MV", 45},
    {PUCK_TABLE_MOTOR_175, "MCV", 46},
    {PUCK_TABLE_MOTOR_175, "MOV", 47},
    {PUCK_TABLE_MOTOR_175, "P", 48},
    {PUCK_TABLE_MOTOR_175, "DP", 50},
    {PUCK_TABLE_MOTOR_175, "E", 52},
    {PUCK_TABLE_MOTOR_175, "OT", 54},
    {PUCK_TABLE_MOTOR_175, "CT", 56},
    {PUCK_TABLE_MOTOR_175, "M", 58},
    {PUCK_TABLE_MOTOR_175, "DS", 60},
    {PUCK_TABLE_MOTOR_175, "MOFST", 61},
    {PUCK_TABLE_MOTOR_175, "IOFST", 62},
    {PUCK_TABLE_MOTOR_175, "UPSECS", 63},
    {PUCK_TABLE_MOTOR_175, "OD", 64},
    {PUCK_TABLE_MOTOR_175, "MDS", 65},
    {PUCK_TABLE_MOTOR_175, "MECH", 66},
    {PUCK_TABLE_MOTOR_175, "CTS", 68},
    {PUCK_TABLE_MOTOR_175, "PIDX", 70},
    {PUCK_TABLE_MOTOR_175, "HSG", 71},
    {PUCK_TABLE_MOTOR_175, "LSG", 72},
    {PUCK_TABLE_MOTOR_175, "IVEL", 73},
    {PUCK_TABLE_MOTOR_175, "IOFF", 74},
    {PUCK_TABLE_MOTOR_175, "MPE", 76},
    {PUCK_TABLE_MOTOR_175, "HOLD", 77},
    {PUCK_TABLE_MOTOR_175, "TSTOP", 78},
    {PUCK_TABLE_MOTOR_175, "KP", 79},
    {PUCK_TABLE_MOTOR_175, "KD", 80},
    {PUCK_TABLE_MOTOR_175, "KI", 81},
    {PUCK_TABLE_MOTOR_175, "ACCEL", 82},
    {PUCK_TABLE_MOTOR_175, "TENST", 83},
    {PUCK_TABLE_MOTOR_175, "TENSO", 84},
    {PUCK_TABLE_MOTOR_175, "JIDX", 85},
    {PUCK_TABLE_MOTOR_175, "IPNM", 86},
    {PUCK_TABLE_MOTOR_175, "HALLS", 87},
    {PUCK_TABLE_MOTOR_175, "HALLH", 88},
    {PUCK_TABLE_MOTOR_175, "POLES", 90},
    {PUCK_TABLE_MOTOR_175, "IKP", 91},
    {PUCK_TABLE_MOTOR_175, "IKI", 92},
    {PUCK_TABLE_MOTOR_175, "IKCOR", 93},
    {PUCK_TABLE_MOTOR_175, "EN", 94},
    {PUCK_TABLE_MOTOR_175, "JP", 96},
    {PUCK_TABLE_MOTOR_175, "JOFST", 98},
    {PUCK_TABLE_MOTOR_175, "TIE", 100},
    {PUCK_TABLE_MOTOR_175, "ECMAX", 101},
    {PUCK_TABLE_MOTOR_175, "ECMIN", 102},
    {PUCK_TABLE_MOTOR_175, "LFLAGS", 103},
    {PUCK_TABLE_MOTOR_175, "LCTC", 104},
    {PUCK_TABLE_MOTOR_175, "LCVC", 105},
    {PUCK_TABLE_MOTOR_175, "TACT", 106},
    {PUCK_TABLE_MOTOR_175, "TACTID", 107},
    {PUCK_TABLE_MOTOR_175, "IHIT", 108},
    {PUCK_TABLE_SAFETY_61, "VERS", 0},
    {PUCK_TABLE_SAFETY_61, "ROLE", 1},
    {PUCK_TABLE_SAFETY_61, "SN", 2},
    {PUCK_TABLE_SAFETY_61, "ID", 3},
    {PUCK_TABLE_SAFETY_61, "ERROR", 4},
    {PUCK_TABLE_SAFETY_61, "STAT", 5},
    {PUCK_TABLE_SAFETY_61, "ADDR", 6},
    {PUCK_TABLE_SAFETY_61, "VALUE", 7},
    {PUCK_TABLE_SAFETY_61, "MODE", 8},
    {PUCK_TABLE_SAFETY_61, "TEMP", 9},
    {PUCK_TABLE_SAFETY_61, "PTEMP", 10},
    {PUCK_TABLE_SAFETY_61, "OTEMP", 11},
    {PUCK_TABLE_SAFETY_61, "BAUD", 12},
    {PUCK_TABLE_SAFETY_61, "LOCK", 13},
    {PUCK_TABLE_SAFETY_61, "DIG0", 14},
    {PUCK_TABLE_SAFETY_61, "DIG1", 15},
    {PUCK_TABLE_SAFETY_61, "FET0", 16},
    {PUCK_TABLE_SAFETY_61, "FET1", 17},
    {PUCK_TABLE_SAFETY_61, "ANA0", 18},
    {PUCK_TABLE_SAFETY_61, "ANA1", 19},
    {PUCK_TABLE_SAFETY_61, "THERM", 20},
    {PUCK_TABLE_SAFETY_61, "VBUS", 21},
    {PUCK_TABLE_SAFETY_61, "IMOTOR", 22},
    {PUCK_TABLE_SAFETY_61, "VLOGIC", 23},
    {PUCK_TABLE_SAFETY_61, "ILOGIC", 24},
    {PUCK_TABLE_SAFETY_61, "SG", 25},
    {PUCK_TABLE_SAFETY_61, "GRPA", 26},
    {PUCK_TABLE_SAFETY_61, "GRPB", 27},
    {PUCK_TABLE_SAFETY_61, "GRPC", 28},
    {PUCK_TABLE_SAFETY_61, "CMD", 29},
    {PUCK_TABLE_SAFETY_61, "SAVE", 30},
    {PUCK_TABLE_SAFETY_61, "LOAD", 31},
    {PUCK_TABLE_SAFETY_61, "DEF", 32},
    {PUCK_TABLE_SAFETY_61, "FIND", 33},
    {PUCK_TABLE_SAFETY_61, "X0", 34},
    {PUCK_TABLE_SAFETY_61, "X1", 35},
    {PUCK_TABLE_SAFETY_61, "X2", 36},
    {PUCK_TABLE_SAFETY_61, "X3", 37},
    {PUCK_TABLE_SAFETY_61, "X4", 38},
    {PUCK_TABLE_SAFETY_61, "X5", 39},
    {PUCK_TABLE_SAFETY_61, "X6", 40},
    {PUCK_TABLE_SAFETY_61, "X7", 41},
    {PUCK_TABLE_SAFETY_61, "ZERO", 42},
    {PUCK_TABLE_SAFETY_61, "PEN", 43},
    {PUCK_TABLE_SAFETY_61, "SAFE", 44},
    {PUCK_TABLE_SAFETY_61, "VL1", 45},
    {PUCK_TABLE_SAFETY_61, "VL2", 46},
    {PUCK_TABLE_SAFETY_61, "TL1", 47},
    {PUCK_TABLE_SAFETY_61, "TL2", 48},
    {PUCK_TABLE_SAFETY_61, "VOLTL1", 49},
    {PUCK_TABLE_SAFETY_61, "VOLTL2", 50},
    {PUCK_TABLE_SAFETY_61, "VOLTH1", 51},
    {PUCK_TABLE_SAFETY_61, "VOLTH2", 52},
    {PUCK_TABLE_SAFETY_61, "PWR", 53},
    {PUCK_TABLE_SAFETY_61, "MAXPWR", 54},
    {PUCK_TABLE_SAFETY_61, "IFAULT", 55},
    {PUCK_TABLE_SAFETY_61, "VNOM", 56},
};

static void test_property_tables(void **state)
{
    (void)state;
    int n = (int)(sizeof expected_codes / sizeof expected_codes[0]);
    for (int i = 0; i < n; i++) {
        int found = -1;
        for (int p = 0; p < PUCK_P_COUNT; p++) {
            if (strcmp(puck_prop_name((puck_prop_t)p), expected_codes[i].name) == 0) {
                found = p;
            }
        }
        if (found < 0) {
            fail_msg("property %s has no enum value", expected_codes[i].name);
        }
        if (puck_prop_code(expected_codes[i].t, (puck_prop_t)found) != expected_codes[i].code) {
            fail_msg("%s %s: code %d, expected %d", puck_table_name(expected_codes[i].t), expected_codes[i].name,
                     puck_prop_code(expected_codes[i].t, (puck_prop_t)found), expected_codes[i].code);
        }
        assert_int_equal(puck_prop_from_code(expected_codes[i].t, expected_codes[i].code), found);
    }
    int nm, ns;
    assert_non_null(puck_table_entries(PUCK_TABLE_MOTOR_175, &nm));
    assert_non_null(puck_table_entries(PUCK_TABLE_SAFETY_61, &ns));
    assert_int_equal(nm + ns, n); /* no row beyond the documented ones */
    /* codes unique within a table */
    for (int t = 0; t < PUCK_TABLE_COUNT; t++) {
        int k;
        const puck_prop_entry_t *e = puck_table_entries((puck_table_t)t, &k);
        for (int i = 0; i < k; i++) {
            for (int j = i + 1; j < k; j++) {
                assert_true(e[i].code != e[j].code);
            }
            assert_string_equal(e[i].name, puck_prop_name(e[i].prop));
        }
    }
    assert_int_equal(puck_prop_code(PUCK_TABLE_SAFETY_61, PUCK_P_IPNM), -1);
    assert_int_equal(puck_prop_code(PUCK_TABLE_MOTOR_175, PUCK_P_TL1), -1);
    assert_int_equal(puck_prop_from_code(PUCK_TABLE_MOTOR_175, 49), -1); /* upper half of P */
    /* firmware selection */
    puck_table_t t;
    assert_int_equal(puck_table_for(256, 175, &t), PUCK_OK);
    assert_int_equal(t, PUCK_TABLE_MOTOR_175);
    assert_int_equal(puck_table_for(256, 174, &t), PUCK_E_FIRMWARE);
    assert_int_equal(puck_table_for(2, 61, &t), PUCK_OK);
    assert_int_equal(t, PUCK_TABLE_SAFETY_61);
    assert_int_equal(puck_table_for(2, 60, &t), PUCK_E_FIRMWARE);
    /* motor roles as libbarrett's Puck::updateRole: TATER, BHAND, WRAPTOR (option bits above 0x1F ignored) */
    assert_int_equal(puck_table_for(PUCK_ROLE_BHAND, 175, &t), PUCK_OK);
    assert_int_equal(t, PUCK_TABLE_MOTOR_175);
    assert_int_equal(puck_table_for(PUCK_ROLE_WRAPTOR | PUCK_ROLE_MAG_ENC_ON_SERIAL, 200, &t), PUCK_OK);
    assert_int_equal(t, PUCK_TABLE_MOTOR_175);
    assert_int_equal(puck_table_for(PUCK_ROLE_BHAND, 174, &t), PUCK_E_FIRMWARE);
    assert_true(puck_role_is_motor(PUCK_ROLE_TATER) && puck_role_is_motor(PUCK_ROLE_BHAND) &&
                puck_role_is_motor(PUCK_ROLE_WRAPTOR));
    /* not motor pucks for libbarrett: GIMBALS, TRIGGER, FORCE (PT_Unknown / PT_ForceTorque) */
    assert_false(puck_role_is_motor(PUCK_ROLE_GIMBALS) || puck_role_is_motor(PUCK_ROLE_TRIGGER) ||
                 puck_role_is_motor(PUCK_ROLE_FORCE) || puck_role_is_motor(PUCK_ROLE_SAFETY));
    assert_int_equal(puck_table_for(PUCK_ROLE_GIMBALS, 300, &t), PUCK_E_FIRMWARE);
    assert_int_equal(puck_table_for(PUCK_ROLE_FORCE, 300, &t), PUCK_E_FIRMWARE);
    assert_string_not_equal(puck_strerror(PUCK_E_FIRMWARE), puck_strerror(PUCK_OK));
}

/* libbarrett wam7w.conf j2mp. */
static const double wam7_j2mp[49] = {
    -42.0, 0, 0, 0, 0, 0, 0,  0, 28.25, -16.8155, 0, 0, 0, 0,  0, -28.25, -16.8155, 0, 0, 0, 0,
    0, 0, 0, -18.0, 0, 0, 0,  0, 0, 0, 0, 9.7, -9.7, 0,        0, 0, 0, 0, 9.7, 9.7, 0,
    0, 0, 0, 0, 0, 0, -14.93,
};

static void wam7_tx(puck_transmission_t *t)
{
    real_t j[49];
    int32_t cts[7] = {4096, 4096, 4096, 4096, 4096, 4096, 4096};
    int32_t ipnm[7] = {2700, 2700, 2700, 2700, 6500, 6500, 17474};
    for (int i = 0; i < 49; i++) {
        j[i] = r_from_double(wam7_j2mp[i]);
    }
    assert_int_equal(puck_transmission_init(t, 7, j, cts, ipnm), PUCK_OK);
}

static void test_transmission_inverse(void **state)
{
    (void)state;
    puck_transmission_t t;
    wam7_tx(&t);
    for (int i = 0; i < 7; i++) {
        for (int k = 0; k < 7; k++) {
            double s = 0;
            for (int j = 0; j < 7; j++) {
                s += r_to_double(t.j2mp[i][j]) * r_to_double(t.m2jp[j][k]);
            }
            assert_near(s, i == k ? 1.0 : 0.0, TOL(1e-12, 1e-5, 2e-4));
        }
    }
    /* wam.md §3.4 m2jp literal (btclient) */
    assert_near(r_to_double(t.m2jp[0][0]), -0.0238095, 1e-5);
    assert_near(r_to_double(t.m2jp[1][1]), 0.0176991, 1e-5);
    assert_near(r_to_double(t.m2jp[1][2]), -0.0176991, 1e-5);
    assert_near(r_to_double(t.m2jp[2][1]), -0.0297345, 1e-5);
    assert_near(r_to_double(t.m2jp[4][4]), 0.0515464, 1e-5);
    assert_near(r_to_double(t.m2jp[5][4]), -0.0515464, 1e-5);
    assert_near(r_to_double(t.m2jp[6][6]), -0.0669792, 1e-5);
    real_t sing[4] = {R(1.0), R(2.0), R(2.0), R(4.0)};
    int32_t c2[2] = {4096, 4096};
    assert_int_equal(puck_transmission_init(&t, 2, sing, c2, c2), PUCK_E_SINGULAR);
    assert_int_equal(puck_transmission_init(&t, PUCK_MAX_MOTORS + 1, sing, c2, c2), PUCK_E_ARG);
}

static void test_counts_and_positions(void **state)
{
    (void)state;
    /* one revolution, half, negative, fractional */
    assert_near(r_to_double(puck_counts_to_rad(4096, 4096)), 2 * M_PI, TOL(1e-12, 1e-5, 1e-5));
    assert_near(r_to_double(puck_counts_to_rad(-2048, 4096)), -M_PI, TOL(1e-12, 1e-5, 1e-5));
    assert_near(r_to_double(puck_counts_to_rad(1, 4096)), 2 * M_PI / 4096, TOL(1e-12, 1e-7, 2e-6));
    /* the fraction of a revolution is carried in 2^-20 rev: <= 3.0e-6 rad, 1/500 of a count */
    assert_near(r_to_double(puck_counts_to_rad(71234, 4096)), 71234 * 2 * M_PI / 4096, TOL(3.1e-6, 1e-4, 2e-5));
    assert_near(r_to_double(puck_counts_to_rad(-71234, 40960)), -71234 * 2 * M_PI / 40960, TOL(3.1e-6, 1e-5, 2e-5));
    assert_int_equal(puck_rad_to_counts(r_from_double(2 * M_PI * (3.5 + 0.5 / 4096)), 4096), 14336);
    assert_int_equal(puck_rad_to_counts(r_from_double(-2 * M_PI * (3.5 - 0.5 / 4096)), 4096), -14336);
    assert_int_equal(puck_rad_to_counts(r_from_double(-0.001), 4096), -1); /* floor */
    assert_int_equal(puck_rad_to_counts(r_from_double(0.0016), 4096), 1);  /* 1 count = 1.534 mrad */

    puck_transmission_t t;
    wam7_tx(&t);
    ts_rng_t rng;
    ts_rng_seed(&rng, 66);
    for (int trial = 0; trial < 200; trial++) {
        real_t jp[7], back[7];
        int32_t p[7];
        double lim[7] = {2.6, 2.0, 2.8, 3.1, 4.7, 1.6, 3.0};
        for (int j = 0; j < 7; j++) {
            jp[j] = r_from_double(ts_rng_uniform(&rng, -lim[j], lim[j]));
        }
        puck_j2pp(&t, jp, p);
        for (int m = 0; m < 7; m++) {
            assert_true(p[m] <= PUCK_POS_MAX && p[m] >= PUCK_POS_MIN);
        }
        puck_p2jp(&t, p, back);
        /* one count of motor m is 2π/4096/ratio of joint: ≤ 1.1e-4 rad at ratio 14.93; floor loses < 1 count */
        for (int j = 0; j < 7; j++) {
            assert_near(r_to_double(back[j]), r_to_double(jp[j]), TOL(2.0e-4, 2.5e-4, 3.0e-4));
        }
    }
    /* home of wam7w zerocal (0,-2,0,3.13,0,0,0): motor 1 at 0, motor 4 = floor(-18·3.13·4096/2π) */
    real_t home[7] = {R(0), R(-2.0), R(0), R(3.13), R(0), R(0), R(0)};
    int32_t ph[7];
    puck_j2pp(&t, home, ph);
    assert_int_equal(ph[0], 0);
    assert_true(abs(ph[3] - (int32_t)floor(-18.0 * 3.13 * 4096 / (2 * M_PI))) <= TOL(0, 1, 1));
    assert_true(abs(ph[1] - (int32_t)floor(28.25 * -2.0 * 4096 / (2 * M_PI))) <= TOL(0, 1, 1));
}

static void test_torque_transforms(void **state)
{
    (void)state;
    puck_transmission_t t;
    wam7_tx(&t);
    ts_rng_t rng;
    ts_rng_seed(&rng, 67);
    for (int trial = 0; trial < 200; trial++) {
        real_t jt[7], mt[7], jt2[7];
        double lim[7] = {40, 40, 30, 20, 8, 8, 2.5};
        for (int j = 0; j < 7; j++) {
            jt[j] = r_from_double(ts_rng_uniform(&rng, -lim[j], lim[j]));
        }
        puck_j2mt(&t, jt, mt);
        puck_m2jt(&t, mt, jt2); /* j2mpᵀ·m2jpᵀ = I */
        for (int j = 0; j < 7; j++) {
            assert_near(r_to_double(jt2[j]), r_to_double(jt[j]), TOL(1e-9, 1e-4, 2e-3));
        }
        int32_t pt[7];
        int nsat = puck_j2pt(&t, jt, pt);
        int expect_sat = 0;
        for (int m = 0; m < 7; m++) {
            double want = r_to_double(mt[m]) * t.ipnm[m];
            if (fabs(want) > 8191) {
                expect_sat++;
                assert_int_equal(pt[m], want > 0 ? 8191 : -8191);
            } else {
                assert_true(fabs(pt[m] - want) <= TOL(0.5 + 1e-6, 0.6, 1.5));
            }
        }
        assert_int_equal(nsat, expect_sat);
        /* back to joint torques: puck rounding is < 0.5 count = 0.5/IPNM N·m per motor */
        real_t back[7];
        puck_pt2jt(&t, pt, back);
        if (nsat == 0) {
            for (int j = 0; j < 7; j++) {
                assert_near(r_to_double(back[j]), r_to_double(jt[j]), TOL(0.02, 0.02, 0.03));
            }
        }
    }
    /* J1: 1 N·m joint -> mt = -1/42 N·m -> -64.29 counts at IPNM 2700 -> -64 */
    real_t one[7] = {R(1.0), R(0), R(0), R(0), R(0), R(0), R(0)};
    int32_t pt[7];
    assert_int_equal(puck_j2pt(&t, one, pt), 0);
    assert_int_equal(pt[0], -64);
    for (int m = 1; m < 7; m++) {
        assert_int_equal(pt[m], 0);
    }
}

static void test_crc_and_bits(void **state)
{
    (void)state;
    /* CRC-15/CAN check value of "123456789" is 0x059E */
    uint8_t bits[72];
    const char *s = "123456789";
    for (int i = 0; i < 9; i++) {
        for (int b = 0; b < 8; b++) {
            bits[i * 8 + b] = (uint8_t)((s[i] >> (7 - b)) & 1);
        }
    }
    assert_int_equal(bus_time_crc15(bits, 72), 0x059E);
    assert_int_equal(bus_time_bits_nominal(8), 111);
    assert_int_equal(bus_time_bits_worst(8), 135);
    assert_int_equal(bus_time_bits_nominal(0), 47);
    ts_rng_t rng;
    ts_rng_seed(&rng, 68);
    for (int trial = 0; trial < 2000; trial++) {
        can_frame_t f = {.id = (uint32_t)ts_rng_uniform(&rng, 0, 2048), .dlc = (uint8_t)ts_rng_uniform(&rng, 0, 9)};
        for (int i = 0; i < f.dlc; i++) {
            f.data[i] = (uint8_t)ts_rng_uniform(&rng, 0, 256);
        }
        int b = bus_time_frame_bits(&f);
        assert_true(b >= bus_time_bits_nominal(f.dlc));
        assert_true(b <= bus_time_bits_worst(f.dlc));
    }
    /* stuff-bit counts cross-checked with an independent Python implementation (tools: none, see docs/can.md) */
    can_frame_t z = {.id = 0, .dlc = 8, .data = {0}};
    assert_int_equal(bus_time_stuff_bits(&z), 16);
    can_frame_t pr;
    assert_int_equal(puck_encode_position(&pr, 5, 2), PUCK_OK);
    assert_int_equal(bus_time_stuff_bits(&pr), 6);
    assert_int_equal(bus_time_frame_bits(&pr), 71 + 6);
    can_frame_t gp;
    puck_encode_get_position(&gp);
    assert_int_equal(bus_time_frame_bits(&gp), 55 + 3);
    can_frame_t bad = {.id = 0x800, .dlc = 1};
    assert_int_equal(bus_time_frame_bits(&bad), -1);
    bus_time_cycle_t c;
    bus_time_cycle_init(&c, 1000000, 1000000); /* 1 ms */
    can_frame_t g;
    puck_encode_get_position(&g);
    int gb = bus_time_cycle_add(&c, &g);
    assert_int_equal(gb, 58);
    assert_int_equal(c.busy_ns, gb * 1000);
    assert_true(bus_time_cycle_fits(&c));
    for (int i = 0; i < 20; i++) {
        bus_time_cycle_add(&c, &g);
    }
    assert_false(bus_time_cycle_fits(&c)); /* 21 × 58 µs = 1.218 ms > 1 ms */
    assert_int_equal(bus_time_cycle_load_ppm(&c), 1218000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bus_ids),
        cmocka_unit_test(test_manual_position_vectors),
        cmocka_unit_test(test_position_reply_forms),
        cmocka_unit_test(test_set_tl1_vector),
        cmocka_unit_test(test_reply_sign_extension),
        cmocka_unit_test(test_packed_torques),
        cmocka_unit_test(test_property_tables),
        cmocka_unit_test(test_transmission_inverse),
        cmocka_unit_test(test_counts_and_positions),
        cmocka_unit_test(test_torque_transforms),
        cmocka_unit_test(test_crc_and_bits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
