/*
 * cli_axis.c — a field path with a list of values: `archsim sweep --grid` and `archsim chain
 * --step` (comma lists and a:step:b ranges).
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static int axis_push(cli_axis *ax, const char *text, size_t len)
{
    char **v = realloc(ax->values, (ax->n + 1) * sizeof *v);
    if (!v)
        return -1;
    ax->values = v;
    if (!(v[ax->n] = malloc(len + 1)))
        return -1;
    memcpy(v[ax->n], text, len);
    v[ax->n][len] = '\0';
    ax->n++;
    return 0;
}

int cli_parse_real(const char *s, double *out)
{
    char *end;
    errno = 0;
    *out = strtod(s, &end);
    return end != s && *end == '\0' && errno == 0 && isfinite(*out) ? 0 : -1;
}

/* Expand "a:step:b" (b included when it is reached to 1e-9 steps) into ax. The values are
 * rounded to 12 significant digits so that 1:0.1:2 gives 1.3, not 1.3000000000000003. */
static int axis_range(cli_axis *ax, const char *item)
{
    char buf[128], *p1, *p2;
    double a, step, b;
    if (strlen(item) >= sizeof buf)
        return -1;
    strcpy(buf, item);
    if (!(p1 = strchr(buf, ':')) || !(p2 = strchr(p1 + 1, ':')) || strchr(p2 + 1, ':'))
        return -1;
    *p1++ = '\0';
    *p2++ = '\0';
    if (cli_parse_real(buf, &a) || cli_parse_real(p1, &step) || cli_parse_real(p2, &b) || step == 0.0 ||
        (b - a) / step < 0.0)
        return -1;
    double count = floor((b - a) / step + 1e-9) + 1.0;
    if (count > CLI_AXIS_MAX_VALUES)
        return -1;
    for (size_t i = 0; i < (size_t)count; ++i) {
        char tmp[40], out[CODEC_REAL_MAX];
        snprintf(tmp, sizeof tmp, "%.12g", a + (double)i * step);
        size_t n = codec_format_real(strtod(tmp, NULL), out);
        if (axis_push(ax, out, n))
            return -2;
    }
    return 0;
}

/* "path=v1,a:step:b,..." into ax. Returns CLI_EXIT_OK, CLI_EXIT_USAGE or CLI_EXIT_INTERNAL
 * (message printed). */
int cli_axis_parse(cli_axis *ax, const char *spec, const char *what)
{
    const char *eq = strchr(spec, '=');
    memset(ax, 0, sizeof *ax);
    if (!eq || eq == spec || eq[1] == '\0') {
        cli_message("%s %s: expected path=values", what, spec);
        return CLI_EXIT_USAGE;
    }
    ax->path = spec;
    ax->path_len = (size_t)(eq - spec);
    for (const char *item = eq + 1; *item;) {
        const char *comma = strchr(item, ',');
        size_t len = comma ? (size_t)(comma - item) : strlen(item);
        char one[128];
        if (len == 0 || len >= sizeof one) {
            cli_message("%s %s: empty or overlong value", what, spec);
            return CLI_EXIT_USAGE;
        }
        memcpy(one, item, len);
        one[len] = '\0';
        int r = strchr(one, ':') ? axis_range(ax, one) : axis_push(ax, one, len);
        if (r == -1 && strchr(one, ':')) {
            cli_message("%s %s: '%s' is not a range a:step:b with b reachable from a", what,
                        spec, one);
            return CLI_EXIT_USAGE;
        }
        if (r != 0) {
            cli_message("out of memory");
            return CLI_EXIT_INTERNAL;
        }
        item += len + (comma ? 1 : 0);
        if (comma && *item == '\0') {
            cli_message("%s %s: trailing comma", what, spec);
            return CLI_EXIT_USAGE;
        }
    }
    return CLI_EXIT_OK;
}

void cli_axis_fini(cli_axis *ax)
{
    for (size_t k = 0; k < ax->n; ++k)
        free(ax->values[k]);
    free(ax->values);
    ax->values = NULL;
    ax->n = 0;
}

size_t cli_axis_label(const cli_axis *ax, size_t i, int first, char *buf, size_t cap)
{
    const char *name = ax->path;
    for (size_t k = 0; k < ax->path_len; ++k)
        if (ax->path[k] == '.')
            name = ax->path + k + 1;
    int len = (int)(ax->path_len - (size_t)(name - ax->path));
    int w = snprintf(buf, cap, "%s%.*s=%s", first ? "" : " ", len, name, ax->values[i]);
    return w < 0 ? 0 : (size_t)w < cap ? (size_t)w : cap - 1;
}
