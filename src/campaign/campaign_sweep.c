/*
 * campaign_sweep.c — a sweep's grid and points (contract in campaign.h, "A sweep"): each
 * point's scene and key, its label, the table's lines, shared by `archsim sweep`, its Slurm
 * array tasks and its merge job, so that all three make the same scenes and keys.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdlib.h>
#include <string.h>

#include "campaign.h"

size_t campaign_sweep_index(const campaign_sweep *g, size_t p, size_t a)
{
    return campaign_grid_index(g->axes, g->n_axes, p, a);
}

arch_status campaign_sweep_scene(const campaign_sweep *g, size_t p, arch_scene *sc,
                                 arch_error *err)
{
    const char *paths[CAMPAIGN_SWEEP_MAX_AXES], *values[CAMPAIGN_SWEEP_MAX_AXES];
    size_t lens[CAMPAIGN_SWEEP_MAX_AXES];
    for (size_t a = 0; a < g->n_axes; ++a) {
        paths[a] = g->axes[a].path;
        lens[a] = g->axes[a].path_len;
        values[a] = g->axes[a].values[campaign_sweep_index(g, p, a)];
    }
    return campaign_point_scene(g->base, paths, lens, values, g->n_axes,
                                g->budget_set[0] ? g->budget_set : NULL, sc, err);
}

arch_status campaign_sweep_decode(campaign_sweep *g, size_t p)
{
    campaign_sweep_point *pt = &g->points[p];
    arch_scene sc;
    arch_error err;
    arch_error_clear(&err);
    memset(pt, 0, sizeof *pt);
    campaign_row_init(&pt->row);
    arch_status st = campaign_sweep_scene(g, p, &sc, &err);
    if (st == ARCH_OK) {
        st = codec_cache_key(&sc, NULL, pt->key);
        arch_scene_fini(&sc);
    }
    if (st == ARCH_ENOMEM)
        return st;
    if (st != ARCH_OK) {
        pt->key[0] = '\0';
        pt->state = CAMPAIGN_POINT_DONE;
        campaign_row_invalid(&pt->row, &err);
    }
    return ARCH_OK;
}

void campaign_sweep_label(const campaign_sweep *g, size_t p, char *buf, size_t cap)
{
    size_t used = 0;
    buf[0] = '\0';
    for (size_t a = 0; a < g->n_axes && used < cap; ++a)
        used += campaign_axis_label(&g->axes[a], campaign_sweep_index(g, p, a), a == 0,
                                    buf + used, cap - used);
}

void campaign_sweep_table_head(const campaign_sweep *g, codec_buf *b)
{
    const char *paths[CAMPAIGN_SWEEP_MAX_AXES];
    size_t lens[CAMPAIGN_SWEEP_MAX_AXES];
    for (size_t a = 0; a < g->n_axes; ++a) {
        paths[a] = g->axes[a].path;
        lens[a] = g->axes[a].path_len;
    }
    campaign_table_head(b, paths, lens, g->n_axes);
}

void campaign_sweep_table_line(const campaign_sweep *g, size_t p, codec_buf *b)
{
    const char *values[CAMPAIGN_SWEEP_MAX_AXES];
    const campaign_sweep_point *pt = &g->points[p];
    for (size_t a = 0; a < g->n_axes; ++a)
        values[a] = g->axes[a].values[campaign_sweep_index(g, p, a)];
    campaign_table_line(b, values, g->n_axes, &pt->row,
                        pt->state == CAMPAIGN_POINT_DONE ? pt->row.status : "", pt->key);
}

void campaign_sweep_fini(campaign_sweep *g)
{
    for (size_t a = 0; a < g->n_axes; ++a)
        campaign_axis_fini(&g->axes[a]);
    free(g->points);
    json_decref(g->base);
    g->points = NULL;
    g->base = NULL;
    g->n_axes = g->n_points = 0;
}
