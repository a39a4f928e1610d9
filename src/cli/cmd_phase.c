/*
 * cmd_phase.c — `archsim phase TABLE.csv OUT.svg`: a sweep table (cmd_sweep.c) drawn as a phase
 * map (render_svg_phase, render.h: the same picture as GET /v1/sweeps/{id}/phase.svg).
 *
 * Defaults are the paper's Fig. 2b axes: x = params.kappa_c, y = params.M (increasing upwards);
 * --x COL --y COL name any two grid columns.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char usage[] =
    "usage: archsim phase TABLE.csv OUT.svg [--x COLUMN] [--y COLUMN] [--title TEXT] [--markdown]\n"
    "  Draw the table.csv of `archsim sweep` as a grid of cells: x = params.kappa_c and\n"
    "  y = params.M by default, each cell coloured by beat_class with vsl_per_beat_L printed.\n"
    "  --markdown also prints the same grid as a Markdown table on stdout.\n";

int cli_cmd_phase(int argc, char **argv)
{
    const char *pos[2], *xcol = "params.kappa_c", *ycol = "params.M", *value;
    const char *title = "Beat class and vsl_per_beat";
    int npos = 0, markdown = 0;
    for (int i = 1; i < argc; ++i) {
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--markdown") == 0) {
            markdown = 1;
        } else if ((m = cli_option(argc, argv, &i, "--x", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            xcol = value;
        } else if ((m = cli_option(argc, argv, &i, "--y", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            ycol = value;
        } else if ((m = cli_option(argc, argv, &i, "--title", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            title = value;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            cli_message("phase: unknown option %s\n%s", argv[i], usage);
            return CLI_EXIT_USAGE;
        } else if (npos == 2) {
            cli_message("phase: too many arguments\n%s", usage);
            return CLI_EXIT_USAGE;
        } else {
            pos[npos++] = argv[i];
        }
    }
    if (npos != 2) {
        cli_message("phase: needs TABLE.csv and OUT.svg\n%s", usage);
        return CLI_EXIT_USAGE;
    }
    char *text = NULL;
    size_t len = 0;
    int rc = cli_read_file(pos[0], &text, &len);
    if (rc != CLI_EXIT_OK)
        return rc;
    render_table c;
    rc = cli_table_parse(text, pos[0], &c);
    cli_output out;
    codec_buf svg, md;
    codec_buf_init(&svg, NULL, NULL);
    codec_buf_init(&md, NULL, NULL);
    if (rc == CLI_EXIT_OK) {
        arch_error err;
        arch_status st = render_svg_phase(&c, xcol, ycol, title, &svg, markdown ? &md : NULL, &err);
        if (st != ARCH_OK) {
            cli_message("phase: %s", err.message);
            rc = st == ARCH_EINVAL ? CLI_EXIT_USAGE : CLI_EXIT_INTERNAL;
        } else if (markdown) {
            fputs(md.data ? md.data : "", stdout);
        }
    }
    if (rc == CLI_EXIT_OK && (rc = cli_output_open(&out, pos[1])) == CLI_EXIT_OK) {
        cli_output_write(&out, svg.data ? svg.data : "", svg.len);
        rc = cli_output_commit(&out);
    }
    codec_buf_fini(&md);
    codec_buf_fini(&svg);
    render_table_fini(&c);
    free(text);
    return rc;
}
