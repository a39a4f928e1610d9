/* errors.c — the engine's error vocabulary, generated from ARCH_STATUS_TABLE in arch.h. */
#include <math.h>
#include <string.h>
#include <time.h>

#include "arch.h"
#include "arch_int.h"

static const char *const messages[] = {
#define ARCH_X_MSG(name, slug, msg) msg,
    ARCH_STATUS_TABLE(ARCH_X_MSG)
#undef ARCH_X_MSG
};

static const char *const slugs[] = {
#define ARCH_X_SLUG(name, slug, msg) slug,
    ARCH_STATUS_TABLE(ARCH_X_SLUG)
#undef ARCH_X_SLUG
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

void arch_error_clear(arch_error *err)
{
    if (!err)
        return;
    memset(err, 0, sizeof *err);
    err->code = ARCH_OK;
    err->t = NAN;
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
