/*
 * cm_step_bench.c - one full control cycle of the core on the MCU, between
 * two marker functions, for counting its executed instructions under
 * qemu-system-arm (tools/cross/cortex-m-count: -singlestep -d exec,nochain,
 * instructions executed from the entry of cm_step_begin to the entry of
 * cm_step_end).
 *
 * The cycle is redundancy_step() (trajectory sample → hierarchy: rule
 * memberships and the θ_pre search, every candidate rate's q̇ from the
 * cycle's two square solves, the look-ahead its strategies need from one
 * kinematics pass and the J-dot expansion → the split of the rest → limits
 * as path scaling → set-points) with redundancy_params_default() on the
 * first redundancy vector's line (WAM 7, 6-D pose task), measured on its
 * last cycle, in mid-motion. Prints the rates evaluated, the triangular
 * solves and the kinematics passes of that cycle; exit status 0 when the
 * cycle succeeded.
 */
#include <string.h>

#include "cm_vectors.h"
#include "redundancy.h"
#include "scalar.h"
#include "semihost.h"

void cm_step_begin(void);
void cm_step_end(void);

/* Out of line and with a side effect the compiler must keep: the markers. */
__attribute__((noinline)) void cm_step_begin(void) { __asm__ volatile("" ::: "memory"); }
__attribute__((noinline)) void cm_step_end(void) { __asm__ volatile("" ::: "memory"); }

int main(void)
{
    const cmv_set_t *s = &cmv_set;
    if (s->n_red == 0) {
        semihost_puts("core-step: no redundancy vector\n");
        return 1;
    }
    const cmv_redundancy_t *v = &s->red_vec[0];
    static redundancy_params_t p;
    static redundancy_state_t st;
    static redundancy_telemetry_t tm;
    traj_t tr;
    redundancy_setpoint_t sp;
    memset(&sp, 0, sizeof sp);
    redundancy_params_default(&p);
    if (traj_line(&tr, &v->from, &v->to, v->v_m_s, v->a_m_s2, v->w_rad_s, v->alpha_rad_s2, p.task_dim == 3) != TRAJ_OK) {
        semihost_puts("core-step: traj_line failed\n");
        return 1;
    }
    redundancy_reset(&st, s->model, v->q0);
    redundancy_error_t e = RED_OK;
    for (int c = 0; c < v->cycles; c++) {
        real_t qm[CHAIN_MAX_JOINTS];
        memcpy(qm, st.q_cmd, sizeof qm);
        redundancy_input_t in = {.q_meas = qm};
        if (c == v->cycles - 1) {
            cm_step_begin();
            e = redundancy_step(s->model, &p, &tr, &st, &in, &sp, &tm);
            cm_step_end();
        } else {
            (void)redundancy_step(s->model, &p, &tr, &st, &in, &sp, &tm);
        }
    }
    semihost_puts("core-step: redundancy_step (cycle ");
    semihost_put_int(v->cycles);
    semihost_puts("): ");
    semihost_put_int(tm.hier.solves);
    semihost_puts(" rates from ");
    semihost_put_int(tm.hier.back_substitutions);
    semihost_puts(" square solves, ");
    semihost_put_int(tm.hier.kinematics_passes);
    semihost_puts(" extra kinematics passes, rule ");
    semihost_puts(hierarchy_rule_name(tm.hier.rule));
    semihost_puts(e == RED_OK ? ", ok\n" : ", FAILED\n");
    return e == RED_OK ? 0 : 1;
}
