#include "debris.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Stacks are at most this many boxes high (0 = on the base): taller random towers topple. */
#define SIM_DEBRIS_MAX_LAYERS 3

/* xorshift64*: a fixed, portable sequence (no libc rand, whose sequence is not specified). */
static uint64_t rng_next(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return *s * 2685821657736338717ULL;
}

static double rng_uniform(uint64_t *s, double lo, double hi)
{
    double u = (double)(rng_next(s) >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * u;
}

int sim_debris_generate(const sim_debris_params_t *d, sim_object_t *out, int max)
{
    if (d->n_boxes < 0 || d->n_boxes > max || !(d->size_min_m > 0) || d->size_min_m > d->size_max_m ||
        !(d->density_kg_m3 > 0) || !(d->region_min_m[0] < d->region_max_m[0]) ||
        !(d->region_min_m[1] < d->region_max_m[1])) {
        return -1;
    }
    uint64_t s = d->seed * 0x9E3779B97F4A7C15ULL + 0x2545F4914F6CDD1DULL; /* never 0 */
    double half_ext[SIM_MAX_OBJECTS][2], top[SIM_MAX_OBJECTS];
    int layers[SIM_MAX_OBJECTS];
    for (int k = 0; k < d->n_boxes; k++) {
        sim_object_t *o = &out[k];
        memset(o, 0, sizeof *o);
        o->shape = SIM_SHAPE_BOX;
        for (int i = 0; i < 3; i++) {
            o->size_m[i] = rng_uniform(&s, d->size_min_m, d->size_max_m);
        }
        /* a spot where the box is carried: on the base, or with its centre over the (shrunk)
         * footprint of the box it lands on, at most SIM_DEBRIS_MAX_LAYERS high; else redraw */
        double x = 0, y = 0, yaw = 0, hx = 0, hy = 0, z0 = d->base_z_m;
        int layer = 0;
        for (int attempt = 0; attempt < 256; attempt++) {
            x = rng_uniform(&s, d->region_min_m[0], d->region_max_m[0]);
            y = rng_uniform(&s, d->region_min_m[1], d->region_max_m[1]);
            yaw = rng_uniform(&s, -M_PI / 2, M_PI / 2);
            double c = fabs(cos(yaw)), sn = fabs(sin(yaw));
            hx = 0.5 * (c * o->size_m[0] + sn * o->size_m[1]);
            hy = 0.5 * (sn * o->size_m[0] + c * o->size_m[1]);
            int below = -1;
            z0 = d->base_z_m;
            for (int j = 0; j < k; j++) {
                if (fabs(out[j].xyz_m[0] - x) < hx + half_ext[j][0] && fabs(out[j].xyz_m[1] - y) < hy + half_ext[j][1] &&
                    top[j] > z0) {
                    z0 = top[j];
                    below = j;
                }
            }
            layer = below < 0 ? 0 : layers[below] + 1;
            if (below < 0 || (layer < SIM_DEBRIS_MAX_LAYERS && fabs(out[below].xyz_m[0] - x) < 0.5 * half_ext[below][0] &&
                              fabs(out[below].xyz_m[1] - y) < 0.5 * half_ext[below][1])) {
                break;
            }
        }
        o->xyz_m[0] = x;
        o->xyz_m[1] = y;
        o->xyz_m[2] = z0 + 0.001 + 0.5 * o->size_m[2];
        o->rpy_rad[2] = yaw;
        o->mass_kg = d->density_kg_m3 * o->size_m[0] * o->size_m[1] * o->size_m[2];
        snprintf(o->name, sizeof o->name, "debris%d", k + 1);
        layers[k] = layer;
        half_ext[k][0] = hx;
        half_ext[k][1] = hy;
        top[k] = o->xyz_m[2] + 0.5 * o->size_m[2];
    }
    return d->n_boxes;
}
