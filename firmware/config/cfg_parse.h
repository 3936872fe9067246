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
 *
 * The INI reader (cfg_ini_parse_file / cfg_ini_parse_string) replaces
 * libinih for every loader: same handler signature, but it refuses, on the
 * line they are on, what inih let through or misreported:
 *   - a line longer than CFG_LINE_MAX - 1 characters (inih cut it at 200
 *     and reported the rest as a syntax error on a later line);
 *   - a NUL byte anywhere in a line (inih ended the value there:
 *     "mass_kg = 10<NUL>7677" loaded as 10);
 *   - "[section" without its "]" ("unterminated section header");
 *   - a section header given twice, a key given twice in one section (in
 *     every file; inih let the later value win);
 *   - a line without "=" (there are no continuation lines: an indented
 *     "key = value" is an ordinary key, leading blanks are ignored).
 * Comments: a line whose first non-blank is ';' or '#', and an inline
 * " ; comment" (';' after a blank), as inih.
 *
 * Physical ranges, applied by the reader to every file by the unit in the
 * key's name, before the loader sees the value (each number of a list):
 *   *_rad  angles, joint limits:  |v| <= CFG_MAX_ANGLE_RAD (2*pi)
 *   *_m    lengths, positions:    |v| <= CFG_MAX_LENGTH_M (10 m)
 *   *_kg   masses:                0 <= v <= CFG_MAX_MASS_KG (1000 kg)
 * except compound units whose last part is rad or m (after _nm, _nms, _ns,
 * _n or _s: kp_nm_rad, kd_nm_s_rad, damping_nms_rad, damping_ns_m are gains
 * and dampings, bounded by their loaders).
 * A value beyond them is a typing error, not a robot (q_max_rad = 150, a tool
 * d_m = 1e308). Values that do not parse as numbers are left to the loader.
 * Bounds of gains are stated where the gain is loaded (controller_config.h,
 * scenario_config.h).
 */
#ifndef ARM_CFG_PARSE_H
#define ARM_CFG_PARSE_H

#include <stdbool.h>
#include <stddef.h>

/** Longest line the INI reader takes, including the newline: 1023 characters. */
#define CFG_LINE_MAX 1024
/** Longest section or key name (characters). */
#define CFG_NAME_MAX 63
/** Most distinct sections / keys in one file (a file with more is refused). */
#define CFG_MAX_SECTIONS 128
#define CFG_MAX_KEYS 1024

/** Any joint angle or joint limit (rad): one turn either way. */
#define CFG_MAX_ANGLE_RAD 6.283185307179586
/** Any length or position in a robot, scene or goal (m): no arm, pelvis or workcell here is 10 m across. */
#define CFG_MAX_LENGTH_M 10.0
/** Any link or body mass (kg). */
#define CFG_MAX_MASS_KG 1000.0

/** The handler the INI reader calls per "key = value": returns nonzero to go on, 0 for an error on this line. */
typedef int (*cfg_ini_handler)(void *user, const char *section, const char *key, const char *value);

struct cfg_error_s;

/**
 * Reads the INI file at path, calling handler(user, section, key, value) for
 * each key in order. Returns 0, -1 (cannot open), -2 (out of memory) or the
 * line (>= 1) of the first error, which is then recorded in e (the reader's
 * own errors, or the handler's). Stops at the first error.
 */
int cfg_ini_parse_file(const char *path, cfg_ini_handler handler, void *user, struct cfg_error_s *e);

/** The same for a NUL-terminated text (a NUL cannot be detected there: the text ends at it). */
int cfg_ini_parse_string(const char *text, cfg_ini_handler handler, void *user, struct cfg_error_s *e);

/** The same for len bytes at data (NULs inside are refused). */
int cfg_ini_parse_buffer(const char *data, size_t len, cfg_ini_handler handler, void *user, struct cfg_error_s *e);

/**
 * Checks lo <= v <= hi; otherwise records "[section] key: <v> outside [lo, hi] <unit>"
 * in e and returns 0. Returns 1 when v is inside.
 */
int cfg_check_range(struct cfg_error_s *e, const char *section, const char *key, double v, double lo, double hi,
                    const char *unit);

/** Parses one number (see above) into *out. Returns 0 or -1 (not a number). */
int cfg_parse_double(const char *text, double *out);

/** A real-valued key of a table-driven section loader: the double field at byte offset off of the
 * loader's struct, its range (lo exclusive when lo_open, hi inclusive) and unit. */
typedef struct {
    const char *key;
    size_t off;
    double lo, hi;
    bool lo_open;
    const char *unit;
} cfg_real_key_t;

/**
 * Parses value as a number (cfg_parse_double) into the double at base + k->off if it lies in k's
 * range; otherwise records "[section] key: '<value>' is not a number" or "... <v> outside (lo, hi]
 * <unit>" ('[' when the low end is included) in e. Returns 1 when set, 0 with the error recorded.
 */
int cfg_set_real_key(struct cfg_error_s *e, const char *section, const cfg_real_key_t *k, const char *value,
                     void *base);

/**
 * A decimal number only, len characters at s: [+-] digits [. digits] [e [+-] digits]; no hex, inf,
 * nan, blanks or pi; finite, neither beyond the doubles nor a denormal (ERANGE). The command-line
 * tools' values. Returns 0 with *out, or -1.
 */
int cfg_parse_decimal(const char *s, size_t len, double *out);

/** Parses exactly n comma-separated numbers. Returns 0 or -1. */
int cfg_parse_vector(const char *text, double *out, int n);

/** Parses up to max numbers; returns the count (>= 1) or -1. */
int cfg_parse_list(const char *text, double *out, int max);

/** Parses a decimal integer into *out. Returns 0 or -1. */
int cfg_parse_int(const char *text, long *out);

/** Parses 0/1/true/false/yes/no/on/off. Returns 0 or -1. */
int cfg_parse_bool(const char *text, bool *out);

/** Error sink a loader fills: the first error wins. */
typedef struct cfg_error_s {
    const char *file;
    char *buf;    /* caller's buffer for the final text */
    size_t len;
    int failed;
    char msg[256]; /* "[section] key: message" of the first error */
} cfg_error_t;

/** Starts an error sink writing the final text into buf. */
void cfg_error_init(cfg_error_t *e, const char *file, char *buf, size_t len);

/**
 * Records "[section] key: message" (printf-style) unless an error is already
 * recorded; with section and key both NULL, just "message" (the reader's own
 * errors that belong to no key).
 */
void cfg_error(cfg_error_t *e, const char *section, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/**
 * Completes the error text as "<file>:<line>: [section] key: message" from
 * cfg_ini_parse_*'s return value (the line of the first error, -1 cannot open,
 * -2 out of memory, 0 none; a line of 0 with an error recorded means the
 * error is not tied to one line, e.g. a missing key). Returns 0 if no error.
 */
int cfg_error_finish(cfg_error_t *e, int ini_ret);

/** If section is "<prefix><N>" with 1 <= N <= max, returns N, else 0. */
int cfg_section_index(const char *section, const char *prefix, int max);

#endif
