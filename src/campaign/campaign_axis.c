/*
 * campaign_axis.c — a field path with a list of values (comma lists and a:step:b ranges): one
 * grid axis of a sweep (`archsim sweep --grid`, POST /v1/sweeps "grid"), the --step list of a
 * chain; and the cartesian product of axes.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"

static int axis_push(campaign_axis *ax, const char *text, size_t len)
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

int campaign_parse_real(const char *s, double *out)
{
    char *end;
    errno = 0;
    *out = strtod(s, &end);
    return end != s && *end == '\0' && errno == 0 && isfinite(*out) ? 0 : -1;
}

/* Expand "a:step:b" (b included when it is reached to 1e-9 steps) into ax. The values are
 * rounded to 12 significant digits so that 1:0.1:2 gives 1.3, not 1.3000000000000003.
 * Returns 0, -1 (not such a range, or too many values: -3) or -2 (out of memory). */
static int axis_range(campaign_axis *ax, const char *item)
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
    if (campaign_parse_real(buf, &a) || campaign_parse_real(p1, &step) ||
        campaign_parse_real(p2, &b) || step == 0.0 || (b - a) / step < 0.0)
        return -1;
    double count = floor((b - a) / step + 1e-9) + 1.0;
    if (count + (double)ax->n > CAMPAIGN_AXIS_MAX_VALUES)
        return -3;
    for (size_t i = 0; i < (size_t)count; ++i) {
        char tmp[40], out[CODEC_REAL_MAX];
        snprintf(tmp, sizeof tmp, "%.12g", a + (double)i * step);
        size_t n = codec_format_real(strtod(tmp, NULL), out);
        if (axis_push(ax, out, n))
            return -2;
    }
    return 0;
}

arch_status campaign_axis_parse(campaign_axis *ax, const char *spec, arch_error *err)
{
    const char *eq = strchr(spec, '=');
    memset(ax, 0, sizeof *ax);
    if (!eq || eq == spec || eq[1] == '\0')
        return arch_error_set(err, ARCH_EINVAL, NULL, "%.300s: expected path=values", spec);
    ax->path = spec;
    ax->path_len = (size_t)(eq - spec);
    for (const char *item = eq + 1; *item;) {
        const char *comma = strchr(item, ',');
        size_t len = comma ? (size_t)(comma - item) : strlen(item);
        char one[128];
        if (len == 0 || len >= sizeof one)
            return arch_error_set(err, ARCH_EINVAL, NULL, "%.300s: empty or overlong value", spec);
        memcpy(one, item, len);
        one[len] = '\0';
        int r = strchr(one, ':') ? axis_range(ax, one)
                : ax->n >= CAMPAIGN_AXIS_MAX_VALUES ? -3
                                                   : axis_push(ax, one, len);
        if (r == -1)
            return arch_error_set(err, ARCH_EINVAL, NULL,
                                  "%.200s: '%s' is not a range a:step:b with b reachable from a",
                                  spec, one);
        if (r == -3) {
            return arch_error_set(err, ARCH_EINVAL, NULL, "%.300s: more than %d values", spec,
                                  CAMPAIGN_AXIS_MAX_VALUES);
        }
        if (r != 0)
            return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
        item += len + (comma ? 1 : 0);
        if (comma && *item == '\0')
            return arch_error_set(err, ARCH_EINVAL, NULL, "%.300s: trailing comma", spec);
    }
    return ARCH_OK;
}

void campaign_axis_fini(campaign_axis *ax)
{
    for (size_t k = 0; k < ax->n; ++k)
        free(ax->values[k]);
    free(ax->values);
    ax->values = NULL;
    ax->n = 0;
}

size_t campaign_axis_label(const campaign_axis *ax, size_t i, int first, char *buf, size_t cap)
{
    const char *name = ax->path;
    for (size_t k = 0; k < ax->path_len; ++k)
        if (ax->path[k] == '.')
            name = ax->path + k + 1;
    int len = (int)(ax->path_len - (size_t)(name - ax->path));
    int w = snprintf(buf, cap, "%s%.*s=%s", first ? "" : " ", len, name, ax->values[i]);
    return w < 0 ? 0 : (size_t)w < cap ? (size_t)w : cap - 1;
}

arch_status campaign_grid_size(const campaign_axis *axes, size_t n_axes, size_t max, size_t *n)
{
    size_t total = 1;
    for (size_t a = 0; a < n_axes; ++a) {
        if (axes[a].n && total > SIZE_MAX / axes[a].n) {
            *n = SIZE_MAX;
            return ARCH_EINVAL;
        }
        total *= axes[a].n;
        if (total > max) {
            *n = total;
            return ARCH_EINVAL;
        }
    }
    *n = total;
    return ARCH_OK;
}

size_t campaign_grid_index(const campaign_axis *axes, size_t n_axes, size_t p, size_t a)
{
    for (size_t b = n_axes; b-- > a + 1;)
        p /= axes[b].n;
    return p % axes[a].n;
}

arch_status campaign_point_scene(const json_t *base, const char *const *paths, const size_t *lens,
                                 const char *const *values, size_t n, const char *extra_set,
                                 arch_scene *sc, arch_error *err)
{
    arch_error_clear(err);
    arch_scene_init(sc);
    json_t *root = json_deep_copy(base);
    arch_status st = root ? ARCH_OK : ARCH_ENOMEM;
    for (size_t a = 0; a < n && st == ARCH_OK; ++a) {
        if (!values[a])
            continue;
        size_t len = lens[a] + strlen(values[a]) + 2;
        char *assign = malloc(len);
        if (!assign) {
            st = ARCH_ENOMEM;
            break;
        }
        snprintf(assign, len, "%.*s=%s", (int)lens[a], paths[a], values[a]);
        st = codec_scene_override(root, assign, err);
        free(assign);
    }
    if (st == ARCH_OK && extra_set)
        st = codec_scene_override(root, extra_set, err);
    if (st == ARCH_OK) {
        arch_scene_fini(sc);
        st = codec_scene_from_json(root, sc, err);
    }
    if (st == ARCH_ENOMEM) {
        err->code = ARCH_ENOMEM;
        snprintf(err->message, sizeof err->message, "out of memory");
    }
    json_decref(root);
    return st;
}
