/*
 * armlcm_wire.h - bounded checking, CSV flattening and random generation of
 * armlcm messages straight on their LCM wire bytes.
 *
 * lcm-gen's decoders trust their input (a negative or huge array count is
 * passed to malloc, strings are not checked for a terminator), so every
 * decoder that sees outside bytes calls aw_check() first: it walks the bytes
 * with the schema generated from the .lcm files (build/gen/lcmtypes/
 * armlcm_schema.c, by armlcm_schema_gen.py) and enforces the fingerprint,
 * the exact length, array maxima, string bounds, finite numbers, enum values
 * and documented ranges. A message that passes decodes safely with the
 * generated armlcm_*_decode and allocates at most the type's max size.
 *
 * Wire format (LCM): big-endian; an 8-byte fingerprint, then the fields in
 * declaration order; nested structs inline without fingerprint; strings as
 * int32 length (including the NUL) + bytes.
 *
 * Host-side code (hal, tools, tests): uses stdio for CSV.
 */
#ifndef ARMLCM_WIRE_H
#define ARMLCM_WIRE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/** Longest string accepted, in bytes including the terminator. */
#define AW_STRING_MAX 256
/** Deepest nesting of structs the walker follows (the types use 3). */
#define AW_MAX_DEPTH 6
/** Most fields in one struct. */
#define AW_MAX_FIELDS 48

typedef enum { AW_I8, AW_I16, AW_I32, AW_I64, AW_BYTE, AW_BOOL, AW_F32, AW_F64, AW_STRING, AW_STRUCT } aw_kind_t;

/** Why a message was rejected; the values are armlcm.lcm_channel_stats_t's REASON_*. */
typedef enum {
    AW_OK = -1,
    AW_TRUNCATED = 0,
    AW_OVERSIZED = 1,
    AW_FINGERPRINT = 2,
    AW_WRONG_TYPE = 3,
    AW_BAD_COUNT = 4,
    AW_BAD_STRING = 5,
    AW_NONFINITE = 6,
    AW_BAD_ENUM = 7,
    AW_OUT_OF_RANGE = 8,
    AW_QUEUE_FULL = 9,
    AW_N_REASONS = 10
} aw_reason_t;

typedef struct aw_struct aw_struct_t;

/** One field of a struct, as declared in its .lcm file. */
typedef struct {
    const char *name;
    aw_kind_t kind;
    const aw_struct_t *sub; /* AW_STRUCT: the nested struct */
    int is_array;           /* 1: declared with a dimension */
    int fixed_len;          /* > 0: fixed-size array */
    int count_field;        /* variable array: index of its count field, else -1 */
    int max_len;            /* elements at most (1 for scalars) */
    int n_enum;             /* > 0: allowed values */
    const int64_t *enum_vals;
    int has_range;          /* 1: value must lie in [range_lo, range_hi] */
    double range_lo, range_hi;
    const char *comment;    /* the .lcm comment: unit and meaning */
} aw_field_t;

struct aw_struct {
    const char *name;      /* e.g. "joint_state_t" */
    int n_fields;
    const aw_field_t *fields;
    int max_size;          /* encoded size at the maxima, without fingerprint [bytes] */
    int n_columns;         /* leaf values at the maxima = CSV columns */
};

/** A top-level type: schema plus the generated functions behind void pointers. */
typedef struct {
    const char *name;            /* "armlcm.joint_state_t" (lcm-spy's name) */
    const aw_struct_t *schema;
    int64_t (*get_hash)(void);
    size_t struct_size;          /* sizeof(armlcm_x_t) */
    int max_size;                /* largest valid message, with fingerprint [bytes] */
    int (*decode)(const void *buf, int offset, int maxlen, void *msg);
    int (*encode)(void *buf, int offset, int maxlen, const void *msg);
    int (*encoded_size)(const void *msg);
    int (*decode_cleanup)(void *msg);
} aw_type_t;

extern const aw_type_t armlcm_types[];
extern const int armlcm_n_types;

/** Details of a rejection, for logs and tests. */
typedef struct {
    aw_reason_t reason;
    int offset;       /* byte offset where it was found */
    char field[96];   /* dotted path of the field, "" for whole-message reasons */
} aw_error_t;

/** The registered type with this name ("armlcm.x_t" or "x_t"), or NULL. */
const aw_type_t *aw_type_by_name(const char *name);

/** The registered type with this fingerprint, or NULL. */
const aw_type_t *aw_type_by_hash(int64_t hash);

/** Reads the fingerprint of a message (0 if len < 8). */
int64_t aw_fingerprint(const void *buf, int len);

/** Short name of a reason ("truncated", ...; "ok" for AW_OK). */
const char *aw_reason_name(aw_reason_t r);

/**
 * Checks len bytes against type t (see the top of the file). Returns AW_OK
 * or the reason; fills *err (may be NULL) with where.
 */
aw_reason_t aw_check(const aw_type_t *t, const void *buf, int len, aw_error_t *err);

/**
 * Checked decode: aw_check, then t->decode into msg (t->struct_size bytes).
 * On AW_OK the caller owns msg's allocations (t->decode_cleanup).
 */
aw_reason_t aw_decode(const aw_type_t *t, const void *buf, int len, void *msg, aw_error_t *err);

/** Writes the CSV header of t's columns (no newline), names like "a.b_3". */
void aw_csv_header(FILE *f, const aw_type_t *t);

/**
 * Writes one CSV row (no newline) of a message that passed aw_check: every
 * column of the header, arrays padded with empty cells up to their maxima,
 * doubles with 17 significant digits (exact round trip). Returns 0 or -1.
 */
int aw_csv_row(FILE *f, const aw_type_t *t, const void *buf, int len);

/** splitmix64 state for aw_random. */
typedef struct {
    uint64_t s;
} aw_rng_t;

/**
 * Writes a random valid message of type t into buf (fingerprint included):
 * counts up to their maxima, enum and range fields inside their sets,
 * printable strings. Returns its length or -1 if maxlen is too small.
 */
int aw_random(const aw_type_t *t, aw_rng_t *rng, void *buf, int maxlen);

#endif
