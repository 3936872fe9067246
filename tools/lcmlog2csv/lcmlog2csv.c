/*
 * lcmlog2csv - turns an LCM log (lcm-logger) into one CSV per channel.
 *
 * usage: lcmlog2csv [-c CHANNEL]... LOGFILE OUTDIR
 *
 * Each event's type is found by its fingerprint among the armlcm types, the
 * payload is checked with aw_check (the same bounded walk the controller
 * uses, so a corrupt log cannot crash the reader) and written as a row of
 * OUTDIR/<CHANNEL>.csv: "log_utime" (the logger's receive time, us) followed
 * by every field, flattened ("a.b_3"), arrays padded to their maxima, doubles
 * with 17 significant digits (exact). Events of unknown types or failing the
 * check are counted and reported, not written. Prints one summary line per
 * channel; exit 0 when the log was read to its end, 1 on errors.
 */
#include <errno.h>
#include <lcm/eventlog.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "lcmtypes/armlcm_wire.h"

#define MAX_CHANNELS 64
#define MAX_FILTERS 32

typedef struct {
    char name[64];
    const aw_type_t *type;
    FILE *f;
    long rows, unknown, rejected;
} chan_t;

static chan_t chans[MAX_CHANNELS];
static int n_chans;

static int valid_name(const char *s)
{
    size_t i, n = strlen(s);
    if (n == 0 || n >= 64) {
        return 0;
    }
    for (i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.')) {
            return 0;
        }
    }
    return 1;
}

static chan_t *channel(const char *name)
{
    int i;
    for (i = 0; i < n_chans; i++) {
        if (strcmp(chans[i].name, name) == 0) {
            return &chans[i];
        }
    }
    if (n_chans == MAX_CHANNELS) {
        return NULL;
    }
    memset(&chans[n_chans], 0, sizeof chans[n_chans]);
    snprintf(chans[n_chans].name, sizeof chans[n_chans].name, "%s", name);
    return &chans[n_chans++];
}

int main(int argc, char **argv)
{
    const char *filters[MAX_FILTERS];
    int n_filters = 0, i, errors = 0;
    const char *log_path = NULL, *out_dir = NULL;
    lcm_eventlog_t *log;
    lcm_eventlog_event_t *ev;
    long skipped_names = 0;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-c") == 0 && i + 1 < argc && n_filters < MAX_FILTERS) {
            filters[n_filters++] = argv[++i];
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "usage: lcmlog2csv [-c CHANNEL]... LOGFILE OUTDIR\n");
            return 2;
        } else if (!log_path) {
            log_path = argv[i];
        } else if (!out_dir) {
            out_dir = argv[i];
        } else {
            fprintf(stderr, "usage: lcmlog2csv [-c CHANNEL]... LOGFILE OUTDIR\n");
            return 2;
        }
    }
    if (!log_path || !out_dir) {
        fprintf(stderr, "usage: lcmlog2csv [-c CHANNEL]... LOGFILE OUTDIR\n");
        return 2;
    }
    log = lcm_eventlog_create(log_path, "r");
    if (!log) {
        fprintf(stderr, "lcmlog2csv: cannot open log %s: %s\n", log_path, strerror(errno));
        return 1;
    }
    if (mkdir(out_dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "lcmlog2csv: cannot create %s: %s\n", out_dir, strerror(errno));
        lcm_eventlog_destroy(log);
        return 1;
    }
    while ((ev = lcm_eventlog_read_next_event(log)) != NULL) {
        chan_t *c;
        int keep = n_filters == 0, k;
        for (k = 0; k < n_filters; k++) {
            keep |= strcmp(filters[k], ev->channel) == 0;
        }
        if (!keep) {
            lcm_eventlog_free_event(ev);
            continue;
        }
        if (!valid_name(ev->channel)) {
            skipped_names++; /* a channel name we will not turn into a file name */
            lcm_eventlog_free_event(ev);
            continue;
        }
        c = channel(ev->channel);
        if (!c) {
            fprintf(stderr, "lcmlog2csv: more than %d channels, ignoring %s\n", MAX_CHANNELS, ev->channel);
            lcm_eventlog_free_event(ev);
            continue;
        }
        {
            const aw_type_t *t = aw_type_by_hash(aw_fingerprint(ev->data, ev->datalen));
            aw_error_t err;
            if (!t) {
                c->unknown++;
            } else if (c->type && c->type != t) {
                c->rejected++; /* a second type on one channel: keep the first */
            } else if (aw_check(t, ev->data, ev->datalen, &err) != AW_OK) {
                if (c->rejected == 0) {
                    fprintf(stderr, "lcmlog2csv: %s event %lld: %s at %s\n", c->name, (long long)ev->eventnum,
                            aw_reason_name(err.reason), err.field[0] ? err.field : "(message)");
                }
                c->rejected++;
            } else {
                if (!c->f) {
                    char path[512];
                    snprintf(path, sizeof path, "%s/%s.csv", out_dir, c->name);
                    c->f = fopen(path, "w");
                    if (!c->f) {
                        fprintf(stderr, "lcmlog2csv: cannot write %s: %s\n", path, strerror(errno));
                        errors++;
                        lcm_eventlog_free_event(ev);
                        break;
                    }
                    c->type = t;
                    fputs("log_utime,", c->f);
                    aw_csv_header(c->f, t);
                    fputc('\n', c->f);
                }
                fprintf(c->f, "%lld,", (long long)ev->timestamp);
                if (aw_csv_row(c->f, t, ev->data, ev->datalen) != 0) {
                    errors++;
                }
                fputc('\n', c->f);
                c->rows++;
            }
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    for (i = 0; i < n_chans; i++) {
        printf("%-24s %-28s rows %6ld  unknown type %ld  rejected %ld\n", chans[i].name,
               chans[i].type ? chans[i].type->name : "-", chans[i].rows, chans[i].unknown, chans[i].rejected);
        if (chans[i].f && fclose(chans[i].f) != 0) {
            errors++;
        }
    }
    if (skipped_names) {
        printf("skipped %ld events on channels with unusual names\n", skipped_names);
    }
    return errors ? 1 : 0;
}
