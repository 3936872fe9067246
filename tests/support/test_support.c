#include "test_support.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "robot_config.h"

void ts_assert_near(double a, double b, double tol, const char *ea, const char *eb, const char *file, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_error("%s:%d: %s = %.12g, %s = %.12g, |diff| = %.3g > tol %.3g\n", file, line, ea, a, eb, b, fabs(a - b),
                    tol);
        _fail(file, line);
    }
}

void ts_rng_seed(ts_rng_t *r, uint64_t seed) { r->s = seed ? seed * 0x9E3779B97F4A7C15ull : 0x2545F4914F6CDD1Dull; }

static uint64_t ts_rng_next(ts_rng_t *r)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    return r->s * 0x2545F4914F6CDD1Dull;
}

double ts_rng_uniform(ts_rng_t *r, double lo, double hi)
{
    double u = (double)(ts_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * u;
}

void ts_load_robot(const char *name, chain_model_t *m)
{
    char path[256];
    char err[256];
    snprintf(path, sizeof path, "config/robots/%s.ini", name);
    if (robot_config_load(path, m, err, sizeof err) != 0) {
        print_error("cannot load %s: %s\n", path, err);
        fail();
    }
}

void ts_random_q(ts_rng_t *r, const chain_model_t *m, double margin_rad, real_t *q)
{
    for (int i = 0; i < m->n_joints; i++) {
        double lo = r_to_double(m->joint[i].q_min_rad) + margin_rad;
        double hi = r_to_double(m->joint[i].q_max_rad) - margin_rad;
        q[i] = r_from_double(ts_rng_uniform(r, lo, hi));
    }
}

void ts_write_variant(const char *src, const char *from, const char *to, char *path)
{
    static char text[65536];
    FILE *in = fopen(src, "r");
    if (in == NULL) {
        fail_msg("cannot open %s", src);
    }
    size_t n = fread(text, 1, sizeof text - 1, in);
    fclose(in);
    text[n] = '\0';
    const char *p = strstr(text, from);
    if (p == NULL) {
        fail_msg("%s has no '%s'", src, from);
    }
    strcpy(path, "/tmp/ts_variant_XXXXXX");
    int fd = mkstemp(path);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (f == NULL) {
        fail_msg("cannot create a file under /tmp");
    }
    fprintf(f, "%.*s%s%s", (int)(p - text), text, to, p + strlen(from));
    fclose(f);
}
