/*
 * test_scene.c - scene and simulator config files: the shipped ones load,
 * bad ones are refused with file, line, section and key.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "robot_config.h"
#include "scene.h"
#include "sim_config.h"
#include "test_support.h"
#include "world.h"

static const char *write_tmp(const char *text)
{
    static char path[64];
    snprintf(path, sizeof path, "/tmp/test_scene_%d.ini", (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

static void test_shipped_scenes_load(void **state)
{
    (void)state;
    static const char *const files[] = {"config/scenes/empty.ini", "config/scenes/wam_table_obstacle.ini",
                                        "config/scenes/hubo_debris.ini"};
    for (unsigned i = 0; i < sizeof files / sizeof files[0]; i++) {
        sim_scene_t s;
        char err[512];
        chain_model_t m;
        sim_config_t c;
        if (sim_scene_load(files[i], &s, err, sizeof err) != 0) {
            fail_msg("%s", err);
        }
        if (robot_config_load(s.robot_file, &m, err, sizeof err) != 0) {
            fail_msg("%s", err);
        }
        if (sim_config_load(s.sim_file, m.n_joints, &c, err, sizeof err) != 0) {
            fail_msg("%s", err);
        }
    }
    sim_scene_t s;
    char err[256];
    assert_int_equal(sim_scene_load("config/scenes/wam_table_obstacle.ini", &s, err, sizeof err), 0);
    assert_int_equal(s.n_objects, 4);
    assert_int_equal(s.object[2].shape, SIM_SHAPE_CYLINDER);
    assert_near(s.object[2].size_m[1], 0.5, 1e-12);
    assert_near(s.ground_z_m, -0.346, 1e-12);
    /* the pole's compliance (its comment derives it) */
    assert_int_equal(sim_scene_load("config/scenes/wam7_pole.ini", &s, err, sizeof err), 0);
    assert_int_equal(s.n_objects, 1);
    assert_near(s.object[0].contact_stiffness_n_m, 3.2e5, 1e-6);
    assert_near(s.object[0].contact_damping_ns_m, 340, 1e-9);
    assert_int_equal(sim_scene_load("config/scenes/wam_table_obstacle.ini", &s, err, sizeof err), 0);
    assert_near(s.object[2].contact_stiffness_n_m, 0, 0); /* none given: the sim config's ERP/CFM */
    assert_int_equal(sim_scene_load("config/scenes/hubo_debris.ini", &s, err, sizeof err), 0);
    assert_true(s.debris.enabled);
    assert_int_equal(s.debris.n_boxes, 30);
}

/* Each shipped scene builds a world that holds still under gravity feed-forward for 0.3 s. */
static void test_shipped_scenes_build(void **state)
{
    (void)state;
    static const char *const files[] = {"config/scenes/empty.ini", "config/scenes/wam_table_obstacle.ini",
                                        "config/scenes/hubo_debris.ini"};
    for (unsigned i = 0; i < sizeof files / sizeof files[0]; i++) {
        sim_scene_t *s = malloc(sizeof *s);
        char err[512];
        chain_model_t m;
        sim_config_t c;
        assert_non_null(s);
        assert_int_equal(sim_scene_load(files[i], s, err, sizeof err), 0);
        assert_int_equal(robot_config_load(s->robot_file, &m, err, sizeof err), 0);
        assert_int_equal(sim_config_load(s->sim_file, m.n_joints, &c, err, sizeof err), 0);
        sim_world_t *w = sim_world_create(&m, &c, err, sizeof err);
        assert_non_null(w);
        if (sim_world_load_scene(w, s, err, sizeof err) != 0) {
            fail_msg("%s: %s", files[i], err);
        }
        double q0[SIM_MAX_JOINTS], q[SIM_MAX_JOINTS], g[SIM_MAX_JOINTS];
        sim_world_get_state(w, q0, NULL);
        for (int k = 0; k < 300; k++) {
            sim_world_gravity(w, g);
            sim_world_set_torque(w, g);
            assert_int_equal(sim_world_step(w, 0.001), 0);
        }
        sim_world_get_state(w, q, NULL);
        for (int j = 0; j < sim_world_n_joints(w); j++) {
            assert_near(q[j], q0[j], 0.01); /* nothing knocks the robot about */
        }
        assert_true(sim_world_max_object_speed(w) < 0.01);
        sim_world_destroy(w);
        free(s);
    }
}

typedef struct {
    const char *text;
    const char *expect; /* substring of the error, after the file name */
} bad_case_t;

static void test_bad_scenes_refused(void **state)
{
    (void)state;
    static const bad_case_t cases[] = {
        {"[scene]\nrobot = x.ini\n[box1]\nsize_m = 1, 1\nxyz_m = 0, 0, 0\n", ":4: [box1] size_m:"},
        {"[scene]\nrobot = x.ini\n[box1]\nsize_m = 1, 1, 1\ncolour = red\n", ":5: [box1] colour: unknown key"},
        {"[scene]\nrobot = x.ini\n[table]\nsize_m = 1, 1, 1\n", ":4: [table] size_m: unknown section"},
        {"[scene]\nrobot = x.ini\n[sphere2]\nradius_m = -1\nxyz_m = 0, 0, 0\n", ":4: [sphere2] radius_m: must be > 0"},
        {"[scene]\nrobot = x.ini\nground_z_m = 0.1 m\n", ":3: [scene] ground_z_m:"},
        {"[scene]\nrobot = x.ini\n[box1]\nsize_m = 1, 1, 1\nmass_kg = -2\nxyz_m = 0,0,0\n", ":5: [box1] mass_kg"},
        {"[scene]\nrobot = x.ini\n[debris]\nn_boxes = 500\n", ":4: [debris] n_boxes"},
        {"[scene]\nrobot = x.ini\n[box1]\nsize_m = 1, 1, 1\n", "[box1] xyz_m: missing"},
        {"[scene]\nground = true\n", "[scene] robot: missing"},
        {"[scene]\nrobot = x.ini\nthis is not ini\n", ":3: syntax error"},
        {"[scene]\nrobot = x.ini\n[cylinder1]\nradius_m = 0.05\nlength_m = 1\nxyz_m = 0,0,0\ncontact_stiffness_n_m = 0\n",
         ":7: [cylinder1] contact_stiffness_n_m: must be > 0"},
        {"[scene]\nrobot = x.ini\n[box1]\nsize_m = 1, 1, 1\nxyz_m = 0,0,0\ncontact_damping_ns_m = -1\n",
         ":6: [box1] contact_damping_ns_m: must be >= 0"},
        {"[scene]\nrobot = x.ini\n[box1]\nsize_m = 1, 1, 1\nxyz_m = 0,0,0\ncontact_damping_ns_m = 10\n",
         "[box1] contact_damping_ns_m: needs contact_stiffness_n_m"},
    };
    for (unsigned i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const char *p = write_tmp(cases[i].text);
        sim_scene_t s;
        char err[512];
        assert_int_equal(sim_scene_load(p, &s, err, sizeof err), -1);
        if (strncmp(err, p, strlen(p)) != 0 || !strstr(err, cases[i].expect)) {
            fail_msg("case %u: '%s' lacks '%s'", i, err, cases[i].expect);
        }
        unlink(p);
    }
    sim_scene_t s;
    char err[256];
    assert_int_equal(sim_scene_load("config/scenes/no_such_scene.ini", &s, err, sizeof err), -1);
    assert_non_null(strstr(err, "cannot open"));
}

static void test_bad_sim_configs_refused(void **state)
{
    (void)state;
    static const bad_case_t cases[] = {
        {"[sim]\ndt_s = 0.002\n", ":2: [sim] dt_s: '0.002' must be in (0, 0.001] s"},
        {"[sim]\nsubsteps = 4\n", ":2: [sim] substeps: unknown key"},
        {"[sim8]\ncoulomb_nm = 1\n", ":2: [sim8] coulomb_nm: unknown section"},
        {"[sim2]\ncoulomb_nm = -1\n", ":2: [sim2] coulomb_nm:"},
        {"[sim2]\nstiffness = 1\n", ":2: [sim2] stiffness: unknown key"},
        {"[pelvis]\nenabled = maybe\n", ":2: [pelvis] enabled:"},
        {"[pelvis]\nenabled = 1\nz_min_m = 0.9\n", "[pelvis] limits"},
        {"[legs]\nn = 2\n", ":2: [legs] n: unknown section"},
    };
    for (unsigned i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const char *p = write_tmp(cases[i].text);
        sim_config_t c;
        char err[512];
        assert_int_equal(sim_config_load(p, 7, &c, err, sizeof err), -1);
        if (strncmp(err, p, strlen(p)) != 0 || !strstr(err, cases[i].expect)) {
            fail_msg("case %u: '%s' lacks '%s'", i, err, cases[i].expect);
        }
        unlink(p);
    }
    /* a joint section beyond the robot's joints */
    const char *p = write_tmp("[sim1]\ncoulomb_nm = 1\n[sim5]\ncoulomb_nm = 1\n");
    sim_config_t c;
    char err[512];
    assert_int_equal(sim_config_load(p, 4, &c, err, sizeof err), -1);
    assert_non_null(strstr(err, ":4: [sim5] coulomb_nm: the robot has only 4 joints"));
    unlink(p);
}

/* The robot files the simulator builds from are refused the same way (robot_config's loader). */
static void test_bad_robot_file_refused(void **state)
{
    (void)state;
    const char *p = write_tmp("[robot]\nname = x\nn_joints = 1\ngravity_m_s2 = 0, 0, -9.805\n"
                              "wrist_center_frame = 0\n[joint1]\nmass_kg = heavy\n");
    chain_model_t m;
    char err[512];
    assert_int_equal(robot_config_load(p, &m, err, sizeof err), -1);
    assert_non_null(strstr(err, ":7: [joint1] mass_kg"));
    unlink(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shipped_scenes_load),
        cmocka_unit_test(test_shipped_scenes_build),
        cmocka_unit_test(test_bad_scenes_refused),
        cmocka_unit_test(test_bad_sim_configs_refused),
        cmocka_unit_test(test_bad_robot_file_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
