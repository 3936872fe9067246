#include "wam_bus.h"

#include "bus_config.h"

#include <stdio.h>
#include <string.h>

#define SAFETY_BROADCAST_ID 0x540u /* from node 10 to group 0: libbarrett BusManager discards it; decoded here */
#define WAKE_STAT_TIMEOUT_US 50000 /* libbarrett: GET STAT after the wake, 50 ms */
#define IDLE_POLL_US 250000        /* libbarrett waitForWam */
#define ACTIVE_POLL_US 50000       /* libbarrett wait for Shift-activate */

static int64_t s_to_us(double s) { return (int64_t)(s * 1e6 + 0.5); }

/* The run clock (wam_bus.h, "Clocks"), µs: in lockstep the cycles counted so far, whatever wall time
 * they took; in real time the endpoint's clock. */
static int64_t run_clock_us(const wam_bus_t *wb)
{
    if (wb->cfg->lockstep) {
        return (int64_t)wb->stats.cycles * s_to_us(wb->cfg->period_s);
    }
    return can_now_us(wb->can);
}

const char *wam_bus_strerror(wam_bus_err_t e)
{
    switch (e) {
    case WAM_BUS_OK:
        return "ok";
    case WAM_BUS_E_CAN:
        return "CAN backend error";
    case WAM_BUS_E_MISSING_PUCK:
        return "a configured puck did not answer";
    case WAM_BUS_E_FIRMWARE:
        return "unsupported puck role or firmware version";
    case WAM_BUS_E_TIMEOUT:
        return "timeout";
    case WAM_BUS_E_WAKE:
        return "a puck did not wake";
    case WAM_BUS_E_ESTOP:
        return "safety module in E-stop";
    case WAM_BUS_E_STATE:
        return "call out of order";
    case WAM_BUS_E_FAULT:
        return "link fault (latched)";
    }
    return "unknown wam_bus error";
}

const char *wam_link_status_name(wam_link_status_t s)
{
    switch (s) {
    case WAM_LINK_OK:
        return "ok";
    case WAM_LINK_DEGRADED:
        return "degraded";
    case WAM_LINK_FAULT:
        return "fault";
    }
    return "?";
}

static puck_table_t table_of(const wam_bus_t *wb, int node)
{
    return (wb->cfg->safety_node_id != 0 && node == wb->cfg->safety_node_id) ? PUCK_TABLE_SAFETY_61
                                                                               : PUCK_TABLE_MOTOR_175;
}

static wam_bus_err_t send(wam_bus_t *wb, const can_frame_t *f)
{
    can_err_t ce = can_send(wb->can, f);
    if (ce != CAN_OK) {
        snprintf(wb->msg, sizeof wb->msg, "CAN backend error: send of 0x%03X on %s: %s", (unsigned)f->id,
                 wb->can->name, can_strerror(ce));
        return WAM_BUS_E_CAN;
    }
    return WAM_BUS_OK;
}

/* Index (motor - 1) of the puck at node, or -1. */
static int motor_of(const wam_bus_t *wb, int node)
{
    int i = bus_config_puck_index(wb->cfg, node);
    return i < 0 ? -1 : wb->cfg->puck[i].motor - 1;
}

/* Asks the safety module its MODE and PEN without waiting: the replies come through note_safety. */
static void ask_safety(wam_bus_t *wb)
{
    static const puck_prop_t props[2] = {PUCK_P_MODE, PUCK_P_PEN};
    for (int k = 0; k < 2; k++) {
        can_frame_t f;
        if (puck_encode_get(&f, (uint32_t)wb->cfg->safety_node_id, puck_prop_code(PUCK_TABLE_SAFETY_61, props[k])) ==
            PUCK_OK) {
            (void)send(wb, &f);
        }
    }
}

/*
 * A frame of the safety module: its SET MODE broadcast to the pucks (0x540) or a reply. Updates
 * wb->safety (a new report bumps seq); true when the frame was the module's (nothing else to do).
 * may_ask: in the cycle's receive path, where the MODE/PEN GETs an IDLE broadcast prompts are sent
 * (not inside a blocking GET, whose await would take their replies for its own).
 */
static bool note_safety(wam_bus_t *wb, const can_frame_t *f, bool may_ask)
{
    int sm = wb->cfg->safety_node_id;
    if (sm == 0 || puck_id_from(f->id) != sm) {
        return false;
    }
    wam_safety_t *s = &wb->safety;
    puck_request_t r;
    if (puck_decode_request(f, &r) == PUCK_OK && r.is_set && puck_id_is_group(r.to) &&
        r.code == puck_prop_code(PUCK_TABLE_MOTOR_175, PUCK_P_MODE)) {
        wb->stats.safety_broadcasts++;
        s->puck_mode = r.value;
        if (r.value == PUCK_MODE_TORQUE) {
            if (s->idled) {
                s->idled = false;
                s->seq++;
            }
        } else if (wb->state == WAM_BUS_STATE_ACTIVE) {
            /* every IDLE broadcast while ACTIVE is a new report: its cause is read again */
            s->idled = true;
            s->idle_cycle = wb->stats.cycles;
            s->mode = -1;
            s->pen = -1;
            s->seq++;
            s->asked = may_ask;
            if (may_ask) {
                ask_safety(wb);
            }
        }
        return true;
    }
    int from, code;
    int32_t v;
    if (puck_decode_reply(f, &from, &code, &v) == PUCK_OK) {
        int32_t *slot = code == puck_prop_code(PUCK_TABLE_SAFETY_61, PUCK_P_MODE)  ? &s->mode
                        : code == puck_prop_code(PUCK_TABLE_SAFETY_61, PUCK_P_PEN) ? &s->pen
                                                                                   : NULL;
        if (slot != NULL && *slot != v) {
            *slot = v;
            s->seq += s->idled ? 1u : 0u;
        }
        return true;
    }
    return false;
}

static void note_mode(wam_bus_t *wb, int m, int32_t mode);

/* A position reply that arrives outside collect: late (previous cycle) or stray. */
static void note_frame_outside_cycle(wam_bus_t *wb, const can_frame_t *f, bool in_cycle)
{
    int node;
    int32_t counts;
    if (note_safety(wb, f, in_cycle)) {
        return;
    }
    int from, code;
    int32_t v;
    if (puck_decode_reply(f, &from, &code, &v) == PUCK_OK && code == puck_prop_code(PUCK_TABLE_MOTOR_175, PUCK_P_MODE) &&
        motor_of(wb, from) >= 0 && wb->torque.state == WAM_TORQUE_PENDING) {
        note_mode(wb, motor_of(wb, from), v); /* a confirmation that came after its cycle's deadline */
        return;
    }
    if (puck_decode_position(f, &node, &counts) == PUCK_OK) {
        int m = motor_of(wb, node);
        if (m >= 0) {
            wb->stats.late_replies++;
            return;
        }
    }
    wb->stats.ignored_frames++;
}

wam_bus_err_t wam_bus_init(wam_bus_t *wb, can_if_t *can, const bus_config_t *cfg)
{
    memset(wb, 0, sizeof *wb);
    wb->can = can;
    wb->cfg = cfg;
    wb->n = cfg->n_pucks;
    wb->tx = cfg->tx;
    wb->safety.puck_mode = -1;
    wb->safety.mode = -1;
    wb->safety.pen = -1;
    wb->torque.want = -1;
    for (int m = 0; m < PUCK_MAX_MOTORS; m++) {
        wb->torque.mode[m] = -1;
    }
    /* libbarrett's host filter: drop frames whose FROM field is the host (0). */
    can_filter_t flt = {.id = 0, .mask = PUCK_FROM_MASK, .invert = true};
    if (can_set_filters(can, &flt, 1) != CAN_OK) {
        snprintf(wb->msg, sizeof wb->msg, "CAN backend error: cannot set the receive filter on %s", can->name);
        return WAM_BUS_E_CAN;
    }
    return WAM_BUS_OK;
}

/* Waits for the reply to a GET of `code` from node, up to timeout_us. */
static wam_bus_err_t await_reply(wam_bus_t *wb, int node, int code, int64_t timeout_us, int32_t *value)
{
    int64_t deadline = can_now_us(wb->can) + timeout_us;
    for (int guard = 0; guard < 10000; guard++) {
        int64_t left = deadline - can_now_us(wb->can);
        if (left < 0) {
            break;
        }
        can_frame_t f;
        can_err_t ce = can_recv(wb->can, &f, left);
        if (ce == CAN_E_TIMEOUT) {
            break;
        }
        if (ce != CAN_OK) {
            snprintf(wb->msg, sizeof wb->msg, "CAN backend error: receive on %s: %s", wb->can->name,
                     can_strerror(ce));
            return WAM_BUS_E_CAN;
        }
        int from, c;
        int32_t v;
        puck_err_t pe = puck_decode_reply(&f, &from, &c, &v);
        if (pe == PUCK_OK && from == node && c == code) {
            (void)note_safety(wb, &f, false); /* the safety module's MODE also feeds wb->safety */
            *value = v;
            return WAM_BUS_OK;
        }
        if (pe == PUCK_E_FORMAT) {
            wb->stats.bad_frames++;
        } else {
            note_frame_outside_cycle(wb, &f, false);
        }
    }
    return WAM_BUS_E_TIMEOUT;
}

static wam_bus_err_t get_code(wam_bus_t *wb, int node, int code, int64_t timeout_us, int attempts, int32_t *value)
{
    for (int a = 0; a < attempts; a++) {
        can_frame_t f;
        if (a > 0) {
            wb->stats.property_retries++;
        }
        puck_encode_get(&f, (uint32_t)node, code);
        wam_bus_err_t e = send(wb, &f);
        if (e != WAM_BUS_OK) {
            return e;
        }
        e = await_reply(wb, node, code, timeout_us, value);
        if (e != WAM_BUS_E_TIMEOUT) {
            return e;
        }
    }
    return WAM_BUS_E_TIMEOUT;
}

wam_bus_err_t wam_bus_get_property(wam_bus_t *wb, int node, puck_prop_t prop, int32_t *value)
{
    int code = puck_prop_code(table_of(wb, node), prop);
    if (code < 0 || node < 1 || node > PUCK_MAX_NODE) {
        snprintf(wb->msg, sizeof wb->msg, "call out of order: node %d has no property %s", node, puck_prop_name(prop));
        return WAM_BUS_E_STATE;
    }
    wam_bus_err_t e = get_code(wb, node, code, s_to_us(wb->cfg->property_timeout_s), 1 + wb->cfg->property_retries,
                               value);
    if (e == WAM_BUS_E_TIMEOUT) {
        snprintf(wb->msg, sizeof wb->msg, "timeout: GET %s of node %d: no reply in %d attempts of %.1f ms",
                 puck_prop_name(prop), node, 1 + wb->cfg->property_retries, wb->cfg->property_timeout_s * 1e3);
    }
    return e;
}

wam_bus_err_t wam_bus_set_property(wam_bus_t *wb, uint32_t to, puck_prop_t prop, int32_t value)
{
    int node = puck_id_is_group(to) ? 1 : (int)to;
    int code = puck_prop_code(table_of(wb, node), prop);
    can_frame_t f;
    if (code < 0 || puck_encode_set(&f, PUCK_HOST_ID, to, code, value) != PUCK_OK) {
        snprintf(wb->msg, sizeof wb->msg, "call out of order: cannot SET %s on 0x%03X", puck_prop_name(prop),
                 (unsigned)to);
        return WAM_BUS_E_STATE;
    }
    return send(wb, &f);
}

/* Step 1. */
static wam_bus_err_t enumerate(wam_bus_t *wb)
{
    const bus_config_t *c = wb->cfg;
    int64_t tmo = s_to_us(c->enumerate_timeout_s);
    for (int id = 1; id <= PUCK_MAX_NODE; id++) {
        int32_t stat;
        wb->found[id] = false;
        wam_bus_err_t e = get_code(wb, id, 5 /* STAT */, tmo, 1, &stat);
        if (e == WAM_BUS_E_CAN) {
            return e;
        }
        if (e != WAM_BUS_OK) {
            continue;
        }
        wb->found[id] = true;
        wb->stat[id] = stat;
    }
    /* A configured node the scan missed gets the start-up's property timeout and retries before it is
     * called missing: the scan's short per-ID timeout is libbarrett's, for IDs that may be empty, and a
     * loaded host (or a busy bus) can miss it for a node that is there. */
    for (int i = 0; i <= wb->n; i++) {
        int id = i < wb->n ? c->puck[i].node_id : c->safety_node_id;
        if (id <= 0 || id > PUCK_MAX_NODE || wb->found[id]) {
            continue;
        }
        int32_t stat;
        wam_bus_err_t e = get_code(wb, id, 5 /* STAT */, s_to_us(c->property_timeout_s), 1 + c->property_retries, &stat);
        if (e == WAM_BUS_E_CAN) {
            return e;
        }
        if (e == WAM_BUS_OK) {
            wb->found[id] = true;
            wb->stat[id] = stat;
            wb->enumerate_rescans++;
        }
    }
    for (int id = 1; id <= PUCK_MAX_NODE; id++) {
        if (!wb->found[id]) {
            continue;
        }
        wam_bus_err_t e = wam_bus_get_property(wb, id, PUCK_P_ROLE, &wb->role[id]);
        if (e == WAM_BUS_OK) {
            e = wam_bus_get_property(wb, id, PUCK_P_VERS, &wb->vers[id]);
        }
        if (e != WAM_BUS_OK) {
            return e;
        }
    }
    for (int i = 0; i < wb->n; i++) {
        int id = c->puck[i].node_id;
        puck_table_t t;
        if (!wb->found[id]) {
            snprintf(wb->msg, sizeof wb->msg,
                     "a configured puck did not answer: puck %d (motor %d) gave no reply to GET STAT while "
                     "enumerating IDs 1..31, nor to %d more of %.1f ms",
                     id, c->puck[i].motor, 1 + c->property_retries, c->property_timeout_s * 1e3);
            return WAM_BUS_E_MISSING_PUCK;
        }
        int32_t r = wb->role[id] & PUCK_ROLE_MASK;
        if (puck_table_for(wb->role[id], wb->vers[id], &t) != PUCK_OK || t != PUCK_TABLE_MOTOR_175) {
            snprintf(wb->msg, sizeof wb->msg,
                     "unsupported puck role or firmware version: puck %d reports ROLE %d (role %d) VERS %d; "
                     "need a motor puck with VERS >= %d",
                     id, (int)wb->role[id], (int)r, (int)wb->vers[id], PUCK_MIN_VERS_MOTOR);
            return WAM_BUS_E_FIRMWARE;
        }
    }
    if (c->safety_node_id != 0) {
        int id = c->safety_node_id;
        puck_table_t t;
        if (!wb->found[id]) {
            snprintf(wb->msg, sizeof wb->msg,
                     "a configured puck did not answer: safety module (node %d) gave no reply to GET STAT", id);
            return WAM_BUS_E_MISSING_PUCK;
        }
        if (puck_table_for(wb->role[id], wb->vers[id], &t) != PUCK_OK || t != PUCK_TABLE_SAFETY_61) {
            snprintf(wb->msg, sizeof wb->msg,
                     "unsupported puck role or firmware version: safety module (node %d) reports ROLE %d VERS %d; "
                     "need ROLE 2 with VERS >= %d",
                     id, (int)wb->role[id], (int)wb->vers[id], PUCK_MIN_VERS_SAFETY);
            return WAM_BUS_E_FIRMWARE;
        }
    }
    return WAM_BUS_OK;
}

/* Steps 2-3. */
static wam_bus_err_t safety_setup(wam_bus_t *wb)
{
    const bus_config_t *c = wb->cfg;
    int sm = c->safety_node_id;
    static const puck_prop_t limits[4] = {PUCK_P_VL1, PUCK_P_VL2, PUCK_P_TL1, PUCK_P_TL2};
    const int32_t values[4] = {c->vl1_q12, c->vl2_q12, c->tl1_counts, c->tl2_counts};
    for (int k = 0; k < 4; k++) {
        int code = puck_prop_code(PUCK_TABLE_SAFETY_61, limits[k]);
        int32_t stat;
        wam_bus_err_t e = wam_bus_set_property(wb, (uint32_t)sm, PUCK_P_DEF, code);
        if (e == WAM_BUS_OK) {
            e = wam_bus_set_property(wb, (uint32_t)sm, PUCK_P_LOAD, code);
        }
        if (e == WAM_BUS_OK) {
            e = wam_bus_get_property(wb, sm, PUCK_P_STAT, &stat);
        }
        if (e != WAM_BUS_OK) {
            return e;
        }
    }
    for (int k = 0; k < 4; k++) {
        wam_bus_err_t e = wam_bus_set_property(wb, (uint32_t)sm, limits[k], values[k]);
        if (e != WAM_BUS_OK) {
            return e;
        }
    }
    int64_t t_end = can_now_us(wb->can) + s_to_us(c->wait_idle_timeout_s);
    int32_t mode = -1;
    for (int guard = 0; guard < 100000; guard++) {
        wam_bus_err_t e = wam_bus_get_property(wb, sm, PUCK_P_MODE, &mode);
        if (e != WAM_BUS_OK) {
            return e;
        }
        if (mode == SAFETY_MODE_IDLE || mode == SAFETY_MODE_ACTIVE) {
            break;
        }
        if (can_now_us(wb->can) >= t_end) {
            snprintf(wb->msg, sizeof wb->msg,
                     "timeout: safety module (node %d) stayed in MODE %d (E-stop) for %.1f s; reset the E-stop "
                     "and Shift-idle",
                     sm, (int)mode, c->wait_idle_timeout_s);
            return WAM_BUS_E_TIMEOUT;
        }
        can_wait_us(wb->can, IDLE_POLL_US);
    }
    return wam_bus_get_property(wb, sm, PUCK_P_ZERO, &wb->safety_zero);
}

/* Steps 4-5. */
static wam_bus_err_t wake_and_read(wam_bus_t *wb)
{
    const bus_config_t *c = wb->cfg;
    bool woke = false;
    for (int i = 0; i < wb->n; i++) {
        int id = c->puck[i].node_id;
        if (wb->stat[id] == PUCK_STAT_RESET) {
            wam_bus_err_t e = wam_bus_set_property(wb, (uint32_t)id, PUCK_P_STAT, PUCK_STAT_READY);
            if (e != WAM_BUS_OK) {
                return e;
            }
            woke = true;
            can_wait_us(wb->can, s_to_us(c->wake_gap_s));
        }
    }
    if (woke) {
        can_wait_us(wb->can, s_to_us(c->wake_wait_s));
    }
    for (int i = 0; i < wb->n; i++) {
        int id = c->puck[i].node_id;
        int32_t stat = -1;
        wam_bus_err_t e = get_code(wb, id, 5, WAKE_STAT_TIMEOUT_US, 1 + c->property_retries, &stat);
        if (e == WAM_BUS_E_CAN) {
            return e;
        }
        if (e != WAM_BUS_OK || stat != PUCK_STAT_READY) {
            snprintf(wb->msg, sizeof wb->msg,
                     "a puck did not wake: puck %d %s after SET STAT=2 and %.2f s (need STAT 2)", id,
                     e == WAM_BUS_OK ? "reports another STAT" : "gave no STAT reply", c->wake_wait_s);
            return WAM_BUS_E_WAKE;
        }
        wb->stat[id] = stat;
    }
    for (int i = 0; i < wb->n; i++) {
        int id = c->puck[i].node_id;
        int32_t cts, ipnm;
        wam_bus_err_t e = wam_bus_get_property(wb, id, PUCK_P_CTS, &cts);
        if (e == WAM_BUS_OK) {
            e = wam_bus_get_property(wb, id, PUCK_P_IPNM, &ipnm);
        }
        if (e != WAM_BUS_OK) {
            return e;
        }
        if (puck_transmission_set_motor(&wb->tx, c->puck[i].motor - 1, cts, ipnm) != PUCK_OK) {
            snprintf(wb->msg, sizeof wb->msg,
                     "unsupported puck role or firmware version: puck %d reports CTS %d IPNM %d (need 1..2^20)", id,
                     (int)cts, (int)ipnm);
            return WAM_BUS_E_FIRMWARE;
        }
    }
    return WAM_BUS_OK;
}

wam_bus_err_t wam_bus_startup(wam_bus_t *wb, const real_t *home_jp)
{
    const bus_config_t *c = wb->cfg;
    wb->state = WAM_BUS_STATE_INIT;
    wb->msg[0] = '\0';
    wam_bus_err_t e = enumerate(wb);
    if (e == WAM_BUS_OK && c->safety_node_id != 0) {
        e = safety_setup(wb);
    }
    if (e == WAM_BUS_OK) {
        e = wake_and_read(wb);
    }
    if (e == WAM_BUS_OK) {
        e = wam_bus_set_property(wb, PUCK_GRP_WAM, PUCK_P_MODE, PUCK_MODE_IDLE);
    }
    if (e == WAM_BUS_OK && wb->safety_zero != 1) {
        /* libbarrett definePosition: the safety module ignores the next velocity fault first (the
         * position jumps with the SET P writes) */
        if (c->safety_node_id != 0) {
            e = wam_bus_set_property(wb, (uint32_t)c->safety_node_id, PUCK_P_IFAULT, PUCK_IFAULT_DEFAULT);
        }
        int32_t p[PUCK_MAX_MOTORS];
        puck_j2pp(&wb->tx, home_jp, p);
        for (int i = 0; i < wb->n && e == WAM_BUS_OK; i++) {
            e = wam_bus_set_property(wb, (uint32_t)c->puck[i].node_id, PUCK_P_P, p[c->puck[i].motor - 1]);
        }
        if (e == WAM_BUS_OK && c->safety_node_id != 0) {
            e = wam_bus_set_property(wb, (uint32_t)c->safety_node_id, PUCK_P_ZERO, 1);
        }
        for (int m = 0; m < wb->n; m++) {
            wb->p[m] = p[m];
        }
    }
    /* libbarrett LowLevelWam's constructor, after zeroing: "prevent velocity faults on startup due to WAM
     * motion while no program was running" */
    if (e == WAM_BUS_OK && c->safety_node_id != 0) {
        e = wam_bus_set_property(wb, (uint32_t)c->safety_node_id, PUCK_P_IFAULT, PUCK_IFAULT_DEFAULT);
    }
    /* A blocking read-back (as libbarrett ends its SET sequences with a GET): the bus keeps order, so
     * every SET above has been handled when it answers. */
    int32_t check = -1;
    if (e == WAM_BUS_OK && c->safety_node_id != 0) {
        e = wam_bus_get_property(wb, c->safety_node_id, PUCK_P_ZERO, &check);
        if (e == WAM_BUS_OK && check != 1) {
            snprintf(wb->msg, sizeof wb->msg, "timeout: safety module reports ZERO = %d after zeroing", (int)check);
            e = WAM_BUS_E_TIMEOUT;
        }
    }
    if (e == WAM_BUS_OK) {
        e = wam_bus_get_property(wb, c->puck[0].node_id, PUCK_P_MODE, &check);
        if (e == WAM_BUS_OK && check != PUCK_MODE_IDLE) {
            snprintf(wb->msg, sizeof wb->msg, "timeout: puck %d reports MODE %d after SET MODE = IDLE",
                     c->puck[0].node_id, (int)check);
            e = WAM_BUS_E_TIMEOUT;
        }
    }
    if (e != WAM_BUS_OK) {
        return e;
    }
    wb->state = WAM_BUS_STATE_READY;
    wb->status = WAM_LINK_OK;
    return WAM_BUS_OK;
}

wam_bus_err_t wam_bus_wait_active(wam_bus_t *wb)
{
    const bus_config_t *c = wb->cfg;
    if (wb->state == WAM_BUS_STATE_INIT) {
        snprintf(wb->msg, sizeof wb->msg, "call out of order: wait_active before start-up");
        return WAM_BUS_E_STATE;
    }
    if (c->safety_node_id == 0) {
        wb->state = WAM_BUS_STATE_ACTIVE;
        return WAM_BUS_OK;
    }
    int64_t t_end = can_now_us(wb->can) + s_to_us(c->wait_active_timeout_s);
    for (int guard = 0; guard < 1000000; guard++) {
        int32_t mode;
        wam_bus_err_t e = wam_bus_get_property(wb, c->safety_node_id, PUCK_P_MODE, &mode);
        if (e != WAM_BUS_OK) {
            return e;
        }
        if (mode == SAFETY_MODE_ACTIVE) {
            wb->state = WAM_BUS_STATE_ACTIVE;
            return WAM_BUS_OK;
        }
        if (mode == SAFETY_MODE_ESTOP) {
            snprintf(wb->msg, sizeof wb->msg, "safety module in E-stop: while waiting for activate");
            return WAM_BUS_E_ESTOP;
        }
        if (can_now_us(wb->can) >= t_end) {
            snprintf(wb->msg, sizeof wb->msg, "timeout: safety module not ACTIVE after %.1f s (press activate)",
                     c->wait_active_timeout_s);
            return WAM_BUS_E_TIMEOUT;
        }
        can_wait_us(wb->can, ACTIVE_POLL_US);
    }
    return WAM_BUS_E_TIMEOUT;
}

/* ---- per cycle ------------------------------------------------------------ */

/* Read-only motor-puck properties whose GETs serve as markers (any GET is side-effect free; these are
 * plain status words every motor firmware >= 175 answers). */
static const puck_prop_t marker_props[WAM_BUS_MARKERS] = {
    PUCK_P_VERS,  PUCK_P_ROLE,  PUCK_P_SN,   PUCK_P_ID,    PUCK_P_ERROR, PUCK_P_STAT,  PUCK_P_MODE,  PUCK_P_TEMP,
    PUCK_P_PTEMP, PUCK_P_OTEMP, PUCK_P_BAUD, PUCK_P_THERM, PUCK_P_VBUS,  PUCK_P_GRPA,  PUCK_P_GRPB,  PUCK_P_GRPC};

/* GET of this cycle's marker property to the puck at config index i. */
static void send_marker(wam_bus_t *wb, int i)
{
    can_frame_t f;
    if (puck_encode_get(&f, (uint32_t)wb->cfg->puck[i].node_id, wb->marker_code) == PUCK_OK &&
        send(wb, &f) == WAM_BUS_OK) {
        wb->stats.resync_markers++;
    }
}

wam_bus_err_t wam_bus_request_positions(wam_bus_t *wb)
{
    if (wb->state == WAM_BUS_STATE_INIT) {
        snprintf(wb->msg, sizeof wb->msg, "call out of order: cycle before start-up");
        return WAM_BUS_E_STATE;
    }
    can_frame_t f;
    for (int guard = 0; guard < 1024; guard++) {
        if (can_recv(wb->can, &f, 0) != CAN_OK) {
            break;
        }
        note_frame_outside_cycle(wb, &f, true);
    }
    /* Pucks that missed the last cycle need this cycle's marker. When all missed (a lost GET P, or the
     * whole link late), one of them, in turn, stands for all: markers to every puck would double the
     * cycle's frames and overrun the deadline. */
    bool all_missed = wb->n > 0;
    for (int m = 0; m < wb->n; m++) {
        all_missed = all_missed && wb->miss[m] > 0;
    }
    int rep = (int)((wb->stats.cycles + 1) % (uint64_t)(wb->n > 0 ? wb->n : 1));
    for (int i = 0; i < wb->n; i++) {
        int m = wb->cfg->puck[i].motor - 1;
        wb->got[m] = false;
        wb->pend[m] = false;
        wb->marked[m] = false;
        wb->resync[m] = wb->miss[m] > 0 && (!all_missed || i == rep);
    }
    wb->retries_left = wb->cfg->position_retries;
    wb->t_request_us = can_now_us(wb->can);
    wb->cycle_open = true;
    wb->stats.cycles++;
    wb->marker_code = puck_prop_code(PUCK_TABLE_MOTOR_175, marker_props[wb->stats.cycles % WAM_BUS_MARKERS]);
    puck_encode_get_position(&f);
    wam_bus_err_t e = send(wb, &f);
    /* after GET P: the marker's reply comes after the position reply of this cycle's GET P */
    for (int i = 0; i < wb->n && e == WAM_BUS_OK; i++) {
        if (wb->resync[wb->cfg->puck[i].motor - 1]) {
            send_marker(wb, i);
        }
    }
    /* the torque-mode confirmation: one GET MODE to the WAM group, every puck answers. Asked again only
     * once the last one is answered by all (some not yet in TORQUE) or is a property timeout old (lost):
     * a new GET MODE while the last one's replies are still on the way would make the count of frames
     * depend on when the host reads them, not on what the pucks said. */
    wam_torque_t *t = &wb->torque;
    int64_t get_age = run_clock_us(wb) - t->t_get_us;
    /* lockstep: the last GET MODE's replies are all read by the end of the next cycle's collect (the
     * pucks answered it before that cycle's step, so before its position replies); a cycle earlier
     * whether they are in yet depends on the host */
    bool answered = t->replies >= wb->n && (!wb->cfg->lockstep || get_age >= 2 * s_to_us(wb->cfg->period_s));
    if (e == WAM_BUS_OK && t->state == WAM_TORQUE_PENDING &&
        (answered || get_age >= s_to_us(wb->cfg->property_timeout_s)) &&
        puck_encode_get(&f, PUCK_GRP_WAM, puck_prop_code(PUCK_TABLE_MOTOR_175, PUCK_P_MODE)) == PUCK_OK &&
        send(wb, &f) == WAM_BUS_OK) {
        t->mode_gets++;
        t->replies = 0;
        t->t_get_us = run_clock_us(wb);
    }
    return e;
}

static int missing_count(const wam_bus_t *wb)
{
    int k = 0;
    for (int m = 0; m < wb->n; m++) {
        k += wb->got[m] ? 0 : 1;
    }
    return k;
}

/* Position replies still missing this cycle, plus 1 while the safety module's MODE/PEN asked in
 * this cycle are not in (the cycle that sees its IDLE broadcast also gives the controller the cause). */
static int waiting_count(const wam_bus_t *wb)
{
    const wam_safety_t *s = &wb->safety;
    return missing_count(wb) + ((s->idled && s->asked && (s->mode < 0 || s->pen < 0)) ? 1 : 0);
}

static void retry_missing(wam_bus_t *wb)
{
    if (missing_count(wb) == wb->n) {
        can_frame_t f; /* nobody answered: the GET P itself was probably lost, ask the group again */
        puck_encode_get_position(&f);
        if (send(wb, &f) == WAM_BUS_OK) {
            wb->stats.retries++;
        }
        for (int i = 0; i < wb->n; i++) {
            int m = wb->cfg->puck[i].motor - 1;
            if (wb->resync[m] && !wb->marked[m]) {
                send_marker(wb, i); /* the same code: any reply to it answers this cycle */
            }
        }
        return;
    }
    for (int i = 0; i < wb->n; i++) {
        int m = wb->cfg->puck[i].motor - 1;
        if (!wb->got[m]) {
            can_frame_t f;
            puck_encode_get(&f, (uint32_t)wb->cfg->puck[i].node_id, 48 /* P */);
            if (send(wb, &f) == WAM_BUS_OK) {
                wb->stats.retries++;
            }
            if (wb->resync[m] && !wb->marked[m]) {
                send_marker(wb, i);
            }
        }
    }
}

static void enter_fault(wam_bus_t *wb, int node)
{
    wb->status = WAM_LINK_FAULT;
    wb->fault_node = node;
    snprintf(wb->msg, sizeof wb->msg, "link fault (latched): puck %d missed %d consecutive cycles; pucks set IDLE",
             node, wb->cfg->miss_cycles_fault);
    (void)wam_bus_safe_hold(wb);
}

/* A MODE reply of the puck of motor m: counts for the torque-mode confirmation while it is pending. */
static void note_mode(wam_bus_t *wb, int m, int32_t mode)
{
    wam_torque_t *t = &wb->torque;
    if (t->state != WAM_TORQUE_PENDING) {
        return;
    }
    t->mode[m] = mode;
    t->confirmed[m] = mode == PUCK_MODE_TORQUE;
    t->replies++;
    bool all = true;
    for (int i = 0; i < wb->n; i++) {
        all = all && t->confirmed[wb->cfg->puck[i].motor - 1];
    }
    if (all) {
        t->state = WAM_TORQUE_CONFIRMED;
    }
}

/*
 * A frame received while a cycle is open: a position reply of this cycle, a marker reply, the
 * safety module's, or something else. A resyncing puck's position reply waits (pend) for this
 * cycle's marker reply; one after the marker answers a retry of this cycle.
 */
static void absorb_reply(wam_bus_t *wb, const can_frame_t *f)
{
    int node;
    int32_t counts;
    puck_err_t pe = puck_decode_position(f, &node, &counts);
    if (pe == PUCK_OK) {
        int m = motor_of(wb, node);
        if (m < 0) {
            wb->stats.ignored_frames++;
        } else if (wb->got[m]) {
            wb->stats.duplicate_replies++;
            wb->p[m] = counts;
        } else if (wb->resync[m] && !wb->marked[m]) {
            wb->pend[m] = true; /* the newest position heard, but maybe a late one of an earlier cycle */
            wb->p[m] = counts;
        } else {
            wb->got[m] = true;
            wb->p[m] = counts;
            wb->stats.replies++;
        }
        return;
    }
    if (pe == PUCK_E_FORMAT) {
        wb->stats.bad_frames++;
        return;
    }
    if (note_safety(wb, f, true)) {
        return;
    }
    int code;
    int32_t v;
    if (puck_decode_reply(f, &node, &code, &v) == PUCK_OK) {
        int m = motor_of(wb, node);
        bool mode_reply = m >= 0 && code == puck_prop_code(PUCK_TABLE_MOTOR_175, PUCK_P_MODE);
        if (mode_reply) {
            note_mode(wb, m, v);
        }
        if (m >= 0 && wb->resync[m] && code == wb->marker_code) {
            /* this cycle's marker: the puck's replies are in step again */
            wb->marked[m] = true;
            if (wb->pend[m] && !wb->got[m]) {
                wb->got[m] = true;
                wb->stats.replies++;
            }
            return;
        }
        if (mode_reply) {
            return;
        }
    }
    wb->stats.ignored_frames++;
}

bool wam_bus_poll_positions(wam_bus_t *wb)
{
    if (!wb->cycle_open) {
        return false;
    }
    can_frame_t f;
    for (int guard = 0; guard < 64 && waiting_count(wb) > 0; guard++) {
        if (can_recv(wb->can, &f, 0) != CAN_OK) {
            break;
        }
        absorb_reply(wb, &f);
    }
    return waiting_count(wb) == 0;
}

wam_link_status_t wam_bus_collect_positions(wam_bus_t *wb, real_t *jp)
{
    if (wb->cycle_open) {
        int64_t tmo = s_to_us(wb->cfg->position_timeout_s);
        int64_t deadline = wb->t_request_us + tmo;
        /* retry k (1..R) at t_request + k·tmo/(R+1): the last leaves time for the answers */
        int total = wb->cfg->position_retries;
        for (int guard = 0; guard < 1000 && waiting_count(wb) > 0; guard++) {
            int64_t now = can_now_us(wb->can);
            if (now >= deadline) {
                break;
            }
            int done = total - wb->retries_left;
            int64_t retry_at = wb->t_request_us + tmo * (done + 1) / (total + 1);
            int64_t until = (wb->retries_left > 0 && now < retry_at) ? retry_at : deadline;
            can_frame_t f;
            can_err_t ce = can_recv(wb->can, &f, until - now);
            if (ce == CAN_E_TIMEOUT) {
                if (until == retry_at && wb->retries_left > 0) {
                    wb->retries_left--;
                    retry_missing(wb);
                }
                continue;
            }
            if (ce != CAN_OK) {
                break;
            }
            absorb_reply(wb, &f);
        }
        wb->cycle_open = false;
        int worst_node = 0, worst = 0;
        for (int i = 0; i < wb->n; i++) {
            int m = wb->cfg->puck[i].motor - 1;
            if (wb->got[m]) {
                wb->miss[m] = 0;
                continue;
            }
            if (wb->pend[m]) {
                wb->stats.unconfirmed_replies++;
            }
            wb->miss[m]++; /* its reply may still be on the way: the next cycle needs a marker */
            wb->stats.lost_replies++;
            if (wb->miss[m] > worst) {
                worst = wb->miss[m];
                worst_node = wb->cfg->puck[i].node_id;
            }
        }
        if (worst > wb->stats.max_consecutive_miss && wb->status != WAM_LINK_FAULT) {
            wb->stats.max_consecutive_miss = worst; /* while the link is live: the run that made the FAULT */
        }
        if (worst == 0) {
            wb->stats.last_cycle_us = can_now_us(wb->can) - wb->t_request_us;
        }
        if (wb->status != WAM_LINK_FAULT) {
            if (worst >= wb->cfg->miss_cycles_fault) {
                enter_fault(wb, worst_node);
            } else if (worst > 0) {
                wb->status = WAM_LINK_DEGRADED;
                wb->stats.degraded_cycles++;
            } else {
                wb->status = WAM_LINK_OK;
            }
        }
    }
    puck_p2jp(&wb->tx, wb->p, jp);
    return wb->status;
}

static wam_bus_err_t send_packed(wam_bus_t *wb, const int32_t *pt)
{
    static const uint32_t groups[3] = {PUCK_GRP_LOWER_WAM, PUCK_GRP_UPPER_WAM, PUCK_GRP_PELVIS};
    for (int g = 0; g < 3; g++) {
        int32_t slot[4] = {0, 0, 0, 0};
        bool used = false;
        for (int i = 0; i < wb->n; i++) {
            if (wb->cfg->puck[i].torque_group == groups[g]) {
                slot[wb->cfg->puck[i].pidx - 1] = pt[wb->cfg->puck[i].motor - 1];
                used = true;
            }
        }
        if (!used) {
            continue;
        }
        can_frame_t f;
        if (puck_encode_torques(&f, groups[g], slot) == PUCK_E_ARG) {
            snprintf(wb->msg, sizeof wb->msg, "group 0x%03X cannot carry packed torques", (unsigned)groups[g]);
            return WAM_BUS_E_STATE;
        }
        wam_bus_err_t e = send(wb, &f);
        if (e != WAM_BUS_OK) {
            return e;
        }
    }
    return WAM_BUS_OK;
}

wam_bus_err_t wam_bus_send_torques(wam_bus_t *wb, const real_t *jt)
{
    int32_t pt[PUCK_MAX_MOTORS] = {0};
    if (wb->state == WAM_BUS_STATE_INIT) {
        snprintf(wb->msg, sizeof wb->msg, "call out of order: torques before start-up");
        return WAM_BUS_E_STATE;
    }
    if (wb->status == WAM_LINK_FAULT) {
        wam_bus_err_t e = send_packed(wb, pt);
        return e == WAM_BUS_OK ? WAM_BUS_E_FAULT : e;
    }
    wb->stats.saturated += (uint64_t)puck_j2pt(&wb->tx, jt, pt);
    return send_packed(wb, pt);
}

wam_bus_err_t wam_bus_safe_hold(wam_bus_t *wb)
{
    int32_t pt[PUCK_MAX_MOTORS] = {0};
    wb->torque.state = WAM_TORQUE_OFF;
    wb->torque.want = -1; /* the next wam_bus_pucks_mode sends its mode again (the link's own FAULT hold) */
    wam_bus_err_t e = send_packed(wb, pt);
    wam_bus_err_t e2 = wam_bus_set_property(wb, PUCK_GRP_WAM, PUCK_P_MODE, PUCK_MODE_IDLE);
    return e != WAM_BUS_OK ? e : e2;
}

wam_bus_err_t wam_bus_pucks_mode(wam_bus_t *wb, int mode, double timeout_s, bool *idled)
{
    wam_torque_t *t = &wb->torque;
    if (idled != NULL) {
        *idled = false;
    }
    if ((mode != PUCK_MODE_IDLE && mode != PUCK_MODE_TORQUE) || wb->state == WAM_BUS_STATE_INIT ||
        !(timeout_s > 0 && timeout_s < 1e6)) {
        snprintf(wb->msg, sizeof wb->msg, "call out of order: pucks mode %d (timeout %g s) before start-up or not "
                 "IDLE/TORQUE", mode, timeout_s);
        return WAM_BUS_E_STATE;
    }
    if (mode == t->want) {
        return WAM_BUS_OK;
    }
    t->want = mode;
    for (int m = 0; m < PUCK_MAX_MOTORS; m++) {
        t->confirmed[m] = false;
        t->mode[m] = -1;
    }
    if (mode == PUCK_MODE_IDLE) {
        t->state = WAM_TORQUE_OFF;
        if (idled != NULL) {
            *idled = true;
        }
        wam_bus_err_t e = wam_bus_safe_hold(wb);
        t->want = PUCK_MODE_IDLE; /* (the hold forgets it) */
        return e;
    }
    t->state = WAM_TORQUE_PENDING;
    t->t_request_us = run_clock_us(wb);
    t->timeout_us = s_to_us(timeout_s);
    wam_bus_err_t e = wam_bus_set_property(wb, PUCK_GRP_WAM, PUCK_P_MODE, PUCK_MODE_TORQUE);
    /* the first GET MODE at once: the pucks answer in order, after the SET, before the next cycle */
    can_frame_t f;
    if (e == WAM_BUS_OK &&
        puck_encode_get(&f, PUCK_GRP_WAM, puck_prop_code(PUCK_TABLE_MOTOR_175, PUCK_P_MODE)) == PUCK_OK) {
        e = send(wb, &f);
        t->mode_gets += e == WAM_BUS_OK ? 1u : 0u;
        t->replies = 0;
        t->t_get_us = run_clock_us(wb);
    }
    return e;
}

wam_torque_state_t wam_bus_torque(wam_bus_t *wb, char *text, size_t len)
{
    wam_torque_t *t = &wb->torque;
    char buf[160];
    if (text == NULL || len == 0) {
        text = buf;
        len = sizeof buf;
    }
    if (t->state == WAM_TORQUE_PENDING && run_clock_us(wb) - t->t_request_us > t->timeout_us) {
        t->state = WAM_TORQUE_TIMEOUT;
    }
    int ok = 0, first = -1;
    for (int i = 0; i < wb->n; i++) {
        if (t->confirmed[wb->cfg->puck[i].motor - 1]) {
            ok++;
        } else if (first < 0) {
            first = i;
        }
    }
    if (t->state == WAM_TORQUE_TIMEOUT && first >= 0) {
        int32_t md = t->mode[wb->cfg->puck[first].motor - 1];
        char rep[48];
        if (md < 0) {
            snprintf(rep, sizeof rep, "no reply to GET MODE");
        } else {
            snprintf(rep, sizeof rep, "reports MODE %d%s", (int)md, md == PUCK_MODE_IDLE ? " = idle" : "");
        }
        snprintf(text, len, "puck %d did not confirm MODE = torque within %.3f s (%s); %d/%d pucks confirmed",
                 wb->cfg->puck[first].node_id, (double)t->timeout_us * 1e-6, rep, ok, wb->n);
    } else {
        snprintf(text, len, "%d/%d pucks confirmed MODE = torque", ok, wb->n);
    }
    return t->state;
}

/* PEN fault fields, bits 0-14 in 3-bit one-hot groups (bit 2 = fault): wam.md §4, [LB] getPendantState. */
static const char *const pen_fields[5] = {"velocity", "torque", "voltage", "heartbeat", "other"};

wam_safety_event_t wam_bus_safety(const wam_bus_t *wb, char *text, size_t len)
{
    const wam_safety_t *s = &wb->safety;
    char buf[200];
    if (text == NULL || len == 0) {
        text = buf;
        len = sizeof buf;
    }
    if (!s->idled) {
        snprintf(text, len, "safety module %s", s->puck_mode == PUCK_MODE_TORQUE ? "active" : "not active");
        return WAM_SAFETY_OK;
    }
    char faults[96] = "";
    size_t k = 0;
    for (int ch = 0; ch < 5 && s->pen >= 0; ch++) {
        if (((uint32_t)s->pen >> (3 * ch)) & 4u) {
            int w = snprintf(faults + k, sizeof faults - k, "%s%s fault", k ? ", " : "", pen_fields[ch]);
            k = (w > 0 && (size_t)w < sizeof faults - k) ? k + (size_t)w : k;
        }
    }
    const char *cause = faults[0] ? faults : (s->pen < 0 ? "cause not read yet" : NULL);
    if (s->mode == SAFETY_MODE_ESTOP) {
        snprintf(text, len, "safety module: E-stop (%s)", cause ? cause : "pendant");
        return WAM_SAFETY_ESTOP;
    }
    snprintf(text, len, "safety module idled the pucks (%s)",
             s->mode < 0 ? "cause not read yet" : (cause ? cause : "Shift-idle"));
    return WAM_SAFETY_IDLED;
}
