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
    int n;
    if (section == NULL && key == NULL) {
        n = 0;
    } else if (key == NULL) {
        n = snprintf(e->msg, sizeof e->msg, "[%s] ", section);
    } else {
        n = snprintf(e->msg, sizeof e->msg, "[%s] %s: ", section ? section : "", key);
    }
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

int cfg_check_range(cfg_error_t *e, const char *section, const char *key, double v, double lo, double hi,
                    const char *unit)
{
    if (v >= lo && v <= hi) {
        return 1;
    }
    cfg_error(e, section, key, "%g outside [%g, %g] %s", v, lo, hi, unit);
    return 0;
}

int cfg_set_real_key(cfg_error_t *e, const char *section, const cfg_real_key_t *k, const char *value, void *base)
{
    double v;
    if (cfg_parse_double(value, &v) != 0) {
        cfg_error(e, section, k->key, "'%s' is not a number", value);
        return 0;
    }
    if (!(v > k->lo || (!k->lo_open && v == k->lo)) || !(v <= k->hi)) {
        cfg_error(e, section, k->key, "%g outside %c%g, %g] %s", v, k->lo_open ? '(' : '[', k->lo, k->hi, k->unit);
        return 0;
    }
    *(double *)(void *)((char *)base + k->off) = v;
    return 1;
}

/* ---- the INI reader ---- */

typedef struct {
    char name[CFG_NAME_MAX + 1];
    int line;
} cfg_section_ent_t;

typedef struct {
    int section; /* index into sections, -1 = before any section */
    int line;
    char key[CFG_NAME_MAX + 1];
} cfg_key_ent_t;

typedef struct {
    cfg_section_ent_t sections[CFG_MAX_SECTIONS];
    cfg_key_ent_t keys[CFG_MAX_KEYS];
    int n_sections, n_keys;
    char line[CFG_LINE_MAX + 1];
} cfg_reader_t;

/* Copies [b, end) into out (CFG_NAME_MAX + 1) without the blanks around it; returns its length (SIZE_MAX if too long). */
static size_t trimmed_name(const char *b, const char *end, char *out)
{
    while (b < end && isspace((unsigned char)*b)) {
        b++;
    }
    while (end > b && isspace((unsigned char)end[-1])) {
        end--;
    }
    size_t n = (size_t)(end - b);
    if (n > CFG_NAME_MAX) {
        return (size_t)-1;
    }
    memcpy(out, b, n);
    out[n] = '\0';
    return n;
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

/* True when the key's unit is a compound whose last part is `unit` (kp_nm_rad = N*m/rad, damping_ns_m = N*s/m). */
static int compound_unit(const char *key, const char *unit)
{
    static const char *const first[] = {"_nm", "_nms", "_ns", "_n", "_s"};
    size_t n = strlen(key) - strlen(unit);
    for (unsigned i = 0; i < sizeof first / sizeof first[0]; i++) {
        size_t m = strlen(first[i]);
        if (n >= m && strncmp(key + n - m, first[i], m) == 0) {
            return 1;
        }
    }
    return 0;
}

/* The physical range of a key by its unit suffix (see cfg_parse.h); values that do not parse are left to the loader. */
static int unit_range_ok(cfg_error_t *e, const char *section, const char *key, const char *value)
{
    double lo, hi;
    const char *what;
    if ((ends_with(key, "_rad") && compound_unit(key, "_rad")) || (ends_with(key, "_m") && compound_unit(key, "_m"))) {
        return 1; /* a gain or a damping, not an angle or a length */
    }
    if (ends_with(key, "_rad")) {
        lo = -CFG_MAX_ANGLE_RAD;
        hi = CFG_MAX_ANGLE_RAD;
        what = "rad (an angle is at most one turn either way)";
    } else if (ends_with(key, "_m")) {
        lo = -CFG_MAX_LENGTH_M;
        hi = CFG_MAX_LENGTH_M;
        what = "m (no length here is beyond 10 m)";
    } else if (ends_with(key, "_kg")) {
        lo = 0.0;
        hi = CFG_MAX_MASS_KG;
        what = "kg (a mass is 0..1000 kg)";
    } else {
        return 1;
    }
    double v[64];
    int n = cfg_parse_list(value, v, 64);
    for (int i = 0; i < n; i++) {
        if (!(v[i] >= lo && v[i] <= hi)) {
            if (n > 1) {
                cfg_error(e, section, key, "value %d (%g) outside [%g, %g] %s", i + 1, v[i], lo, hi, what);
            } else {
                cfg_error(e, section, key, "%g outside [%g, %g] %s", v[i], lo, hi, what);
            }
            return 0;
        }
    }
    return 1;
}

/* One line (NUL-terminated in r->line, no newline) of the file; returns 1 to go on, 0 on an error (recorded). */
static int read_line(cfg_reader_t *r, int lineno, int *cur, cfg_ini_handler handler, void *user, cfg_error_t *e)
{
    char *s = r->line;
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1])) {
        s[--n] = '\0';
    }
    s = (char *)skip_ws(s);
    if (*s == '\0' || *s == ';' || *s == '#') {
        return 1;
    }
    const char *secname = *cur >= 0 ? r->sections[*cur].name : "";
    if (*s == '[') {
        char *close = strchr(s, ']');
        if (close == NULL) {
            cfg_error(e, NULL, NULL, "unterminated section header '%.40s' (no ']')", s);
            return 0;
        }
        const char *after = skip_ws(close + 1);
        if (*after != '\0' && *after != ';' && *after != '#') {
            cfg_error(e, NULL, NULL, "text after the section header: '%.40s'", after);
            return 0;
        }
        char name[CFG_NAME_MAX + 1];
        size_t len = trimmed_name(s + 1, close, name);
        if (len == (size_t)-1 || len == 0) {
            cfg_error(e, NULL, NULL, "section name %s", len == 0 ? "empty" : "longer than 63 characters");
            return 0;
        }
        for (int i = 0; i < r->n_sections; i++) {
            if (strcmp(r->sections[i].name, name) == 0) {
                cfg_error(e, name, NULL, "section given twice (first on line %d)", r->sections[i].line);
                return 0;
            }
        }
        if (r->n_sections >= CFG_MAX_SECTIONS) {
            cfg_error(e, name, NULL, "more than %d sections in one file", CFG_MAX_SECTIONS);
            return 0;
        }
        memcpy(r->sections[r->n_sections].name, name, len + 1);
        r->sections[r->n_sections].line = lineno;
        *cur = r->n_sections++;
        return 1;
    }
    char *eq = strchr(s, '=');
    if (eq == NULL) {
        cfg_error(e, NULL, NULL,
                  "syntax error: '%.40s' is not 'key = value' or '[section]' (there are no continuation lines)", s);
        return 0;
    }
    char key[CFG_NAME_MAX + 1];
    size_t klen = trimmed_name(s, eq, key);
    if (klen == 0 || klen == (size_t)-1) {
        cfg_error(e, secname, NULL, "key %s", klen == 0 ? "missing before '='" : "longer than 63 characters");
        return 0;
    }
    char *value = (char *)skip_ws(eq + 1);
    for (char *c = value; *c; c++) {
        if (*c == ';' && c > value && isspace((unsigned char)c[-1])) {
            *c = '\0';
            break;
        }
    }
    n = strlen(value);
    while (n > 0 && isspace((unsigned char)value[n - 1])) {
        value[--n] = '\0';
    }
    for (int i = 0; i < r->n_keys; i++) {
        if (r->keys[i].section == *cur && strcmp(r->keys[i].key, key) == 0) {
            cfg_error(e, secname, key, "given twice (first on line %d)", r->keys[i].line);
            return 0;
        }
    }
    if (r->n_keys >= CFG_MAX_KEYS) {
        cfg_error(e, secname, key, "more than %d keys in one file", CFG_MAX_KEYS);
        return 0;
    }
    if (!unit_range_ok(e, secname, key, value)) {
        return 0;
    }
    cfg_key_ent_t *k = &r->keys[r->n_keys++];
    k->section = *cur;
    k->line = lineno;
    memcpy(k->key, key, klen + 1);
    int ok = handler(user, secname, key, value);
    return ok && !e->failed;
}

int cfg_ini_parse_buffer(const char *data, size_t len, cfg_ini_handler handler, void *user, cfg_error_t *e)
{
    cfg_reader_t *r = calloc(1, sizeof *r);
    if (r == NULL) {
        return -2;
    }
    size_t pos = 0;
    if (len >= 3 && (unsigned char)data[0] == 0xEF && (unsigned char)data[1] == 0xBB && (unsigned char)data[2] == 0xBF) {
        pos = 3; /* UTF-8 byte order mark */
    }
    int lineno = 0, cur = -1, ret = 0;
    while (pos < len) {
        lineno++;
        const char *start = data + pos;
        const char *nl = memchr(start, '\n', len - pos);
        size_t n = nl ? (size_t)(nl - start) : len - pos;
        pos += n + (nl ? 1 : 0);
        if (n >= CFG_LINE_MAX) {
            cfg_error(e, NULL, NULL, "line longer than %d characters (%zu)", CFG_LINE_MAX - 1, n);
            ret = lineno;
            break;
        }
        const char *nul = memchr(start, '\0', n);
        if (nul != NULL) {
            cfg_error(e, NULL, NULL, "NUL byte in column %zu", (size_t)(nul - start) + 1);
            ret = lineno;
            break;
        }
        memcpy(r->line, start, n);
        r->line[n] = '\0';
        if (!read_line(r, lineno, &cur, handler, user, e)) {
            ret = lineno;
            break;
        }
    }
    free(r);
    return ret;
}

int cfg_ini_parse_string(const char *text, cfg_ini_handler handler, void *user, cfg_error_t *e)
{
    return cfg_ini_parse_buffer(text, strlen(text), handler, user, e);
}

/* Files larger than this are refused (the largest config is a few kB). */
#define CFG_FILE_MAX (4u << 20)

int cfg_ini_parse_file(const char *path, cfg_ini_handler handler, void *user, cfg_error_t *e)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        return -1;
    }
    size_t cap = 8192, len = 0;
    char *buf = malloc(cap);
    if (buf == NULL) {
        fclose(f);
        return -2;
    }
    for (;;) {
        if (len == cap) {
            if (cap >= CFG_FILE_MAX) {
                free(buf);
                fclose(f);
                cfg_error(e, NULL, NULL, "file larger than %u bytes", CFG_FILE_MAX);
                return 1;
            }
            char *nb = realloc(buf, cap * 2);
            if (nb == NULL) {
                free(buf);
                fclose(f);
                return -2;
            }
            buf = nb;
            cap *= 2;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) {
            break;
        }
    }
    int rd_err = ferror(f);
    fclose(f);
    if (rd_err) {
        free(buf);
        return -1;
    }
    int ret = cfg_ini_parse_buffer(buf, len, handler, user, e);
    free(buf);
    return ret;
}

int cfg_parse_decimal(const char *s, size_t len, double *out)
{
    char tmp[64];
    size_t i = 0;
    int digits = 0;
    if (len == 0 || len >= sizeof tmp) {
        return -1;
    }
    if (s[i] == '+' || s[i] == '-') {
        i++;
    }
    while (i < len && s[i] >= '0' && s[i] <= '9') {
        i++;
        digits++;
    }
    if (i < len && s[i] == '.') {
        i++;
        while (i < len && s[i] >= '0' && s[i] <= '9') {
            i++;
            digits++;
        }
    }
    if (digits == 0) {
        return -1;
    }
    if (i < len && (s[i] == 'e' || s[i] == 'E')) {
        int ed = 0;
        i++;
        if (i < len && (s[i] == '+' || s[i] == '-')) {
            i++;
        }
        while (i < len && s[i] >= '0' && s[i] <= '9') {
            i++;
            ed++;
        }
        if (ed == 0) {
            return -1;
        }
    }
    if (i != len) {
        return -1;
    }
    memcpy(tmp, s, len);
    tmp[len] = '\0';
    errno = 0;
    char *end;
    double d = strtod(tmp, &end);
    if (*end != '\0' || errno == ERANGE || !isfinite(d)) {
        return -1; /* ERANGE: beyond the doubles, or a denormal like 5e-324 */
    }
    *out = d;
    return 0;
}
