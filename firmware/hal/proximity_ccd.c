#include "proximity_ccd.h"

#include <ccd/ccd.h>
#include <ccd/vec3.h>
#include <math.h>
#include <string.h>

#include "scalar_conv.h"

#define PROX_REFINE_MAX 64 /* alternating-projection steps per pair */

/* A shape in the base frame as libccd's support callbacks see it, with an extra inflation. */
typedef struct {
    const coll_shape_t *s;
    double inflate_m;
} ccd_obj_t;

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static double norm3(const double *a) { return sqrt(dot3(a, a)); }

/* The radius the shape's core is swept by (its rounding). */
static double sweep_radius(const coll_shape_t *s)
{
    return (s->type == COLL_SPHERE || s->type == COLL_CAPSULE) ? s->radius_m : 0.0;
}

/* Support point of the shape's core (the shape minus its sweep radius) in direction d (any length). */
static void core_support(const coll_shape_t *s, const double *d, double *out)
{
    switch (s->type) {
    case COLL_SPHERE:
        memcpy(out, s->p0_m, sizeof(double) * 3);
        return;
    case COLL_CAPSULE:
        memcpy(out, dot3(d, s->p0_m) >= dot3(d, s->p1_m) ? s->p0_m : s->p1_m, sizeof(double) * 3);
        return;
    case COLL_BOX:
        memcpy(out, s->p0_m, sizeof(double) * 3);
        for (int k = 0; k < 3; k++) {
            double ax[3] = {s->R[k], s->R[3 + k], s->R[6 + k]}; /* column k: the box's axis k */
            double sg = dot3(d, ax) >= 0 ? 1.0 : -1.0;
            for (int i = 0; i < 3; i++) {
                out[i] += sg * s->half_m[k] * ax[i];
            }
        }
        return;
    case COLL_CYLINDER: {
        double u[3], m[3], L = 0;
        for (int i = 0; i < 3; i++) {
            u[i] = s->p1_m[i] - s->p0_m[i];
            m[i] = 0.5 * (s->p0_m[i] + s->p1_m[i]);
        }
        L = norm3(u);
        for (int i = 0; i < 3; i++) {
            u[i] /= L;
        }
        double du = dot3(d, u), dp[3] = {d[0] - du * u[0], d[1] - du * u[1], d[2] - du * u[2]};
        double np = norm3(dp), sg = du >= 0 ? 1.0 : -1.0;
        for (int i = 0; i < 3; i++) {
            out[i] = m[i] + sg * 0.5 * L * u[i] + (np > 1e-12 ? s->radius_m * dp[i] / np : 0.0);
        }
        return;
    }
    }
}

/* The point of the shape's core (solid) nearest to x. */
static void core_closest(const coll_shape_t *s, const double *x, double *out)
{
    switch (s->type) {
    case COLL_SPHERE:
        memcpy(out, s->p0_m, sizeof(double) * 3);
        return;
    case COLL_CAPSULE: {
        double e[3] = {s->p1_m[0] - s->p0_m[0], s->p1_m[1] - s->p0_m[1], s->p1_m[2] - s->p0_m[2]};
        double w[3] = {x[0] - s->p0_m[0], x[1] - s->p0_m[1], x[2] - s->p0_m[2]};
        double t = dot3(w, e) / dot3(e, e);
        t = t < 0 ? 0 : (t > 1 ? 1 : t);
        for (int i = 0; i < 3; i++) {
            out[i] = s->p0_m[i] + t * e[i];
        }
        return;
    }
    case COLL_BOX: {
        double w[3] = {x[0] - s->p0_m[0], x[1] - s->p0_m[1], x[2] - s->p0_m[2]};
        memcpy(out, s->p0_m, sizeof(double) * 3);
        for (int k = 0; k < 3; k++) {
            double ax[3] = {s->R[k], s->R[3 + k], s->R[6 + k]};
            double c = dot3(w, ax), h = s->half_m[k];
            c = c < -h ? -h : (c > h ? h : c);
            for (int i = 0; i < 3; i++) {
                out[i] += c * ax[i];
            }
        }
        return;
    }
    case COLL_CYLINDER: {
        double u[3], m[3], w[3];
        for (int i = 0; i < 3; i++) {
            u[i] = s->p1_m[i] - s->p0_m[i];
            m[i] = 0.5 * (s->p0_m[i] + s->p1_m[i]);
            w[i] = x[i] - m[i];
        }
        double L = norm3(u);
        for (int i = 0; i < 3; i++) {
            u[i] /= L;
        }
        double a = dot3(w, u), rad[3] = {w[0] - a * u[0], w[1] - a * u[1], w[2] - a * u[2]}, nr = norm3(rad);
        a = a < -0.5 * L ? -0.5 * L : (a > 0.5 * L ? 0.5 * L : a);
        double k = nr > s->radius_m ? s->radius_m / nr : 1.0;
        for (int i = 0; i < 3; i++) {
            out[i] = m[i] + a * u[i] + k * rad[i];
        }
        return;
    }
    }
}

/* Distance from the point p0 + t·e of a segment core to the obstacle's core. */
static double seg_obstacle(const coll_shape_t *link, const double *e, const coll_shape_t *obstacle, double t)
{
    double x[3], y[3];
    for (int i = 0; i < 3; i++) {
        x[i] = link->p0_m[i] + t * e[i];
    }
    core_closest(obstacle, x, y);
    double d[3] = {x[0] - y[0], x[1] - y[1], x[2] - y[2]};
    return norm3(d);
}

/* libccd support callback: core support + (sweep radius + inflation)·d̂. */
static void ccd_support(const void *obj, const ccd_vec3_t *dir, ccd_vec3_t *v)
{
    const ccd_obj_t *o = obj;
    double d[3] = {dir->v[0], dir->v[1], dir->v[2]}, p[3];
    core_support(o->s, d, p);
    double n = norm3(d), r = sweep_radius(o->s) + o->inflate_m;
    for (int i = 0; i < 3; i++) {
        v->v[i] = p[i] + (n > 0 ? r * d[i] / n : 0.0);
    }
}

/* Centre and radius of a bounding sphere. */
static void bounding_sphere(const coll_shape_t *s, double *c, double *r)
{
    switch (s->type) {
    case COLL_SPHERE:
        memcpy(c, s->p0_m, sizeof(double) * 3);
        *r = s->radius_m;
        return;
    case COLL_BOX:
        memcpy(c, s->p0_m, sizeof(double) * 3);
        *r = norm3(s->half_m);
        return;
    default: {
        double u[3];
        for (int i = 0; i < 3; i++) {
            c[i] = 0.5 * (s->p0_m[i] + s->p1_m[i]);
            u[i] = 0.5 * (s->p1_m[i] - s->p0_m[i]);
        }
        double h = norm3(u);
        *r = s->type == COLL_CAPSULE ? h + s->radius_m : sqrt(h * h + s->radius_m * s->radius_m);
        return;
    }
    }
}

void prox_params_default(const coll_model_t *c, prox_params_t *p)
{
    p->influence_m = c != NULL ? c->influence_radius_m : 0.15;
    p->epa_tolerance = 1e-6;
    p->max_iterations = 100;
}

void prox_pose_shape(const coll_shape_t *s, const frame_t *f, coll_shape_t *out)
{
    double R[9], t[3];
    for (int r = 0; r < 3; r++) {
        t[r] = r_to_double(f->p.x[r]);
        for (int k = 0; k < 3; k++) {
            R[3 * r + k] = r_to_double(f->R.m[r][k]);
        }
    }
    coll_shape_t o = *s;
    for (int r = 0; r < 3; r++) {
        o.p0_m[r] = t[r] + R[3 * r] * s->p0_m[0] + R[3 * r + 1] * s->p0_m[1] + R[3 * r + 2] * s->p0_m[2];
        o.p1_m[r] = t[r] + R[3 * r] * s->p1_m[0] + R[3 * r + 1] * s->p1_m[1] + R[3 * r + 2] * s->p1_m[2];
        for (int k = 0; k < 3; k++) {
            o.R[3 * r + k] = R[3 * r] * s->R[k] + R[3 * r + 1] * s->R[3 + k] + R[3 * r + 2] * s->R[6 + k];
        }
    }
    *out = o;
}

int prox_pair(const coll_shape_t *link, const coll_shape_t *obstacle, const prox_params_t *p, prox_pair_t *out)
{
    double cl[3], rl, co[3], ro;
    bounding_sphere(link, cl, &rl);
    bounding_sphere(obstacle, co, &ro);
    double dc[3] = {cl[0] - co[0], cl[1] - co[1], cl[2] - co[2]};
    if (norm3(dc) - rl - ro >= p->influence_m) {
        return 0;
    }
    ccd_obj_t a = {link, p->influence_m}, b = {obstacle, 0.0};
    ccd_t ccd;
    CCD_INIT(&ccd);
    ccd.support1 = ccd_support;
    ccd.support2 = ccd_support;
    ccd.max_iterations = p->max_iterations;
    ccd.epa_tolerance = p->epa_tolerance;
    /* libccd's GJK decides whether the link inflated by rho meets the obstacle (distance < rho) */
    if (!ccdGJKIntersect(&a, &b, &ccd)) {
        return 0;
    }
    /* a start direction for the alternating projections: from the obstacle's centre towards the link's */
    double u[3];
    memcpy(u, dc, sizeof u);
    double nu = norm3(u);
    if (!(nu > 0)) {
        u[0] = 0, u[1] = 0, u[2] = 1, nu = 1;
    }
    for (int i = 0; i < 3; i++) {
        u[i] /= nu;
    }
    /* refine to the cores' nearest pair. A point core: its nearest obstacle point. A segment core: the
     * distance of its points to the obstacle's core is convex along it: golden-section search (48 steps,
     * 0.618^48 < 1e-9 of the length). Box/cylinder links: alternating projections between the cores
     * from the obstacle's support point along u (convex sets: converges to the nearest pair), bounded,
     * stopping when a step moves < 1e-9 m. */
    double sl[3], so[3];
    if (link->type == COLL_SPHERE) {
        memcpy(sl, link->p0_m, sizeof sl);
        core_closest(obstacle, sl, so);
    } else if (link->type == COLL_CAPSULE) {
        const double gr = 0.6180339887498949;
        double lo = 0, hi = 1, e[3];
        for (int i = 0; i < 3; i++) {
            e[i] = link->p1_m[i] - link->p0_m[i];
        }
        double t1 = hi - gr * (hi - lo), t2 = lo + gr * (hi - lo), f1 = seg_obstacle(link, e, obstacle, t1),
               f2 = seg_obstacle(link, e, obstacle, t2);
        for (int it = 0; it < 48; it++) {
            if (f1 <= f2) {
                hi = t2, t2 = t1, f2 = f1;
                t1 = hi - gr * (hi - lo);
                f1 = seg_obstacle(link, e, obstacle, t1);
            } else {
                lo = t1, t1 = t2, f1 = f2;
                t2 = lo + gr * (hi - lo);
                f2 = seg_obstacle(link, e, obstacle, t2);
            }
        }
        double t = 0.5 * (lo + hi);
        /* the ends are candidates too (a minimum at t = 0 or 1 is only approached by the search) */
        double f = seg_obstacle(link, e, obstacle, t), f0 = seg_obstacle(link, e, obstacle, 0.0),
               fe = seg_obstacle(link, e, obstacle, 1.0);
        if (f0 <= f && f0 <= fe) {
            t = 0.0;
        } else if (fe <= f) {
            t = 1.0;
        }
        for (int i = 0; i < 3; i++) {
            sl[i] = link->p0_m[i] + t * e[i];
        }
        core_closest(obstacle, sl, so);
    } else {
        core_support(obstacle, u, so);
        core_closest(link, so, sl);
        for (int it = 0; it < PROX_REFINE_MAX; it++) {
            double so2[3], sl2[3];
            core_closest(obstacle, sl, so2);
            core_closest(link, so2, sl2);
            double mv = 0;
            for (int i = 0; i < 3; i++) {
                mv = fmax(mv, fmax(fabs(so2[i] - so[i]), fabs(sl2[i] - sl[i])));
            }
            memcpy(so, so2, sizeof so);
            memcpy(sl, sl2, sizeof sl);
            if (mv < 1e-9) {
                break;
            }
        }
    }
    double v[3] = {sl[0] - so[0], sl[1] - so[1], sl[2] - so[2]}, nv = norm3(v);
    double gap;
    if (nv > 1e-9) {
        for (int i = 0; i < 3; i++) {
            u[i] = v[i] / nv;
        }
        gap = nv - sweep_radius(link) - sweep_radius(obstacle);
    } else {
        /* the cores overlap (deeper than r_L + r_B): libccd's EPA depth and direction of the inflated pair */
        ccd_real_t depth;
        ccd_vec3_t dir, pos;
        if (ccdGJKPenetration(&a, &b, &ccd, &depth, &dir, &pos) != 0) {
            return -1;
        }
        double nd = sqrt(dir.v[0] * dir.v[0] + dir.v[1] * dir.v[1] + dir.v[2] * dir.v[2]);
        if (!(nd > 0) || !isfinite(nd)) {
            return -1;
        }
        for (int i = 0; i < 3; i++) {
            u[i] = -dir.v[i] / nd; /* libccd's dir points from obj1 (the link) to obj2 */
        }
        gap = p->influence_m - (double)depth;
    }
    if (!(gap < p->influence_m)) {
        return 0;
    }
    out->distance_m = gap;
    for (int i = 0; i < 3; i++) {
        out->normal[i] = u[i];
        out->link_point_m[i] = sl[i] - sweep_radius(link) * u[i];
        out->obstacle_point_m[i] = so[i] + sweep_radius(obstacle) * u[i];
    }
    return 1;
}

typedef struct {
    int link;
    int obstacle;
    prox_pair_t pair;
} found_t;

int prox_compute(const coll_model_t *c, const kin_state_t *ks, const coll_shape_t *obstacles, int n_obstacles,
                 const prox_params_t *p, proximity_t *out, int cap, prox_stats_t *st)
{
    if (c == NULL || ks == NULL || p == NULL || (out == NULL && cap > 0) || cap < 0 || n_obstacles < 0 ||
        n_obstacles > PROX_MAX_OBSTACLES || (n_obstacles > 0 && obstacles == NULL) || ks->n != c->n_joints) {
        return -1;
    }
    prox_stats_t s;
    memset(&s, 0, sizeof s);
    /* the obstacle list: the caller's, then the model's base-fixed shapes */
    coll_shape_t obs[PROX_MAX_OBSTACLES + COLL_MAX_SHAPES];
    int n_obs = 0;
    for (int i = 0; i < n_obstacles; i++) {
        obs[n_obs++] = obstacles[i];
    }
    for (int k = 0; k < c->n_shapes; k++) {
        if (c->shape[k].link == 0) {
            obs[n_obs++] = c->shape[k]; /* already in the base frame (the frame ks's frames are in) */
        }
    }
    found_t f[CHAIN_MAX_JOINTS * (PROX_MAX_OBSTACLES + COLL_MAX_SHAPES)];
    int nf = 0;
    for (int k = 0; k < c->n_shapes; k++) {
        const coll_shape_t *sh = &c->shape[k];
        if (sh->link < 1 || sh->link > ks->n) {
            continue;
        }
        coll_shape_t w;
        prox_pose_shape(sh, &ks->frame[sh->link], &w);
        for (int j = 0; j < n_obs; j++) {
            prox_pair_t pr;
            s.pairs++;
            double cl[3], rl, co[3], ro;
            bounding_sphere(&w, cl, &rl);
            bounding_sphere(&obs[j], co, &ro);
            double dc[3] = {cl[0] - co[0], cl[1] - co[1], cl[2] - co[2]};
            if (norm3(dc) - rl - ro >= p->influence_m) {
                s.rejected++;
                continue;
            }
            s.ccd_calls++;
            int r = prox_pair(&w, &obs[j], p, &pr);
            if (r < 0) {
                s.ccd_failures++;
                continue;
            }
            if (r == 0) {
                continue;
            }
            s.in_range++;
            int slot = -1;
            for (int q = 0; q < nf; q++) {
                if (f[q].link == sh->link && f[q].obstacle == j) {
                    slot = q;
                    break;
                }
            }
            if (slot < 0) {
                slot = nf++;
                f[slot].link = sh->link;
                f[slot].obstacle = j;
                f[slot].pair = pr;
            } else if (pr.distance_m < f[slot].pair.distance_m) {
                f[slot].pair = pr;
            }
        }
    }
    /* insertion sort by distance (nf ≤ 7·48) */
    for (int i = 1; i < nf; i++) {
        found_t x = f[i];
        int j = i - 1;
        while (j >= 0 && f[j].pair.distance_m > x.pair.distance_m) {
            f[j + 1] = f[j];
            j--;
        }
        f[j + 1] = x;
    }
    s.found = nf;
    int n = nf < cap ? nf : cap;
    for (int i = 0; i < n; i++) {
        const prox_pair_t *pr = &f[i].pair; /* cppcheck-suppress uninitvar ; f[0..nf-1] are written above */
        out[i].link = f[i].link;
        out[i].point_m = vec3_make(r_from_double(pr->link_point_m[0]), r_from_double(pr->link_point_m[1]),
                                   r_from_double(pr->link_point_m[2]));
        out[i].normal = vec3_make(r_from_double(pr->normal[0]), r_from_double(pr->normal[1]), r_from_double(pr->normal[2]));
        out[i].distance_m = r_from_double(pr->distance_m);
    }
    if (st != NULL) {
        *st = s;
    }
    return n;
}
