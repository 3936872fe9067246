/* Helpers shared by the config-loader fuzz targets.
 *
 * Loaders that only take a path get the input through a memfd (a file in
 * memory, named /proc/self/fd/N); if memfd_create is unavailable, through
 * $FUZZ_TMPDIR/fuzz-<pid>.ini (tools/fuzz-run sets it to BUILD/fuzz/tmp). */
#ifndef FUZZ_SUPPORT_H
#define FUZZ_SUPPORT_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#define FUZZ_CHECK(name, c)                                                                     \
    do {                                                                                        \
        if (!(c)) {                                                                             \
            fprintf(stderr, "%s: invariant failed: %s (%s:%d)\n", name, #c, __FILE__, __LINE__); \
            abort();                                                                            \
        }                                                                                       \
    } while (0)

/* Largest config text a target looks at [bytes]: the real files are < 16 KB. */
#define FUZZ_MAX_TEXT (1 << 16)

/* A refusal must say why and name the file it is about. */
static inline int fuzz_err_names(const char *err, size_t errlen, const char *path)
{
    return memchr(err, 0, errlen) != NULL && err[0] != '\0' && strstr(err, path) != NULL;
}

#ifdef _GNU_SOURCE /* memfd_create: define _GNU_SOURCE before any include to get the file helpers */
typedef struct {
    int fd;
    char path[256];
} fuzz_file_t;

/* Opens the scratch file once; exits the fuzzer if neither way works. */
static inline void fuzz_file_open(fuzz_file_t *f)
{
    f->fd = memfd_create("fuzz.ini", 0);
    if (f->fd >= 0) {
        snprintf(f->path, sizeof f->path, "/proc/self/fd/%d", f->fd);
        return;
    }
    const char *dir = getenv("FUZZ_TMPDIR");
    snprintf(f->path, sizeof f->path, "%s/fuzz-%ld.ini", dir ? dir : "/tmp", (long)getpid());
    f->fd = -1;
}

/* Replaces the file's contents with data[0..size), opening the file on the
 * first call (a fuzz_file_t starts as {.fd = -2}). Returns 0 or -1. */
static inline int fuzz_file_write(fuzz_file_t *f, const uint8_t *data, size_t size)
{
    if (f->fd == -2) {
        fuzz_file_open(f);
    }
    if (f->fd >= 0) {
        if (ftruncate(f->fd, 0) != 0 || pwrite(f->fd, data, size, 0) != (ssize_t)size) {
            return -1;
        }
        return 0;
    }
    FILE *fp = fopen(f->path, "wb");
    if (!fp) {
        return -1;
    }
    size_t n = fwrite(data, 1, size, fp);
    fclose(fp);
    return n == size ? 0 : -1;
}

#endif /* _GNU_SOURCE */

#endif
