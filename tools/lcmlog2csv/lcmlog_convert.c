/* lcmlog_convert.c - the conversion of lcmlog2csv (see lcmlog2csv.c and lcmlog_read.h). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "lcmlog_read.h"
#include "lcmtypes/armlcm_wire.h"

#define MAX_CHANNELS 64
#define MAX_FILTERS 32
#define MAX_TYPES 32  /* distinct types counted per channel in the first pass */
#define MAX_REPORTS 3 /* refused events printed per channel (all are counted) */

typedef struct {
    char name[64];
    const aw_type_t *type; /* the channel's type: the most frequent valid one */
    const aw_type_t *seen[MAX_TYPES];
    long seen_n[MAX_TYPES];
    int n_seen;
    FILE *f;
    long rows, unknown, rejected, reported;
} chan_t;

typedef struct {
    const char *const *filters;
    int n_filters;
    long skipped_names, too_many_channels;
    chan_t chans[MAX_CHANNELS];
    int n_chans;
    FILE *out, *err;
} opts_t;

static int valid_name(const char *s)
{
    size_t i, n = strlen(s);
    if (n == 0 || n >= 64) {
        return 0;
    }
    for (i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
              c == '.')) {
            return 0;
        }
    }
    return 1;
}

static chan_t *channel(opts_t *o, const char *name)
{
    chan_t *chans = o->chans;
    int i;
    for (i = 0; i < o->n_chans; i++) {
        if (strcmp(chans[i].name, name) == 0) {
            return &chans[i];
        }
    }
    if (o->n_chans == MAX_CHANNELS) {
        return NULL;
    }
    memset(&chans[o->n_chans], 0, sizeof chans[o->n_chans]);
    snprintf(chans[o->n_chans].name, sizeof chans[o->n_chans].name, "%s", name);
    return &chans[o->n_chans++];
}


/* The channel of an event, or NULL when the event is filtered out or its channel cannot be a file name. */
static chan_t *event_channel(opts_t *o, const lcmlog_event_t *ev, int count)
{
    int keep = o->n_filters == 0;
    for (int k = 0; k < o->n_filters; k++) {
        keep |= strcmp(o->filters[k], ev->channel) == 0;
    }
    if (!keep) {
        return NULL;
    }
    if (!valid_name(ev->channel)) {
        o->skipped_names += count;
        return NULL;
    }
    chan_t *c = channel(o, ev->channel);
    if (c == NULL) {
        o->too_many_channels += count;
    }
    return c;
}

static void report(FILE *err, chan_t *c, const lcmlog_event_t *ev, const char *fmt, const char *a, const char *b)
{
    if (c->reported++ < MAX_REPORTS) {
        fprintf(err, "lcmlog2csv: %s event %lld (byte %lld): ", c->name, (long long)ev->eventnum,
                (long long)ev->offset);
        fprintf(err, fmt, a, b);
        fputc('\n', err);
    }
}

/* First pass: per channel, how many valid events of each type. Returns 0 or -1 (cannot open). */
static int count_types(const char *log_path, opts_t *o)
{
    lcmlog_reader_t r;
    lcmlog_event_t ev;
    lcmlog_damage_t d;
    lcmlog_status_t st;
    if (lcmlog_open(&r, log_path) != 0) {
        return -1;
    }
    while ((st = lcmlog_next(&r, &ev, &d)) != LCMLOG_END && st != LCMLOG_IO_ERROR) {
        if (st != LCMLOG_EVENT) {
            continue;
        }
        chan_t *c = event_channel(o, &ev, 0);
        const aw_type_t *t = c ? aw_type_by_hash(aw_fingerprint(ev.data, ev.datalen)) : NULL;
        if (t == NULL || aw_check(t, ev.data, ev.datalen, NULL) != AW_OK) {
            continue;
        }
        int k;
        for (k = 0; k < c->n_seen && c->seen[k] != t; k++) {
        }
        if (k == c->n_seen && k < MAX_TYPES) {
            c->seen[c->n_seen++] = t;
        }
        if (k < MAX_TYPES) {
            c->seen_n[k]++;
        }
    }
    lcmlog_close(&r);
    for (int i = 0; i < o->n_chans; i++) {
        chan_t *c = &o->chans[i];
        int best = -1;
        for (int k = 0; k < c->n_seen; k++) {
            if (best < 0 || c->seen_n[k] > c->seen_n[best]) {
                best = k; /* the most events (ties: the first seen) */
            }
        }
        c->type = best >= 0 ? c->seen[best] : NULL;
    }
    o->skipped_names = 0;
    o->too_many_channels = 0;
    return 0;
}

int lcmlog_to_csv(const char *log_path, const char *out_dir, const char *const *filters, int n_filters, FILE *out,
                  FILE *errf)
{
    opts_t *o = calloc(1, sizeof *o);
    int i, errors = 0;
    if (o == NULL) {
        fprintf(errf, "lcmlog2csv: out of memory\n");
        return 1;
    }
    o->filters = filters;
    o->n_filters = n_filters;
    o->out = out;
    o->err = errf;
    if (count_types(log_path, o) != 0) {
        fprintf(o->err, "lcmlog2csv: cannot open log %s: %s\n", log_path, strerror(errno));
        free(o);
        return 1;
    }
    if (mkdir(out_dir, 0777) != 0 && errno != EEXIST) {
        fprintf(o->err, "lcmlog2csv: cannot create %s: %s\n", out_dir, strerror(errno));
        free(o);
        return 1;
    }
    lcmlog_reader_t r;
    if (lcmlog_open(&r, log_path) != 0) {
        fprintf(o->err, "lcmlog2csv: cannot open log %s: %s\n", log_path, strerror(errno));
        free(o);
        return 1;
    }
    long events = 0, damaged = 0;
    long long damaged_bytes = 0;
    lcmlog_event_t ev;
    lcmlog_damage_t d;
    lcmlog_status_t st;
    while ((st = lcmlog_next(&r, &ev, &d)) != LCMLOG_END) {
        if (st == LCMLOG_IO_ERROR) {
            fprintf(o->err, "lcmlog2csv: %s: read error after byte %lld: %s\n", log_path, (long long)r.off,
                    strerror(errno));
            damaged++;
            break;
        }
        if (st == LCMLOG_GARBAGE || st == LCMLOG_TRUNCATED) {
            damaged++;
            damaged_bytes += d.length;
            if (st == LCMLOG_GARBAGE) {
                fprintf(o->err, "lcmlog2csv: %s: %s at bytes %lld..%lld (%lld bytes, after event %lld): skipped to %s\n",
                        log_path, d.what, (long long)d.offset, (long long)(d.offset + d.length - 1),
                        (long long)d.length, (long long)d.after_event,
                        d.offset + d.length < r.size ? "the next event" : "the end of the log");
            } else {
                fprintf(o->err, "lcmlog2csv: %s: the event at byte %lld (after event %lld) is %s: %lld of %lld bytes\n",
                        log_path, (long long)d.offset, (long long)d.after_event, d.what, (long long)d.length,
                        (long long)d.needed);
            }
            continue;
        }
        events++;
        chan_t *c = event_channel(o, &ev, 1);
        if (c == NULL) {
            continue;
        }
        const aw_type_t *t = aw_type_by_hash(aw_fingerprint(ev.data, ev.datalen));
        aw_error_t err;
        if (!t) {
            c->unknown++;
            report(o->err, c, &ev, "unknown type (fingerprint not an armlcm type)%s%s", "", "");
        } else if (c->type && c->type != t) {
            c->rejected++;
            report(o->err, c, &ev, "an event of type %s on a channel of %s: rejected", t->name, c->type->name);
        } else if (aw_check(t, ev.data, ev.datalen, &err) != AW_OK) {
            c->rejected++;
            report(o->err, c, &ev, "%s at %s: rejected", aw_reason_name(err.reason), err.field[0] ? err.field : "(message)");
        } else {
            if (!c->f) {
                char path[512];
                snprintf(path, sizeof path, "%s/%s.csv", out_dir, c->name);
                c->f = fopen(path, "w");
                if (!c->f) {
                    fprintf(o->err, "lcmlog2csv: cannot write %s: %s\n", path, strerror(errno));
                    errors++;
                    break;
                }
                fputs("log_utime,", c->f);
                aw_csv_header(c->f, t);
                fputc('\n', c->f);
            }
            fprintf(c->f, "%lld,", (long long)ev.timestamp_us);
            if (aw_csv_row(c->f, t, ev.data, ev.datalen) != 0) {
                errors++;
            }
            fputc('\n', c->f);
            c->rows++;
        }
    }
    lcmlog_close(&r);
    for (i = 0; i < o->n_chans; i++) {
        fprintf(o->out, "%-24s %-28s rows %6ld  unknown type %ld  rejected %ld\n", o->chans[i].name,
               o->chans[i].type ? o->chans[i].type->name : "-", o->chans[i].rows, o->chans[i].unknown, o->chans[i].rejected);
        if (o->chans[i].f && fclose(o->chans[i].f) != 0) {
            errors++;
        }
    }
    if (o->skipped_names) {
        fprintf(o->out, "skipped %ld events on channels with unusual names\n", o->skipped_names);
    }
    if (o->too_many_channels) {
        fprintf(o->out, "skipped %ld events on channels beyond the first %d\n", o->too_many_channels, MAX_CHANNELS);
    }
    if (damaged) {
        fprintf(o->out, "log damaged: %ld places, %lld bytes not read as events (%ld events read)\n", damaged, damaged_bytes,
               events);
    }
    free(o);
    return errors || damaged ? 1 : 0;
}
