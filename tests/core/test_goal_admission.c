/* tests/core/test_goal_admission.c - the resumable goal admission (firmware/core/goal_admission.c):
 * the verdict does not depend on how the work is sliced, a slice never spends more than its budget
 * (a limit sample at most ADMISSION_LIMIT_ITERATIONS − 1 over), the work is bounded, a point beyond
 * the arm is found with the right point, and the limit phase names the joint that would hit its
 * limit. 7-DOF WAM, every scalar build. */
#include "test_support.h"

#include <string.h>

#include "goal_admission.h"
#include "kinematics.h"

static chain_model_t wam;
static real_t q0[CHAIN_MAX_JOINTS];

static void setup(void)
{
    ts_load_robot("wam7", &wam);
    static const double q[7] = {0, 0.1, 0, 1.7, -0.1, 0.35, 0};
    for (int i = 0; i < 7; i++) {
        q0[i] = r_from_double(q[i]);
    }
}

static vec3_t tool_of(const real_t *q)
{
    frame_t t;
    assert_int_equal(kinematics_fk(&wam, q, &t), KIN_OK);
    return t.p;
}

/* Runs a reach admission with the given budget per slice; returns the verdict, the slices it took and
 * the largest work of one slice. */
static admission_status_t run_reach(vec3_t p1, uint32_t budget, int *slices, uint32_t *max_slice, uint32_t *work)
{
    goal_admission_t ad;
    admission_reach_begin(&ad, &wam, q0, tool_of(q0), p1, R(0.02), R(1e-4));
    *slices = 0;
    *max_slice = 0;
    admission_status_t st;
    do {
        uint32_t before = ad.work;
        st = admission_step(&ad, &wam, NULL, budget);
        uint32_t used = ad.work - before;
        *max_slice = used > *max_slice ? used : *max_slice;
        (*slices)++;
        assert_true(*slices < 2000000);
    } while (st == ADM_PENDING);
    *work = ad.work;
    return st;
}

static void test_reach_slicing_invariant(void **state)
{
    (void)state;
    setup();
    vec3_t p = tool_of(q0);
    vec3_t inside = vec3_add(p, vec3_make(R(0.0), R(0.2), R(-0.15)));
    int s1, s2;
    uint32_t m1, m2, w1, w2;
    admission_status_t a = run_reach(inside, UINT32_MAX, &s1, &m1, &w1);
    admission_status_t b = run_reach(inside, 7, &s2, &m2, &w2);
    assert_int_equal(a, ADM_OK);
    assert_int_equal(b, ADM_OK);
    assert_int_equal(w1, w2); /* the same iterations, only cut into slices */
    assert_int_equal(s1, 1);
    assert_true(s2 >= (int)(w2 / 7));
    assert_true(m2 <= 7);
    assert_true(w1 <= ADMISSION_WORK_MAX);
}

static void test_reach_finds_the_point_out_of_reach(void **state)
{
    (void)state;
    setup();
    /* a line from the tool straight up to 1.6 m above the shoulder: the WAM reaches ~1 m */
    vec3_t p1 = vec3_make(R(0.0), R(0.0), R(1.95));
    int s;
    uint32_t m, w;
    goal_admission_t ad;
    admission_reach_begin(&ad, &wam, q0, tool_of(q0), p1, R(0.02), R(1e-4));
    admission_status_t st;
    do {
        st = admission_step(&ad, &wam, NULL, 50);
    } while (st == ADM_PENDING);
    assert_int_equal(st, ADM_OUT_OF_REACH);
    /* the failing point lies on the line, beyond what the arm can reach from the shoulder */
    real_t dz = r_sub(ad.fail_point.x[2], wam.base.p.x[2]);
    double r = r_to_double(vec3_norm(vec3_make(ad.fail_point.x[0], ad.fail_point.x[1], dz)));
    assert_true(r > 0.85);
    assert_true(ad.work <= ADMISSION_WORK_MAX);
    (void)run_reach(p1, 13, &s, &m, &w);
    assert_true(m <= 13);
}

static void test_bad_input(void **state)
{
    (void)state;
    setup();
    goal_admission_t ad;
    vec3_t p = tool_of(q0);
    /* a line longer than ADMISSION_MAX_STEPS steps is the caller's to refuse */
    admission_reach_begin(&ad, &wam, q0, p, vec3_add(p, vec3_make(R(20.0), R(0), R(0))), R(0.02), R(1e-4));
    assert_int_equal(admission_step(&ad, &wam, NULL, 10), ADM_BAD_INPUT);
    admission_reach_begin(&ad, &wam, q0, p, p, R(0), R(1e-4));
    assert_int_equal(admission_step(&ad, &wam, NULL, 10), ADM_BAD_INPUT);
    admission_limits_begin(&ad, &wam, q0, 9, 6, R(0.02), 10);
    assert_int_equal(admission_step(&ad, &wam, NULL, 10), ADM_BAD_INPUT);
}

/* The limit phase: a line whose joint path with joint 3 held drives a joint past its band is
 * refused, naming that joint; with a band wide enough the same line passes. */
static void test_limit_phase(void **state)
{
    (void)state;
    setup();
    frame_t from;
    assert_int_equal(kinematics_fk(&wam, q0, &from), KIN_OK);
    frame_t to = from;
    to.p = vec3_add(from.p, vec3_make(R(0.0), R(0.25), R(0.0)));
    traj_t tr;
    assert_int_equal(traj_line(&tr, &from, &to, R(0.2), R(2.0), R(1.0), R(4.0), false), TRAJ_OK);
    /* which joints move, and how far: a huge margin (more than half the range) puts every moving
     * joint outside its band at once */
    goal_admission_t ad;
    memset(&ad, 0, sizeof ad);
    admission_limits_begin(&ad, &wam, q0, 3, 6, R(0.02), 50);
    admission_status_t st;
    do {
        st = admission_step(&ad, &wam, &tr, 25);
    } while (st == ADM_PENDING);
    assert_int_equal(st, ADM_OK);
    uint32_t w_ok = ad.work;
    assert_true(w_ok <= 50u * ADMISSION_LIMIT_ITERATIONS);
    /* joint 1 must turn to move the tool sideways: shrink its band to its start value */
    chain_model_t tight = wam;
    tight.joint[0].q_min_rad = r_sub(q0[0], R(0.03));
    tight.joint[0].q_max_rad = r_add(q0[0], R(0.03));
    memset(&ad, 0, sizeof ad);
    admission_limits_begin(&ad, &tight, q0, 3, 6, R(0.02), 50);
    do {
        st = admission_step(&ad, &tight, &tr, 25);
    } while (st == ADM_PENDING);
    assert_int_equal(st, ADM_LIMIT);
    assert_int_equal(ad.fail_joint, 1);
    assert_true(ad.fail_upper); /* +y from x > 0 turns joint 1 positive */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reach_slicing_invariant),
        cmocka_unit_test(test_reach_finds_the_point_out_of_reach),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_limit_phase),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
