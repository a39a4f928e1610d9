/*
 * cmd_study.c — `archsim study accuracy`: what accuracy costs. One scene is run over a ladder of
 * discretisations and tolerances, one knob at a time, and each rung is compared with a reference
 * run much finer than the finest rung (docs/accuracy.md).
 *
 *   archsim study accuracy [SCENE.json] [--set path=value ...] [--out DIR] [--jobs N] [--quick]
 *                          [--wall-budget S] [--t-end T] [--q LIST] [--head LIST] [--eps LIST]
 *                          [--rtol LIST] [--ref-q Q] [--ref-head NF:NQ] [--ref-rtol R] [--quiet]
 *
 * The ladders (defaults in `usage`): flagellum segments Q, head resolution (head_nf, head_nq),
 * regularisation eps (eps_flag = eps_head) and CVODE rtol (atol = rtol/100). Every rung is the
 * scene with one knob changed. The reference is ONE run with the finest Q, head and rtol
 * together (--ref-*) and the scene's eps. eps changes the regularised problem itself, not its
 * discretisation, so the eps ladder has its own reference: its smallest-eps rung (the other
 * knobs at the scene's values); its errors are the model's dependence on eps, reported apart.
 * Every run keeps the scene's stop rules, with run.t_end = T (default 300) and, with
 * --wall-budget, run.wall_budget = S.
 *
 * Errors per rung against its reference: frequency and vsl_per_beat (relative), the
 * mean_abs_curvature profile (relative L2 over s, interpolated linearly onto the reference's s
 * grid) and the body-frame shape psi(s) = theta(s) - theta_1 at phases 0, 1/4, 1/2, 3/4 of each
 * run's final averaged beat (t = t_begin + phase * period, linear in t between samples and in s
 * onto the reference's midpoints; max abs difference, rad). Cost per rung: wall seconds per
 * simulated beat, RHS and Jacobian evaluations, steps. Observed order per knob and metric: the
 * least-squares slope of log(error) against log(h), h = 1/Q, 1/head_nf, eps, rtol, over the rungs
 * whose error is above 10x the reference's own estimated error in that knob: C h_ref^p of a first
 * fit over all the knob's rungs (h_ref the reference's value; for eps the smallest eps). Each rung
 * also carries the error of the knobs held at the scene's values, so a ladder flattens where that
 * floor is reached; the table shows it, and the fit over a flattened ladder says so by a low
 * order.
 *
 * Output: a table on stdout, DIR/accuracy.csv (tidy: one row per rung and metric),
 * DIR/orders.csv, DIR/work_precision.svg (error against wall seconds per beat, log-log, one line
 * per knob, one panel per metric). Results go to DIR/runs/<cache key>.json — the cache key of the
 * run's scene with run.wall_budget = 0 (codec_cache_key), the file exactly what `archsim run`
 * writes — so an interrupted study resumes and an `archsim run` result can be dropped in. A
 * stored result that was canceled, or that hit a smaller wall budget than the current one, runs
 * again.
 *
 * DESIGN. The plan, the analysis and every output's text come from src/study (study.h), which
 * archsimd's POST /v1/studies shares; this file is the CLI's way of running the plan. As in
 * `archsim sweep`, runs go to the process pool (src/exec, at most --jobs at a time): a crashing
 * run cannot take the study with it, and the CLI stays single-threaded. SIGINT/SIGTERM cancel
 * the running runs (nothing kept of them: a canceled result runs again on resume), keep the
 * finished ones and exit 15, as the sweep does. The parent reads every
 * result back from its file, the same path for a fresh and a cached run. A failed run still
 * gives its rung a row (errors NaN when metrics are missing).
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "exec.h"
#include "study.h"

static const char usage[] =
    "usage: archsim study accuracy [SCENE.json|-] [--defaults] [--set path=value ...]\n"
    "                              [--out DIR] [--jobs N] [--quick] [--wall-budget S] [--t-end T]\n"
    "                              [--q LIST] [--head LIST] [--eps LIST] [--rtol LIST]\n"
    "                              [--ref-q Q] [--ref-head NF:NQ] [--ref-rtol R] [--plan] "
    "[--quiet]\n"
    "  Run the scene (default: the built-in defaults) over ladders of one knob at a time and\n"
    "  compare each rung with one reference run that has the finest Q, head and rtol together:\n"
    "    --q 20,40,60,80,120 --ref-q 160            flagellum segments (multiples of 20)\n"
    "    --head 2:6,4:10,6:16 --ref-head 8:24       head_nf:head_nq (even)\n"
    "    --eps 0.02,0.01,0.005                      eps_flag = eps_head; reference: the smallest\n"
    "    --rtol 1e-3,1e-4,1e-5,1e-6 --ref-rtol 1e-8 CVODE rtol, atol = rtol/100\n"
    "  Every run uses the scene's stop rules with run.t_end = T (300) and run.wall_budget = S\n"
    "  (none). --quick: scene at Q = 20, head 2:6, T = 40 with --q 20,40 --ref-q 60 --head 2:6\n"
    "  --ref-head 4:10 --eps 0.02,0.01 --rtol 1e-3,1e-4 --ref-rtol 1e-5 (about a minute).\n"
    "  Errors (frequency, vsl_per_beat relative; curvature profile relative L2; shape at 4\n"
    "  phases, rad) and costs go to stdout and DIR/accuracy.csv (DIR defaults to accuracy),\n"
    "  orders of convergence to DIR/orders.csv, the work-precision diagram to\n"
    "  DIR/work_precision.svg; runs are cached in DIR/runs/<key>.json, so a study resumes.\n"
    "  Runs go to N worker processes (--jobs, default 1). --plan lists the runs, their cache\n"
    "  keys and which are stored, and runs nothing.\n";

typedef enum { RUN_PENDING = 0, RUN_RUNNING, RUN_DONE } run_state;

/* The CLI's side of one run of the plan: its worker process and whether it was on disk. */
typedef struct {
    run_state state;
    pid_t pid;
    int cached; /* found on disk */
} cli_run;

typedef struct {
    study *plan; /* the runs, their outcomes and the analysis; owned */
    cli_run runs[STUDY_MAX_RUNS];
    const char *dir;
    char *runs_dir;
    size_t jobs;
    int quiet;
} cli_study;

/* ---------------------------------------------------------------------------------------------
 * Options.
 * ------------------------------------------------------------------------------------------- */
static int parse_real(const char *s, double *out)
{
    char *end;
    errno = 0;
    *out = strtod(s, &end);
    return end != s && *end == '\0' && errno == 0 && isfinite(*out) ? 0 : -1;
}

static int parse_count(const char *s, size_t *out)
{
    double v;
    if (parse_real(s, &v) || v < 1 || v > 1e6 || v != floor(v))
        return -1;
    *out = (size_t)v;
    return 0;
}

/* "a,b,c" into vals (and "nf:nq" pairs into vals and nq when nq != NULL). Returns the count, or
 * -1 on a malformed list. */
static int parse_list(const char *text, double *vals, size_t *nq, size_t cap)
{
    char buf[512];
    size_t n = 0;
    if (strlen(text) >= sizeof buf)
        return -1;
    strcpy(buf, text);
    for (char *item = strtok(buf, ","); item; item = strtok(NULL, ",")) {
        if (n == cap)
            return -1;
        if (nq) {
            char *colon = strchr(item, ':');
            size_t a, b;
            if (!colon)
                return -1;
            *colon = '\0';
            if (parse_count(item, &a) || parse_count(colon + 1, &b))
                return -1;
            vals[n] = (double)a;
            nq[n] = b;
        } else if (parse_real(item, &vals[n]) || !(vals[n] > 0.0)) {
            return -1;
        }
        ++n;
    }
    return n ? (int)n : -1;
}

/* ---------------------------------------------------------------------------------------------
 * Running and loading.
 * ------------------------------------------------------------------------------------------- */
static char *run_path(const cli_study *cs, const study_run *r)
{
    return cli_key_path(cs->runs_dir, r->key);
}

/* Read the stored result of r into it. Returns 1 when loaded, 0 when there is none (or it must
 * run again: canceled, or a wall-budget stop under a smaller budget), -1 when unreadable. */
static int run_load(const cli_study *cs, study_run *r)
{
    char *path = run_path(cs, r);
    FILE *fp = path ? fopen(path, "rb") : NULL;
    free(path);
    if (!fp)
        return 0;
    json_error_t jerr;
    json_t *root = json_loadf(fp, 0, &jerr);
    fclose(fp);
    arch_error err;
    arch_scene rsc;
    arch_result res;
    arch_error_clear(&err);
    if (!root || codec_result_from_json(root, &rsc, &res, &err) != ARCH_OK) {
        json_decref(root);
        study_run_set_missing(r, "io");
        return -1;
    }
    json_decref(root);
    double had = rsc.run.wall_budget, want = r->sc.run.wall_budget;
    arch_scene_fini(&rsc);
    int again = res.status == ARCH_ECANCELED ||
                (res.status == ARCH_EWALL && (want == 0.0 || want > had));
    if (again) {
        arch_result_fini(&res);
        return 0;
    }
    study_run_take_result(r, &res);
    return 1;
}

/* A worker's run stops (canceled) once the pool passed on SIGINT/SIGTERM (exec.h). */
static int worker_progress(void *user, const arch_progress *p)
{
    (void)user;
    (void)p;
    return exec_stop_requested() ? 1 : 0;
}

static void worker_run(const cli_study *cs, const study_run *r)
{
    arch_result res;
    arch_result_init(&res);
    arch_callbacks cb = {.progress = worker_progress,
                         .user = NULL,
                         .progress_interval = 0.5,
                         .clock = cli_monotonic_clock};
    arch_run(&r->sc, &cb, &res);
    int rc = cli_save_result(cs->runs_dir, r->key, &r->sc, &res);
    arch_result_fini(&res);
    fflush(stderr);
    _exit(rc);
}

static void report_run(const cli_study *cs, size_t i, size_t done, size_t total)
{
    const study_run *r = &cs->plan->runs[i];
    if (cs->quiet)
        return;
    if (r->loaded)
        cli_message("study: %zu/%zu %s%s: %s %s, t = %.4g, %ld steps, %.1f s, %.3g s/beat", done,
                    total, r->label, cs->runs[i].cached ? " (cached)" : "", r->status, r->stop,
                    r->res.t_final, r->res.cost.steps, r->res.cost.wall, r->wall_per_beat);
    else
        cli_message("study: %zu/%zu %s: %s", done, total, r->label, r->status);
}

/* The pool's callbacks (exec.h). */
typedef struct {
    cli_study *cs;
    size_t done;
} study_run_ctx;

static void pool_run(void *user, size_t i)
{
    const cli_study *cs = ((study_run_ctx *)user)->cs;
    worker_run(cs, &cs->plan->runs[i]);
}

static void pool_started(void *user, size_t i, pid_t pid)
{
    cli_run *c = &((study_run_ctx *)user)->cs->runs[i];
    c->pid = pid;
    c->state = RUN_RUNNING;
}

static void pool_done(void *user, const exec_outcome *o)
{
    study_run_ctx *ctx = user;
    cli_study *cs = ctx->cs;
    cli_run *c = &cs->runs[o->task];
    study_run *r = &cs->plan->runs[o->task];
    c->state = RUN_DONE;
    int ws = o->wait_status;
    if (o->fork_errno) {
        char why[64];
        snprintf(why, sizeof why, "fork: %s", strerror(o->fork_errno));
        study_run_set_missing(r, why);
    } else if (o->canceled && run_load(cs, r) != 1) {
        study_run_set_missing(r, "canceled");
    } else if (WIFSIGNALED(ws)) {
        study_run_set_missing(r, o->hung ? "killed" : "crashed");
    } else if (run_load(cs, r) != 1) {
        char why[32];
        snprintf(why, sizeof why, "no result (exit %d)", WIFEXITED(ws) ? WEXITSTATUS(ws) : -1);
        study_run_set_missing(r, why);
    }
    report_run(cs, o->task, ++ctx->done, cs->plan->n_runs);
}

static int study_execute(cli_study *cs)
{
    study *st = cs->plan;
    study_run_ctx ctx = {.cs = cs, .done = 0};
    size_t todo = 0;
    size_t *tasks = malloc((st->n_runs ? st->n_runs : 1) * sizeof *tasks);
    if (!tasks) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    for (size_t i = 0; i < st->n_runs; ++i) {
        if (run_load(cs, &st->runs[i]) == 1) {
            cs->runs[i].cached = 1;
            cs->runs[i].state = RUN_DONE;
            report_run(cs, i, ++ctx.done, st->n_runs);
        } else {
            tasks[todo++] = i;
        }
    }
    if (todo && !cs->quiet)
        cli_message("study: %zu of %zu runs to do, %zu at a time, results in %s", todo, st->n_runs,
                    cs->jobs, cs->runs_dir);
    exec_pool_config pc = {.jobs = cs->jobs,
                           .run = pool_run,
                           .started = pool_started,
                           .done = pool_done,
                           .user = &ctx};
    exec_status es = exec_pool_run(&pc, tasks, todo);
    free(tasks);
    if (es == EXEC_CANCELED) {
        cli_message("study: interrupted; finished runs are kept in %s", cs->runs_dir);
        return CLI_EXIT_CANCELED;
    }
    return CLI_EXIT_OK;
}

/* ---------------------------------------------------------------------------------------------
 * Output.
 * ------------------------------------------------------------------------------------------- */
/* Write text (taken; NULL means out of memory) to DIR/name as an all-or-nothing file. Returns
 * CLI_EXIT_OK or an exit code (message printed). */
static int write_dir_file(const cli_study *cs, const char *name, char *text)
{
    if (!text) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    size_t n = strlen(cs->dir) + strlen(name) + 2;
    char *path = malloc(n);
    int rc = CLI_EXIT_INTERNAL;
    cli_output out;
    if (!path) {
        cli_message("out of memory");
        goto done;
    }
    snprintf(path, n, "%s/%s", cs->dir, name);
    if ((rc = cli_output_open(&out, path)) != CLI_EXIT_OK)
        goto done;
    if (cli_output_write(&out, text, strlen(text)) != 0 || ferror(out.fp)) {
        out.failed = 1;
        out.errno_saved = errno;
    }
    rc = cli_output_commit(&out);
done:
    free(path);
    free(text);
    return rc;
}

/* The study's plan failed: say why as the CLI always has. */
static void print_fault(const study_fault *f)
{
    switch (f->kind) {
    case STUDY_FAULT_SCENE:
        cli_message("study: run %s: %s: %s", f->label, f->err.field, f->err.message);
        break;
    case STUDY_FAULT_KEY:
        cli_message("study: run %s: cannot compute its cache key", f->label);
        break;
    case STUDY_FAULT_TOO_MANY:
        cli_message("study: more than %d runs", STUDY_MAX_RUNS);
        break;
    default:
        cli_message("out of memory");
        break;
    }
}

/* ---------------------------------------------------------------------------------------------
 * The subcommand.
 * ------------------------------------------------------------------------------------------- */
/* One "--flag VALUE" option and where its value goes. */
typedef struct {
    const char *flag;
    const char **value;
} study_option;

/* cli_option over a NULL-terminated table: 1 matched (value stored), 0 none, -1 usage error. */
static int match_option(const study_option *opts, int argc, char **argv, int *i)
{
    for (const study_option *o = opts; o->flag; ++o) {
        int r = cli_option(argc, argv, i, o->flag, o->value);
        if (r != 0)
            return r;
    }
    return 0;
}

/* The options with values, as given. */
typedef struct {
    const char *q, *head, *eps, *rtol, *ref_q, *ref_head, *ref_rtol, *jobs, *wall, *tend;
} ladder_options;

/* The options into sp (its defaults already set) and *jobs. Returns the name of the last bad
 * option, or NULL when every option given parsed. */
static const char *apply_options(const ladder_options *o, study_spec *sp, size_t *jobs)
{
    const char *bad = NULL;
    const char *lists[STUDY_KNOB_COUNT] = {o->q, o->head, o->eps, o->rtol};
    static const char *const flags[STUDY_KNOB_COUNT] = {"--q", "--head", "--eps", "--rtol"};
    int n;
    double tmp;
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k) {
        if (!lists[k])
            continue;
        n = parse_list(lists[k], sp->ladder[k], k == STUDY_KNOB_HEAD ? sp->ladder_nq : NULL,
                       STUDY_MAX_RUNGS);
        if (n > 0)
            sp->n_ladder[k] = (size_t)n;
        else
            bad = flags[k];
    }
    if (o->ref_q && parse_count(o->ref_q, &sp->ref_q))
        bad = "--ref-q";
    if (o->ref_head) {
        double nf = 0.0;
        size_t nq = 0;
        if (parse_list(o->ref_head, &nf, &nq, 1) != 1)
            bad = "--ref-head";
        sp->ref_nf = (size_t)nf;
        sp->ref_nq = nq;
    }
    if (o->ref_rtol && (parse_real(o->ref_rtol, &sp->ref_rtol) || !(sp->ref_rtol > 0.0)))
        bad = "--ref-rtol";
    if (o->jobs && (parse_count(o->jobs, jobs) || *jobs > 64))
        bad = "--jobs";
    if (o->wall && (parse_real(o->wall, &sp->wall_budget) || sp->wall_budget < 0.0))
        bad = "--wall-budget";
    if (o->tend && (parse_real(o->tend, &tmp) || !(tmp > 0.0)))
        bad = "--t-end";
    else if (o->tend)
        sp->t_end = tmp;
    return bad;
}

/* The study in *cs (zeroed by the caller; its plan and paths are freed by the caller). */
static int study_accuracy_run(cli_study *cs, int argc, char **argv)
{
    cli_scene_args sa;
    study_spec sp;
    int rc = CLI_EXIT_OK, quick = 0, plan = 0;
    ladder_options lo = {0};
    cs->dir = "accuracy";
    const study_option options[] = {
        {"--out", &cs->dir},        {"--jobs", &lo.jobs},          {"--q", &lo.q},
        {"--head", &lo.head},       {"--eps", &lo.eps},             {"--rtol", &lo.rtol},
        {"--ref-q", &lo.ref_q},     {"--ref-head", &lo.ref_head},   {"--ref-rtol", &lo.ref_rtol},
        {"--wall-budget", &lo.wall}, {"--t-end", &lo.tend},          {NULL, NULL}};
    cli_scene_args_init(&sa);
    for (int i = 1; i < argc; ++i) {
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--quick") == 0) {
            quick = 1;
        } else if (strcmp(argv[i], "--quiet") == 0) {
            cs->quiet = 1;
        } else if (strcmp(argv[i], "--plan") == 0) {
            plan = 1;
        } else if ((r = match_option(options, argc, argv, &i)) != 0) {
            if (r < 0)
                return CLI_EXIT_USAGE;
        } else if ((r = cli_scene_arg(&sa, "study accuracy", argc, argv, &i)) != 0) {
            if (r < 0)
                return CLI_EXIT_USAGE;
        } else {
            cli_message("study accuracy: unknown option '%s'\n%s", argv[i], usage);
            return CLI_EXIT_USAGE;
        }
    }
    if (!sa.src.path)
        sa.src.defaults = 1;
    if ((rc = cli_scene_args_finish(&sa, "study accuracy")) != CLI_EXIT_OK)
        return rc;

    /* Ladders: the defaults or the quick ones, then the options. */
    study_spec_init(&sp, quick);
    size_t jobs = 1;
    const char *bad = apply_options(&lo, &sp, &jobs);
    if (bad) {
        cli_message("study accuracy: bad value for %s\n%s", bad, usage);
        rc = CLI_EXIT_USAGE;
        goto done;
    }
    cs->jobs = jobs;
    arch_scene scene;
    if ((rc = cli_load_scene(&sa.src, &scene)) != CLI_EXIT_OK)
        goto done;
    arch_status ss = study_spec_set_scene(&sp, &scene);
    arch_scene_fini(&scene);
    if (ss != ARCH_OK) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
        goto done;
    }
    {
        size_t nrun = strlen(cs->dir) + sizeof "/runs";
        if (!(cs->runs_dir = malloc(nrun))) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
            goto done;
        }
        snprintf(cs->runs_dir, nrun, "%s/runs", cs->dir);
    }
    study_fault fault;
    if (study_create(&sp, &cs->plan, &fault) != ARCH_OK) {
        print_fault(&fault);
        rc = fault.kind == STUDY_FAULT_NOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
        goto done;
    }
    study *st = cs->plan;
    if ((rc = cli_make_dir(cs->dir)) != CLI_EXIT_OK ||
        (rc = cli_make_dir(cs->runs_dir)) != CLI_EXIT_OK)
        goto done;
    if (plan) { /* the runs, their keys and what is stored; nothing runs */
        for (size_t i = 0; i < st->n_runs; ++i) {
            study_run *r = &st->runs[i];
            int l = run_load(cs, r);
            printf("%-12s %s %s\n", r->label, r->key,
                   l == 1   ? r->stop
                   : l == 0 ? "to run"
                            : "unreadable");
        }
        rc = fflush(stdout) == 0 ? CLI_EXIT_OK : CLI_EXIT_IO;
        goto done;
    }
    if ((rc = study_execute(cs)) != CLI_EXIT_OK)
        goto done;
    study_analyse(st);
    char *table = study_table_text(st);
    if (!table) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
        goto done;
    }
    fputs(table, stdout);
    free(table);
    if ((rc = write_dir_file(cs, "accuracy.csv", study_accuracy_csv(st))) != CLI_EXIT_OK ||
        (rc = write_dir_file(cs, "orders.csv", study_orders_csv(st))) != CLI_EXIT_OK ||
        (rc = write_dir_file(cs, "work_precision.svg", study_svg(st))) != CLI_EXIT_OK)
        goto done;
    if (fflush(stdout) != 0)
        rc = CLI_EXIT_IO;
    else if (!st->runs[st->ref_run].loaded)
        rc = CLI_EXIT_FAILURE; /* no reference: every error is undefined */
done:
    study_spec_fini(&sp);
    return rc;
}

static int study_accuracy(int argc, char **argv)
{
    cli_study *cs = calloc(1, sizeof *cs);
    if (!cs) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    int rc = study_accuracy_run(cs, argc, argv);
    study_destroy(cs->plan);
    free(cs->runs_dir);
    free(cs);
    return rc;
}

int cli_cmd_study(int argc, char **argv)
{
    if (argc >= 2 && strcmp(argv[1], "accuracy") == 0)
        return study_accuracy(argc - 1, argv + 1);
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        fputs(usage, stdout);
        return CLI_EXIT_OK;
    }
    cli_message("study: expected a study name: accuracy\n%s", usage);
    return CLI_EXIT_USAGE;
}
