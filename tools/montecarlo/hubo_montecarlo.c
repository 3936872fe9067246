/*
 * hubo_montecarlo - the Monte Carlo study of the four upper arm joints
 * (Jeong & Lee 2022) that yields the geometric constraint of the pelvis
 * optimisation (firmware/core/pelvis_opt.h).
 *
 * Samples RSP, RSR, RSY, REB uniformly within their joint limits (the wrist
 * joints at 0: they do not enter J_C), evaluates the upper-block measure
 * m = sqrt(det(J_C·J_Cᵀ)) (m³; J_C from jacobian_decoupled.h) and the
 * shoulder–wrist distance r, and histograms (r, m). For each r-bin the
 * percentile P of m is taken (the better part of the self-motion manifold at
 * that distance: self-motion keeps r and moves the rest); the constraint is
 * the shell [r_min, r_max] of contiguous bins around the peak whose
 * percentile stays >= ε. It also checks the wrist directions reached inside
 * the shell with m >= ε (azimuth x elevation cells of 10°), to decide whether
 * an angular bound is needed.
 *
 * Usage:
 *   hubo_montecarlo [--robot F] [--samples N] [--seed S] [--epsilon E]
 *                   [--percentile P] [--bin-width W] [--out F] [--hist F]
 * Writes the constraint INI (--out, default config/robots/hubo_constraint.ini)
 * and, with --hist, the histogram CSV the plot script reads. Deterministic for
 * a seed. A progress bar with rate and ETA goes to stderr when it is a tty.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "jacobian_decoupled.h"
#include "kinematics.h"
#include "robot_config.h"
#include "scalar_conv.h"

#define M_BINS 400        /* measure histogram bins */
#define M_RANGE 0.1       /* m³: the measure's range (peak ~0.077 for DRC-HUBO+) */
#define MAX_R_BINS 1000
#define AZ_CELLS 36
#define EL_CELLS 18
#define MIN_BIN_COUNT 50  /* a bin with fewer samples is not evidence of anything */

typedef struct {
    uint64_t s;
} rng_t;

/* splitmix64: one 64-bit state, good enough and the same on every host. */
static uint64_t rng_next(rng_t *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static double rng_uniform(rng_t *r, double lo, double hi)
{
    return lo + (hi - lo) * ((double)(rng_next(r) >> 11) * (1.0 / 9007199254740992.0));
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void progress(long done, long total, double t0)
{
    double el = now_s() - t0;
    double rate = el > 0 ? (double)done / el : 0;
    double eta = rate > 0 ? (double)(total - done) / rate : 0;
    int w = 40, fill = (int)((double)w * (double)done / (double)total);
    char bar[64];
    for (int i = 0; i < w; i++) {
        bar[i] = i < fill ? '#' : '.';
    }
    bar[w] = 0;
    fprintf(stderr, "\r[%s] %5.1f%% %ld/%ld  %.2f Msamples/s  ETA %.1f s ", bar, 100.0 * (double)done / (double)total,
            done, total, rate / 1e6, eta);
    fflush(stderr);
}

static void usage(void)
{
    fprintf(stderr, "usage: hubo_montecarlo [--robot F] [--samples N] [--seed S] [--epsilon E_m3] [--percentile P]\n"
                    "                       [--bin-width W_m] [--out F.ini] [--hist F.csv]\n");
}

/* Percentile p (0..100) of the measure in r-bin b, from its histogram (bin centre, m³). */
static double bin_percentile(const uint32_t *h, long count, double p)
{
    if (count == 0) {
        return 0;
    }
    double want = p / 100.0 * (double)count;
    long acc = 0;
    for (int k = 0; k < M_BINS; k++) {
        acc += h[k];
        if ((double)acc >= want) {
            return (k + 0.5) * M_RANGE / M_BINS;
        }
    }
    return M_RANGE;
}

int main(int argc, char **argv)
{
    const char *robot = "config/robots/hubo_arm.ini";
    const char *out = "config/robots/hubo_constraint.ini";
    const char *hist = NULL;
    long samples = 1000000;
    unsigned long long seed = 1;
    double eps = 0.02, pct = 90.0, bw = 0.0025;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (v == NULL) {
            usage();
            return 2;
        }
        char *end = NULL;
        if (strcmp(a, "--robot") == 0) {
            robot = v;
        } else if (strcmp(a, "--out") == 0) {
            out = v;
        } else if (strcmp(a, "--hist") == 0) {
            hist = v;
        } else if (strcmp(a, "--samples") == 0) {
            samples = strtol(v, &end, 10);
        } else if (strcmp(a, "--seed") == 0) {
            seed = strtoull(v, &end, 10);
        } else if (strcmp(a, "--epsilon") == 0) {
            eps = strtod(v, &end);
        } else if (strcmp(a, "--percentile") == 0) {
            pct = strtod(v, &end);
        } else if (strcmp(a, "--bin-width") == 0) {
            bw = strtod(v, &end);
        } else {
            usage();
            return 2;
        }
        if (end != NULL && *end != 0) {
            fprintf(stderr, "hubo_montecarlo: %s: '%s' is not a number\n", a, v);
            return 2;
        }
        i++;
    }
    if (samples < 1000 || samples > 100000000 || !(eps > 0 && eps < M_RANGE) || !(pct > 0 && pct < 100) ||
        !(bw >= 0.0005 && bw <= 0.05)) {
        fprintf(stderr, "hubo_montecarlo: need 1000 <= samples <= 1e8, 0 < epsilon < %g, 0 < percentile < 100, "
                        "0.0005 <= bin-width <= 0.05\n", M_RANGE);
        return 2;
    }
    chain_model_t m;
    char err[512];
    if (robot_config_load(robot, &m, err, sizeof err) != 0) {
        fprintf(stderr, "hubo_montecarlo: %s\n", err);
        return 1;
    }
    if (m.n_joints != 7 || m.wrist_center_frame == 0) {
        fprintf(stderr, "hubo_montecarlo: %s: need a 7-joint arm with a spherical wrist\n", robot);
        return 1;
    }

    /* r-bins up to the largest possible shoulder–wrist distance: |upper| + |forearm| bounds it */
    double r_bound = 1.5;
    int nb = (int)ceil(r_bound / bw);
    if (nb > MAX_R_BINS) {
        nb = MAX_R_BINS;
        r_bound = nb * bw;
    }
    uint32_t(*h)[M_BINS] = calloc((size_t)nb, sizeof *h);
    long *count = calloc((size_t)nb, sizeof *count);
    if (h == NULL || count == NULL) {
        fprintf(stderr, "hubo_montecarlo: out of memory\n");
        return 1;
    }
    double r_lo_seen = 1e9, r_hi_seen = 0, m_peak = 0;
    /* keep the wrist direction and the measure of every sample cheaply: cells per r-bin would be
     * large, so the direction check is done in a second pass over the same seeded stream */
    rng_t rng = {seed};
    real_t q[7] = {R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO, R_ZERO};
    int tty = isatty(STDERR_FILENO);
    double t0 = now_s();
    for (int pass = 0; pass < 2; pass++) {
        rng.s = seed;
        static uint32_t dir[AZ_CELLS][EL_CELLS];
        double shell_lo = 0, shell_hi = 0;
        if (pass == 1) {
            /* bounds from the histogram: contiguous bins around the peak of the percentile */
            int peak = -1;
            double best = -1;
            for (int b = 0; b < nb; b++) {
                double v = count[b] >= MIN_BIN_COUNT ? bin_percentile(h[b], count[b], pct) : 0;
                if (v > best) {
                    best = v;
                    peak = b;
                }
            }
            int lo = peak, hi = peak;
            while (lo > 0 && count[lo - 1] >= MIN_BIN_COUNT && bin_percentile(h[lo - 1], count[lo - 1], pct) >= eps) {
                lo--;
            }
            while (hi + 1 < nb && count[hi + 1] >= MIN_BIN_COUNT &&
                   bin_percentile(h[hi + 1], count[hi + 1], pct) >= eps) {
                hi++;
            }
            if (best < eps) {
                fprintf(stderr, "hubo_montecarlo: no distance keeps the %g%% percentile >= %g m^3\n", pct, eps);
                return 1;
            }
            shell_lo = lo * bw;
            shell_hi = (hi + 1) * bw;
            if (shell_hi > r_hi_seen) {
                shell_hi = r_hi_seen;
            }
            memset(dir, 0, sizeof dir);
            long in_shell = 0;
            for (long s = 0; s < samples; s++) {
                for (int j = 0; j < 4; j++) {
                    q[j] = r_from_double(rng_uniform(&rng, r_to_double(m.joint[j].q_min_rad),
                                                     r_to_double(m.joint[j].q_max_rad)));
                }
                kin_state_t ks;
                jacd_t d;
                if (kinematics_compute(&m, q, KIN_REF_WRIST, &ks) != KIN_OK || jacobian_decouple(&ks, &d) != JACD_OK) {
                    fprintf(stderr, "hubo_montecarlo: kinematics failed\n");
                    return 1;
                }
                vec3_t w = vec3_sub(ks.wrist_center, ks.frame[0].p);
                double r = r_to_double(vec3_norm(w));
                double mu = sqrt(fmax(0.0, r_to_double(jacobian_det_jc(&d))));
                if (r < shell_lo || r > shell_hi || mu < eps) {
                    continue;
                }
                in_shell++;
                double az = atan2(r_to_double(w.x[1]), r_to_double(w.x[0]));
                double el = asin(fmax(-1.0, fmin(1.0, r_to_double(w.x[2]) / r)));
                int ia = (int)floor((az + M_PI) / (2 * M_PI) * AZ_CELLS);
                int ie = (int)floor((el + M_PI / 2) / M_PI * EL_CELLS);
                ia = ia < 0 ? 0 : (ia >= AZ_CELLS ? AZ_CELLS - 1 : ia);
                ie = ie < 0 ? 0 : (ie >= EL_CELLS ? EL_CELLS - 1 : ie);
                dir[ia][ie]++;
                if (tty && (s & 0x3fff) == 0) {
                    progress(samples + s, 2 * samples, t0);
                }
            }
            int covered = 0;
            for (int a = 0; a < AZ_CELLS; a++) {
                for (int e = 0; e < EL_CELLS; e++) {
                    covered += dir[a][e] > 0;
                }
            }
            if (tty) {
                progress(2 * samples, 2 * samples, t0);
                fputc('\n', stderr);
            }
            FILE *f = fopen(out, "w");
            if (f == NULL) {
                fprintf(stderr, "hubo_montecarlo: cannot write %s\n", out);
                return 1;
            }
            fprintf(f, "# Geometric constraint of the pelvis optimisation (firmware/core/pelvis_opt.h), written by\n"
                       "# tools/montecarlo/hubo_montecarlo (make montecarlo) from %s: Monte Carlo over the\n"
                       "# four upper joints RSP, RSR, RSY, REB uniform within their joint limits (Jeong & Lee 2022).\n"
                       "# measure = sqrt(det(J_C*J_C^T)) of the 3x4 upper block of J_W (m^3); per r-bin the\n"
                       "# percentile_pct of it; the shell is the contiguous run of bins around the peak whose\n"
                       "# percentile stays >= epsilon_m3. Do not edit by hand: rerun the tool (docs/humanoid.md).\n\n",
                    robot);
            fprintf(f, "[constraint]\n");
            fprintf(f, "r_min_m = %.4f            ; inner radius of the shell of shoulder-wrist distances\n", shell_lo);
            fprintf(f, "r_max_m = %.4f            ; outer radius (the stretch singularity is at r_stretch_max_m)\n\n",
                    shell_hi);
            fprintf(f, "[montecarlo]\n");
            fprintf(f, "samples = %ld\n", samples);
            fprintf(f, "seed = %llu\n", seed);
            fprintf(f, "epsilon_m3 = %g           ; least upper-block measure inside the shell\n", eps);
            fprintf(f, "percentile_pct = %g       ; of the measure within each distance bin\n", pct);
            fprintf(f, "bin_width_m = %g\n", bw);
            fprintf(f, "min_bin_count = %d        ; bins with fewer samples end the shell\n", MIN_BIN_COUNT);
            fprintf(f, "r_stretch_min_m = %.4f    ; least shoulder-wrist distance sampled (REB at its lower limit)\n",
                    r_lo_seen);
            fprintf(f, "r_stretch_max_m = %.4f    ; largest sampled (REB at -11.59 deg: the stretch singularity)\n",
                    r_hi_seen);
            fprintf(f, "measure_peak_m3 = %.4f    ; largest measure sampled\n", m_peak);
            fprintf(f, "shell_samples = %ld       ; samples inside the shell with measure >= epsilon\n", in_shell);
            fprintf(f, "direction_cells_covered = %d ; 10 deg azimuth x elevation cells of the wrist direction\n",
                    covered);
            fprintf(f, "direction_cells_total = %d   ; reached inside the shell (all = no angular bound needed)\n",
                    AZ_CELLS * EL_CELLS);
            fclose(f);
            if (hist != NULL) {
                FILE *hf = fopen(hist, "w");
                if (hf == NULL) {
                    fprintf(stderr, "hubo_montecarlo: cannot write %s\n", hist);
                    return 1;
                }
                fprintf(hf, "# r_lo_m,r_hi_m,count,p10_m3,p50_m3,p%g_m3,max_m3,then %d measure-bin counts over [0,%g] m^3\n",
                        pct, M_BINS, M_RANGE);
                fprintf(hf, "# epsilon_m3=%g r_min_m=%.4f r_max_m=%.4f r_stretch_max_m=%.4f samples=%ld seed=%llu\n",
                        eps, shell_lo, shell_hi, r_hi_seen, samples, seed);
                for (int b = 0; b < nb; b++) {
                    if (count[b] == 0) {
                        continue;
                    }
                    int top = 0;
                    for (int k = 0; k < M_BINS; k++) {
                        if (h[b][k]) {
                            top = k;
                        }
                    }
                    fprintf(hf, "%.5f,%.5f,%ld,%.5f,%.5f,%.5f,%.5f", b * bw, (b + 1) * bw, count[b],
                            bin_percentile(h[b], count[b], 10), bin_percentile(h[b], count[b], 50),
                            bin_percentile(h[b], count[b], pct), (top + 1) * M_RANGE / M_BINS);
                    for (int k = 0; k < M_BINS; k++) {
                        fprintf(hf, ",%u", h[b][k]);
                    }
                    fputc('\n', hf);
                }
                fclose(hf);
            }
            printf("hubo_montecarlo: N=%ld seed=%llu epsilon=%g m^3 p%g: shell r in [%.4f, %.4f] m (stretch %.4f m), "
                   "%d/%d direction cells, %.2f s\n",
                   samples, seed, eps, pct, shell_lo, shell_hi, r_hi_seen, covered, AZ_CELLS * EL_CELLS,
                   now_s() - t0);
            break;
        }
        for (long s = 0; s < samples; s++) {
            for (int j = 0; j < 4; j++) {
                q[j] = r_from_double(
                    rng_uniform(&rng, r_to_double(m.joint[j].q_min_rad), r_to_double(m.joint[j].q_max_rad)));
            }
            kin_state_t ks;
            jacd_t d;
            if (kinematics_compute(&m, q, KIN_REF_WRIST, &ks) != KIN_OK || jacobian_decouple(&ks, &d) != JACD_OK) {
                fprintf(stderr, "hubo_montecarlo: kinematics failed\n");
                return 1;
            }
            double r = r_to_double(vec3_norm(vec3_sub(ks.wrist_center, ks.frame[0].p)));
            double mu = sqrt(fmax(0.0, r_to_double(jacobian_det_jc(&d))));
            int b = (int)floor(r / bw);
            int k = (int)floor(mu / M_RANGE * M_BINS);
            b = b < 0 ? 0 : (b >= nb ? nb - 1 : b);
            k = k < 0 ? 0 : (k >= M_BINS ? M_BINS - 1 : k);
            h[b][k]++;
            count[b]++;
            r_lo_seen = fmin(r_lo_seen, r);
            r_hi_seen = fmax(r_hi_seen, r);
            m_peak = fmax(m_peak, mu);
            if (tty && (s & 0x3fff) == 0) {
                progress(s, 2 * samples, t0);
            }
        }
    }
    free(h);
    free(count);
    return 0;
}
