/*
 * test_debris.c - the seeded debris generator (same seed, same boxes;
 * inside the region; stacked) and the humanoid's debris scene: the boxes
 * settle to rest, the pelvis carries the upper body's weight.
 */
#include <stdlib.h>
#include <string.h>

#include "debris.h"
#include "robot_config.h"
#include "scene.h"
#include "sim_config.h"
#include "test_support.h"
#include "world.h"

static void test_generator_deterministic_and_bounded(void **state)
{
    (void)state;
    sim_debris_params_t d;
    sim_debris_defaults(&d);
    d.seed = 42;
    sim_object_t a[SIM_MAX_OBJECTS], b[SIM_MAX_OBJECTS], c[SIM_MAX_OBJECTS];
    assert_int_equal(sim_debris_generate(&d, a, SIM_MAX_OBJECTS), 30);
    assert_int_equal(sim_debris_generate(&d, b, SIM_MAX_OBJECTS), 30);
    assert_memory_equal(a, b, sizeof(sim_object_t) * 30);
    d.seed = 43;
    assert_int_equal(sim_debris_generate(&d, c, SIM_MAX_OBJECTS), 30);
    assert_true(memcmp(a, c, sizeof(sim_object_t) * 30) != 0);
    int stacked = 0;
    for (int i = 0; i < 30; i++) {
        assert_true(a[i].xyz_m[0] >= d.region_min_m[0] && a[i].xyz_m[0] <= d.region_max_m[0]);
        assert_true(a[i].xyz_m[1] >= d.region_min_m[1] && a[i].xyz_m[1] <= d.region_max_m[1]);
        for (int k = 0; k < 3; k++) {
            assert_true(a[i].size_m[k] >= d.size_min_m && a[i].size_m[k] <= d.size_max_m);
        }
        assert_true(a[i].xyz_m[2] - 0.5 * a[i].size_m[2] >= d.base_z_m);
        assert_near(a[i].mass_kg, d.density_kg_m3 * a[i].size_m[0] * a[i].size_m[1] * a[i].size_m[2], 1e-12);
        stacked += a[i].xyz_m[2] - 0.5 * a[i].size_m[2] > d.base_z_m + 0.01;
    }
    assert_true(stacked >= 5); /* 30 boxes on 0.3 x 0.6 m do pile up */
    d.n_boxes = 65;
    assert_int_equal(sim_debris_generate(&d, a, SIM_MAX_OBJECTS), -1);
}

static sim_world_t *hubo_world(const char *scene_path, chain_model_t *m, sim_scene_t *s)
{
    char err[512];
    sim_config_t c;
    if (sim_scene_load(scene_path, s, err, sizeof err) != 0 || robot_config_load(s->robot_file, m, err, sizeof err) != 0 ||
        sim_config_load(s->sim_file, m->n_joints, &c, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    sim_world_t *w = sim_world_create(m, &c, err, sizeof err);
    if (!w) {
        fail_msg("%s", err);
    }
    return w;
}

/* The 30 boxes come to rest on the table, and stay there while the braked robot stands by. */
static void test_hubo_debris_settles(void **state)
{
    (void)state;
    chain_model_t m;
    sim_scene_t *s = malloc(sizeof *s);
    assert_non_null(s);
    sim_world_t *w = hubo_world("config/scenes/hubo_debris.ini", &m, s);
    char err[512];
    if (sim_world_load_scene(w, s, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_int_equal(sim_world_n_objects(w), 31);
    assert_true(sim_world_max_object_speed(w) < s->debris.settle_v_max_m_s);
    assert_near(sim_world_time(w), 0, 0);
    int n = sim_world_n_joints(w);
    assert_int_equal(n, 11);
    for (int j = 0; j < n; j++) {
        sim_world_set_brake(w, j, 1e4);
    }
    assert_int_equal(sim_world_step(w, 0.2), 0);
    assert_true(sim_world_max_object_speed(w) < s->debris.settle_v_max_m_s);
    sim_snapshot_t *snap = malloc(sizeof *snap);
    assert_non_null(snap);
    sim_world_snapshot(w, snap);
    for (int i = 1; i < snap->n_objects; i++) {
        if (!(snap->object_p_m[i][2] > 0.55)) { /* on the table, none fell off to the floor */
            fail_msg("object %d at %.3f %.3f %.3f", i, snap->object_p_m[i][0], snap->object_p_m[i][1], snap->object_p_m[i][2]);
        }
    }
    free(snap);
    free(s);
    sim_world_destroy(w);
}

/* Pelvis: braked, the height slider carries the whole upper body, the lateral ones nothing. */
static void test_hubo_pelvis_carries_weight(void **state)
{
    (void)state;
    chain_model_t m;
    sim_scene_t *s = malloc(sizeof *s);
    assert_non_null(s);
    sim_world_t *w = hubo_world("config/scenes/hubo_debris.ini", &m, s);
    char err[256];
    sim_config_t c;
    assert_int_equal(sim_config_load(s->sim_file, m.n_joints, &c, err, sizeof err), 0);
    int n = sim_world_n_joints(w), na = m.n_joints;
    double zero[SIM_MAX_JOINTS] = {0}, tau[SIM_MAX_JOINTS], G[SIM_MAX_JOINTS], q[SIM_MAX_JOINTS];
    for (int j = 0; j < n; j++) {
        sim_world_set_brake(w, j, 1e4);
    }
    sim_world_set_torque(w, zero);
    assert_int_equal(sim_world_step(w, 0.05), 0);
    sim_world_tau_measured(w, tau);
    sim_world_gravity(w, G);
    double mass = c.pelvis.pelvis_mass_kg + c.pelvis.torso_mass_kg;
    for (int i = 0; i < na; i++) {
        mass += r_to_double(m.joint[i].mass_kg);
    }
    double g = -r_to_double(m.gravity_m_s2.x[2]);
    assert_near(tau[na + SIM_PELVIS_Z], mass * g, 0.01 * mass * g);
    assert_near(G[na + SIM_PELVIS_Z], mass * g, 1e-9 * mass * g);
    assert_near(tau[na + SIM_PELVIS_X], 0, 0.01);
    assert_near(tau[na + SIM_PELVIS_Y], 0, 0.01);
    /* released and commanded: the pelvis lowers 10 cm under a PD on its height */
    for (int j = 0; j < n; j++) {
        sim_world_set_brake(w, j, j < na ? 1e4 : 0);
    }
    sim_world_get_state(w, q, NULL);
    double z0 = q[na + SIM_PELVIS_Z];
    for (int k = 0; k < 1000; k++) {
        double qs[SIM_MAX_JOINTS], qd[SIM_MAX_JOINTS];
        sim_world_get_state(w, qs, qd);
        sim_world_gravity(w, G);
        for (int j = 0; j < n; j++) {
            tau[j] = j < na ? 0 : G[j] + 4000.0 * (q[j] - qs[j]) - 800.0 * qd[j];
        }
        tau[na + SIM_PELVIS_Z] = G[na + SIM_PELVIS_Z] + 4000.0 * (z0 - 0.1 - qs[na + SIM_PELVIS_Z]) -
                                 800.0 * qd[na + SIM_PELVIS_Z];
        sim_world_set_torque(w, tau);
        assert_int_equal(sim_world_step(w, 0.002), 0);
    }
    sim_world_get_state(w, q, NULL);
    assert_near(q[na + SIM_PELVIS_Z], z0 - 0.1, 0.005);
    free(s);
    sim_world_destroy(w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_generator_deterministic_and_bounded),
        cmocka_unit_test(test_hubo_debris_settles),
        cmocka_unit_test(test_hubo_pelvis_carries_weight),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
