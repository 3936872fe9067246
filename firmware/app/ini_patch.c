#include "ini_patch.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Start of the line after p (or the terminator). */
static char *next_line(char *p)
{
    char *nl = strchr(p, '\n');
    return nl ? nl + 1 : p + strlen(p);
}

/* True when the line at p is "[name]" (spaces allowed). */
static int is_section(const char *p, const char *name)
{
    while (*p == ' ' || *p == '\t') {
        p++;
    }
    if (*p != '[') {
        return 0;
    }
    p++;
    size_t n = strlen(name);
    if (strncmp(p, name, n) != 0) {
        return 0;
    }
    return p[n] == ']';
}

static int is_any_section(const char *p)
{
    while (*p == ' ' || *p == '\t') {
        p++;
    }
    return *p == '[';
}

/* True when the line at p sets key. */
static int is_key(const char *p, const char *key)
{
    while (*p == ' ' || *p == '\t') {
        p++;
    }
    size_t n = strlen(key);
    if (strncmp(p, key, n) != 0) {
        return 0;
    }
    p += n;
    while (*p == ' ' || *p == '\t') {
        p++;
    }
    return *p == '=' || *p == ':';
}

static int splice(char *text, size_t cap, char *at, size_t remove, const char *insert)
{
    size_t len = strlen(text), ins = strlen(insert);
    if (len - remove + ins + 1 > cap) {
        return -1;
    }
    memmove(at + ins, at + remove, len - (size_t)(at - text) - remove + 1);
    memcpy(at, insert, ins);
    return 0;
}

int ini_patch_set(char *text, size_t cap, const char *section, const char *key, const char *value)
{
    char line[256];
    snprintf(line, sizeof line, "%s = %s\n", key, value);
    char *p = text;
    while (*p) {
        if (is_section(p, section)) {
            char *body = next_line(p);
            char *q = body;
            while (*q && !is_any_section(q)) {
                if (is_key(q, key)) {
                    return splice(text, cap, q, (size_t)(next_line(q) - q), line);
                }
                q = next_line(q);
            }
            return splice(text, cap, body, 0, line);
        }
        p = next_line(p);
    }
    char block[320];
    size_t len = strlen(text);
    snprintf(block, sizeof block, "%s[%s]\n%s", (len > 0 && text[len - 1] != '\n') ? "\n" : "", section, line);
    return splice(text, cap, text + len, 0, block);
}

char *ini_patch_read_file(const char *path, size_t extra, size_t *cap)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        return NULL;
    }
    if (fseek(f, 0, SEEK_END) != 0) {
        fclose(f);
        return NULL;
    }
    long n = ftell(f);
    if (n < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return NULL;
    }
    size_t c = (size_t)n + extra + 1;
    char *buf = malloc(c);
    if (buf == NULL) {
        fclose(f);
        return NULL;
    }
    size_t got = fread(buf, 1, (size_t)n, f);
    fclose(f);
    buf[got] = '\0';
    *cap = c;
    return buf;
}
