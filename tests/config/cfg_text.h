/*
 * cfg_text.h - building broken INI texts for the loader tests: one key set
 * to a value inside its section (the line replaced, or added after the
 * section header, or the section appended), without duplicating a section or
 * a key (the INI reader refuses both, so appending "[goal1]\nkey = x" no
 * longer overrides anything).
 */
#ifndef TESTS_CFG_TEXT_H
#define TESTS_CFG_TEXT_H

#include <stdio.h>
#include <string.h>

/* out (capacity cap) = base with "key = value" in [section]. Returns out. */
static inline char *cfg_text_set(char *out, size_t cap, const char *base, const char *section, const char *key,
                                 const char *value)
{
    char hdr[96];
    snprintf(hdr, sizeof hdr, "[%s]\n", section);
    const char *h = base;
    while ((h = strstr(h, hdr)) != NULL && h != base && h[-1] != '\n') {
        h++;
    }
    if (h == NULL) {
        snprintf(out, cap, "%s%s%s = %s\n", base, hdr, key, value);
        return out;
    }
    const char *body = h + strlen(hdr);
    const char *end = strstr(body, "\n[");
    end = end ? end + 1 : body + strlen(body);
    size_t kl = strlen(key);
    for (const char *l = body; l < end; l = strchr(l, '\n') + 1) {
        if (strncmp(l, key, kl) == 0 && (l[kl] == ' ' || l[kl] == '=')) {
            const char *nl = strchr(l, '\n');
            snprintf(out, cap, "%.*s%s = %s%s", (int)(l - base), base, key, value, nl ? nl : "\n");
            return out;
        }
    }
    snprintf(out, cap, "%.*s%s = %s\n%s", (int)(body - base), base, key, value, body);
    return out;
}

/* out = base with the first `from` replaced by `to`. Returns out. */
static inline char *cfg_text_replace(char *out, size_t cap, const char *base, const char *from, const char *to)
{
    const char *p = strstr(base, from);
    if (p == NULL) {
        snprintf(out, cap, "%s", base);
        return out;
    }
    snprintf(out, cap, "%.*s%s%s", (int)(p - base), base, to, p + strlen(from));
    return out;
}

#endif
