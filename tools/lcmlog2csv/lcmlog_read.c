#include "lcmlog_read.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

static int64_t be(const uint8_t *p, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; i++) {
        v = (v << 8) | p[i];
    }
    if (n == 4) {
        return (int32_t)(uint32_t)v;
    }
    return (int64_t)v;
}

int lcmlog_open(lcmlog_reader_t *r, const char *path)
{
    memset(r, 0, sizeof *r);
    r->last_eventnum = -1;
    r->f = fopen(path, "rb");
    if (r->f == NULL) {
        return -1;
    }
    if (fseeko(r->f, 0, SEEK_END) != 0 || (r->size = ftello(r->f)) < 0 || fseeko(r->f, 0, SEEK_SET) != 0) {
        int e = errno;
        fclose(r->f);
        r->f = NULL;
        errno = e;
        return -1;
    }
    return 0;
}

void lcmlog_close(lcmlog_reader_t *r)
{
    if (r->f) {
        fclose(r->f);
    }
    free(r->buf);
    memset(r, 0, sizeof *r);
}

/* Offset of the next sync word at or after from (-1: none before the end). Leaves the file position undefined. */
static int64_t find_sync(lcmlog_reader_t *r, int64_t from)
{
    if (fseeko(r->f, from, SEEK_SET) != 0) {
        return -1;
    }
    uint32_t w = 0;
    int64_t off = from;
    int have = 0, c;
    while ((c = getc(r->f)) != EOF) {
        w = (w << 8) | (uint32_t)c;
        off++;
        if (++have >= 4 && w == LCMLOG_SYNC) {
            return off - 4;
        }
    }
    return -1;
}

static int read_at(lcmlog_reader_t *r, int64_t off, void *dst, size_t n)
{
    if (fseeko(r->f, off, SEEK_SET) != 0) {
        return -1;
    }
    return fread(dst, 1, n, r->f) == n ? 0 : -1;
}

/* Fills dmg as garbage from off to the next sync word after off (or the end); moves the reader there. */
static lcmlog_status_t garbage(lcmlog_reader_t *r, int64_t off, const char *what, lcmlog_damage_t *dmg)
{
    int64_t next = find_sync(r, off + 1);
    if (next < 0) {
        next = r->size;
    }
    dmg->offset = off;
    dmg->length = next - off;
    dmg->needed = 0;
    dmg->after_event = r->last_eventnum;
    dmg->what = what;
    r->off = next;
    return LCMLOG_GARBAGE;
}

lcmlog_status_t lcmlog_next(lcmlog_reader_t *r, lcmlog_event_t *ev, lcmlog_damage_t *dmg)
{
    if (r->done || r->off >= r->size) {
        r->done = 1;
        return LCMLOG_END;
    }
    int64_t off = r->off;
    int64_t left = r->size - off;
    uint8_t hdr[28];
    size_t got = left < 28 ? (size_t)left : 28;
    if (read_at(r, off, hdr, got) != 0) {
        return LCMLOG_IO_ERROR;
    }
    static const uint8_t sync[4] = {0xED, 0xA1, 0xDA, 0x01};
    size_t cmp = got < 4 ? got : 4;
    if (memcmp(hdr, sync, cmp) != 0) {
        return garbage(r, off, "garbage (no sync word)", dmg);
    }
    if (got < 28) {
        /* the start of an event header, then the end of the file */
        dmg->offset = off;
        dmg->length = (int64_t)got;
        dmg->needed = 28;
        dmg->after_event = r->last_eventnum;
        dmg->what = "cut mid-header";
        r->done = 1;
        return LCMLOG_TRUNCATED;
    }
    int64_t eventnum = be(hdr + 4, 8), ts = be(hdr + 12, 8);
    int32_t chlen = (int32_t)be(hdr + 20, 4), dlen = (int32_t)be(hdr + 24, 4);
    if (chlen <= 0 || chlen >= LCMLOG_MAX_CHANNEL) {
        return garbage(r, off, "bad header (channel length)", dmg);
    }
    if (dlen < 0 || dlen > LCMLOG_MAX_DATA) {
        return garbage(r, off, "bad header (data length)", dmg);
    }
    int64_t need = 28 + (int64_t)chlen + dlen;
    if (need > left) {
        if (find_sync(r, off + 1) >= 0) {
            return garbage(r, off, "bad header (runs past the next events)", dmg);
        }
        dmg->offset = off;
        dmg->length = left;
        dmg->needed = need;
        dmg->after_event = r->last_eventnum;
        dmg->what = "cut mid-payload";
        r->done = 1;
        return LCMLOG_TRUNCATED;
    }
    size_t body = (size_t)chlen + (size_t)dlen;
    if (body > r->cap) {
        uint8_t *nb = realloc(r->buf, body);
        if (nb == NULL) {
            return LCMLOG_IO_ERROR;
        }
        r->buf = nb;
        r->cap = body;
    }
    if (read_at(r, off + 28, r->buf, body) != 0) {
        return LCMLOG_IO_ERROR;
    }
    if (memchr(r->buf, '\0', (size_t)chlen) != NULL) {
        return garbage(r, off, "bad header (NUL in the channel name)", dmg);
    }
    memcpy(ev->channel, r->buf, (size_t)chlen);
    ev->channel[chlen] = '\0';
    ev->eventnum = eventnum;
    ev->timestamp_us = ts;
    ev->offset = off;
    ev->datalen = dlen;
    ev->data = r->buf + chlen;
    r->off = off + need;
    r->last_eventnum = eventnum;
    return LCMLOG_EVENT;
}
