/* armlcm_wire.c - see armlcm_wire.h. */
#include "armlcm_wire.h"

#include <math.h>
#include <string.h>

const aw_type_t *aw_type_by_name(const char *name)
{
    int i;
    if (!name) {
        return NULL;
    }
    for (i = 0; i < armlcm_n_types; i++) {
        if (strcmp(armlcm_types[i].name, name) == 0 || strcmp(armlcm_types[i].schema->name, name) == 0) {
            return &armlcm_types[i];
        }
    }
    return NULL;
}

const aw_type_t *aw_type_by_hash(int64_t hash)
{
    int i;
    for (i = 0; i < armlcm_n_types; i++) {
        if (armlcm_types[i].get_hash() == hash) {
            return &armlcm_types[i];
        }
    }
    return NULL;
}

static uint64_t get_be(const uint8_t *p, int n)
{
    uint64_t v = 0;
    int i;
    for (i = 0; i < n; i++) {
        v = (v << 8) | p[i];
    }
    return v;
}

static void put_be(uint8_t *p, int n, uint64_t v)
{
    int i;
    for (i = n - 1; i >= 0; i--) {
        p[i] = (uint8_t)(v & 0xffu);
        v >>= 8;
    }
}

int64_t aw_fingerprint(const void *buf, int len)
{
    if (!buf || len < 8) {
        return 0;
    }
    return (int64_t)get_be((const uint8_t *)buf, 8);
}

const char *aw_reason_name(aw_reason_t r)
{
    static const char *const names[AW_N_REASONS] = {
        "truncated", "oversized", "fingerprint", "wrong_type", "bad_count",
        "bad_string", "nonfinite", "bad_enum", "out_of_range", "queue_full",
    };
    if (r == AW_OK) {
        return "ok";
    }
    if ((int)r < 0 || r >= AW_N_REASONS) {
        return "unknown";
    }
    return names[r];
}

static int prim_size(aw_kind_t k)
{
    switch (k) {
    case AW_I8:
    case AW_BYTE:
    case AW_BOOL:
        return 1;
    case AW_I16:
        return 2;
    case AW_I32:
    case AW_F32:
        return 4;
    case AW_I64:
    case AW_F64:
        return 8;
    default:
        return 0;
    }
}

/* A primitive's value as a double (integers exactly up to 2^53). */
static double prim_value(aw_kind_t k, const uint8_t *p, int64_t *ival)
{
    uint64_t u = get_be(p, prim_size(k));
    int64_t i = 0;
    double d;
    switch (k) {
    case AW_I8:
        i = (int8_t)(uint8_t)u;
        break;
    case AW_BYTE:
    case AW_BOOL:
        i = (int64_t)u;
        break;
    case AW_I16:
        i = (int16_t)(uint16_t)u;
        break;
    case AW_I32:
        i = (int32_t)(uint32_t)u;
        break;
    case AW_I64:
        i = (int64_t)u;
        break;
    case AW_F32: {
        uint32_t w = (uint32_t)u;
        float f;
        memcpy(&f, &w, sizeof f);
        *ival = 0;
        return (double)f;
    }
    case AW_F64:
        memcpy(&d, &u, sizeof d);
        *ival = 0;
        return d;
    default:
        break;
    }
    *ival = i;
    return (double)i;
}

static int is_float(aw_kind_t k) { return k == AW_F32 || k == AW_F64; }

static void set_err(aw_error_t *err, aw_reason_t r, int off, const char *path, const char *name, int idx)
{
    if (!err) {
        return;
    }
    err->reason = r;
    err->offset = off;
    if (name) {
        if (idx >= 0) {
            snprintf(err->field, sizeof err->field, "%s%s[%d]", path, name, idx);
        } else {
            snprintf(err->field, sizeof err->field, "%s%s", path, name);
        }
    } else {
        err->field[0] = '\0';
    }
}

/* Walks one struct at buf[pos..len); returns the position after it, or -(reason+1). */
static int walk(const aw_struct_t *s, const uint8_t *buf, int pos, int len, int depth, const char *path,
                aw_error_t *err)
{
    int64_t ivals[AW_MAX_FIELDS];
    int fi;
    if (depth > AW_MAX_DEPTH || s->n_fields > AW_MAX_FIELDS) {
        set_err(err, AW_BAD_COUNT, pos, path, s->name, -1);
        return -(AW_BAD_COUNT + 1);
    }
    for (fi = 0; fi < s->n_fields; fi++) {
        const aw_field_t *f = &s->fields[fi];
        int64_t n = 1;
        int64_t e;
        ivals[fi] = 0;
        if (f->is_array) {
            n = f->fixed_len > 0 ? f->fixed_len : ivals[f->count_field];
        }
        for (e = 0; e < n; e++) {
            int idx = f->is_array ? (int)e : -1;
            if (f->kind == AW_STRUCT) {
                char sub[96];
                if (idx >= 0) {
                    snprintf(sub, sizeof sub, "%s%s[%d].", path, f->name, idx);
                } else {
                    snprintf(sub, sizeof sub, "%s%s.", path, f->name);
                }
                pos = walk(f->sub, buf, pos, len, depth + 1, sub, err);
                if (pos < 0) {
                    return pos;
                }
            } else if (f->kind == AW_STRING) {
                int64_t slen;
                if (len - pos < 4) {
                    set_err(err, AW_TRUNCATED, pos, path, f->name, idx);
                    return -(AW_TRUNCATED + 1);
                }
                slen = (int32_t)(uint32_t)get_be(buf + pos, 4);
                if (slen < 1 || slen > AW_STRING_MAX) {
                    set_err(err, AW_BAD_STRING, pos, path, f->name, idx);
                    return -(AW_BAD_STRING + 1);
                }
                pos += 4;
                if (len - pos < slen) {
                    set_err(err, AW_TRUNCATED, pos, path, f->name, idx);
                    return -(AW_TRUNCATED + 1);
                }
                /* exactly one terminator, at the end */
                if (memchr(buf + pos, 0, (size_t)slen) != buf + pos + slen - 1) {
                    set_err(err, AW_BAD_STRING, pos, path, f->name, idx);
                    return -(AW_BAD_STRING + 1);
                }
                pos += (int)slen;
            } else {
                int sz = prim_size(f->kind);
                int64_t iv;
                double v;
                if (len - pos < sz) {
                    set_err(err, AW_TRUNCATED, pos, path, f->name, idx);
                    return -(AW_TRUNCATED + 1);
                }
                v = prim_value(f->kind, buf + pos, &iv);
                if (is_float(f->kind) && !isfinite(v)) {
                    set_err(err, AW_NONFINITE, pos, path, f->name, idx);
                    return -(AW_NONFINITE + 1);
                }
                if (f->n_enum > 0) {
                    int k, ok = 0;
                    for (k = 0; k < f->n_enum; k++) {
                        ok |= f->enum_vals[k] == iv;
                    }
                    if (!ok) {
                        set_err(err, AW_BAD_ENUM, pos, path, f->name, idx);
                        return -(AW_BAD_ENUM + 1);
                    }
                }
                if (f->has_range && (v < f->range_lo || v > f->range_hi)) {
                    /* a count out of range is its own reason: the array would be unbounded */
                    int is_count = 0, k;
                    for (k = fi + 1; k < s->n_fields; k++) {
                        is_count |= s->fields[k].count_field == fi;
                    }
                    aw_reason_t r = is_count ? AW_BAD_COUNT : AW_OUT_OF_RANGE;
                    set_err(err, r, pos, path, f->name, idx);
                    return -((int)r + 1);
                }
                if (!f->is_array) {
                    ivals[fi] = iv;
                }
                pos += sz;
            }
        }
    }
    return pos;
}

aw_reason_t aw_check(const aw_type_t *t, const void *buf, int len, aw_error_t *err)
{
    const uint8_t *b = (const uint8_t *)buf;
    int64_t h;
    int pos;
    if (err) {
        err->reason = AW_OK;
        err->offset = 0;
        err->field[0] = '\0';
    }
    if (!t || !buf || len < 8) {
        set_err(err, AW_TRUNCATED, 0, "", NULL, -1);
        return AW_TRUNCATED;
    }
    h = aw_fingerprint(b, len);
    if (h != t->get_hash()) {
        aw_reason_t r = aw_type_by_hash(h) ? AW_WRONG_TYPE : AW_FINGERPRINT;
        set_err(err, r, 0, "", NULL, -1);
        return r;
    }
    if (len > t->max_size) {
        set_err(err, AW_OVERSIZED, t->max_size, "", NULL, -1);
        return AW_OVERSIZED;
    }
    pos = walk(t->schema, b, 8, len, 0, "", err);
    if (pos < 0) {
        return (aw_reason_t)(-pos - 1);
    }
    if (pos != len) {
        set_err(err, AW_OVERSIZED, pos, "", NULL, -1);
        return AW_OVERSIZED;
    }
    return AW_OK;
}

aw_reason_t aw_decode(const aw_type_t *t, const void *buf, int len, void *msg, aw_error_t *err)
{
    aw_reason_t r = aw_check(t, buf, len, err);
    if (r != AW_OK) {
        return r;
    }
    if (t->decode(buf, 0, len, msg) != len) {
        /* cannot happen after a passing check; treat as truncated */
        set_err(err, AW_TRUNCATED, 0, "", NULL, -1);
        return AW_TRUNCATED;
    }
    return AW_OK;
}

/* ---- CSV ---------------------------------------------------------------- */

static int field_columns(const aw_field_t *f)
{
    int per = f->kind == AW_STRUCT ? f->sub->n_columns : 1;
    return per * f->max_len;
}

static void header_struct(FILE *out, const aw_struct_t *s, const char *prefix, int *first, int depth)
{
    int fi, e;
    if (depth > AW_MAX_DEPTH) {
        return;
    }
    for (fi = 0; fi < s->n_fields; fi++) {
        const aw_field_t *f = &s->fields[fi];
        for (e = 0; e < f->max_len; e++) {
            char name[160];
            if (f->is_array) {
                snprintf(name, sizeof name, "%s%s_%d", prefix, f->name, e);
            } else {
                snprintf(name, sizeof name, "%s%s", prefix, f->name);
            }
            if (f->kind == AW_STRUCT) {
                char sub[168];
                snprintf(sub, sizeof sub, "%s.", name);
                header_struct(out, f->sub, sub, first, depth + 1);
            } else {
                fprintf(out, "%s%s", *first ? "" : ",", name);
                *first = 0;
            }
        }
    }
}

void aw_csv_header(FILE *f, const aw_type_t *t)
{
    int first = 1;
    header_struct(f, t->schema, "", &first, 0);
}

static void empty_cells(FILE *out, int n, int *first)
{
    int i;
    for (i = 0; i < n; i++) {
        fputs(*first ? "" : ",", out);
        *first = 0;
    }
}

/* Emits the values of one struct (already checked); returns the new position or -1. */
static int row_struct(FILE *out, const aw_struct_t *s, const uint8_t *buf, int pos, int len, int *first, int depth)
{
    int64_t ivals[AW_MAX_FIELDS];
    int fi;
    if (depth > AW_MAX_DEPTH || s->n_fields > AW_MAX_FIELDS) {
        return -1;
    }
    for (fi = 0; fi < s->n_fields; fi++) {
        const aw_field_t *f = &s->fields[fi];
        int64_t n = 1, e;
        ivals[fi] = 0;
        if (f->is_array) {
            n = f->fixed_len > 0 ? f->fixed_len : ivals[f->count_field];
        }
        if (n < 0 || n > f->max_len) {
            return -1;
        }
        for (e = 0; e < n; e++) {
            if (f->kind == AW_STRUCT) {
                pos = row_struct(out, f->sub, buf, pos, len, first, depth + 1);
                if (pos < 0) {
                    return -1;
                }
            } else if (f->kind == AW_STRING) {
                int32_t slen;
                int k;
                if (len - pos < 4) {
                    return -1;
                }
                slen = (int32_t)(uint32_t)get_be(buf + pos, 4);
                pos += 4;
                if (slen < 1 || len - pos < slen) {
                    return -1;
                }
                fputs(*first ? "\"" : ",\"", out);
                *first = 0;
                for (k = 0; k < slen - 1; k++) {
                    char c = (char)buf[pos + k];
                    if (c == '"') {
                        fputc('"', out);
                    }
                    fputc(c, out);
                }
                fputc('"', out);
                pos += slen;
            } else {
                int sz = prim_size(f->kind);
                int64_t iv;
                double v;
                if (len - pos < sz) {
                    return -1;
                }
                v = prim_value(f->kind, buf + pos, &iv);
                fputs(*first ? "" : ",", out);
                *first = 0;
                if (f->kind == AW_F64) {
                    fprintf(out, "%.17g", v);
                } else if (f->kind == AW_F32) {
                    fprintf(out, "%.9g", v);
                } else {
                    fprintf(out, "%lld", (long long)iv);
                }
                if (!f->is_array) {
                    ivals[fi] = iv;
                }
                pos += sz;
            }
        }
        if (f->is_array && n < f->max_len) {
            empty_cells(out, (int)(f->max_len - n) * (field_columns(f) / f->max_len), first);
        }
    }
    return pos;
}

int aw_csv_row(FILE *f, const aw_type_t *t, const void *buf, int len)
{
    int first = 1;
    if (aw_check(t, buf, len, NULL) != AW_OK) {
        return -1;
    }
    return row_struct(f, t->schema, (const uint8_t *)buf, 8, len, &first, 0) == len ? 0 : -1;
}

/* ---- random messages ---------------------------------------------------- */

static uint64_t rng_next(aw_rng_t *r)
{
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static double rng_unit(aw_rng_t *r) { return (double)(rng_next(r) >> 11) * (1.0 / 9007199254740992.0); }

static int random_struct(const aw_struct_t *s, aw_rng_t *rng, uint8_t *buf, int pos, int maxlen, int depth)
{
    int64_t ivals[AW_MAX_FIELDS];
    int fi;
    if (depth > AW_MAX_DEPTH || s->n_fields > AW_MAX_FIELDS) {
        return -1;
    }
    for (fi = 0; fi < s->n_fields; fi++) {
        const aw_field_t *f = &s->fields[fi];
        int64_t n = 1, e;
        ivals[fi] = 0;
        if (f->is_array) {
            n = f->fixed_len > 0 ? f->fixed_len : ivals[f->count_field];
        }
        for (e = 0; e < n; e++) {
            if (f->kind == AW_STRUCT) {
                pos = random_struct(f->sub, rng, buf, pos, maxlen, depth + 1);
                if (pos < 0) {
                    return -1;
                }
            } else if (f->kind == AW_STRING) {
                int slen = 1 + (int)(rng_next(rng) % 24u), k;
                if (maxlen - pos < 4 + slen) {
                    return -1;
                }
                put_be(buf + pos, 4, (uint64_t)slen);
                pos += 4;
                for (k = 0; k < slen - 1; k++) {
                    buf[pos + k] = (uint8_t)('a' + rng_next(rng) % 26u);
                }
                buf[pos + slen - 1] = 0;
                pos += slen;
            } else {
                int sz = prim_size(f->kind);
                int64_t iv;
                uint64_t raw;
                if (maxlen - pos < sz) {
                    return -1;
                }
                if (is_float(f->kind)) {
                    double lo = f->has_range ? f->range_lo : -1000.0;
                    double hi = f->has_range ? f->range_hi : 1000.0;
                    double v = lo + (hi - lo) * rng_unit(rng);
                    if (f->kind == AW_F64) {
                        memcpy(&raw, &v, sizeof raw);
                    } else {
                        float fv = (float)v;
                        uint32_t w;
                        memcpy(&w, &fv, sizeof w);
                        raw = w;
                    }
                    iv = 0;
                } else {
                    int bits = sz * 8;
                    if (f->n_enum > 0) {
                        iv = f->enum_vals[rng_next(rng) % (uint64_t)f->n_enum];
                    } else if (f->has_range) {
                        int64_t lo = (int64_t)f->range_lo, hi = (int64_t)f->range_hi;
                        iv = lo + (int64_t)(rng_next(rng) % (uint64_t)(hi - lo + 1));
                    } else if (f->kind == AW_BOOL) {
                        iv = (int64_t)(rng_next(rng) & 1u);
                    } else {
                        iv = (int64_t)(rng_next(rng) >> (64 - bits + 1)); /* non-negative, fits */
                        if (rng_next(rng) & 1u) {
                            iv = -iv;
                        }
                        if (f->kind == AW_BYTE) {
                            iv &= 0xff;
                        }
                    }
                    raw = (uint64_t)iv;
                }
                put_be(buf + pos, sz, raw);
                if (!f->is_array) {
                    ivals[fi] = iv;
                }
                pos += sz;
            }
        }
    }
    return pos;
}

int aw_random(const aw_type_t *t, aw_rng_t *rng, void *buf, int maxlen)
{
    uint8_t *b = (uint8_t *)buf;
    if (maxlen < 8) {
        return -1;
    }
    put_be(b, 8, (uint64_t)t->get_hash());
    return random_struct(t->schema, rng, b, 8, maxlen, 0);
}
