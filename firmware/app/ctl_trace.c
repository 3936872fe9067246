#include "ctl_trace.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "scalar_conv.h"

static const char *const trace_fixed_cols[CTL_TRACE_FIXED] = {
    "t_s", "state", "goal_id", "path_time_s", "pd_x", "pd_y", "pd_z", "p_x", "p_y", "p_z", "path_err_m",
    "track_err_m", "theta_pre_rad", "theta_rate_rad_s", "strategy", "rule", "manipulability", "det_square",
    "sing_class", "path_scale", "blend_max", "rot_err_rad", "tau_ext_valid"};

int ctl_trace_init(ctl_trace_t *t, int n, size_t rows)
{
    t->n = n;
    t->cols = CTL_TRACE_FIXED + CTL_TRACE_PER_JOINT * n;
    t->cap = rows;
    t->rows = 0;
    t->data = calloc(rows * (size_t)t->cols, sizeof(float));
    return t->data ? 0 : -1;
}

void ctl_trace_add(ctl_trace_t *t, const app_ctl_t *a)
{
    if (t->data == NULL || t->rows >= t->cap) {
        return;
    }
    float *r = t->data + t->rows * (size_t)t->cols;
    const redundancy_telemetry_t *tm = &a->tm;
    bool v = a->tm_valid;
    double wmax = 0;
    if (v) {
        for (int s = 0; s < STRATEGY_MAX; s++) {
            wmax = fmax(wmax, r_to_double(tm->hier.weight[s]));
        }
    }
    double fixed[CTL_TRACE_FIXED] = {
        a->t_s,
        (double)a->sup.state,
        (double)(a->moving ? a->goal.goal_id : -1),
        v ? r_to_double(tm->path_time_s) : 0,
        a->desired_p[0],
        a->desired_p[1],
        a->desired_p[2],
        a->tool_p[0],
        a->tool_p[1],
        a->tool_p[2],
        v ? a->path_err_m : 0,
        v ? a->track_err_m : 0,
        v ? r_to_double(tm->theta_pre_rad) : 0,
        v ? r_to_double(tm->theta_pre_rate_rad_s) : 0,
        v ? (double)tm->hier.active : -1,
        v ? (double)tm->hier.rule : -1,
        v ? r_to_double(tm->manipulability) : 0,
        v ? r_to_double(tm->det_square) : 0,
        v ? (double)tm->sing_class : -1,
        v ? r_to_double(tm->path_scale) : 1,
        wmax,
        v ? r_to_double(tm->rot_error_rad) : 0,
        a->tau_ext_valid ? 1 : 0,
    };
    for (int c = 0; c < CTL_TRACE_FIXED; c++) {
        r[c] = (float)fixed[c];
    }
    float *j = r + CTL_TRACE_FIXED;
    for (int i = 0; i < t->n; i++) {
        j[i] = (float)r_to_double(a->q[i]);
        j[t->n + i] = (float)r_to_double(a->qd[i]);
        j[2 * t->n + i] = (float)r_to_double(a->q_sp[i]);
        j[3 * t->n + i] = (float)r_to_double(a->qd_sp[i]);
        j[4 * t->n + i] = (float)r_to_double(a->tau[i]);
        j[5 * t->n + i] = (float)r_to_double(a->tau_ext[i]);
    }
    t->rows++;
}

int ctl_trace_write(const ctl_trace_t *t, const char *path)
{
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        return -1;
    }
    for (int c = 0; c < CTL_TRACE_FIXED; c++) {
        fprintf(f, "%s%s", c ? "," : "", trace_fixed_cols[c]);
    }
    static const char *const per[CTL_TRACE_PER_JOINT] = {"q", "qd", "q_sp", "qd_sp", "tau", "tau_ext"};
    for (int k = 0; k < CTL_TRACE_PER_JOINT; k++) {
        for (int i = 0; i < t->n; i++) {
            fprintf(f, ",%s%d", per[k], i + 1);
        }
    }
    fprintf(f, "\n");
    for (size_t r = 0; r < t->rows; r++) {
        const float *row = t->data + r * (size_t)t->cols;
        for (int c = 0; c < t->cols; c++) {
            fprintf(f, "%s%.7g", c ? "," : "", (double)row[c]);
        }
        fprintf(f, "\n");
    }
    return fclose(f);
}

void ctl_trace_free(ctl_trace_t *t)
{
    free(t->data);
    t->data = NULL;
    t->rows = t->cap = 0;
}
