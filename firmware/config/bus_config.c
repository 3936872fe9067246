#include "bus_config.h"

#include <stdio.h>
#include <string.h>

#include "cfg_parse.h"
#include "scalar_conv.h"

_Static_assert(sizeof(int) == sizeof(int32_t), "int config fields are stored as int32_t");

typedef enum { K_INT, K_DOUBLE, K_STRING, K_GROUP } key_kind_t;

typedef struct {
    const char *key;
    key_kind_t kind;
    size_t off;
    double lo, hi; /* allowed range */
} key_def_t;

#define BK(k, kind, field, lo, hi) {k, kind, offsetof(bus_config_t, field), lo, hi}
static const key_def_t bus_keys[] = {
    BK("interface", K_STRING, interface, 0, 0),
    BK("bitrate_bit_s", K_INT, bitrate_bit_s, 10000, 1000000),
    BK("period_s", K_DOUBLE, period_s, 1e-4, 1.0),
    BK("enumerate_timeout_s", K_DOUBLE, enumerate_timeout_s, 1e-5, 1.0),
    BK("property_timeout_s", K_DOUBLE, property_timeout_s, 1e-5, 1.0),
    BK("property_retries", K_INT, property_retries, 0, 10),
    BK("wake_gap_s", K_DOUBLE, wake_gap_s, 0, 1.0),
    BK("wake_wait_s", K_DOUBLE, wake_wait_s, 0, 10.0),
    BK("wait_idle_timeout_s", K_DOUBLE, wait_idle_timeout_s, 0, 600.0),
    BK("wait_active_timeout_s", K_DOUBLE, wait_active_timeout_s, 0, 3600.0),
    BK("position_timeout_s", K_DOUBLE, position_timeout_s, 1e-5, 1.0),
    BK("position_retries", K_INT, position_retries, 0, 3),
    BK("miss_cycles_fault", K_INT, miss_cycles_fault, 1, 1000),
    BK("puck_boot_s", K_DOUBLE, puck_boot_s, 0, 10.0),
};
static const key_def_t safety_keys[] = {
    BK("node_id", K_INT, safety_node_id, 0, 31),
    BK("vers", K_INT, safety_vers, 0, 100000),
    BK("tl1_counts", K_INT, tl1_counts, 0, 8191),
    BK("tl2_counts", K_INT, tl2_counts, 0, 8191),
    BK("vl1_q12_m_s", K_INT, vl1_q12, 0, 65535),
    BK("vl2_q12_m_s", K_INT, vl2_q12, 0, 65535),
    BK("heartbeat_timeout_s", K_DOUBLE, heartbeat_timeout_s, 1e-4, 10.0),
    BK("point_radius_m", K_DOUBLE, point_radius_m, 0, 5.0),
};
#undef BK
#define PK(k, kind, field, lo, hi) {k, kind, offsetof(bus_puck_cfg_t, field), lo, hi}
static const key_def_t puck_keys[] = {
    PK("node_id", K_INT, node_id, 1, 31),
    PK("motor", K_INT, motor, 1, PUCK_MAX_MOTORS),
    PK("torque_group", K_GROUP, torque_group, 1, 13), /* 1, 2 (WAM) or 13 (pelvis); checked in validate */
    PK("pidx", K_INT, pidx, 1, 4),
    PK("vers", K_INT, vers, 0, 100000),
    PK("role", K_INT, role, 0, 65535),
};
#undef PK
#define N_OF(a) (int)(sizeof a / sizeof a[0])

typedef struct {
    cfg_error_t *err;
    bus_config_t *b;
    long n_joints;
    long n_motors; /* [bus] n_motors: the arm's joints plus body drives (0 = n_joints) */
    unsigned bus_seen, safety_seen, tx_seen;
    unsigned puck_seen[BUS_MAX_PUCKS];
    int any_section; /* bit 0 bus, 1 bus_safety, 2 transmission */
} loader_t;

static int set_key(loader_t *L, const key_def_t *defs, int n, unsigned *seen, void *base, const char *section,
                   const char *key, const char *value)
{
    for (int k = 0; k < n; k++) {
        if (strcmp(key, defs[k].key) != 0) {
            continue;
        }
        if (*seen & (1u << k)) {
            cfg_error(L->err, section, key, "given twice");
            return 0;
        }
        *seen |= 1u << k;
        char *p = (char *)base + defs[k].off;
        if (defs[k].kind == K_STRING) {
            if (strlen(value) == 0 || strlen(value) >= 16) {
                cfg_error(L->err, section, key, "must be 1..15 characters");
                return 0;
            }
            snprintf(p, 16, "%s", value);
            return 1;
        }
        if (defs[k].kind == K_DOUBLE) {
            double d;
            if (cfg_parse_double(value, &d) != 0 || d < defs[k].lo || d > defs[k].hi) {
                cfg_error(L->err, section, key, "'%s' is not a number in [%g, %g]", value, defs[k].lo, defs[k].hi);
                return 0;
            }
            memcpy(p, &d, sizeof d);
            return 1;
        }
        long v;
        if (cfg_parse_int(value, &v) != 0 || (double)v < defs[k].lo || (double)v > defs[k].hi) {
            cfg_error(L->err, section, key, "'%s' is not an integer in [%g, %g]", value, defs[k].lo, defs[k].hi);
            return 0;
        }
        if (defs[k].kind == K_GROUP) {
            uint32_t g = 0x400u | (uint32_t)v;
            memcpy(p, &g, sizeof g);
        } else {
            int32_t i = (int32_t)v; /* int fields are 32-bit on every target of the loader */
            memcpy(p, &i, sizeof i);
        }
        return 1;
    }
    cfg_error(L->err, section, key, "unknown key");
    return 0;
}

/* Motors on the bus: the arm's n_joints, or [bus] n_motors when the bus also carries body drives. */
static int motor_count(const loader_t *L) { return (int)(L->n_motors > 0 ? L->n_motors : L->n_joints); }

static int parse_int_list(loader_t *L, const char *section, const char *key, const char *value, int32_t *out,
                          long lo, long hi)
{
    double v[PUCK_MAX_MOTORS];
    int n = motor_count(L);
    if (n < 1 || cfg_parse_vector(value, v, n) != 0) {
        cfg_error(L->err, section, key, "'%s' is not %d integers ([robot] n_joints must come first)", value, n);
        return 0;
    }
    for (int i = 0; i < n; i++) {
        if (!(v[i] >= (double)lo && v[i] <= (double)hi) || v[i] != (double)(long)v[i]) {
            cfg_error(L->err, section, key, "entry %d (%g) is not an integer in [%ld, %ld]", i + 1, v[i], lo, hi);
            return 0;
        }
        out[i] = (int32_t)v[i];
    }
    return 1;
}

static int handle_transmission(loader_t *L, const char *section, const char *key, const char *value)
{
    int n = motor_count(L);
    int row = 0;
    if (sscanf(key, "j2mp_row%d", &row) == 1) {
        char canon[32];
        snprintf(canon, sizeof canon, "j2mp_row%d", row);
        if (strcmp(canon, key) != 0 || row < 1 || row > n) {
            cfg_error(L->err, section, key, "unknown key (rows are j2mp_row1..j2mp_row%d)", n);
            return 0;
        }
        if (L->tx_seen & (1u << row)) {
            cfg_error(L->err, section, key, "given twice");
            return 0;
        }
        L->tx_seen |= 1u << row;
        if (cfg_parse_vector(value, L->b->j2mp[row - 1], n) != 0) {
            cfg_error(L->err, section, key, "'%s' is not %d numbers", value, n);
            return 0;
        }
        return 1;
    }
    unsigned bit;
    int32_t *dst;
    long lo = 1, hi = 1 << 20;
    if (strcmp(key, "cts_counts_per_rev") == 0) {
        bit = 1u << 20;
        dst = L->b->cts;
    } else if (strcmp(key, "ipnm_counts_per_nm") == 0) {
        bit = 1u << 21;
        dst = L->b->ipnm;
    } else {
        cfg_error(L->err, section, key, "unknown key");
        return 0;
    }
    if (L->tx_seen & bit) {
        cfg_error(L->err, section, key, "given twice");
        return 0;
    }
    L->tx_seen |= bit;
    return parse_int_list(L, section, key, value, dst, lo, hi);
}

static int handler(void *user, const char *section, const char *key, const char *value)
{
    loader_t *L = user;
    if (L->err->failed) {
        return 1;
    }
    if (strcmp(section, "robot") == 0) {
        if (strcmp(key, "n_joints") == 0 &&
            (cfg_parse_int(value, &L->n_joints) != 0 || L->n_joints < 1 || L->n_joints > PUCK_MAX_MOTORS)) {
            cfg_error(L->err, section, key, "'%s' is not an integer in 1..%d", value, PUCK_MAX_MOTORS);
            return 0;
        }
        return 1;
    }
    if (strcmp(section, "bus") == 0) {
        L->any_section |= 1;
        if (strcmp(key, "n_motors") == 0) {
            /* optional, before [transmission] and [puckN]: the humanoid's bus also drives its pelvis */
            if (L->n_joints < 1 || L->n_motors != 0 || cfg_parse_int(value, &L->n_motors) != 0 ||
                L->n_motors < L->n_joints || L->n_motors > PUCK_MAX_MOTORS) {
                cfg_error(L->err, section, key, "'%s' is not an integer in [robot] n_joints..%d (given once, after n_joints)",
                          value, PUCK_MAX_MOTORS);
                L->n_motors = -1;
                return 0;
            }
            return 1;
        }
        return set_key(L, bus_keys, N_OF(bus_keys), &L->bus_seen, L->b, section, key, value);
    }
    if (strcmp(section, "bus_safety") == 0) {
        L->any_section |= 2;
        return set_key(L, safety_keys, N_OF(safety_keys), &L->safety_seen, L->b, section, key, value);
    }
    if (strcmp(section, "transmission") == 0) {
        L->any_section |= 4;
        return handle_transmission(L, section, key, value);
    }
    int idx = cfg_section_index(section, "puck", BUS_MAX_PUCKS);
    if (idx > 0) {
        if (L->n_joints < 1 || idx > motor_count(L)) {
            cfg_error(L->err, section, key, "puck section beyond the %d motors ([robot] n_joints, [bus] n_motors)",
                      motor_count(L));
            return 0;
        }
        return set_key(L, puck_keys, N_OF(puck_keys), &L->puck_seen[idx - 1], &L->b->puck[idx - 1], section, key,
                       value);
    }
    if (strncmp(section, "bus", 3) == 0 || strncmp(section, "puck", 4) == 0 ||
        strncmp(section, "transmission", 12) == 0) {
        cfg_error(L->err, section, key, "unknown section");
        return 0;
    }
    return 1; /* the robot loader's (and others') sections */
}

static int missing(cfg_error_t *e, const char *section, const key_def_t *defs, int n, unsigned seen)
{
    for (int k = 0; k < n; k++) {
        if (!(seen & (1u << k))) {
            cfg_error(e, section, defs[k].key, "missing");
            return 1;
        }
    }
    return 0;
}

int bus_config_puck_index(const bus_config_t *b, int node_id)
{
    for (int i = 0; i < b->n_pucks; i++) {
        if (b->puck[i].node_id == node_id) {
            return i;
        }
    }
    return -1;
}

static int validate(loader_t *L)
{
    cfg_error_t *e = L->err;
    bus_config_t *b = L->b;
    int n = motor_count(L);
    if (n < 1) {
        cfg_error(e, "robot", "n_joints", "missing");
        return -1;
    }
    if (missing(e, "bus", bus_keys, N_OF(bus_keys), L->bus_seen) ||
        missing(e, "bus_safety", safety_keys, N_OF(safety_keys), L->safety_seen)) {
        return -1;
    }
    for (int r = 1; r <= n; r++) {
        if (!(L->tx_seen & (1u << r))) {
            char k[32];
            snprintf(k, sizeof k, "j2mp_row%d", r);
            cfg_error(e, "transmission", k, "missing");
            return -1;
        }
    }
    if (!(L->tx_seen & (1u << 20))) {
        cfg_error(e, "transmission", "cts_counts_per_rev", "missing");
        return -1;
    }
    if (!(L->tx_seen & (1u << 21))) {
        cfg_error(e, "transmission", "ipnm_counts_per_nm", "missing");
        return -1;
    }
    b->n_pucks = n;
    b->n_motors = n;
    unsigned motors = 0;
    for (int i = 0; i < n; i++) {
        char s[16];
        snprintf(s, sizeof s, "puck%d", i + 1);
        if (missing(e, s, puck_keys, N_OF(puck_keys), L->puck_seen[i])) {
            return -1;
        }
        const bus_puck_cfg_t *p = &b->puck[i];
        if (motors & (1u << p->motor) || p->motor > n) {
            cfg_error(e, s, "motor", "motor %d used twice or beyond the %d motors", p->motor, n);
            return -1;
        }
        motors |= 1u << p->motor;
        if (p->torque_group != PUCK_GRP_LOWER_WAM && p->torque_group != PUCK_GRP_UPPER_WAM &&
            p->torque_group != PUCK_GRP_PELVIS) {
            cfg_error(e, s, "torque_group", "%u is not a packed-torque group (1, 2 or 13)",
                      (unsigned)(p->torque_group & 0x1Fu));
            return -1;
        }
        if (p->node_id == b->safety_node_id) {
            cfg_error(e, s, "node_id", "%d is the safety module's node ID", p->node_id);
            return -1;
        }
        for (int j = 0; j < i; j++) {
            if (b->puck[j].node_id == p->node_id) {
                cfg_error(e, s, "node_id", "%d used twice", p->node_id);
                return -1;
            }
            if (b->puck[j].torque_group == p->torque_group && b->puck[j].pidx == p->pidx) {
                cfg_error(e, s, "pidx", "slot %d of group 0x%03X used twice", p->pidx, p->torque_group);
                return -1;
            }
        }
    }
    if (b->tl1_counts > b->tl2_counts || b->vl1_q12 > b->vl2_q12) {
        cfg_error(e, "bus_safety", "tl1_counts", "warning limits must not exceed the fault limits");
        return -1;
    }
    real_t j2mp[PUCK_MAX_MOTORS * PUCK_MAX_MOTORS];
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) {
            j2mp[i * n + j] = r_from_double(b->j2mp[i][j]);
        }
    }
    puck_err_t pe = puck_transmission_init(&b->tx, n, j2mp, b->cts, b->ipnm);
    if (pe != PUCK_OK) {
        cfg_error(e, "transmission", "j2mp_row1", "%s", puck_strerror(pe));
        return -1;
    }
    return 0;
}

int bus_config_load(const char *path, bus_config_t *b, char *err, size_t errlen)
{
    loader_t L;
    cfg_error_t e;
    memset(&L, 0, sizeof L);
    memset(b, 0, sizeof *b);
    cfg_error_init(&e, path, err, errlen);
    L.err = &e;
    L.b = b;
    int ret = cfg_ini_parse_file(path, handler, &L, &e);
    if (cfg_error_finish(&e, ret) != 0) {
        return -1;
    }
    if (validate(&L) != 0) {
        cfg_error_finish(&e, 0);
        return -1;
    }
    return 0;
}
