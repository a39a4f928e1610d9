/*
 * cli.h — the archsim command line: the subcommand table's function type, the subcommands, the
 * exit codes and the helpers every subcommand shares (messages, scene loading, atomic output).
 *
 * Adding a subcommand: write cmd_<name>.c with `int cli_cmd_<name>(int argc, char **argv)`,
 * declare it below and add one line to the table in main.c. argv[0] is the subcommand's name;
 * the function returns the process exit code. Messages go to stderr as "archsim: ...", results
 * to stdout or a file; nothing but the result is ever written to stdout.
 *
 * Single-threaded; the SIGINT flag is the only process-wide state (cmd_run.c).
 */
#ifndef ARCHSIM_CLI_H
#define ARCHSIM_CLI_H

#include <stdio.h>

#include "arch.h"
#include "campaign.h"
#include "codec.h"
#include "render.h"

/* Exit codes. Engine failures get one code per class so that batch scripts (Slurm arrays) can
 * tell a numerical failure from a budget stop without parsing the result. */
#define CLI_EXIT_TABLE(X)                                                                         \
    X(CLI_EXIT_OK, 0, "success")                                                                  \
    X(CLI_EXIT_FAILURE, 1, "other failure (a subcommand's own error)")                            \
    X(CLI_EXIT_USAGE, 2, "bad usage, bad scene or bad --set")                                     \
    X(CLI_EXIT_IO, 3, "cannot read the input or write the output")                                \
    X(CLI_EXIT_CVODE, 10, "run ended: CVODE integrator failure (cvode)")                          \
    X(CLI_EXIT_SINGULAR, 11, "run ended: singular elastohydrodynamic system (singular)")          \
    X(CLI_EXIT_NONFINITE, 12, "run ended: non-finite value in the state (nonfinite)")             \
    X(CLI_EXIT_STEPS, 13, "run ended: step budget run.max_steps exhausted (step_budget)")         \
    X(CLI_EXIT_WALL, 14, "run ended: wall-clock budget run.wall_budget exhausted (wall_budget)")  \
    X(CLI_EXIT_CANCELED, 15, "run ended: interrupted by SIGINT or SIGTERM (canceled)")            \
    X(CLI_EXIT_CONTACT, 16, "run ended: self-contact (self_contact)")                             \
    X(CLI_EXIT_INTERNAL, 17, "internal error or out of memory (internal, nomem)")

enum {
#define CLI_X_ENUM(name, value, doc) name = value,
    CLI_EXIT_TABLE(CLI_X_ENUM)
#undef CLI_X_ENUM
};

/* Exit code for the status a run ended with (ARCH_EINVAL: CLI_EXIT_USAGE). */
int cli_exit_code(arch_status status);

/* One row of the subcommand table. */
typedef struct {
    const char *name;
    int (*fn)(int argc, char **argv);
    const char *summary; /* one line for `archsim help`; NULL: internal, not listed */
} cli_command;

int cli_cmd_run(int argc, char **argv);
int cli_cmd_scene(int argc, char **argv);
int cli_cmd_fields(int argc, char **argv);
int cli_cmd_version(int argc, char **argv);
int cli_cmd_plot(int argc, char **argv);   /* cmd_plot.c */
int cli_cmd_export(int argc, char **argv); /* cmd_plot.c */
int cli_cmd_db(int argc, char **argv);     /* cmd_db.c */
int cli_cmd_serve(int argc, char **argv);  /* cmd_serve.c */
int cli_cmd_sweep(int argc, char **argv);  /* cmd_sweep.c */
int cli_cmd_chain(int argc, char **argv);  /* cmd_chain.c */
int cli_cmd_cusp(int argc, char **argv);   /* cmd_cusp.c */
int cli_cmd_hysteresis(int argc, char **argv); /* cmd_hysteresis.c */
int cli_cmd_phase(int argc, char **argv);  /* cmd_phase.c */
int cli_cmd_study(int argc, char **argv);  /* cmd_study.c */
int cli_cmd_sweep_task(int argc, char **argv);    /* cmd_sweep_slurm.c: one Slurm array task */
int cli_cmd_sweep_collect(int argc, char **argv); /* cmd_sweep_slurm.c: the merge job */
int cli_cmd_job_task(int argc, char **argv); /* cmd_sweep_slurm.c: a job of archsimd's Slurm executor */
int cli_cmd_fit(int argc, char **argv);    /* cmd_fit.c */

/* ---------------------------------------------------------------------------------------------
 * Helpers (cli_util.c).
 * ------------------------------------------------------------------------------------------- */

/* "archsim: " + message + newline on stderr. */
void cli_message(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* "archsim: <field>: <detail>" (the message's leading repetition of the field dropped), or
 * "archsim: <message>" when there is no field. */
void cli_print_error(const arch_error *err);

/* Option matching for "--name VALUE" and "--name=VALUE". Returns 1 and sets *value (borrowed
 * from argv) if argv[*i] is the option, advancing *i past a separate value; 0 if argv[*i] is not
 * the option; -1 (message printed) if the value is missing. */
int cli_option(int argc, char **argv, int *i, const char *name, const char **value);

/* Read a whole file, or stdin for "-". *text is malloc'ed and NUL-terminated (the caller frees).
 * Returns CLI_EXIT_OK, or CLI_EXIT_IO with a message printed. */
int cli_read_file(const char *path, char **text, size_t *len);

/* Where a scene comes from: a file (or "-"), or the defaults; then --set overrides in order. */
typedef struct {
    const char *path;   /* NULL with defaults set */
    int defaults;       /* start from the default scene instead of reading path */
    const char **sets;  /* "path=value" strings, borrowed */
    size_t n_sets;
} cli_scene_source;

/* Parsing of the scene arguments shared by subcommands that take a scene: one positional
 * SCENE (a file or "-"), --defaults, and repeatable --set path=value. Not copyable (src.sets
 * points into the struct). */
#define CLI_MAX_SETS 256
typedef struct {
    cli_scene_source src;
    const char *sets[CLI_MAX_SETS];
} cli_scene_args;

void cli_scene_args_init(cli_scene_args *a);
/* Consume argv[*i] if it is a scene argument. Returns 1 (consumed; *i may advance), 0 (not a
 * scene argument: an option for the caller), or -1 (usage error, message printed). */
int cli_scene_arg(cli_scene_args *a, const char *cmd, int argc, char **argv, int *i);
/* After the loop: rejects SCENE with --defaults, makes a missing SCENE stdin. Returns
 * CLI_EXIT_OK or CLI_EXIT_USAGE (message printed). */
int cli_scene_args_finish(cli_scene_args *a, const char *cmd);

/* Load, override, decode and validate a scene. sc is initialised here and owned by the caller
 * on CLI_EXIT_OK (arch_scene_fini). Returns CLI_EXIT_OK, CLI_EXIT_USAGE (bad scene or --set,
 * message printed), CLI_EXIT_IO or CLI_EXIT_INTERNAL. */
int cli_load_scene(const cli_scene_source *src, arch_scene *sc);

/* The scene object of src before decoding: the file (or {} for --defaults) with the --set
 * overrides applied. *out is a new reference on CLI_EXIT_OK; else CLI_EXIT_USAGE, CLI_EXIT_IO or
 * CLI_EXIT_INTERNAL (message printed). */
int cli_scene_root(const cli_scene_source *src, json_t **out);

/* The result database `--from KEY` looks keys up in when --db is not given (the daemon's). */
#define CLI_DEFAULT_DB "archsim.db"

/* Continuation (cli_parent.c). The parent of --from: a result file, or a cache key (64 hex
 * digits that are not a file's name) looked up in the database db (NULL: CLI_DEFAULT_DB).
 * p is codec_parent_init'ed by the caller. Returns CLI_EXIT_OK, CLI_EXIT_USAGE (not a result,
 * no such key: message printed), CLI_EXIT_IO or CLI_EXIT_INTERNAL. */
int cli_load_parent(const char *from, const char *db, codec_parent *p);
/* The child's scene (codec_continue): src's file or --defaults when given, else the parent's
 * scene, then src's --set overrides, started from the parent's final state. sc is initialised
 * here, owned by the caller on CLI_EXIT_OK. CLI_EXIT_USAGE names the field for a parent that
 * ended in a failure, or a field that changes the state's size (numerics.Q, ...). */
int cli_load_child(const codec_parent *p, const cli_scene_source *src, arch_scene *sc);

/* Create directory dir (one level) unless it exists. Returns CLI_EXIT_OK or CLI_EXIT_IO (message
 * printed). */
int cli_make_dir(const char *dir);
/* arch_clock_fn: CLOCK_MONOTONIC in seconds (for the engine's wall budget and cost.wall). */
double cli_monotonic_clock(void *user);

/* SIGINT and SIGTERM while a command runs its steps in this process (chain, cusp): caught from
 * cli_stop_catch until cli_stop_release (which puts back the handlers it found; not nested), and
 * once one arrived cli_stop_requested() is true. cli_stop_progress is an arch_callbacks.progress
 * that asks the running step to stop (the engine ends it ARCH_ECANCELED). */
void cli_stop_catch(void);
void cli_stop_release(void);
int cli_stop_requested(void);
int cli_stop_progress(void *user, const arch_progress *p);
/* "DIR/KEY.json", malloc'ed (NULL when out of memory): where sweep and study keep one result. */
char *cli_key_path(const char *dir, const char *key);
/* Write the result JSON of sc and res atomically to "DIR/KEY.json" (cli_key_path). Returns
 * CLI_EXIT_OK, CLI_EXIT_IO (message printed) or CLI_EXIT_INTERNAL (out of memory, or the result
 * cannot be encoded). */
int cli_save_result(const char *dir, const char *key, const arch_scene *sc,
                    const arch_result *res);

/* The grid axes of a sweep and the --step list of a chain are campaign_axis (campaign.h):
 * "path=v1,a:step:b,..." into ax. Returns CLI_EXIT_OK, CLI_EXIT_USAGE or CLI_EXIT_INTERNAL
 * (message printed, prefixed with what: "sweep: --grid"). ax is campaign_axis_fini-able. */
int cli_axis_parse(campaign_axis *ax, const char *spec, const char *what);

/* Table rows (sweep and chain tables) are campaign_row (campaign.h). Fill row from the result
 * file at path. Returns 0, or -1 when the file is missing or unreadable (status "io", error
 * says why). */
int cli_row_read(const char *path, campaign_row *row);
/* The CAMPAIGN_ROW_HEADER cells of row (no leading or trailing comma). */
void cli_row_csv(FILE *fp, const campaign_row *row);
/* One CSV cell: quoted when it holds a comma, quote or line end. */
void cli_csv_text(FILE *fp, const char *s);
/* snprintf(dst, cap, "%s", src), "" for NULL. */
void cli_copy_text(char *dst, size_t cap, const char *src);

/* One continuation step (cli_step.c; `archsim chain`, `archsim cusp`): a campaign_step
 * (campaign.h, campaign_step_init), cached meaning found in the steps directory. */
typedef campaign_step cli_step;
/* The step whose scene is base (a scene object, borrowed; NULL only with a parent: the parent's
 * scene) with the overrides sets[0..n_sets), started from parent's final state (NULL: a fresh
 * start from the scene's initial shape). Its result is steps_dir/<key>.json: read when stored
 * (a stored step that ended canceled or wall_budget runs again), else run with cb when may_run
 * and saved there. Fills s. Returns CLI_EXIT_OK when the step ended ok, with next (when not
 * NULL, codec_parent_init'ed by the caller) holding its final state; otherwise the exit code of
 * how it ended (cli_exit_code: 16 for self_contact, ...), CLI_EXIT_USAGE for a refused scene
 * (row status invalid, error naming the field), CLI_EXIT_CANCELED when cb canceled it (nothing
 * stored), CLI_EXIT_FAILURE when it is not stored and may_run is 0 (s->run = 0, status
 * not_run), CLI_EXIT_IO / CLI_EXIT_INTERNAL. Prints only for those last two. */
int cli_step_do(const json_t *base, const char *const *sets, size_t n_sets,
                const codec_parent *parent, const char *steps_dir, int may_run,
                const arch_callbacks *cb, cli_step *s, codec_parent *next);

/* A CSV table the CLI wrote (sweep's table.csv, chain's chain.csv) is read as a render_table
 * (render.h): parse text, prefixing a message with name. Returns CLI_EXIT_OK, CLI_EXIT_USAGE
 * (ragged or empty table; message printed) or CLI_EXIT_INTERNAL. t is render_table_fini-able. */
int cli_table_parse(const char *text, const char *name, render_table *t);

/* An output that appears whole or not at all: a file written as a temporary in the same
 * directory and renamed over path on commit, or stdout (path NULL or "-"). */
typedef struct {
    FILE *fp;
    char *path;   /* final path, NULL for stdout */
    char *tmp;    /* temporary path, NULL for stdout and for a direct write */
    int direct;   /* path is a device or FIFO (/dev/null, a pipe): written in place, never
                   * replaced by a renamed temporary */
    int failed;   /* a write failed; errno_saved has why */
    int errno_saved;
} cli_output;

/* Returns CLI_EXIT_OK or CLI_EXIT_IO (message printed). */
int cli_output_open(cli_output *out, const char *path);
/* codec_write_fn-compatible sink; user is the cli_output. */
int cli_output_write(void *user, const char *data, size_t len);
/* Flush, close and rename into place. Returns CLI_EXIT_OK or CLI_EXIT_IO (message printed; the
 * temporary is removed). */
int cli_output_commit(cli_output *out);
/* Close and remove the temporary without touching path. Accepts a never-opened output. */
void cli_output_abort(cli_output *out);

#endif
