/* The CAN backend registry of can.h: the built-in backends (SocketCAN, loopback) and the ones a
 * program registers, opened by a URL-like name. Kept apart from can.c so that a program (or a fuzz
 * target) using one backend directly links no other. */
#include <stdio.h>
#include <string.h>

#include "can.h"
#include "can_loopback.h"

static can_err_t open_socketcan(can_if_t *c, const char *arg, char *err, int errlen)
{
    return can_socketcan_open(c, arg, err, errlen);
}

static const can_backend_t socketcan_backend = {"socketcan", "IFACE: a SocketCAN interface (vcan0, can0)",
                                                open_socketcan};
static const can_backend_t loopback_backend = {"loopback", "NAME: an in-memory bus registered under NAME (tests)",
                                               can_loopback_open_named};
/* slot 0 and 1: the built-ins; the rest: can_register_backend (process-wide, set up before the loop) */
static const can_backend_t *registry[CAN_MAX_BACKENDS] = {&socketcan_backend, &loopback_backend};

static const can_backend_t *find_backend(const char *scheme, size_t len)
{
    for (int i = 0; i < CAN_MAX_BACKENDS; i++) {
        const can_backend_t *b = registry[i];
        if (b != NULL && strlen(b->scheme) == len && strncmp(b->scheme, scheme, len) == 0) {
            return b;
        }
    }
    return NULL;
}

can_err_t can_register_backend(const can_backend_t *b)
{
    if (b == NULL || b->scheme == NULL || b->scheme[0] == '\0' || b->open == NULL ||
        find_backend(b->scheme, strlen(b->scheme)) != NULL) {
        return CAN_E_ARG;
    }
    for (int i = 0; i < CAN_MAX_BACKENDS; i++) {
        if (registry[i] == NULL) {
            registry[i] = b;
            return CAN_OK;
        }
    }
    return CAN_E_FULL;
}

can_err_t can_open(can_if_t *c, const char *name, char *err, int errlen)
{
    if (err != NULL && errlen > 0) {
        err[0] = '\0';
    }
    if (c == NULL || name == NULL || name[0] == '\0') {
        if (err != NULL) {
            snprintf(err, (size_t)errlen, "no CAN interface named");
        }
        return CAN_E_ARG;
    }
    const char *colon = strchr(name, ':');
    size_t len = colon ? (size_t)(colon - name) : strlen(name);
    const char *arg = colon ? colon + 1 : "";
    const can_backend_t *b = find_backend(name, len);
    if (b == NULL && colon == NULL) {
        b = &socketcan_backend; /* a bare interface name */
        arg = name;
    }
    if (b == NULL) {
        if (err != NULL) {
            int w = snprintf(err, (size_t)errlen, "CAN '%s': no backend '%.*s' in this program (it has:", name,
                             (int)len, name);
            for (int i = 0; i < CAN_MAX_BACKENDS && w > 0 && w < errlen; i++) {
                if (registry[i] != NULL) {
                    w += snprintf(err + w, (size_t)(errlen - w), " %s:", registry[i]->scheme);
                }
            }
            if (w > 0 && w < errlen) {
                snprintf(err + w, (size_t)(errlen - w), ")");
            }
        }
        return CAN_E_NO_BACKEND;
    }
    return b->open(c, arg, err, errlen);
}
