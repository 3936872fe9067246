/*
 * ini_patch.h - set "key = value" in a section of an INI text (used to apply
 * a scenario's [controller_set] overrides to a controller file before its
 * own loader parses it, so the loader's checks apply to the result).
 */
#ifndef ARM_INI_PATCH_H
#define ARM_INI_PATCH_H

#include <stddef.h>

/**
 * In text (NUL-terminated, capacity cap bytes), replaces the line of `key`
 * inside [section] by "key = value", adds it after the section header if the
 * section lacks it, or appends the section. Returns 0, or -1 when the result
 * does not fit cap.
 */
int ini_patch_set(char *text, size_t cap, const char *section, const char *key, const char *value);

/** Reads a whole file into a malloc'ed buffer of at least extra spare bytes (*cap set). NULL on error. */
char *ini_patch_read_file(const char *path, size_t extra, size_t *cap);

#endif
