#include "pucks.h"

#include <math.h>
#include <string.h>

#include "scalar_conv.h"

#define C_VERS 0
#define C_ROLE 1
#define C_ID 3
#define C_STAT 5
#define C_MODE 8
#define C_GRPA 26
#define C_GRPB 27
#define C_GRPC 28
#define C_T 42
#define C_P 48
#define C_CTS 68
#define C_PIDX 70
#define C_JIDX 85
#define C_IPNM 86
#define C_POLES 90
#define MAX_OUT 16

void pucks_init(pucks_t *pk, const bus_config_t *cfg, pucks_world_t world, int64_t now_us)
{
    memset(pk, 0, sizeof *pk);
    pk->n = cfg->n_pucks;
    pk->tx = cfg->tx;
    pk->world = world;
    pk->boot_us = (int64_t)(cfg->puck_boot_s * 1e6 + 0.5);
    pk->brake_nm_s_rad = 5.0; /* [PRJ] shorted-winding braking, no published figure */
    pk->auto_activate_at_us = -1;
    pk->reactivate_at_us = -1;
    for (int i = 0; i < pk->n; i++) {
        const bus_puck_cfg_t *c = &cfg->puck[i];
        puck_emu_t *p = &pk->p[i];
        p->node_id = c->node_id;
        p->motor = c->motor - 1;
        p->boot_done_us = -1;
        p->props[C_VERS] = c->vers;
        p->props[C_ROLE] = c->role;
        p->props[C_ID] = c->node_id;
        p->props[C_STAT] = PUCK_STAT_RESET;
        p->props[C_MODE] = PUCK_MODE_IDLE;
        p->props[C_GRPA] = 0;
        p->props[C_GRPB] = (int32_t)(c->torque_group & 0x1Fu);
        p->props[C_GRPC] = 4;
        p->props[C_PIDX] = c->pidx;
        p->props[C_JIDX] = c->motor;
        p->props[C_CTS] = cfg->cts[c->motor - 1];
        p->props[C_IPNM] = cfg->ipnm[c->motor - 1];
        p->props[C_POLES] = 6; /* wrist variant (wam7w) */
    }
    pk->has_safety = cfg->safety_node_id != 0;
    if (pk->has_safety) {
        safety_module_init(&pk->sm, cfg, now_us);
    }
}

static bool in_group(const puck_emu_t *p, uint32_t to)
{
    if (!puck_id_is_group(to)) {
        return (int)to == p->node_id;
    }
    int32_t g = (int32_t)(to & 0x1Fu);
    return g == p->props[C_GRPA] || g == p->props[C_GRPB] || g == p->props[C_GRPC];
}

int32_t pucks_counts(const pucks_t *pk, int i, const double *q)
{
    real_t jq[PUCK_MAX_MOTORS], mp[PUCK_MAX_MOTORS];
    for (int j = 0; j < pk->n; j++) {
        jq[j] = r_from_double(q[j]);
    }
    puck_j2mp(&pk->tx, jq, mp);
    const puck_emu_t *p = &pk->p[i];
    /* modulo 2^32 (unsigned), like the puck's own counter: a SET P near the int32 ends must not overflow */
    return (int32_t)((uint32_t)puck_rad_to_counts(mp[p->motor], p->props[C_CTS]) + (uint32_t)p->offset);
}

static int32_t wrap22(int32_t v)
{
    uint32_t u = ((uint32_t)v + 0x200000u) & 0x3FFFFFu;
    return (int32_t)u - 0x200000;
}

static void world_state(const pucks_t *pk, double *q, double *qd)
{
    for (int j = 0; j < PUCK_MAX_MOTORS; j++) {
        q[j] = 0;
        qd[j] = 0;
    }
    if (pk->world.joint_state) {
        pk->world.joint_state(pk->world.user, q, qd);
    }
}

static void apply_mode_all(pucks_t *pk, int32_t mode)
{
    for (int i = 0; i < pk->n; i++) {
        if (pk->p[i].props[C_STAT] == PUCK_STAT_READY && pk->p[i].props[C_MODE] != mode) {
            pk->p[i].props[C_MODE] = mode;
            pk->p[i].torque_cmd = 0;
        }
    }
}

static int puck_on_frame(pucks_t *pk, int i, const can_frame_t *f, can_frame_t *out, int max)
{
    puck_emu_t *p = &pk->p[i];
    if (p->silent || p->boot_done_us >= 0) {
        return 0;
    }
    uint32_t tg;
    int32_t v[4];
    if (puck_decode_torques(f, &tg, v) == PUCK_OK) {
        if (in_group(p, tg) && p->props[C_STAT] == PUCK_STAT_READY && tg != PUCK_GRP_WHOLE_BUS) {
            int s = p->props[C_PIDX];
            if (s >= 1 && s <= 4) {
                p->torque_cmd = v[s - 1];
            }
        }
        return 0;
    }
    puck_request_t r;
    if (puck_decode_request(f, &r) != PUCK_OK || !in_group(p, r.to)) {
        return 0;
    }
    bool reset = p->props[C_STAT] == PUCK_STAT_RESET;
    if (reset && !(r.code == C_STAT || r.code == C_VERS || r.code == C_ROLE)) {
        return 0; /* the monitor answers only STAT, VERS and ROLE */
    }
    if (!r.is_set) {
        if (max < 1) {
            return 0;
        }
        if (r.code == C_P && !reset) {
            double q[PUCK_MAX_MOTORS], qd[PUCK_MAX_MOTORS];
            world_state(pk, q, qd);
            if (puck_encode_position_form(out, p->node_id, wrap22(pucks_counts(pk, i, q)), pk->pos_form) != PUCK_OK) {
                return 0;
            }
            pk->stats.position_replies++;
            return 1;
        }
        if (puck_prop_from_code(PUCK_TABLE_MOTOR_175, r.code) < 0) {
            return 0;
        }
        pk->stats.replies++;
        return puck_encode_reply(out, p->node_id, r.code, p->props[r.code]) == PUCK_OK ? 1 : 0;
    }
    if (reset) {
        if (r.code == C_STAT && r.value == PUCK_STAT_READY && p->boot_done_us < 0) {
            p->boot_done_us = 0; /* the time is set by the caller (pucks_on_frame) */
        }
        return 0;
    }
    if (puck_prop_from_code(PUCK_TABLE_MOTOR_175, r.code) < 0) {
        return 0;
    }
    switch (r.code) {
    case C_P: {
        double q[PUCK_MAX_MOTORS], qd[PUCK_MAX_MOTORS];
        world_state(pk, q, qd);
        p->offset = 0;
        p->offset = (int32_t)((uint32_t)r.value - (uint32_t)pucks_counts(pk, i, q));
        break;
    }
    case C_MODE:
        if (r.value == PUCK_MODE_TORQUE && pk->has_safety && pk->sm.mode != SAFETY_MODE_ACTIVE) {
            break; /* no motor power unless the safety module is ACTIVE: the puck keeps its mode */
        }
        p->props[C_MODE] = r.value;
        p->torque_cmd = 0;
        break;
    case C_VERS:
    case C_ROLE:
    case C_ID:
        break; /* read-only in the emulation */
    case C_STAT:
        if (r.value == PUCK_STAT_RESET) {
            p->props[C_STAT] = PUCK_STAT_RESET;
            p->props[C_MODE] = PUCK_MODE_IDLE;
        }
        break;
    default:
        p->props[r.code] = r.value;
        break;
    }
    return 0;
}

int pucks_on_frame(pucks_t *pk, const can_frame_t *f, int64_t now_us, can_frame_t *out, int max)
{
    int k = 0;
    pk->stats.frames_in++;
    if (pk->rx_log != NULL && pk->rx_log_n < pk->rx_log_cap) {
        pk->rx_log[pk->rx_log_n++] = *f;
    }
    if (pk->has_safety) {
        /* the safety module's own broadcast is never received back (sender), but a host SET MODE to the group is */
        k += safety_module_on_frame(&pk->sm, f, now_us, out + k, max - k);
    }
    for (int i = 0; i < pk->n && k < max; i++) {
        bool was_reset = pk->p[i].props[C_STAT] == PUCK_STAT_RESET && pk->p[i].boot_done_us < 0;
        k += puck_on_frame(pk, i, f, out + k, max - k);
        if (was_reset && pk->p[i].boot_done_us == 0) {
            pk->p[i].boot_done_us = now_us + pk->boot_us;
        }
    }
    if (puck_id_is_group(f->id) && f->dlc == 8) {
        pk->stats.torque_frames++;
    }
    return k;
}

int64_t pucks_next_event_us(const pucks_t *pk, int64_t now_us)
{
    int64_t t = -1;
    for (int i = 0; i < pk->n; i++) {
        int64_t b = pk->p[i].boot_done_us;
        if (b > now_us && (t < 0 || b < t)) {
            t = b;
        }
    }
    if (pk->has_safety && pk->sm.mode == SAFETY_MODE_ACTIVE) {
        int64_t h = pk->sm.last_getp_us + pk->sm.heartbeat_timeout_us + 1;
        if (h > now_us && (t < 0 || h < t)) {
            t = h;
        }
    }
    if (pk->auto_activate_at_us > now_us && (t < 0 || pk->auto_activate_at_us < t)) {
        t = pk->auto_activate_at_us;
    }
    if (pk->reactivate_at_us > now_us && (t < 0 || pk->reactivate_at_us < t)) {
        t = pk->reactivate_at_us;
    }
    return t;
}

static double point_speed(const pucks_t *pk, const double *qd)
{
    if (pk->world.point_speed) {
        return pk->world.point_speed(pk->world.user);
    }
    /* Bound: each of joints 1-4 moves the point at most at |qd|·r (r from the config). */
    double v = 0;
    for (int j = 0; j < pk->n && j < 4; j++) {
        v += fabs(qd[j]) * pk->sm.point_radius_m;
    }
    return v;
}

int pucks_update(pucks_t *pk, int64_t now_us, can_frame_t *out, int max)
{
    int k = 0;
    for (int i = 0; i < pk->n; i++) {
        puck_emu_t *p = &pk->p[i];
        if (p->boot_done_us >= 0 && now_us >= p->boot_done_us) {
            p->boot_done_us = -1;
            p->props[C_STAT] = PUCK_STAT_READY;
            p->props[C_MODE] = PUCK_MODE_IDLE;
        }
    }
    if (!pk->has_safety) {
        return 0;
    }
    double q[PUCK_MAX_MOTORS], qd[PUCK_MAX_MOTORS];
    world_state(pk, q, qd);
    safety_module_update(&pk->sm, now_us, point_speed(pk, qd));
    if (pk->auto_activate && pk->sm.ram[42] == 1 && pk->sm.mode == SAFETY_MODE_IDLE && pk->sm.fault_mask == 0) {
        if (pk->auto_activate_at_us < 0) {
            pk->auto_activate_at_us = now_us + 100000; /* an operator's reaction, 0.1 s */
        } else if (now_us >= pk->auto_activate_at_us) {
            (void)safety_module_activate(&pk->sm, now_us);
            pk->auto_activate = false;
        }
    } else if (pk->operator_reactivate && !pk->auto_activate && pk->sm.ram[42] == 1 &&
               pk->sm.mode == SAFETY_MODE_IDLE) {
        /* the operator who saw the module idle the arm (a torque or velocity fault) clears it on the
         * pendant and presses activate again, a second later: what a reset-and-enable recovery needs */
        if (pk->reactivate_at_us < 0) {
            pk->reactivate_at_us = now_us + 1000000;
        } else if (now_us >= pk->reactivate_at_us) {
            safety_module_idle(&pk->sm, now_us);
            (void)safety_module_activate(&pk->sm, now_us);
            pk->reactivate_at_us = -1;
        }
    }
    if (k < max && safety_module_take_broadcast(&pk->sm, &out[k])) {
        apply_mode_all(pk, safety_module_puck_mode(&pk->sm));
        k++;
    }
    return k;
}

void pucks_joint_torques(const pucks_t *pk, const double *qd, double *jt)
{
    int32_t pt[PUCK_MAX_MOTORS] = {0};
    bool idle[PUCK_MAX_MOTORS] = {false};
    for (int i = 0; i < pk->n; i++) {
        const puck_emu_t *p = &pk->p[i];
        bool torque = p->props[C_STAT] == PUCK_STAT_READY && p->props[C_MODE] == PUCK_MODE_TORQUE && !p->silent;
        pt[p->motor] = torque ? puck_torque_saturate(p->torque_cmd) : 0;
        idle[p->motor] = !torque;
    }
    real_t rj[PUCK_MAX_MOTORS];
    puck_transmission_t tx = pk->tx;
    for (int i = 0; i < pk->n; i++) {
        (void)puck_transmission_set_motor(&tx, pk->p[i].motor, pk->p[i].props[C_CTS], pk->p[i].props[C_IPNM]);
    }
    puck_pt2jt(&tx, pt, rj);
    for (int j = 0; j < pk->n; j++) {
        jt[j] = r_to_double(rj[j]);
    }
    /* A braking motor resists its own motion; map that to the joints it drives. */
    for (int j = 0; j < pk->n; j++) {
        bool any = false;
        for (int m = 0; m < pk->n; m++) {
            if (idle[m] && !r_is_zero(pk->tx.j2mp[m][j])) {
                any = true;
            }
        }
        if (any) {
            jt[j] -= pk->brake_nm_s_rad * qd[j];
        }
    }
}

int64_t pucks_service(pucks_t *pk, can_if_t *c)
{
    can_frame_t in, out[MAX_OUT];
    for (int guard = 0; guard < 4096; guard++) {
        if (can_recv(c, &in, 0) != CAN_OK) {
            break;
        }
        int64_t now = can_now_us(c);
        int k = pucks_update(pk, now, out, MAX_OUT);
        for (int i = 0; i < k; i++) {
            (void)can_send(c, &out[i]);
        }
        k = pucks_on_frame(pk, &in, now, out, MAX_OUT);
        for (int i = 0; i < k; i++) {
            (void)can_send(c, &out[i]);
        }
    }
    int64_t now = can_now_us(c);
    int k = pucks_update(pk, now, out, MAX_OUT);
    for (int i = 0; i < k; i++) {
        (void)can_send(c, &out[i]);
    }
    return pucks_next_event_us(pk, now);
}

int64_t pucks_loopback_hook(void *ctx, int64_t now_us)
{
    pucks_link_t *l = ctx;
    (void)now_us;
    return pucks_service(l->pk, l->c);
}
