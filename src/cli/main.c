/*
 * main.c — the archsim executable: process set-up and the subcommand table.
 *
 * To add a subcommand, add one line to `commands` (and its prototype to cli.h).
 */
#include <nettle/version.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"

#ifndef ARCHSIM_GIT_DESCRIBE
#define ARCHSIM_GIT_DESCRIBE "unknown"
#endif

/* OpenBLAS is limited to one thread: parallelism is across runs (docs/architecture.md, "Threads
 * and processes"). */
void openblas_set_num_threads(int num_threads);

static int cmd_help(int argc, char **argv);

static const cli_command commands[] = {
    {"run", cli_cmd_run, "integrate a scene and write the result JSON"},
    {"scene", cli_cmd_scene, "print a scene as used (defaults filled), its canonical text or key"},
    {"fields", cli_cmd_fields, "list the scene fields with defaults, ranges and units"},
    {"plot", cli_cmd_plot, "draw the SVG pictures of a saved result into a directory"},
    {"export", cli_cmd_export, "write the waveform and metrics of a saved result as CSV"},
    {"sweep", cli_cmd_sweep, "run a scene over a grid of field values, resumable, into a table"},
    {"chain", cli_cmd_chain, "run parameter steps in order, each from the previous final state"},
    {"cusp", cli_cmd_cusp, "the cusp surface: kappa_c up and down by continuation per M, folds"},
    {"hysteresis", cli_cmd_hysteresis, "draw chain tables' up and down branches; where they coexist"},
    {"study", cli_cmd_study, "accuracy study: ladders of Q, head, eps, rtol against a reference"},
    {"phase", cli_cmd_phase, "draw a sweep table as an SVG phase map (class and vsl per cell)"},
    {"fit", cli_cmd_fit, "rank stored results against a tracked cell's mean |kappa|, then refine"},
    {"db", cli_cmd_db, "merge, export, stats, vacuum, check a result database"},
    {"serve", cli_cmd_serve, "run the archsimd daemon (same flags as archsimd)"},
    {"version", cli_cmd_version, "print the program, model and library versions"},
    {"help", cmd_help, "this list, or `archsim help CMD` for one subcommand's usage"},
    /* Internal: what the batch scripts of `archsim sweep --slurm` and of archsimd's Slurm
     * executor run (docs/slurm.md). */
    {"_sweep-task", cli_cmd_sweep_task, NULL},
    {"_sweep-collect", cli_cmd_sweep_collect, NULL},
    {"_job-task", cli_cmd_job_task, NULL},
};
#define N_COMMANDS (sizeof commands / sizeof commands[0])

static const cli_command *find_command(const char *name)
{
    for (size_t i = 0; i < N_COMMANDS; ++i)
        if (strcmp(commands[i].name, name) == 0)
            return &commands[i];
    return NULL;
}

static void print_usage(FILE *fp)
{
    fprintf(fp, "usage: archsim COMMAND [ARGS...]\n\ncommands:\n");
    for (size_t i = 0; i < N_COMMANDS; ++i)
        if (commands[i].summary)
            fprintf(fp, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(fp, "\nexit codes:\n");
#define CLI_X_DOC(name, value, doc) fprintf(fp, "  %3d  %s\n", value, doc);
    CLI_EXIT_TABLE(CLI_X_DOC)
#undef CLI_X_DOC
}

static int cmd_help(int argc, char **argv)
{
    if (argc < 2) {
        print_usage(stdout);
        return CLI_EXIT_OK;
    }
    const cli_command *c = find_command(argv[1]);
    if (!c || c->fn == cmd_help) {
        cli_message("help: unknown command '%s'", argv[1]);
        return CLI_EXIT_USAGE;
    }
    char *sub[] = {argv[1], "--help", NULL};
    return c->fn(2, sub);
}

int cli_cmd_version(int argc, char **argv)
{
    (void)argv;
    if (argc > 1) {
        cli_message("version: takes no arguments");
        return CLI_EXIT_USAGE;
    }
    printf("archsim %s (%s)\nmodel version %d\njansson %s, nettle %d.%d\n", arch_version(),
           ARCHSIM_GIT_DESCRIBE, arch_model_version(), JANSSON_VERSION, NETTLE_VERSION_MAJOR,
           NETTLE_VERSION_MINOR);
    return fflush(stdout) == 0 ? CLI_EXIT_OK : CLI_EXIT_IO;
}

int main(int argc, char **argv)
{
    openblas_set_num_threads(1);
    codec_global_init();
    if (argc < 2) {
        print_usage(stderr);
        return CLI_EXIT_USAGE;
    }
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0)
        name = "help";
    else if (strcmp(name, "--version") == 0)
        name = "version";
    const cli_command *c = find_command(name);
    if (!c) {
        cli_message("unknown command '%s' (try 'archsim help')", argv[1]);
        return CLI_EXIT_USAGE;
    }
    return c->fn(argc - 1, argv + 1);
}
