/*
 * test_collision_config.c - config/robots/<robot>_collision.ini and their loader
 * (firmware/config/collision_config.c): the shipped files load, belong to
 * their chains, and put every capsule end on the chain's DH skeleton (the
 * points the simulator's capsules join: o_{i-1}, o_{i-1} + d_i·z_{i-1}, o_i,
 * the tool point) at random configurations; every kind of bad input is an
 * error naming file, line, section and key; obstacle primitives convert.
 */
#include "test_support.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "collision_config.h"
#include "kinematics.h"

static void load(const char *path, coll_model_t *c)
{
    char err[512];
    if (collision_config_load(path, c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
}

static void test_files_load(void **s)
{
    (void)s;
    coll_model_t c;
    chain_model_t m, m4;
    char err[256];
    load("config/robots/wam7_collision.ini", &c);
    ts_load_robot("wam7", &m);
    ts_load_robot("wam4", &m4);
    assert_string_equal(c.robot, "wam7");
    assert_int_equal(c.n_shapes, 6);
    assert_near(c.influence_radius_m, 0.15, 0);
    assert_int_equal(c.shape[0].type, COLL_CAPSULE);
    assert_int_equal(c.shape[0].link, 3);
    assert_near(c.shape[0].radius_m, 0.05, 0);
    assert_int_equal(c.shape[5].type, COLL_SPHERE);
    assert_int_equal(collision_config_check(&c, &m, err, sizeof err), 0);
    assert_int_equal(collision_config_check(&c, &m4, err, sizeof err), -1);
    assert_non_null(strstr(err, "'wam7'"));
    load("config/robots/hubo_arm_collision.ini", &c);
    assert_int_equal(c.n_shapes, 7);
    assert_int_equal(c.shape[6].type, COLL_BOX);
    assert_int_equal(c.shape[6].link, 0);
    assert_near(c.shape[6].half_m[1], 0.15, 1e-15);
    ts_load_robot("hubo_arm", &m);
    assert_int_equal(collision_config_check(&c, &m, err, sizeof err), 0);
}

static double dist3(const double *a, const double *b)
{
    return sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
}

static void to_world(const frame_t *f, const double *p, double *w)
{
    for (int r = 0; r < 3; r++) {
        w[r] = r_to_double(f->p.x[r]);
        for (int c = 0; c < 3; c++) {
            w[r] += r_to_double(f->R.m[r][c]) * p[c];
        }
    }
}

static void skeleton_case(const char *robot, const char *file)
{
    coll_model_t c;
    chain_model_t m;
    load(file, &c);
    ts_load_robot(robot, &m);
    ts_rng_t rng;
    ts_rng_seed(&rng, 5);
    for (int t = 0; t < 20; t++) {
        real_t q[CHAIN_MAX_JOINTS];
        ts_random_q(&rng, &m, 0.05, q);
        kin_state_t ks;
        assert_int_equal(kinematics_compute(&m, q, KIN_REF_TOOL, &ks), KIN_OK);
        for (int k = 0; k < c.n_shapes; k++) {
            const coll_shape_t *sh = &c.shape[k];
            if (sh->link == 0) {
                continue;
            }
            const int i = sh->link;
            double cand[4][3];
            for (int r = 0; r < 3; r++) {
                double o = r_to_double(ks.frame[i - 1].p.x[r]), z = r_to_double(ks.frame[i - 1].R.m[r][2]);
                cand[0][r] = o;
                cand[1][r] = o + r_to_double(m.joint[i - 1].d_m) * z;
                cand[2][r] = r_to_double(ks.frame[i].p.x[r]);
                cand[3][r] = r_to_double(ks.tool.p.x[r]);
            }
            int nends = sh->type == COLL_SPHERE ? 1 : 2;
            for (int e = 0; e < nends; e++) {
                double w[3];
                to_world(&ks.frame[i], e == 0 ? sh->p0_m : sh->p1_m, w);
                double best = 1e9;
                for (int j = 0; j < 4; j++) {
                    best = fmin(best, dist3(w, cand[j]));
                }
                if (best > TOL(1e-9, 1e-5, 1e-4)) {
                    fail_msg("%s %s end %d is %.6f m off the skeleton", file, sh->name, e, best);
                }
            }
        }
    }
}

static void test_on_skeleton_wam7(void **s)
{
    (void)s;
    skeleton_case("wam7", "config/robots/wam7_collision.ini");
}

static void test_on_skeleton_hubo(void **s)
{
    (void)s;
    skeleton_case("hubo_arm", "config/robots/hubo_arm_collision.ini");
}

static const char *const GOOD = "[collision]\nrobot = wam7\nn_joints = 7\ninfluence_radius_m = 0.15\n"
                                "[shape1]\nlink = 3\ntype = capsule\np0_m = 0, 0.55, 0\np1_m = 0, 0, 0\nradius_m = 0.05\n"
                                "[shape2]\nlink = 7\ntype = box\ncenter_m = 0, 0, 0\nsize_m = 0.1, 0.1, 0.1\n";

/* GOOD with the first occurrence of from replaced by to must fail with a message containing want. */
static void expect_error(const char *from, const char *to, const char *want)
{
    char text[1024], err[512];
    const char *p = strstr(GOOD, from);
    assert_non_null(p);
    size_t pre = (size_t)(p - GOOD);
    snprintf(text, sizeof text, "%.*s%s%s", (int)pre, GOOD, to, p + strlen(from));
    coll_model_t c;
    if (collision_config_parse_string(text, "t.ini", &c, err, sizeof err) == 0) {
        fail_msg("accepted: %s -> %s", from, to);
    }
    if (strstr(err, want) == NULL) {
        fail_msg("error '%s' does not contain '%s'", err, want);
    }
}

static void test_errors(void **s)
{
    (void)s;
    char err[512];
    coll_model_t c;
    assert_int_equal(collision_config_parse_string(GOOD, "t.ini", &c, err, sizeof err), 0);
    assert_int_equal(c.n_shapes, 2);
    assert_near(c.shape[1].half_m[0], 0.05, 1e-15);
    expect_error("radius_m = 0.05", "radius_m = 0", "t.ini:10: [shape1] radius_m: '0' is not a number in (0, 1] m");
    expect_error("radius_m = 0.05", "radius_m = 1.5", "[shape1] radius_m");
    expect_error("radius_m = 0.05", "radius_m = 0.05 m", "[shape1] radius_m");
    expect_error("radius_m = 0.05", "radius_m = 0.05\nradius_m = 0.06", "[shape1] radius_m: given twice");
    expect_error("radius_m = 0.05", "radius = 0.05", "[shape1] radius: unknown key");
    expect_error("radius_m = 0.05\n", "", "[shape1] radius_m: missing (a capsule needs it)");
    expect_error("link = 7", "link = 8", "[shape2] link");
    expect_error("n_joints = 7", "n_joints = 5", "[shape2] link: 7 is beyond n_joints = 5");
    expect_error("type = box", "type = cone", "'cone' is not one of sphere, capsule, box, cylinder");
    expect_error("size_m = 0.1, 0.1, 0.1", "size_m = 0.1, 0.1, 0.1\nradius_m = 0.1", "[shape2] radius_m: does not belong to a box");
    expect_error("size_m = 0.1, 0.1, 0.1", "size_m = 0.1, -0.1, 0.1", "[shape2] size_m");
    expect_error("center_m = 0, 0, 0", "center_m = 0, 0, 6", "[shape2] center_m");
    expect_error("p1_m = 0, 0, 0", "p1_m = 0, 0.5499, 0", "[shape1] p1_m: the capsule's axis is 0.000100 m long");
    expect_error("[shape2]", "[shape3]", "[shape2] : missing (shapes are numbered 1..3 without gaps)");
    expect_error("[shape2]", "[shape17]", "unknown section");
    expect_error("[shape2]", "[links]", "[links] link: unknown section");
    expect_error("influence_radius_m = 0.15", "influence_radius_m = 2", "[collision] influence_radius_m");
    expect_error("influence_radius_m = 0.15\n", "", "[collision] influence_radius_m: missing");
    expect_error("robot = wam7\n", "", "[collision] robot: missing");
    expect_error("type = capsule\n", "", "[shape1] type: missing");
    assert_int_equal(collision_config_load("config/robots/no_such_collision.ini", &c, err, sizeof err), -1);
}

static void test_obstacle_make(void **s)
{
    (void)s;
    coll_shape_t o;
    double R[9], rpy[3] = {M_PI / 2, 0, 0}, xyz[3] = {0.5, 0.1, 0.2}, size[3] = {0.05, 0.4, 0};
    coll_rpy_to_R(rpy, R); /* roll 90 deg: the local z points along world -y */
    assert_int_equal(coll_obstacle_make(1, xyz, R, size, &o), 0);
    assert_int_equal(o.type, COLL_CYLINDER);
    assert_int_equal(o.link, -1);
    assert_near(o.radius_m, 0.05, 0);
    assert_near(o.p0_m[1], 0.1 + 0.2, 1e-12);
    assert_near(o.p1_m[1], 0.1 - 0.2, 1e-12);
    assert_near(o.p0_m[2], 0.2, 1e-12);
    double box[3] = {0.2, 0.4, 0.6};
    assert_int_equal(coll_obstacle_make(0, xyz, R, box, &o), 0);
    assert_int_equal(o.type, COLL_BOX);
    assert_near(o.half_m[2], 0.3, 1e-15);
    assert_near(o.R[7], 1.0, 1e-12);
    assert_int_equal(coll_obstacle_make(2, xyz, R, size, &o), 0);
    assert_int_equal(o.type, COLL_SPHERE);
    assert_int_equal(coll_obstacle_make(3, xyz, R, size, &o), -1);
    box[1] = -0.4;
    assert_int_equal(coll_obstacle_make(0, xyz, R, box, &o), -1);
    box[1] = NAN;
    assert_int_equal(coll_obstacle_make(0, xyz, R, box, &o), -1);
    size[0] = 0;
    assert_int_equal(coll_obstacle_make(2, xyz, R, size, &o), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_files_load),
        cmocka_unit_test(test_on_skeleton_wam7),
        cmocka_unit_test(test_on_skeleton_hubo),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_obstacle_make),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
