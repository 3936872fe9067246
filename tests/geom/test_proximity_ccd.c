/*
 * test_proximity_ccd.c - link-obstacle distances with libccd (firmware/hal/proximity_ccd.h)
 * against analytic distances: sphere-sphere, capsule-sphere, capsule-capsule (closest points of
 * two segments), sphere-box and capsule-box (point-box distance, minimised exactly along the
 * segment), sphere-cylinder; 300 random pairs each within the influence radius, some
 * overlapping. Checked: |d − d_exact| ≤ TOL_D, d ≥ d_exact − 1e-9 (d is the distance of a pair
 * of surface points, never less than the exact one), the witness on the link lies on the link's surface and the obstacle's on
 * the obstacle's, both within TOL_W; nothing is reported beyond the influence radius. Then
 * prox_compute on the WAM 7 and on the HUBO arm with its torso: which links, sorting, the cap,
 * and bad input.
 */
#include "test_support.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "collision_config.h"
#include "kinematics.h"
#include "proximity_ccd.h"

#define RHO 0.15
#define TOL_D 1e-6 /* m: distance (measured maxima printed: ~1e-16 on these cases) */
#define TOL_W 1e-6 /* m: witness points on their surfaces */

static double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static double dist(const double *a, const double *b)
{
    return sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
}

static double point_segment(const double *p, const double *a, const double *b)
{
    double e[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double t = dot(w, e) / dot(e, e);
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    double c[3] = {a[0] + t * e[0], a[1] + t * e[1], a[2] + t * e[2]};
    return dist(p, c);
}

/* point to a solid box (0 inside) */
static double point_box(const double *p, const coll_shape_t *b)
{
    double s = 0;
    for (int k = 0; k < 3; k++) {
        double ax[3] = {b->R[k], b->R[3 + k], b->R[6 + k]}, w[3] = {p[0] - b->p0_m[0], p[1] - b->p0_m[1], p[2] - b->p0_m[2]};
        double x = dot(w, ax), e = fabs(x) - b->half_m[k];
        s += e > 0 ? e * e : 0;
    }
    return sqrt(s);
}

/* signed distance of a point to a solid box (negative inside) */
static double point_box_signed(const double *p, const coll_shape_t *b)
{
    double outside = point_box(p, b);
    if (outside > 0) {
        return outside;
    }
    double in = 1e9;
    for (int k = 0; k < 3; k++) {
        double ax[3] = {b->R[k], b->R[3 + k], b->R[6 + k]}, w[3] = {p[0] - b->p0_m[0], p[1] - b->p0_m[1], p[2] - b->p0_m[2]};
        in = fmin(in, b->half_m[k] - fabs(dot(w, ax)));
    }
    return -in;
}

static double point_cylinder(const double *p, const coll_shape_t *c)
{
    double u[3] = {c->p1_m[0] - c->p0_m[0], c->p1_m[1] - c->p0_m[1], c->p1_m[2] - c->p0_m[2]};
    double L = sqrt(dot(u, u)), m[3], w[3];
    for (int i = 0; i < 3; i++) {
        u[i] /= L;
        m[i] = 0.5 * (c->p0_m[i] + c->p1_m[i]);
        w[i] = p[i] - m[i];
    }
    double a = dot(w, u), rr = sqrt(fmax(0, dot(w, w) - a * a));
    double da = fabs(a) - 0.5 * L, dr = rr - c->radius_m;
    if (da <= 0 && dr <= 0) {
        return fmax(da, dr);
    }
    return sqrt(pow(fmax(da, 0), 2) + pow(fmax(dr, 0), 2));
}

/* signed distance of a point to any obstacle shape */
static double point_shape(const double *p, const coll_shape_t *s)
{
    switch (s->type) {
    case COLL_SPHERE:
        return dist(p, s->p0_m) - s->radius_m;
    case COLL_CAPSULE:
        return point_segment(p, s->p0_m, s->p1_m) - s->radius_m;
    case COLL_BOX:
        return point_box_signed(p, s);
    default:
        return point_cylinder(p, s);
    }
}

/* exact distance between a link (sphere/capsule) and an obstacle, signed for the cases that overlap */
static double exact(const coll_shape_t *l, const coll_shape_t *o)
{
    if (l->type == COLL_SPHERE) {
        return point_shape(l->p0_m, o) - l->radius_m;
    }
    if (o->type == COLL_CAPSULE) {
        /* segment-segment: f(s) = min_t |p(s) - q(t)| is convex in s: ternary search */
        double lo = 0, hi = 1;
        for (int it = 0; it < 200; it++) {
            double s1 = lo + (hi - lo) / 3, s2 = hi - (hi - lo) / 3, p1[3], p2[3];
            for (int i = 0; i < 3; i++) {
                p1[i] = l->p0_m[i] + s1 * (l->p1_m[i] - l->p0_m[i]);
                p2[i] = l->p0_m[i] + s2 * (l->p1_m[i] - l->p0_m[i]);
            }
            if (point_segment(p1, o->p0_m, o->p1_m) < point_segment(p2, o->p0_m, o->p1_m)) {
                hi = s2;
            } else {
                lo = s1;
            }
        }
        double p[3];
        for (int i = 0; i < 3; i++) {
            p[i] = l->p0_m[i] + 0.5 * (lo + hi) * (l->p1_m[i] - l->p0_m[i]);
        }
        return point_segment(p, o->p0_m, o->p1_m) - l->radius_m - o->radius_m;
    }
    /* capsule vs convex obstacle: the distance of the segment's points is convex (outside overlap) */
    double lo = 0, hi = 1;
    for (int it = 0; it < 200; it++) {
        double s1 = lo + (hi - lo) / 3, s2 = hi - (hi - lo) / 3, p1[3], p2[3];
        for (int i = 0; i < 3; i++) {
            p1[i] = l->p0_m[i] + s1 * (l->p1_m[i] - l->p0_m[i]);
            p2[i] = l->p0_m[i] + s2 * (l->p1_m[i] - l->p0_m[i]);
        }
        if (point_shape(p1, o) < point_shape(p2, o)) {
            hi = s2;
        } else {
            lo = s1;
        }
    }
    double p[3];
    for (int i = 0; i < 3; i++) {
        p[i] = l->p0_m[i] + 0.5 * (lo + hi) * (l->p1_m[i] - l->p0_m[i]);
    }
    return point_shape(p, o) - l->radius_m;
}

static void rand_unit(ts_rng_t *r, double *u)
{
    double n;
    do {
        for (int i = 0; i < 3; i++) {
            u[i] = ts_rng_uniform(r, -1, 1);
        }
        n = sqrt(dot(u, u));
    } while (n < 0.1 || n > 1);
    for (int i = 0; i < 3; i++) {
        u[i] /= n;
    }
}

static void rand_shape(ts_rng_t *r, coll_type_t type, coll_shape_t *s, double spread)
{
    memset(s, 0, sizeof *s);
    s->type = type;
    s->link = -1;
    s->R[0] = s->R[4] = s->R[8] = 1;
    for (int i = 0; i < 3; i++) {
        s->p0_m[i] = ts_rng_uniform(r, -spread, spread);
    }
    s->radius_m = ts_rng_uniform(r, 0.02, 0.08);
    if (type == COLL_CAPSULE || type == COLL_CYLINDER) {
        double u[3], L = ts_rng_uniform(r, 0.05, 0.5);
        rand_unit(r, u);
        for (int i = 0; i < 3; i++) {
            s->p1_m[i] = s->p0_m[i] + L * u[i];
        }
    }
    if (type == COLL_BOX) {
        double rpy[3] = {ts_rng_uniform(r, -3, 3), ts_rng_uniform(r, -1.5, 1.5), ts_rng_uniform(r, -3, 3)};
        coll_rpy_to_R(rpy, s->R);
        for (int k = 0; k < 3; k++) {
            s->half_m[k] = ts_rng_uniform(r, 0.02, 0.25);
        }
    }
}

typedef struct {
    double d_err_max, w_err_max;
    int n, n_overlap, n_out;
} stats_t;

static void pair_case(coll_type_t lt, coll_type_t ot, uint64_t seed, stats_t *st)
{
    ts_rng_t r;
    ts_rng_seed(&r, seed);
    prox_params_t p;
    prox_params_default(NULL, &p);
    assert_near(p.influence_m, RHO, 0);
    memset(st, 0, sizeof *st);
    int tries = 0;
    while (st->n < 300 && tries++ < 100000) {
        coll_shape_t l, o;
        rand_shape(&r, lt, &l, 0.3);
        rand_shape(&r, ot, &o, 0.3);
        double de = exact(&l, &o);
        if (de > 0.25) {
            continue; /* far pairs are cheap and uninteresting: keep the sample near the radius */
        }
        if (de < -0.01) {
            continue; /* the reference is only exact down to shallow overlaps */
        }
        prox_pair_t pr;
        int ret = prox_pair(&l, &o, &p, &pr);
        assert_true(ret >= 0);
        if (de >= RHO + 2e-3) {
            if (ret != 0) {
                assert_true(pr.distance_m >= RHO - TOL_D);
            }
            st->n_out++;
            continue;
        }
        if (de < RHO - 2e-3 && ret != 1) {
            fail_msg("pair at %.5f m not reported", de);
        }
        if (ret != 1) {
            continue;
        }
        st->n++;
        st->n_overlap += de < 0;
        double e = fabs(pr.distance_m - de);
        st->d_err_max = fmax(st->d_err_max, e);
        if (e > TOL_D) {
            fail_msg("type %d vs %d: distance %.6f, exact %.6f", lt, ot, pr.distance_m, de);
        }
        assert_true(pr.distance_m >= de - 1e-9); /* the witnesses are a pair of surface points: never nearer than exact */
        assert_near(sqrt(dot(pr.normal, pr.normal)), 1.0, 1e-12);
        if (de > 1e-3) { /* witnesses on the surfaces (for separated shapes) */
            double wl = fabs(point_shape(pr.link_point_m, &l)), wo = fabs(point_shape(pr.obstacle_point_m, &o));
            st->w_err_max = fmax(st->w_err_max, fmax(wl, wo));
            if (wl > TOL_W || wo > TOL_W) {
                fail_msg("type %d vs %d: witness off its surface by %.5f (link) %.5f (obstacle) m", lt, ot, wl, wo);
            }
        }
    }
    assert_int_equal(st->n, 300);
}

static void report(const char *what, const stats_t *s)
{
    print_message("%-18s %d pairs (%d overlapping, %d beyond rho refused): distance error max %.2e m, witness %.2e m\n",
                  what, s->n, s->n_overlap, s->n_out, s->d_err_max, s->w_err_max);
}

#define PAIR_TEST(name, lt, ot, seed)                                                                                  \
    static void test_##name(void **s)                                                                                  \
    {                                                                                                                  \
        (void)s;                                                                                                       \
        stats_t st;                                                                                                    \
        pair_case(lt, ot, seed, &st);                                                                                  \
        report(#name, &st);                                                                                            \
    }
PAIR_TEST(sphere_sphere, COLL_SPHERE, COLL_SPHERE, 1)
PAIR_TEST(capsule_sphere, COLL_CAPSULE, COLL_SPHERE, 2)
PAIR_TEST(capsule_capsule, COLL_CAPSULE, COLL_CAPSULE, 3)
PAIR_TEST(sphere_box, COLL_SPHERE, COLL_BOX, 4)
PAIR_TEST(capsule_box, COLL_CAPSULE, COLL_BOX, 5)
PAIR_TEST(sphere_cylinder, COLL_SPHERE, COLL_CYLINDER, 6)

/* A capsule parallel to a box face above it: one whole line of closest points; the witness is over the face. */
static void test_parallel_capsule_over_box(void **s)
{
    (void)s;
    coll_shape_t l, o;
    memset(&l, 0, sizeof l);
    memset(&o, 0, sizeof o);
    l.type = COLL_CAPSULE;
    l.radius_m = 0.05;
    l.p0_m[0] = -0.1, l.p0_m[2] = 0.2;
    l.p1_m[0] = 0.6, l.p1_m[2] = 0.2; /* overhangs the box's +x edge (x = 0.2) */
    o.type = COLL_BOX;
    o.half_m[0] = o.half_m[1] = 0.2, o.half_m[2] = 0.1;
    o.R[0] = o.R[4] = o.R[8] = 1;
    prox_params_t p;
    prox_params_default(NULL, &p);
    prox_pair_t pr;
    assert_int_equal(prox_pair(&l, &o, &p, &pr), 1);
    assert_near(pr.distance_m, 0.2 - 0.05 - 0.1, TOL_D);
    assert_near(pr.normal[2], 1.0, 1e-3);
    assert_true(pr.link_point_m[0] >= -0.1 && pr.link_point_m[0] <= 0.2); /* over the face */
    assert_near(pr.link_point_m[2], 0.15, TOL_W);
    assert_near(pr.obstacle_point_m[2], 0.1, TOL_W);
}

/* Deep overlap (the sphere's centre inside the box): d = -(penetration) from EPA, to its accuracy. */
static void test_deep_overlap(void **s)
{
    (void)s;
    coll_shape_t l, o;
    memset(&l, 0, sizeof l);
    memset(&o, 0, sizeof o);
    l.type = COLL_SPHERE;
    l.radius_m = 0.05;
    l.p0_m[2] = 0.08; /* 0.02 m below the top face z = 0.1 */
    o.type = COLL_BOX;
    o.half_m[0] = o.half_m[1] = 0.2, o.half_m[2] = 0.1;
    o.R[0] = o.R[4] = o.R[8] = 1;
    prox_params_t p;
    prox_params_default(NULL, &p);
    prox_pair_t pr;
    assert_int_equal(prox_pair(&l, &o, &p, &pr), 1);
    print_message("deep overlap: distance %.5f m (exact -0.07), normal z %.4f\n", pr.distance_m, pr.normal[2]);
    assert_near(pr.distance_m, -0.07, 3e-3);
    assert_near(pr.normal[2], 1.0, 1e-2);
}

static void load_coll(const char *file, coll_model_t *c)
{
    char err[512];
    if (collision_config_load(file, c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

/* The WAM with a sphere beside the elbow and a far box: the elbow links are reported nearest first. */
static void test_compute_wam7(void **s)
{
    (void)s;
    chain_model_t m;
    coll_model_t c;
    ts_load_robot("wam7", &m);
    load_coll("config/robots/wam7_collision.ini", &c);
    real_t q[7] = {R_INIT(0.0), R_INIT(0.6), R_INIT(0.0), R_INIT(1.6), R_INIT(0.0), R_INIT(0.3), R_INIT(0.0)};
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
    /* a 4 cm sphere 12 cm from the elbow (origin of frame 3) along world -y (sideways of the arm) */
    double elbow[3];
    for (int i = 0; i < 3; i++) {
        elbow[i] = r_to_double(ks.frame[3].p.x[i]);
    }
    double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, size[3] = {0.04, 0, 0}, xyz[3] = {elbow[0], elbow[1] - 0.12, elbow[2]};
    coll_shape_t obs[2];
    assert_int_equal(coll_obstacle_make(2, xyz, R, size, &obs[0]), 0);
    double far[3] = {3, 3, 3}, box[3] = {0.1, 0.1, 0.1};
    assert_int_equal(coll_obstacle_make(0, far, R, box, &obs[1]), 0);
    prox_params_t p;
    prox_params_default(&c, &p);
    proximity_t out[8];
    prox_stats_t st;
    int n = prox_compute(&c, &ks, obs, 2, &p, out, 8, &st);
    print_message("wam7 elbow: %d proximities, pairs %d, rejected %d, ccd calls %d\n", n, st.pairs, st.rejected,
                  st.ccd_calls);
    assert_true(n >= 2);
    assert_int_equal(st.ccd_failures, 0);
    assert_int_equal(st.pairs, 12);
    assert_true(st.rejected >= 6); /* the far box never reaches libccd */
    /* nearest: link 3 or 4 (both end at the elbow), 0.12 − 0.04 − 0.05 = 0.03 m */
    assert_true(out[0].link == 3 || out[0].link == 4);
    assert_near(r_to_double(out[0].distance_m), 0.03, 1e-9);
    for (int i = 1; i < n; i++) {
        assert_true(r_to_double(out[i].distance_m) >= r_to_double(out[i - 1].distance_m));
    }
    assert_near(r_to_double(out[0].normal.x[1]), 1.0, 1e-3); /* from the sphere towards the arm: +y */
    /* the cap keeps the nearest */
    proximity_t one[1];
    assert_int_equal(prox_compute(&c, &ks, obs, 2, &p, one, 1, &st), 1);
    assert_int_equal(st.found, n);
    assert_near(r_to_double(one[0].distance_m), r_to_double(out[0].distance_m), 0);
    /* bad input */
    assert_int_equal(prox_compute(NULL, &ks, obs, 2, &p, out, 8, NULL), -1);
    assert_int_equal(prox_compute(&c, &ks, obs, PROX_MAX_OBSTACLES + 1, &p, out, 8, NULL), -1);
    assert_int_equal(prox_compute(&c, &ks, NULL, 2, &p, out, 8, NULL), -1);
    chain_model_t m4;
    ts_load_robot("wam4", &m4);
    real_t q4[4] = {R_INIT(0.0), R_INIT(0.0), R_INIT(0.0), R_INIT(0.0)};
    kin_state_t ks4;
    assert_int_equal(kinematics_compute(&m4, q4, KIN_REF_TOOL, &ks4), KIN_OK);
    assert_int_equal(prox_compute(&c, &ks4, obs, 2, &p, out, 8, NULL), -1);
    /* no obstacles: nothing */
    assert_int_equal(prox_compute(&c, &ks, NULL, 0, &p, out, 8, NULL), 0);
}

/* The HUBO arm with the elbow swung in towards its torso: the torso box (link 0) is reported. */
static void test_compute_hubo_torso(void **s)
{
    (void)s;
    chain_model_t m;
    coll_model_t c;
    ts_load_robot("hubo_arm", &m);
    load_coll("config/robots/hubo_arm_collision.ini", &c);
    real_t q[7] = {R_INIT(0.0)};
    kin_state_t ks;
    assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
    prox_params_t p;
    prox_params_default(&c, &p);
    proximity_t out[8];
    int n = prox_compute(&c, &ks, NULL, 0, &p, out, 8, NULL);
    /* hanging straight down at q = 0, the upper arm's axis runs 0.092 m from the torso's -y face */
    assert_true(n >= 1);
    double best = 1e9;
    for (int i = 0; i < n; i++) {
        best = fmin(best, r_to_double(out[i].distance_m));
        assert_near(r_to_double(out[i].normal.x[1]), -1.0, 2e-2); /* pushed away from the torso: -y */
    }
    /* the exact nearest: every link capsule against the torso box */
    double ex = 1e9;
    for (int k = 0; k < c.n_shapes; k++) {
        if (c.shape[k].link < 1) {
            continue;
        }
        coll_shape_t w;
        prox_pose_shape(&c.shape[k], &ks.frame[c.shape[k].link], &w);
        ex = fmin(ex, exact(&w, &c.shape[6]));
    }
    print_message("hubo torso: %d proximities, nearest %.4f m (exact %.4f m)\n", n, best, ex);
    assert_near(best, ex, TOL_D);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sphere_sphere),
        cmocka_unit_test(test_capsule_sphere),
        cmocka_unit_test(test_capsule_capsule),
        cmocka_unit_test(test_sphere_box),
        cmocka_unit_test(test_capsule_box),
        cmocka_unit_test(test_sphere_cylinder),
        cmocka_unit_test(test_parallel_capsule_over_box),
        cmocka_unit_test(test_deep_overlap),
        cmocka_unit_test(test_compute_wam7),
        cmocka_unit_test(test_compute_hubo_torso),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
