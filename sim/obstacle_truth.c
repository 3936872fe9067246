#include "obstacle_truth.h"

#include <math.h>
#include <string.h>

#include "kinematics.h"
#include "scalar_conv.h"

int obstacle_truth_init(obstacle_truth_t *t, const chain_model_t *m, const sim_scene_t *s, const char *collision_path,
                        char *err, size_t errlen)
{
    memset(t, 0, sizeof *t);
    t->min_distance_m = 1e9;
    t->first_contact_t_s = -1;
    t->last_contact_t_s = -1;
    if (s != NULL) {
        for (int i = 0; i < s->n_objects && t->n_obstacles < PROX_MAX_OBSTACLES; i++) {
            const sim_object_t *o = &s->object[i];
            if (o->mass_kg > 0) {
                continue;
            }
            double R[9];
            coll_rpy_to_R(o->rpy_rad, R);
            int shape = o->shape == SIM_SHAPE_BOX ? 0 : (o->shape == SIM_SHAPE_CYLINDER ? 1 : 2);
            if (coll_obstacle_make(shape, o->xyz_m, R, o->size_m, &t->obstacle[t->n_obstacles]) == 0) {
                t->n_obstacles++;
            }
        }
    }
    if (collision_path == NULL || t->n_obstacles == 0) {
        return 0;
    }
    FILE *f = fopen(collision_path, "r");
    if (f == NULL) {
        return 0; /* no collision model for this robot: contacts only */
    }
    fclose(f);
    if (collision_config_load(collision_path, &t->coll, err, errlen) != 0 ||
        collision_config_check(&t->coll, m, err, errlen) != 0) {
        return -1;
    }
    prox_params_default(&t->coll, &t->params);
    t->distances = true;
    return 0;
}

double obstacle_truth_contacts(obstacle_truth_t *t, const sim_contact_t *c, int n)
{
    double F[3] = {0, 0, 0};
    bool touch = false;
    for (int i = 0; i < n; i++) {
        const sim_contact_t *k = &c[i];
        double sign = 0;
        if (k->a_kind == SIM_TOUCH_LINK && k->b_kind == SIM_TOUCH_OBJECT) {
            sign = 1; /* force_n is the force on a, the link */
        } else if (k->a_kind == SIM_TOUCH_OBJECT && k->b_kind == SIM_TOUCH_LINK) {
            sign = -1;
        }
        if (sign != 0) {
            touch = true;
            for (int a = 0; a < 3; a++) {
                F[a] += sign * k->force_n[a];
            }
        }
    }
    if (!touch) {
        return -1;
    }
    double f = sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2]);
    t->contact_force_max_n = fmax(t->contact_force_max_n, f);
    return f;
}

void obstacle_truth_step(obstacle_truth_t *t, const chain_model_t *m, const double *q, bool touched, double t_s)
{
    t->steps++;
    if (touched) {
        t->contact_steps++;
        if (t->first_contact_t_s < 0) {
            t->first_contact_t_s = t_s;
        }
        t->last_contact_t_s = t_s;
    }
    if (!t->distances) {
        return;
    }
    real_t qr[CHAIN_MAX_JOINTS];
    for (int i = 0; i < m->n_joints; i++) {
        qr[i] = r_from_double(q[i]);
    }
    kin_state_t ks;
    if (kinematics_compute(m, qr, KIN_REF_TOOL, &ks) != KIN_OK) {
        return;
    }
    proximity_t p[1];
    prox_stats_t st;
    if (prox_compute(&t->coll, &ks, t->obstacle, t->n_obstacles, &t->params, p, 1, &st) > 0) {
        double d = r_to_double(p[0].distance_m);
        if (d < t->min_distance_m) {
            t->min_distance_m = d;
            t->min_distance_link = p[0].link;
        }
    }
}

static void num(FILE *f, const char *k, double v, bool known)
{
    if (known && isfinite(v)) {
        fprintf(f, "  \"%s\": %.6f,\n", k, v);
    } else {
        fprintf(f, "  \"%s\": null,\n", k);
    }
}

void obstacle_truth_write_json(const obstacle_truth_t *t, double period_s, FILE *f)
{
    num(f, "gt_min_obstacle_distance_mm", t->min_distance_m * 1e3, t->distances && t->min_distance_m < 1e8);
    fprintf(f, "  \"gt_min_obstacle_distance_link\": %d,\n", t->min_distance_link);
    fprintf(f, "  \"gt_obstacle_distances\": %s,\n", t->distances ? "true" : "false");
    fprintf(f, "  \"gt_robot_obstacle_contact_steps\": %llu,\n", (unsigned long long)t->contact_steps);
    num(f, "gt_contact_force_max_n", t->contact_force_max_n, true);
    num(f, "gt_contact_duration_ms", (double)t->contact_steps * period_s * 1e3, true);
    num(f, "gt_first_contact_t_s", t->first_contact_t_s, t->first_contact_t_s >= 0);
    num(f, "gt_last_contact_t_s", t->last_contact_t_s, t->last_contact_t_s >= 0);
}
