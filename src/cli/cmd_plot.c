/*
 * cmd_plot.c — `archsim plot RESULT.json DIR` (the four SVG pictures) and `archsim export
 * RESULT.json DIR` (the CSV tables) from a saved result.
 *
 * The result is decoded with codec_result_from_json; the metrics are recomputed from its samples
 * with the scene's own stop rules (cli_analyse, arch_result_analyse), so a saved result gives the same pictures and
 * numbers as the live run. Nothing is written to stdout.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "plotout.h"

static const char plot_usage[] =
    "usage: archsim plot RESULT.json DIR\n"
    "  Draw waveform.svg, track.svg, limit_cycle.svg and kymograph.svg of a saved result (from\n"
    "  `archsim run --out`, or - for stdin) into DIR (created if missing).\n";

static const char export_usage[] =
    "usage: archsim export RESULT.json DIR\n"
    "  Write waveform.csv (one row per sample per joint), curvature.csv (time-averaged |kappa|\n"
    "  along the flagellum), metrics.csv (one row) and beats.csv (the metrics of the window\n"
    "  ending at each beat: how they approach the limit cycle) of a saved result into DIR.\n";

/* Shared body: parse "RESULT DIR", load the result, analyse it, then write with fn. */
static int with_result(const char *cmd, const char *usage, int argc, char **argv,
                       int (*fn)(const char *, const arch_scene *, const arch_samples *,
                                 const arch_metrics *))
{
    const char *pos[2];
    int npos = 0;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        }
        if (argv[i][0] == '-' && argv[i][1] != '\0') {
            cli_message("%s: unknown option %s\n%s", cmd, argv[i], usage);
            return CLI_EXIT_USAGE;
        }
        if (npos == 2) {
            cli_message("%s: too many arguments\n%s", cmd, usage);
            return CLI_EXIT_USAGE;
        }
        pos[npos++] = argv[i];
    }
    if (npos != 2) {
        cli_message("%s: needs RESULT.json and DIR\n%s", cmd, usage);
        return CLI_EXIT_USAGE;
    }

    char *text = NULL;
    size_t len = 0;
    int rc = cli_read_file(pos[0], &text, &len);
    if (rc != CLI_EXIT_OK)
        return rc;
    json_error_t jerr;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
    free(text);
    if (!root) {
        cli_message("%s: %s: line %d: %s", cmd, pos[0], jerr.line, jerr.text);
        return CLI_EXIT_USAGE;
    }
    arch_scene sc;
    arch_result res;
    arch_error err;
    arch_error_clear(&err);
    arch_status st = codec_result_from_json(root, &sc, &res, &err);
    json_decref(root);
    if (st != ARCH_OK) {
        cli_print_error(&err);
        return st == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
    }
    rc = cli_analyse(&sc, &res);
    if (rc == CLI_EXIT_OK)
        rc = fn(pos[1], &sc, &res.samples, &res.metrics);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return rc;
}

int cli_cmd_plot(int argc, char **argv)
{
    return with_result("plot", plot_usage, argc, argv, cli_write_plots);
}

int cli_cmd_export(int argc, char **argv)
{
    return with_result("export", export_usage, argc, argv, cli_write_tables);
}
