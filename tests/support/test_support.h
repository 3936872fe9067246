/*
 * test_support.h - shared helpers for the CMocka suites: tolerances per scalar
 * build, near-equality asserts that print both numbers, a seeded RNG, and
 * loading the project's robot configs.
 */
#ifndef ARM_TEST_SUPPORT_H
#define ARM_TEST_SUPPORT_H

#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "scalar.h"
#include "scalar_conv.h"
#include "chain.h"

/* Pick a tolerance by the build's scalar type. */
#if defined(REAL_FIXED)
#define TOL(d, f, x) (x)
#elif defined(REAL_FLOAT)
#define TOL(d, f, x) (f)
#else
#define TOL(d, f, x) (d)
/**
 * Writes a copy of the file src with the first occurrence of from replaced by to into a new file
 * under /tmp (its name into path, at least 40 bytes), or fails the test. The caller unlinks it.
 */
void ts_write_variant(const char *src, const char *from, const char *to, char *path);

#endif

/** Fails the test (with both values and the expression) when |a - b| > tol. */
#define assert_near(a, b, tol) ts_assert_near((double)(a), (double)(b), (double)(tol), #a, #b, __FILE__, __LINE__)
void ts_assert_near(double a, double b, double tol, const char *ea, const char *eb, const char *file, int line);

/** Same, for real_t values. */
#define assert_real_near(a, b, tol) assert_near(r_to_double(a), r_to_double(b), tol)

/** Deterministic RNG (xorshift64*), seeded per test. */
typedef struct {
    uint64_t s;
} ts_rng_t;
void ts_rng_seed(ts_rng_t *r, uint64_t seed);
/** Uniform in [lo, hi). */
double ts_rng_uniform(ts_rng_t *r, double lo, double hi);

/** Load config/robots/<name>.ini (relative to the repo root) or fail the test. */
void ts_load_robot(const char *name, chain_model_t *m);

/** Uniform random configuration within the joint limits shrunk by margin_rad. */
void ts_random_q(ts_rng_t *r, const chain_model_t *m, double margin_rad, real_t *q);

/**
 * Writes a copy of the file src with the first occurrence of from replaced by to into a new file
 * under /tmp (its name into path, at least 40 bytes), or fails the test. The caller unlinks it.
 */
void ts_write_variant(const char *src, const char *from, const char *to, char *path);

#endif
