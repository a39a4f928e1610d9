/*
 * cli_sweep.c — what the local sweep (cmd_sweep.c) and the Slurm one (cmd_sweep_slurm.c) share
 * in the command line: DIR/table.csv written from the grid's rows, and releasing a sweep. The
 * grid itself (points, scenes, keys, table lines) is src/campaign's (campaign_sweep).
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sweep.h"

int sweep_table_write(const sweep *sw)
{
    size_t n = strlen(sw->dir) + sizeof "/table.csv";
    char *path = malloc(n);
    cli_output out;
    if (!path) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    snprintf(path, n, "%s/table.csv", sw->dir);
    int rc = cli_output_open(&out, path);
    free(path);
    if (rc != CLI_EXIT_OK)
        return rc;
    FILE *fp = out.fp;
    const campaign_sweep *g = &sw->grid;
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    campaign_sweep_table_head(g, &b);
    for (size_t p = 0; p < g->n_points; ++p) {
        campaign_sweep_table_line(g, p, &b);
        if (b.len >= CODEC_BUF_FLUSH || p + 1 == g->n_points) {
            if (b.data)
                fputs(b.data, fp);
            codec_buf_reset(&b);
        }
    }
    if (codec_buf_status(&b) != ARCH_OK) {
        out.failed = 1;
        out.errno_saved = ENOMEM;
    }
    codec_buf_fini(&b);
    if (ferror(fp)) {
        out.failed = 1;
        out.errno_saved = errno;
    }
    return cli_output_commit(&out);
}

void sweep_fini(sweep *sw)
{
    campaign_sweep_fini(&sw->grid);
    free(sw->points_dir);
    json_decref(sw->plan);
    sw->points_dir = NULL;
    sw->plan = NULL;
}
