#include "safety_module.h"

#include <string.h>

#define C_MODE 8
#define C_STAT 5
#define C_SAVE 30
#define C_LOAD 31
#define C_DEF 32
#define C_ZERO 42
#define C_PEN 43
#define C_VL1 45
#define C_VL2 46
#define C_TL1 47
#define C_TL2 48
#define C_IFAULT 55
#define VL2_ESTOP_US 500000 /* "does not fall below VL2 within 1/2 second" */

static int code_of(puck_prop_t p) { return puck_prop_code(PUCK_TABLE_SAFETY_61, p); }

void safety_module_init(safety_module_t *sm, const bus_config_t *cfg, int64_t now_us)
{
    memset(sm, 0, sizeof *sm);
    sm->node_id = cfg->safety_node_id;
    sm->vers = cfg->safety_vers;
    sm->mode = SAFETY_MODE_IDLE;
    sm->heartbeat_timeout_us = (int64_t)(cfg->heartbeat_timeout_s * 1e6 + 0.5);
    sm->point_radius_m = cfg->point_radius_m;
    sm->last_getp_us = now_us;
    sm->vl2_since_us = -1;
    sm->factory[code_of(PUCK_P_VERS)] = cfg->safety_vers;
    sm->factory[code_of(PUCK_P_ROLE)] = PUCK_ROLE_SAFETY;
    sm->factory[code_of(PUCK_P_ID)] = cfg->safety_node_id;
    sm->factory[C_STAT] = PUCK_STAT_READY;
    sm->factory[C_TL1] = cfg->tl1_counts;
    sm->factory[C_TL2] = cfg->tl2_counts;
    sm->factory[C_VL1] = cfg->vl1_q12;
    sm->factory[C_VL2] = cfg->vl2_q12;
    sm->factory[code_of(PUCK_P_VNOM)] = 48000; /* [PRJ] nominal bus voltage, mV */
    memcpy(sm->eeprom, sm->factory, sizeof sm->eeprom);
    memcpy(sm->ram, sm->factory, sizeof sm->ram);
}

int safety_module_puck_mode(const safety_module_t *sm)
{
    return sm->mode == SAFETY_MODE_ACTIVE ? PUCK_MODE_TORQUE : PUCK_MODE_IDLE;
}

static void set_mode(safety_module_t *sm, safety_mode_t m)
{
    if (sm->mode != m) {
        sm->mode = m;
        sm->broadcast_pending = true;
    }
}

static void fault(safety_module_t *sm, safety_channel_t ch)
{
    sm->fault_mask |= 1u << ch;
    if (sm->mode == SAFETY_MODE_ACTIVE) {
        set_mode(sm, SAFETY_MODE_IDLE);
    }
}

int32_t safety_module_pendant(const safety_module_t *sm)
{
    uint32_t pen = 3u << 26; /* no button pressed */
    if (sm->mode == SAFETY_MODE_ACTIVE) {
        pen |= 1u << 25;
    } else if (sm->mode == SAFETY_MODE_IDLE) {
        pen |= 1u << 24;
    }
    for (int ch = 0; ch < 5; ch++) {
        unsigned v = (sm->fault_mask & (1u << ch)) ? 4u : ((sm->warn_mask & (1u << ch)) ? 2u : 1u);
        pen |= (uint32_t)v << (3 * ch);
    }
    return (int32_t)pen;
}

static int reply(safety_module_t *sm, int code, int32_t v, can_frame_t *out, int max)
{
    if (max < 1 || puck_encode_reply(out, sm->node_id, code, v) != PUCK_OK) {
        return 0;
    }
    sm->stats.replies++;
    return 1;
}

static void watch_torques(safety_module_t *sm, const can_frame_t *f)
{
    uint32_t g;
    int32_t v[4];
    if (puck_decode_torques(f, &g, v) != PUCK_OK) {
        return;
    }
    sm->warn_mask &= ~(1u << SAFETY_CH_TORQUE);
    for (int i = 0; i < 4; i++) {
        int32_t a = v[i] < 0 ? -v[i] : v[i];
        if (a > sm->ram[C_TL2]) {
            if (sm->mode == SAFETY_MODE_ACTIVE) {
                sm->stats.torque_faults++;
                fault(sm, SAFETY_CH_TORQUE);
            }
        } else if (a > sm->ram[C_TL1]) {
            sm->warn_mask |= 1u << SAFETY_CH_TORQUE;
            sm->stats.torque_warnings++;
        }
    }
}

int safety_module_on_frame(safety_module_t *sm, const can_frame_t *f, int64_t now_us, can_frame_t *out, int max)
{
    if (f->id == PUCK_GRP_WAM && f->dlc == 1 && f->data[0] == 48) {
        sm->last_getp_us = now_us; /* heartbeat */
        return 0;
    }
    if (puck_id_is_group(f->id) && f->dlc == 8) {
        watch_torques(sm, f);
        return 0;
    }
    puck_request_t r;
    if (puck_decode_request(f, &r) != PUCK_OK || r.to != (uint32_t)sm->node_id) {
        return 0;
    }
    sm->stats.requests++;
    if (r.code >= 128 || puck_prop_from_code(PUCK_TABLE_SAFETY_61, r.code) < 0) {
        return 0; /* the firmware has no such property: no answer */
    }
    if (!r.is_set) {
        int32_t v = sm->ram[r.code];
        if (r.code == C_MODE) {
            v = (int32_t)sm->mode;
        } else if (r.code == C_PEN) {
            v = safety_module_pendant(sm);
        }
        return reply(sm, r.code, v, out, max);
    }
    int32_t v = r.value;
    switch (r.code) {
    case C_DEF:
        if (v >= 0 && v < 128) {
            sm->eeprom[v] = sm->factory[v];
        }
        break;
    case C_LOAD:
        if (v >= 0 && v < 128) {
            sm->ram[v] = sm->eeprom[v];
        }
        break;
    case C_SAVE:
        if (v >= 0 && v < 128) {
            sm->eeprom[v] = sm->ram[v];
        }
        break;
    case C_MODE:
    case C_STAT:
    case C_PEN:
        break; /* owned by the module (pendant), not the host */
    default:
        sm->ram[r.code] = v;
        break;
    }
    return 0;
}

void safety_module_update(safety_module_t *sm, int64_t now_us, double point_speed_m_s)
{
    if (sm->mode == SAFETY_MODE_ACTIVE && now_us - sm->last_getp_us > sm->heartbeat_timeout_us) {
        sm->stats.heartbeat_faults++;
        fault(sm, SAFETY_CH_HEARTBEAT);
    }
    double vq12 = point_speed_m_s * 4096.0;
    if (vq12 > (double)sm->ram[C_VL2]) {
        if (sm->ram[C_IFAULT] > 0) {
            sm->ram[C_IFAULT]--;
        } else {
            if (sm->mode == SAFETY_MODE_ACTIVE) {
                sm->stats.velocity_faults++;
                fault(sm, SAFETY_CH_VELOCITY);
            }
            if (sm->vl2_since_us < 0) {
                sm->vl2_since_us = now_us;
            } else if (now_us - sm->vl2_since_us > VL2_ESTOP_US && sm->mode != SAFETY_MODE_ESTOP) {
                safety_module_estop(sm);
            }
        }
    } else {
        sm->vl2_since_us = -1;
        if (vq12 > (double)sm->ram[C_VL1]) {
            if (!(sm->warn_mask & (1u << SAFETY_CH_VELOCITY))) {
                sm->stats.velocity_warnings++;
            }
            sm->warn_mask |= 1u << SAFETY_CH_VELOCITY;
        } else {
            sm->warn_mask &= ~(1u << SAFETY_CH_VELOCITY);
        }
    }
}

bool safety_module_take_broadcast(safety_module_t *sm, can_frame_t *out)
{
    if (!sm->broadcast_pending) {
        return false;
    }
    sm->broadcast_pending = false;
    return puck_encode_set(out, sm->node_id, PUCK_GRP_WHOLE_BUS, C_MODE, safety_module_puck_mode(sm)) == PUCK_OK;
}

void safety_module_estop(safety_module_t *sm)
{
    if (sm->mode != SAFETY_MODE_ESTOP) {
        sm->stats.estops++;
    }
    set_mode(sm, SAFETY_MODE_ESTOP);
}

void safety_module_idle(safety_module_t *sm, int64_t now_us)
{
    sm->fault_mask = 0;
    sm->vl2_since_us = -1;
    sm->last_getp_us = now_us;
    set_mode(sm, SAFETY_MODE_IDLE);
}

bool safety_module_activate(safety_module_t *sm, int64_t now_us)
{
    if (sm->mode != SAFETY_MODE_IDLE || sm->ram[C_ZERO] != 1 || sm->fault_mask != 0) {
        return false;
    }
    sm->last_getp_us = now_us;
    set_mode(sm, SAFETY_MODE_ACTIVE);
    return true;
}
