/* plotout.c — analysis, pictures and tables of a run written into a directory (plotout.h). */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "plotout.h"
#include "render.h"

int cli_analyse(const arch_scene *sc, arch_result *res)
{
    arch_error err;
    arch_error_clear(&err);
    arch_status rc = arch_result_analyse(sc, res, &err);
    if (rc != ARCH_OK) {
        cli_print_error(&err);
        return rc == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_FAILURE;
    }
    return CLI_EXIT_OK;
}

int cli_write_buf(const char *dir, const char *name, const codec_buf *buf)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *path = malloc(n);
    if (!path) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    snprintf(path, n, "%s/%s", dir, name);
    cli_output out;
    int rc = cli_output_open(&out, path);
    if (rc == CLI_EXIT_OK) {
        cli_output_write(&out, buf->data ? buf->data : "", buf->len);
        rc = cli_output_commit(&out);
    }
    free(path);
    return rc;
}

int cli_write_plots(const char *dir, const arch_scene *sc, const arch_samples *s,
                    const arch_metrics *m)
{
    (void)sc; /* the pictures need only the samples and metrics */
    int rc = cli_make_dir(dir);
    codec_buf buf;
    codec_buf_init(&buf, NULL, NULL);
    for (size_t k = 0; k < RENDER_PLOT_COUNT && rc == CLI_EXIT_OK; ++k) {
        const render_plot *pl = &render_plots[k];
        char name[48];
        snprintf(name, sizeof name, "%s.svg", pl->name);
        arch_error err;
        arch_error_clear(&err);
        codec_buf_reset(&buf);
        arch_status st = pl->draw(s, m, &buf, &err);
        if (st == ARCH_EINVAL) {
            cli_message("%s skipped: %s", name, err.message);
            continue;
        }
        if (st != ARCH_OK) {
            cli_print_error(&err);
            rc = CLI_EXIT_INTERNAL;
            break;
        }
        rc = cli_write_buf(dir, name, &buf);
    }
    codec_buf_fini(&buf);
    return rc;
}

int cli_write_tables(const char *dir, const arch_scene *sc, const arch_samples *s,
                     const arch_metrics *m)
{
    int rc = cli_make_dir(dir);
    codec_buf buf;
    codec_buf_init(&buf, NULL, NULL);
    arch_beat_opts bo;
    arch_scene_beat_opts(sc, &bo);
    for (int k = 0; k < 4 && rc == CLI_EXIT_OK; ++k) {
        static const char *const names[4] = {"waveform.csv", "curvature.csv", "metrics.csv",
                                             "beats.csv"};
        arch_error err;
        arch_error_clear(&err);
        codec_buf_reset(&buf);
        arch_status st = k == 0   ? render_csv_waveform(s, &buf, &err)
                         : k == 1 ? render_csv_curvature(m, &buf, &err)
                         : k == 2 ? render_csv_metrics(m, &buf, &err)
                                  : render_csv_beats(s, &bo, &buf, &err);
        if (st != ARCH_OK) {
            cli_print_error(&err);
            rc = st == ARCH_EINVAL ? CLI_EXIT_FAILURE : CLI_EXIT_INTERNAL;
            break;
        }
        rc = cli_write_buf(dir, names[k], &buf);
    }
    codec_buf_fini(&buf);
    return rc;
}
