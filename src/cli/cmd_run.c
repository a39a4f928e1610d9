/*
 * cmd_run.c — `archsim run`: load a scene, integrate it, write the result JSON.
 *
 * The result is written whatever the run's outcome (a failed run keeps its samples up to the
 * failure), atomically when it goes to a file. SIGINT cancels through the engine's progress
 * callback, so a Ctrl-C still leaves a partial result; a second SIGINT kills as usual. SIGTERM
 * (kill, a batch system's time limit or scancel) is treated the same way. The
 * progress bar is drawn on stderr only when stderr is a terminal.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "exec.h"
#include "plotout.h"

#define BAR_WIDTH 30

static const char usage[] =
    "usage: archsim run [SCENE.json|-] [--defaults] [--out FILE] [--plot DIR] [--csv DIR]\n"
    "                   [--quiet] [--set path=value ...] [--from RESULT.json|KEY [--db FILE]]\n"
    "  Integrate SCENE (a file, or - / nothing for stdin; --defaults: the default scene) and\n"
    "  write the result JSON to stdout or, atomically, to FILE. --set overrides one scene field\n"
    "  (repeatable, applied in order): --set params.kappa_c=2.5 --set effects.head=none.\n"
    "  --from continues a stored run: its final theta and m copied exactly, X0 and t reset;\n"
    "  the scene is the parent's (or SCENE / --defaults when given) with the --set overrides;\n"
    "  the parent is a result file or a cache key in the database FILE (default archsim.db).\n"
    "  The parent must have ended ok and have the same state size (numerics.Q, ...).\n"
    "  --plot DIR / --csv DIR also write the SVG pictures / CSV tables of the run into DIR (as\n"
    "  `archsim plot` / `archsim export` would from the saved result).\n"
    "  Exit codes: see `archsim help`.\n";

typedef struct {
    int draw;  /* stderr is a terminal and --quiet was not given */
    int drawn; /* a bar is on the screen (needs a newline before the next message) */
} progress_state;

static int on_progress(void *user, const arch_progress *p)
{
    progress_state *ps = user;
    if (ps->draw) {
        double frac = p->t_end > 0 ? p->t / p->t_end : 0.0;
        frac = frac < 0 ? 0 : frac > 1 ? 1 : frac;
        int fill = (int)lround(frac * BAR_WIDTH);
        char bar[BAR_WIDTH + 1];
        memset(bar, '#', (size_t)fill);
        memset(bar + fill, '.', (size_t)(BAR_WIDTH - fill));
        bar[BAR_WIDTH] = '\0';
        char resid[32] = "";
        if (isfinite(p->residual))
            snprintf(resid, sizeof resid, "  residual %.2g", p->residual);
        fprintf(stderr, "\r[%s] t = %.3g / %.3g  beats %zu  steps %ld  wall %.1f s%s ", bar, p->t,
                p->t_end, p->beats, p->steps, p->wall, resid);
        fflush(stderr);
        ps->drawn = 1;
    }
    return exec_stop_requested() ? 1 : 0; /* SIGINT or SIGTERM: the run ends canceled */
}

static void report(const arch_result *res, int quiet)
{
    if (res->status == ARCH_OK) {
        /* a run past its contacts (run.stop_on_contact = false) says so */
        char contact[96] = "";
        if (res->diag.contact_steps > 0)
            snprintf(contact, sizeof contact, "; in contact from t = %g (%ld entries, %ld steps)",
                     res->diag.contact_t_first, res->diag.contact_episodes, res->diag.contact_steps);
        if (!quiet)
            cli_message("ok (%s): t = %g, %zu beats, %zu samples, %ld steps, %.2f s wall%s",
                        arch_stop_reason_name((arch_stop_reason)res->stop_reason), res->t_final,
                        res->metrics.beats_simulated, res->samples.n, res->cost.steps,
                        res->cost.wall, contact);
        return;
    }
    const arch_error *e = &res->error;
    char when[48] = "";
    if (isfinite(e->t))
        snprintf(when, sizeof when, " at t = %g", e->t);
    cli_message("run ended with %s%s: %s%s%s", arch_status_name(res->status), when,
                e->field[0] ? e->field : "", e->field[0] ? ": " : "",
                e->message[0] ? e->message : arch_strerror(res->status));
}

int cli_cmd_run(int argc, char **argv)
{
    cli_scene_args args;
    const char *out_path = NULL, *plot_dir = NULL, *csv_dir = NULL, *value;
    const char *from = NULL, *db = NULL;
    int quiet = 0, rc = CLI_EXIT_OK;
    cli_scene_args_init(&args);
    for (int i = 1; i < argc; ++i) {
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--quiet") == 0 || strcmp(argv[i], "-q") == 0) {
            quiet = 1;
        } else if ((m = cli_option(argc, argv, &i, "--out", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            out_path = value;
        } else if ((m = cli_option(argc, argv, &i, "--plot", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            plot_dir = value;
        } else if ((m = cli_option(argc, argv, &i, "--csv", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            csv_dir = value;
        } else if ((m = cli_option(argc, argv, &i, "--from", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            from = value;
        } else if ((m = cli_option(argc, argv, &i, "--db", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            db = value;
        } else if ((m = cli_scene_arg(&args, "run", argc, argv, &i)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
        } else {
            cli_message("run: unknown option %s\n%s", argv[i], usage);
            return CLI_EXIT_USAGE;
        }
    }
    if (db && !from) {
        cli_message("run: --db is only for --from KEY\n%s", usage);
        return CLI_EXIT_USAGE;
    }
    if (!from && (rc = cli_scene_args_finish(&args, "run")) != CLI_EXIT_OK)
        return rc;
    if (from && args.src.defaults && args.src.path) {
        cli_message("run: give a scene or --defaults, not both");
        return CLI_EXIT_USAGE;
    }

    arch_scene sc;
    arch_result res;
    cli_output out;
    arch_result_init(&res);
    if (from) {
        codec_parent parent;
        codec_parent_init(&parent);
        rc = cli_load_parent(from, db, &parent);
        if (rc == CLI_EXIT_OK)
            rc = cli_load_child(&parent, &args.src, &sc);
        else
            arch_scene_init(&sc);
        codec_parent_fini(&parent);
        if (rc != CLI_EXIT_OK) {
            arch_scene_fini(&sc);
            return rc;
        }
    } else if ((rc = cli_load_scene(&args.src, &sc)) != CLI_EXIT_OK) {
        return rc;
    }
    /* Open the output before the run: a bad path should not cost a simulation. */
    if ((rc = cli_output_open(&out, out_path)) != CLI_EXIT_OK)
        goto done;

    progress_state ps = {.draw = !quiet && isatty(STDERR_FILENO), .drawn = 0};
    arch_callbacks cb = {.progress = on_progress,
                         .user = &ps,
                         .progress_interval = 0.2,
                         .clock = cli_monotonic_clock};
    exec_stop_catch(1); /* the second signal is not caught */
    arch_run(&sc, &cb, &res);
    exec_stop_release();
    if (ps.drawn)
        fputc('\n', stderr);

    arch_status wrc = codec_result_write(&sc, &res, cli_output_write, &out);
    if (wrc == ARCH_EINTERNAL || wrc == ARCH_OK) {
        rc = cli_output_commit(&out); /* reports a failed write with its errno */
    } else {
        cli_output_abort(&out);
        cli_message("cannot encode the result: %s", arch_strerror(wrc));
        rc = CLI_EXIT_INTERNAL;
    }
    report(&res, quiet);
    /* Pictures and tables from the run's own metrics; a failure to write them is an I/O error
     * only when the run itself succeeded (its own exit code says more otherwise). */
    int prc = CLI_EXIT_OK;
    if (plot_dir && res.samples.n > 0)
        prc = cli_write_plots(plot_dir, &sc, &res.samples, &res.metrics);
    if (csv_dir && res.samples.n > 0 && prc == CLI_EXIT_OK)
        prc = cli_write_tables(csv_dir, &sc, &res.samples, &res.metrics);
    if (rc == CLI_EXIT_OK)
        rc = cli_exit_code(res.status);
    if (rc == CLI_EXIT_OK)
        rc = prc;
done:
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return rc;
}
