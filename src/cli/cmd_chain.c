/*
 * cmd_chain.c — `archsim chain`: an ordered list of parameter steps, each run from the previous
 * step's final state (continuation, model.md 0 D7), every step cached on disk.
 *
 *   archsim chain SCENE.json --step params.kappa_c=2.5:0.5:4.5,4:-0.5:2.5
 *                 [--step path=...] [--set path=value ...] [--from RESULT.json|KEY [--db FILE]]
 *                 [--wall-budget S] [--out DIR] [--quiet]
 *
 * Step i is the base scene (file or --defaults, then the --set overrides) with value i of every
 * --step list (all lists have one length) and run.wall_budget = S when given. Step 0 starts from
 * the scene's own initial shape, or from the --from parent (without SCENE / --defaults, each
 * step's scene is then its parent's with the step's values); step i > 0 from step i-1's final
 * state (exactly what `archsim run --from STEP_i-1.json --set ...` would run). Each result goes
 * to DIR/steps/<cache key>.json; its key's lineage is its parent's key (docs/cache.md), so a
 * repeated chain, or one that shares a prefix of steps, finds them there and runs nothing. A
 * stored step that ended on a wall budget or was canceled runs again (not deterministic).
 * DIR/chain.csv has one row per step (rewritten after every step).
 *
 * DESIGN. Steps are sequential by nature (each needs the one before), so they run in this
 * process, one at a time; the previous step's parent is read back from its result file, the
 * same path for a computed and a stored step. The first step that does not end ok stops the
 * chain: its row says how it ended, the later rows say not_run, the message names the step, and
 * the exit code is that step's (16 for self_contact, ...; 2 for a step whose scene is refused,
 * e.g. an override that changes numerics.Q).
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"

#define CHAIN_MAX_AXES 8

static const char usage[] =
    "usage: archsim chain [SCENE.json] [--defaults] [--set path=value ...]\n"
    "                     --step path=SPEC [--step ...] [--from RESULT.json|KEY [--db FILE]]\n"
    "                     [--wall-budget S] [--out DIR] [--quiet]\n"
    "  Run the scene once per step, each step from the previous step's final state (theta and\n"
    "  m copied, X0 and t reset). SPEC lists the step values in order, as for sweep --grid:\n"
    "  --step params.kappa_c=2.5:0.5:4.5,4:-0.5:2.5 is 2.5 3 ... 4.5 4 ... 2.5. Several --step\n"
    "  lists (all of one length) change several fields per step. The first step starts from\n"
    "  the scene's initial shape, or from --from (a result file or a cache key in the database\n"
    "  FILE, default archsim.db; without SCENE each step is then its parent's scene with the\n"
    "  step's values). Results go to DIR/steps/<cache key>.json (DIR defaults to\n"
    "  chain); a stored step is not run again. DIR/chain.csv: one row per step. The chain stops\n"
    "  at the first step that does not end ok; the exit code is that step's.\n";

typedef cli_step chain_step;

typedef struct {
    campaign_axis axes[CHAIN_MAX_AXES];
    size_t n_axes, n_steps;
    chain_step *steps;
    json_t *base;         /* the scene object with the --set overrides */
    char budget_set[64];  /* "run.wall_budget=S" or "" */
    const char *dir;
    char *steps_dir;
    int quiet;
} chain;

/* The overrides of step i: one per axis, then the budget. sets[] point into buf. */
static size_t step_sets(const chain *ch, size_t i, char buf[][192], const char **sets)
{
    size_t n = 0;
    for (size_t a = 0; a < ch->n_axes; ++a) {
        snprintf(buf[n], 192, "%.*s=%s", (int)ch->axes[a].path_len, ch->axes[a].path,
                 ch->axes[a].values[i]);
        sets[n] = buf[n];
        ++n;
    }
    if (ch->budget_set[0])
        sets[n++] = ch->budget_set;
    return n;
}

/* "kappa_c=3.5 M=900": the last path component of each axis and step i's value. */
static void step_label(const chain *ch, size_t i, char *buf, size_t cap)
{
    size_t used = 0;
    buf[0] = '\0';
    for (size_t a = 0; a < ch->n_axes && used < cap; ++a)
        used += campaign_axis_label(&ch->axes[a], i, a == 0, buf + used, cap - used);
}

static int table_write(const chain *ch)
{
    size_t n = strlen(ch->dir) + sizeof "/chain.csv";
    char *path = malloc(n);
    cli_output out;
    if (!path) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    snprintf(path, n, "%s/chain.csv", ch->dir);
    int rc = cli_output_open(&out, path);
    free(path);
    if (rc != CLI_EXIT_OK)
        return rc;
    FILE *fp = out.fp;
    fputs("step,", fp);
    for (size_t a = 0; a < ch->n_axes; ++a) {
        char name[160];
        snprintf(name, sizeof name, "%.*s", (int)ch->axes[a].path_len, ch->axes[a].path);
        cli_csv_text(fp, name);
        fputc(',', fp);
    }
    fputs(CAMPAIGN_ROW_HEADER ",status,cached,key,parent,error\n", fp);
    for (size_t i = 0; i < ch->n_steps; ++i) {
        const chain_step *s = &ch->steps[i];
        fprintf(fp, "%zu,", i);
        for (size_t a = 0; a < ch->n_axes; ++a) {
            cli_csv_text(fp, ch->axes[a].values[i]);
            fputc(',', fp);
        }
        cli_row_csv(fp, &s->row);
        fputc(',', fp);
        cli_csv_text(fp, s->run ? s->row.status : "not_run");
        fprintf(fp, ",%s,", s->run ? (s->cached ? "1" : "0") : "");
        cli_csv_text(fp, s->key);
        fputc(',', fp);
        cli_csv_text(fp, s->parent);
        fputc(',', fp);
        cli_csv_text(fp, s->row.error);
        fputc('\n', fp);
    }
    return cli_output_commit(&out);
}

/* Run (or find) step i from parent (NULL: fresh). Fills the step's row; returns CLI_EXIT_OK
 * when the step ended ok, else the exit code the chain ends with (message printed). */
static int chain_step_do(chain *ch, size_t i, const codec_parent *parent, codec_parent *next)
{
    chain_step *s = &ch->steps[i];
    char label[256], buf[CHAIN_MAX_AXES][192];
    const char *sets[CHAIN_MAX_AXES + 1];
    size_t n = step_sets(ch, i, buf, sets);
    step_label(ch, i, label, sizeof label);
    arch_callbacks cb = {.progress = cli_stop_progress,
                         .progress_interval = 0.2,
                         .clock = cli_monotonic_clock};
    double t0 = cli_monotonic_clock(NULL);
    int rc = cli_step_do(ch->base, sets, n, parent, ch->steps_dir, 1, &cb, s, next);
    if (rc == CLI_EXIT_USAGE && arch_status_named(s->row.status) == ARCH_EINVAL) {
        cli_message("chain: step %zu (%s) refused: %s", i, label, s->row.error);
        return rc;
    }
    if (rc != CLI_EXIT_OK && rc != CLI_EXIT_CANCELED && rc != CLI_EXIT_IO &&
        rc != CLI_EXIT_INTERNAL)
        cli_message("chain: step %zu (%s) ended with %s%s%s; the chain stops there (%zu of %zu "
                    "steps not run)",
                    i, label, s->row.status, s->row.error[0] ? ": " : "", s->row.error,
                    ch->n_steps - i - 1, ch->n_steps);
    if (!ch->quiet)
        cli_message("chain step %zu/%zu %s: %s %s %s vsl %.4g, %.1f s%s", i + 1, ch->n_steps,
                    label, s->row.status, s->row.stop_reason, s->row.beat_class, s->row.vsl,
                    cli_monotonic_clock(NULL) - t0, s->cached ? " (stored)" : "");
    return rc;
}

static int chain_execute(chain *ch, codec_parent *first)
{
    codec_parent cur, next;
    codec_parent_init(&cur);
    codec_parent_init(&next);
    const codec_parent *parent = first;
    int rc = CLI_EXIT_OK;
    size_t stored = 0;
    double t0 = cli_monotonic_clock(NULL);
    for (size_t i = 0; i < ch->n_steps && rc == CLI_EXIT_OK; ++i) {
        if (cli_stop_requested()) {
            rc = CLI_EXIT_CANCELED;
            break;
        }
        rc = chain_step_do(ch, i, parent, &next);
        stored += ch->steps[i].cached;
        int trc = table_write(ch);
        if (rc == CLI_EXIT_OK)
            rc = trc;
        /* next becomes the parent of step i + 1 */
        codec_parent tmp = cur;
        cur = next;
        next = tmp;
        codec_parent_fini(&next);
        codec_parent_init(&next);
        parent = &cur;
    }
    if (!ch->quiet)
        cli_message("chain: %zu steps, %zu stored already, %.0f s", ch->n_steps, stored,
                    cli_monotonic_clock(NULL) - t0);
    codec_parent_fini(&cur);
    codec_parent_fini(&next);
    return rc;
}

static void chain_fini(chain *ch)
{
    for (size_t a = 0; a < ch->n_axes; ++a)
        campaign_axis_fini(&ch->axes[a]);
    free(ch->steps);
    free(ch->steps_dir);
    json_decref(ch->base);
}

int cli_cmd_chain(int argc, char **argv)
{
    cli_scene_args args;
    chain ch;
    const char *value, *from = NULL, *db = NULL;
    int rc = CLI_EXIT_OK;
    memset(&ch, 0, sizeof ch);
    ch.dir = "chain";
    cli_scene_args_init(&args);
    for (int i = 1; i < argc && rc == CLI_EXIT_OK; ++i) {
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            chain_fini(&ch);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--quiet") == 0 || strcmp(argv[i], "-q") == 0) {
            ch.quiet = 1;
        } else if ((m = cli_option(argc, argv, &i, "--step", &value)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
            else if (ch.n_axes == CHAIN_MAX_AXES) {
                cli_message("chain: at most %d --step lists", CHAIN_MAX_AXES);
                rc = CLI_EXIT_USAGE;
            } else
                rc = cli_axis_parse(&ch.axes[ch.n_axes++], value, "chain: --step");
        } else if ((m = cli_option(argc, argv, &i, "--wall-budget", &value)) != 0) {
            double wb = 0;
            if (m < 0 || campaign_parse_real(value, &wb) || wb < 0) {
                cli_message("chain: --wall-budget takes seconds >= 0");
                rc = CLI_EXIT_USAGE;
            } else if (wb > 0) {
                snprintf(ch.budget_set, sizeof ch.budget_set, "run.wall_budget=%s", value);
            }
        } else if ((m = cli_option(argc, argv, &i, "--out", &value)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
            else
                ch.dir = value;
        } else if ((m = cli_option(argc, argv, &i, "--from", &value)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
            else
                from = value;
        } else if ((m = cli_option(argc, argv, &i, "--db", &value)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
            else
                db = value;
        } else if ((m = cli_scene_arg(&args, "chain", argc, argv, &i)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
        } else {
            cli_message("chain: unknown option %s\n%s", argv[i], usage);
            rc = CLI_EXIT_USAGE;
        }
    }
    if (rc == CLI_EXIT_OK && ch.n_axes == 0) {
        cli_message("chain: needs at least one --step path=values\n%s", usage);
        rc = CLI_EXIT_USAGE;
    }
    for (size_t a = 1; a < ch.n_axes && rc == CLI_EXIT_OK; ++a) {
        if (ch.axes[a].n != ch.axes[0].n) {
            cli_message("chain: --step %.*s has %zu values, --step %.*s has %zu: every list "
                        "needs one value per step",
                        (int)ch.axes[a].path_len, ch.axes[a].path, ch.axes[a].n,
                        (int)ch.axes[0].path_len, ch.axes[0].path, ch.axes[0].n);
            rc = CLI_EXIT_USAGE;
        }
    }
    if (rc == CLI_EXIT_OK && db && !from) {
        cli_message("chain: --db is only for --from KEY");
        rc = CLI_EXIT_USAGE;
    }
    /* With --from and no scene, each step is its parent's scene with the step's overrides. */
    int own_scene = !from || args.src.path || args.src.defaults;
    if (rc == CLI_EXIT_OK && own_scene)
        rc = cli_scene_args_finish(&args, "chain");
    if (rc == CLI_EXIT_OK && args.src.path && strcmp(args.src.path, "-") == 0) {
        cli_message("chain: the scene must be a file or --defaults");
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK && own_scene) {
        /* A bad base scene is a usage error before any step runs. */
        arch_scene sc;
        if ((rc = cli_load_scene(&args.src, &sc)) == CLI_EXIT_OK)
            rc = cli_scene_root(&args.src, &ch.base);
        arch_scene_fini(&sc);
    }
    codec_parent first;
    codec_parent_init(&first);
    if (rc == CLI_EXIT_OK && from)
        rc = cli_load_parent(from, db, &first);
    if (rc == CLI_EXIT_OK) {
        size_t n = strlen(ch.dir) + sizeof "/steps";
        ch.n_steps = ch.axes[0].n;
        ch.steps = calloc(ch.n_steps, sizeof *ch.steps);
        ch.steps_dir = malloc(n);
        if (!ch.steps || !ch.steps_dir) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
        } else {
            snprintf(ch.steps_dir, n, "%s/steps", ch.dir);
            for (size_t i = 0; i < ch.n_steps; ++i)
                campaign_step_init(&ch.steps[i]);
        }
    }
    if (rc == CLI_EXIT_OK && (rc = cli_make_dir(ch.dir)) == CLI_EXIT_OK)
        rc = cli_make_dir(ch.steps_dir);
    if (rc == CLI_EXIT_OK) {
        cli_stop_catch();
        rc = chain_execute(&ch, from ? &first : NULL);
        cli_stop_release();
    }
    codec_parent_fini(&first);
    chain_fini(&ch);
    return rc;
}
