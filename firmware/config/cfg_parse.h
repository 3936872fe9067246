/*
 * cfg_parse.h - value parsing shared by every INI loader (robots, controllers,
 * scenes, scenarios, buses). Host-side only (uses libc and libinih).
 *
 * Numbers: a decimal number, optionally times pi: "0.55", "-pi/2", "pi",
 * "0.5*pi", "3*pi/4". Vectors: comma-separated numbers. Anything else after a
 * number (including a unit written in the value) is an error: units live in
 * the key names (d_m, alpha_rad, mass_kg, ...).
 *
 * Errors are reported as "<file>:<line>: [section] key: message".
 */
#ifndef ARM_CFG_PARSE_H
#define ARM_CFG_PARSE_H

#include <stdbool.h>
#include <stddef.h>

/** Parses one number (see above) into *out. Returns 0 or -1 (not a number). */
int cfg_parse_double(const char *text, double *out);

/** Parses exactly n comma-separated numbers. Returns 0 or -1. */
int cfg_parse_vector(const char *text, double *out, int n);

/** Parses up to max numbers; returns the count (>= 1) or -1. */
int cfg_parse_list(const char *text, double *out, int max);

/** Parses a decimal integer into *out. Returns 0 or -1. */
int cfg_parse_int(const char *text, long *out);

/** Parses 0/1/true/false/yes/no/on/off. Returns 0 or -1. */
int cfg_parse_bool(const char *text, bool *out);

/** Error sink a loader fills: the first error wins. */
typedef struct {
    const char *file;
    char *buf;    /* caller's buffer for the final text */
    size_t len;
    int failed;
    char msg[256]; /* "[section] key: message" of the first error */
} cfg_error_t;

/** Starts an error sink writing the final text into buf. */
void cfg_error_init(cfg_error_t *e, const char *file, char *buf, size_t len);

/** Records "[section] key: message" (printf-style) unless an error is already recorded. */
void cfg_error(cfg_error_t *e, const char *section, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/**
 * Completes the error text as "<file>:<line>: [section] key: message" from
 * ini_parse's return value (the line of the first error, -1 cannot open,
 * -2 out of memory, 0 none; a line of 0 with an error recorded means the
 * error is not tied to one line, e.g. a missing key). Returns 0 if no error.
 */
int cfg_error_finish(cfg_error_t *e, int ini_ret);

/** If section is "<prefix><N>" with 1 <= N <= max, returns N, else 0. */
int cfg_section_index(const char *section, const char *prefix, int max);

#endif
