/*
 * lcm-flood - floods the controller's inbound LCM channels with garbage (issue 11, docs/faults.md):
 * RATE messages per second on EVERY channel for SECONDS s. Half of them are random bytes of random
 * length (0-300), half start with the channel type's real 8-byte fingerprint followed by random
 * bytes, so they get past LCM's type check into the decoder and lcm_link's validation. Garbage is
 * malformed by construction: a fingerprinted message that happens to decode as a well-formed one
 * (a zero-obstacle ARM_SCENE is only a few bytes) is drawn again, so the check "none accepted"
 * cannot fail by chance; how many were redrawn is printed.
 *
 *   lcm-flood [--lcm-url URL] [--rate N] [--seconds S] [--seed N] [CHANNEL ...]
 *
 * Default channels: ARM_GOAL ARM_OPERATOR_CMD ARM_SCENE ARM_PELVIS_CMD (everything armctl
 * subscribes). Only for a private network namespace (tools/netns-run): the URL must carry ttl=0.
 * Prints what it sent; exit 0, 2 on bad arguments, 1 when LCM cannot be opened.
 */
#include <lcm/lcm.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lcmtypes/armlcm_cartesian_goal_t.h"
#include "lcmtypes/armlcm_operator_command_t.h"
#include "lcmtypes/armlcm_pelvis_command_t.h"
#include "lcmtypes/armlcm_scene_t.h"
#include "lcmtypes/armlcm_wire.h"

#define FLOOD_MAX_CH 8

static uint32_t rng_next(uint32_t *s)
{
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *s = x;
    return x;
}

static int64_t hash_of(const char *ch)
{
    if (strcmp(ch, "ARM_GOAL") == 0) {
        return __armlcm_cartesian_goal_t_get_hash();
    }
    if (strcmp(ch, "ARM_OPERATOR_CMD") == 0) {
        return __armlcm_operator_command_t_get_hash();
    }
    if (strcmp(ch, "ARM_SCENE") == 0) {
        return __armlcm_scene_t_get_hash();
    }
    if (strcmp(ch, "ARM_PELVIS_CMD") == 0) {
        return __armlcm_pelvis_command_t_get_hash();
    }
    return 0;
}

/* Is buf a well-formed message of ch's type (the bounded wire checker: the generated decoders
 * would malloc whatever length a random string header claims)? What lcm_link then decides about its
 * values is its own business: a well-formed one is never sent. */
static int well_formed(const char *ch, const uint8_t *buf, int len)
{
    const aw_type_t *t = aw_type_by_hash(hash_of(ch));
    return t != NULL && aw_check(t, buf, len, NULL) == AW_OK;
}

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

int main(int argc, char **argv)
{
    const char *url = "udpm://239.255.76.67:7667?ttl=0";
    double rate = 10000, seconds = 10;
    uint32_t seed = 12345;
    const char *chans[FLOOD_MAX_CH];
    int nch = 0;
    for (int i = 1; i < argc; i++) {
        const char *k = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strncmp(k, "--lcm-url=", 10) == 0) {
            url = k + 10;
        } else if (strcmp(k, "--lcm-url") == 0 && v) {
            url = v;
            i++;
        } else if (strcmp(k, "--rate") == 0 && v) {
            rate = atof(v);
            i++;
        } else if (strcmp(k, "--seconds") == 0 && v) {
            seconds = atof(v);
            i++;
        } else if (strcmp(k, "--seed") == 0 && v) {
            seed = (uint32_t)strtoul(v, NULL, 10);
            i++;
        } else if (k[0] != '-' && nch < FLOOD_MAX_CH) {
            chans[nch++] = k;
        } else {
            fprintf(stderr, "usage: lcm-flood [--lcm-url URL] [--rate N] [--seconds S] [--seed N] [CHANNEL ...]\n");
            return 2;
        }
    }
    if (!(rate > 0 && rate <= 1e6 && seconds > 0 && seconds <= 3600) || seed == 0) {
        fprintf(stderr, "lcm-flood: rate must be in (0, 1e6], seconds in (0, 3600], seed > 0\n");
        return 2;
    }
    if (strstr(url, "ttl=0") == NULL) {
        fprintf(stderr, "lcm-flood: refusing a URL without ttl=0 (only inside a private network namespace)\n");
        return 2;
    }
    if (nch == 0) {
        chans[nch++] = "ARM_GOAL";
        chans[nch++] = "ARM_OPERATOR_CMD";
        chans[nch++] = "ARM_SCENE";
        chans[nch++] = "ARM_PELVIS_CMD";
    }
    lcm_t *lcm = lcm_create(url);
    if (lcm == NULL) {
        fprintf(stderr, "lcm-flood: cannot open LCM at %s\n", url);
        return 1;
    }
    /* 1 ms batches on absolute deadlines: RATE per channel per second, on average */
    const int64_t tick_ns = 1000000;
    double per_tick = rate / 1000.0, owed = 0;
    int64_t t0 = now_ns(), next = t0, end = t0 + (int64_t)(seconds * 1e9);
    uint64_t sent = 0, errors = 0, redrawn = 0;
    uint8_t buf[8 + 300];
    while (next < end) {
        owed += per_tick;
        int n = (int)owed;
        owed -= n;
        for (int m = 0; m < n; m++) {
            for (int c = 0; c < nch; c++) {
                int len = 0, off = 0;
                for (int tries = 0;; tries++) {
                    uint32_t r = rng_next(&seed);
                    len = (int)(r % 301u);
                    off = 0;
                    if ((r >> 16) & 1u) {
                        uint64_t h = (uint64_t)hash_of(chans[c]);
                        for (int b = 0; b < 8; b++) {
                            buf[b] = (uint8_t)(h >> (56 - 8 * b));
                        }
                        off = 8;
                    }
                    for (int b = off; b < off + len; b++) {
                        buf[b] = (uint8_t)rng_next(&seed);
                    }
                    if (!well_formed(chans[c], buf, off + len)) {
                        break;
                    }
                    redrawn++;
                    if (tries >= 100) { /* cannot happen with random bytes; never send a valid one */
                        fprintf(stderr, "lcm-flood: 100 draws in a row decoded as valid %s messages\n", chans[c]);
                        lcm_destroy(lcm);
                        return 1;
                    }
                }
                if (lcm_publish(lcm, chans[c], buf, (unsigned)(off + len)) == 0) {
                    sent++;
                } else {
                    errors++;
                }
            }
        }
        next += tick_ns;
        struct timespec ts = {(time_t)(next / 1000000000), (long)(next % 1000000000)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
    }
    double wall = (double)(now_ns() - t0) * 1e-9;
    printf("lcm-flood: %llu messages on %d channels in %.2f s (%.0f per channel per second), %llu publish errors, "
           "%llu well-formed draws redrawn\n",
           (unsigned long long)sent, nch, wall, (double)sent / nch / wall, (unsigned long long)errors,
           (unsigned long long)redrawn);
    lcm_destroy(lcm);
    return 0;
}
