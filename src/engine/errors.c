/* errors.c — the engine's error vocabulary (slugs, messages, kinds), generated from
 * ARCH_STATUS_TABLE in arch.h. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "arch.h"
#include "arch_int.h"

static const char *const messages[] = {
#define ARCH_X_MSG(name, slug, kind, cut, msg) msg,
    ARCH_STATUS_TABLE(ARCH_X_MSG)
#undef ARCH_X_MSG
};

static const char *const slugs[] = {
#define ARCH_X_SLUG(name, slug, kind, cut, msg) slug,
    ARCH_STATUS_TABLE(ARCH_X_SLUG)
#undef ARCH_X_SLUG
};

static const arch_status_kind kinds[] = {
#define ARCH_X_KIND(name, slug, kind, cut, msg) kind,
    ARCH_STATUS_TABLE(ARCH_X_KIND)
#undef ARCH_X_KIND
};

static const unsigned char cuts[] = {
#define ARCH_X_CUT(name, slug, kind, cut, msg) cut,
    ARCH_STATUS_TABLE(ARCH_X_CUT)
#undef ARCH_X_CUT
};

const char *arch_strerror(arch_status code)
{
    if ((int)code < 0 || code >= ARCH_STATUS_COUNT)
        return "unknown status";
    return messages[code];
}

const char *arch_status_name(arch_status code)
{
    if ((int)code < 0 || code >= ARCH_STATUS_COUNT)
        return "unknown";
    return slugs[code];
}

arch_status arch_status_named(const char *name)
{
    for (int k = 0; name && k < ARCH_STATUS_COUNT; ++k)
        if (strcmp(name, slugs[k]) == 0)
            return (arch_status)k;
    return ARCH_STATUS_COUNT;
}

arch_status_kind arch_status_kind_of(arch_status code)
{
    if ((int)code < 0 || code >= ARCH_STATUS_COUNT)
        return ARCH_KIND_UNKNOWN;
    return kinds[code];
}

int arch_status_cut(arch_status code)
{
    if ((int)code < 0 || code >= ARCH_STATUS_COUNT)
        return 0;
    return cuts[code];
}

void arch_error_clear(arch_error *err)
{
    if (!err)
        return;
    memset(err, 0, sizeof *err);
    err->code = ARCH_OK;
    err->t = NAN;
}

arch_status arch_error_set(arch_error *err, arch_status code, const char *field, const char *fmt,
                           ...)
{
    if (!err)
        return code;
    arch_error_clear(err);
    err->code = code;
    snprintf(err->field, sizeof err->field, "%s", field ? field : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
    return code;
}

const char *arch_version(void)
{
    return ARCH_VERSION_STRING;
}

int arch_model_version(void)
{
    return ARCH_MODEL_VERSION;
}

double arch_wall_clock(void)
{
    struct timespec ts;
    if (timespec_get(&ts, TIME_UTC) != TIME_UTC)
        return 0.0;
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
