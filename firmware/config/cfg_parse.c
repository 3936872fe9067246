#include "cfg_parse.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const char *skip_ws(const char *s)
{
    while (*s && isspace((unsigned char)*s)) {
        s++;
    }
    return s;
}

/* Parses a number at *p (advancing it): [sign] (decimal [*pi] | pi) [/ decimal]. */
static int parse_number_at(const char **p, double *out)
{
    const char *s = skip_ws(*p);
    double sign = 1.0;
    if (*s == '-' || *s == '+') {
        sign = *s == '-' ? -1.0 : 1.0;
        s++;
    }
    s = skip_ws(s);
    double v;
    if (strncmp(s, "pi", 2) == 0) {
        v = M_PI;
        s += 2;
    } else {
        char *end;
        errno = 0;
        v = strtod(s, &end);
        if (end == s || errno == ERANGE) {
            return -1;
        }
        /* reject "nan"/"inf" spelled as numbers */
        if (!isfinite(v)) {
            return -1;
        }
        s = skip_ws(end);
        if (*s == '*') {
            s = skip_ws(s + 1);
            if (strncmp(s, "pi", 2) != 0) {
                return -1;
            }
            v *= M_PI;
            s += 2;
        }
    }
    s = skip_ws(s);
    if (*s == '/') {
        char *end;
        s = skip_ws(s + 1);
        double d = strtod(s, &end);
        if (end == s || d == 0.0 || !isfinite(d)) {
            return -1;
        }
        v /= d;
        s = end;
    }
    *out = sign * v;
    *p = skip_ws(s);
    return 0;
}

int cfg_parse_double(const char *text, double *out)
{
    const char *p = text;
    double v;
    if (parse_number_at(&p, &v) != 0 || *p != '\0') {
        return -1;
    }
    *out = v;
    return 0;
}

int cfg_parse_list(const char *text, double *out, int max)
{
    const char *p = text;
    int n = 0;
    for (;;) {
        double v;
        if (n >= max || parse_number_at(&p, &v) != 0) {
            return -1;
        }
        out[n++] = v;
        if (*p == '\0') {
            return n;
        }
        if (*p != ',') {
            return -1;
        }
        p++;
    }
}

int cfg_parse_vector(const char *text, double *out, int n)
{
    double tmp[64];
    if (n > 64) {
        return -1;
    }
    int got = cfg_parse_list(text, tmp, n);
    if (got != n) {
        return -1;
    }
    memcpy(out, tmp, sizeof(double) * (size_t)n);
    return 0;
}

int cfg_parse_int(const char *text, long *out)
{
    char *end;
    errno = 0;
    const char *s = skip_ws(text);
    long v = strtol(s, &end, 10);
    if (end == s || errno == ERANGE || *skip_ws(end) != '\0') {
        return -1;
    }
    *out = v;
    return 0;
}

int cfg_parse_bool(const char *text, bool *out)
{
    static const char *yes[] = {"1", "true", "yes", "on"};
    static const char *no[] = {"0", "false", "no", "off"};
    for (int i = 0; i < 4; i++) {
        if (strcasecmp(text, yes[i]) == 0) {
            *out = true;
            return 0;
        }
        if (strcasecmp(text, no[i]) == 0) {
            *out = false;
            return 0;
        }
    }
    return -1;
}

void cfg_error_init(cfg_error_t *e, const char *file, char *buf, size_t len)
{
    e->file = file;
    e->buf = buf;
    e->len = len;
    e->failed = 0;
    e->msg[0] = '\0';
    if (buf && len) {
        buf[0] = '\0';
    }
}

void cfg_error(cfg_error_t *e, const char *section, const char *key, const char *fmt, ...)
{
    if (e->failed) {
        return;
    }
    e->failed = 1;
    int n = snprintf(e->msg, sizeof e->msg, "[%s] %s: ", section ? section : "", key ? key : "");
    if (n < 0 || (size_t)n >= sizeof e->msg) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->msg + n, sizeof e->msg - (size_t)n, fmt, ap);
    va_end(ap);
}

int cfg_error_finish(cfg_error_t *e, int ini_ret)
{
    if (ini_ret == -1) {
        snprintf(e->buf, e->len, "%s: cannot open file", e->file);
        return -1;
    }
    if (ini_ret == -2) {
        snprintf(e->buf, e->len, "%s: out of memory while parsing", e->file);
        return -1;
    }
    if (ini_ret > 0 && !e->failed) {
        snprintf(e->buf, e->len, "%s:%d: syntax error (expected [section] or key = value)", e->file, ini_ret);
        return -1;
    }
    if (!e->failed) {
        return 0;
    }
    if (ini_ret > 0) {
        snprintf(e->buf, e->len, "%s:%d: %s", e->file, ini_ret, e->msg);
    } else {
        snprintf(e->buf, e->len, "%s: %s", e->file, e->msg);
    }
    return -1;
}

int cfg_section_index(const char *section, const char *prefix, int max)
{
    size_t pl = strlen(prefix);
    if (strncmp(section, prefix, pl) != 0) {
        return 0;
    }
    const char *s = section + pl;
    if (*s < '1' || *s > '9') {
        return 0;
    }
    char *end;
    long v = strtol(s, &end, 10);
    if (*end != '\0' || v < 1 || v > max) {
        return 0;
    }
    return (int)v;
}
