/*
 * lcmlog_read.h - a reader of LCM log files (lcm-logger's format) that says
 * where a log is damaged instead of stopping there (lcmlog2csv, issue 15).
 *
 * The format: events one after another, each
 *   uint32 sync 0xEDA1DA01, int64 event number, int64 timestamp (us),
 *   int32 channel length, int32 data length, channel bytes, data bytes
 * all big-endian. lcm_eventlog (liblcm) stops at the first header it does
 * not like and drops a cut last event without a word; this reader reports:
 *   - garbage: bytes that are not an event, from its offset to the next sync
 *     word (the reader resynchronises there and goes on);
 *   - a bad header (channel length not 1..LCMLOG_MAX_CHANNEL-1, a data
 *     length < 0 or running past the end of the file while a later sync word
 *     exists): counted as garbage from its sync word;
 *   - a truncated event: the last event cut mid-header or mid-payload.
 * Host-side (stdio, malloc).
 */
#ifndef LCMLOG_READ_H
#define LCMLOG_READ_H

#include <stdint.h>
#include <stdio.h>

#define LCMLOG_SYNC 0xEDA1DA01u
/** Channel names are shorter than this (liblcm's own limit). */
#define LCMLOG_MAX_CHANNEL 1000
/** Largest payload taken (bytes); a header claiming more is a bad header. */
#define LCMLOG_MAX_DATA (64 * 1024 * 1024)

typedef enum {
    LCMLOG_EVENT = 0, /* ev filled */
    LCMLOG_END,       /* clean end of the file */
    LCMLOG_GARBAGE,   /* dmg filled: bytes skipped; reading goes on at the next sync word */
    LCMLOG_TRUNCATED, /* dmg filled: the last event is cut; the next call returns LCMLOG_END */
    LCMLOG_IO_ERROR,  /* the file could not be read (errno) */
} lcmlog_status_t;

typedef struct {
    int64_t eventnum;
    int64_t timestamp_us;
    int64_t offset;               /* byte offset of the event's sync word */
    char channel[LCMLOG_MAX_CHANNEL]; /* NUL-terminated (a NUL inside is a bad header) */
    int32_t datalen;
    const uint8_t *data;          /* valid until the next lcmlog_next */
} lcmlog_event_t;

typedef struct {
    int64_t offset;    /* first byte not read as an event */
    int64_t length;    /* bytes skipped (garbage) or present (truncated event) */
    int64_t needed;    /* truncated: bytes the event's header asked for */
    int64_t after_event; /* event number of the last good event before it (-1: none) */
    const char *what;  /* "garbage", "bad header: ...", "cut mid-header", "cut mid-payload" */
} lcmlog_damage_t;

typedef struct {
    FILE *f;
    int64_t off;  /* next byte to read */
    int64_t size; /* file size */
    uint8_t *buf;
    size_t cap;
    int64_t last_eventnum;
    int done;
} lcmlog_reader_t;

/** Opens path. Returns 0, or -1 (errno set). */
int lcmlog_open(lcmlog_reader_t *r, const char *path);

/** The next event or damage record (see lcmlog_status_t). */
lcmlog_status_t lcmlog_next(lcmlog_reader_t *r, lcmlog_event_t *ev, lcmlog_damage_t *dmg);

/** Closes the file and frees the buffer. */
void lcmlog_close(lcmlog_reader_t *r);

/**
 * lcmlog2csv's conversion (lcmlog2csv.c describes it): the log at log_path
 * into out_dir/<CHANNEL>.csv, only the n_filters channels given (all if 0);
 * the summary to out, what was refused or damaged (with byte offsets and
 * event numbers) to err. Returns 0, or 1 when part of the log could not be
 * read or a CSV not written.
 */
int lcmlog_to_csv(const char *log_path, const char *out_dir, const char *const *filters, int n_filters, FILE *out,
                  FILE *err);

#endif
