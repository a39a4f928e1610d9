/*
 * cmd_fit.c — `archsim fit`: a tracked cell against the result database, then refinement runs
 * near the best match (docs/fit.md; the maths is src/fit).
 *
 *   archsim fit --profile cell.csv [--db archsim.db] [--out DIR] [--refine N] ...
 *   archsim fit --shapes frames.csv ...
 *
 * DESIGN. The search reads every stored result's mean |kappa| profile (fit_search_store). The
 * refinement is a pattern search in (M, kappa_c) around the best match (fit_plan_neighbours):
 * each round runs the neighbours the database lacks as ordinary runs in worker processes (the
 * process pool, src/exec, like sweep and study), each worker storing its result into the
 * database exactly as a daemon's worker would (store_result_build, store_result_put: the same
 * key, so the daemon and later fits find them), then the ranking is read again. The database
 * connection is closed while workers run (no SQLite handle crosses a fork) and every worker
 * opens its own. The number of runs is bounded by --refine; the rounds end early when a round
 * has nothing new to run.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "plotout.h"

#ifdef ARCHSIM_HAVE_STORE
#include "exec.h"
#include "fit_search.h"
#include "render.h"
#include "store_codec.h"

#define FIT_MAX_REFINE 1000
#define FIT_MAX_ROUNDS 20

static const char usage[] =
    "usage: archsim fit (--profile CELL.csv | --shapes FRAMES.csv) [--db FILE] [--out DIR]\n"
    "                   [--refine N] [--rounds R] [--jobs N] [--step-M D] [--step-kappa D]\n"
    "                   [--l-min UM] [--l-max UM] [--rank ssd|rbar] [--top N]\n"
    "                   [--window UM] [--ds UM] [--min-cover F] [--include-no-beat] [--quiet]\n"
    "  Rank every stored result of the database FILE (default archsim.db) by how well its mean\n"
    "  |kappa| profile, scaled to a flagellum length l in [--l-min, --l-max] um (30, 60), matches\n"
    "  the tracked cell over the tracked arclength; then run up to N (default 8) refinement runs\n"
    "  around the best match in (M, kappa_c), R rounds (default 3), --jobs at a time, storing\n"
    "  them in FILE, and rank again. --refine 0 only searches.\n"
    "  --profile: CSV " FIT_PROFILE_HEADER " (um, 1/um). --shapes: CSV " FIT_SHAPES_HEADER ",\n"
    "  curvature by a tangent-angle line over --window um (5) on a --ds um grid (1), kept while\n"
    "  --min-cover of the frames (0.5) reach it. --rank ssd (the paper's sum of squares, default)\n"
    "  or rbar. Writes DIR (default fit)/ranking.json, ranking.csv, tracked.csv, profile.svg,\n"
    "  waveforms.svg. docs/fit.md.\n";

/* The runs of one refinement round, shared with the workers (read-only there). */
typedef struct {
    const char *db;
    const fit_round *rd; /* the runs: scene text, key, lineage */
    size_t failed; /* parent only: workers that stored nothing (crash, fork, store failure) */
} refine_batch;

static int worker_progress(void *user, const arch_progress *p)
{
    (void)user;
    (void)p;
    return exec_stop_requested() ? 1 : 0;
}

/* In the child: run scene t and store its result. Never returns. */
static void refine_run(void *user, size_t t)
{
    const refine_batch *b = user;
    arch_scene sc;
    arch_result res;
    arch_error err;
    arch_error_clear(&err);
    arch_result_init(&res);
    if (codec_scene_from_text(b->rd->scenes[t], strlen(b->rd->scenes[t]), &sc, &err) != ARCH_OK)
        _exit(CLI_EXIT_INTERNAL);
    arch_callbacks cb = {.progress = worker_progress,
                         .progress_interval = 0.5,
                         .clock = cli_monotonic_clock};
    arch_run(&sc, &cb, &res);
    int rc = CLI_EXIT_CANCELED; /* nothing stored for a canceled run */
    if (res.status != ARCH_ECANCELED) {
        store_result row;
        store *st = NULL;
        store_config cfg = {.path = b->db};
        store_error serr;
        rc = CLI_EXIT_INTERNAL;
        if (store_result_build(b->rd->keys[t], b->rd->scenes[t], b->rd->lineages[t], &sc, &res, &row) ==
            ARCH_OK) {
            if (store_open(&cfg, &st, &serr) == STORE_OK &&
                store_result_put(st, &row, &serr) == STORE_OK)
                rc = cli_exit_code(res.status);
            else
                cli_message("fit: storing a refinement run into %s: %s", b->db, serr.message);
            store_close(st);
            store_result_fini(&row);
        }
    }
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    fflush(stderr);
    _exit(rc);
}

/* A worker that stored nothing: fork failed, crashed, or exited below the run codes (10-16). */
static void refine_done(void *user, const exec_outcome *o)
{
    refine_batch *b = user;
    int code = WIFEXITED(o->wait_status) ? WEXITSTATUS(o->wait_status) : -1;
    if (o->fork_errno || code < 0 || (code != CLI_EXIT_OK && (code < 10 || code > 16)))
        b->failed++;
}

typedef struct {
    const char *profile_path, *shapes_path, *db, *dir;
    size_t refine, rounds, jobs, top;
    double step_M, step_kappa;
    fit_opts opts;
    fit_curvature_opts copts;
    int include_no_beat, quiet;
} fit_args;

static int parse_size(const char *v, size_t lo, size_t hi, size_t *out)
{
    char *end = NULL;
    long long x = strtoll(v, &end, 10);
    if (!*v || *end || x < (long long)lo || x > (long long)hi)
        return -1;
    *out = (size_t)x;
    return 0;
}

static int parse_args(int argc, char **argv, fit_args *a)
{
    memset(a, 0, sizeof *a);
    a->db = CLI_DEFAULT_DB;
    a->dir = "fit";
    a->refine = 8;
    a->rounds = 3;
    a->jobs = 1;
    a->top = 20;
    a->step_M = 100.0;
    a->step_kappa = 0.25;
    fit_opts_default(&a->opts);
    fit_curvature_opts_default(&a->copts);
    for (int i = 1; i < argc; ++i) {
        const char *v = NULL;
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return -2;
        }
        if (strcmp(argv[i], "--include-no-beat") == 0) {
            a->include_no_beat = 1;
            continue;
        }
        if (strcmp(argv[i], "--quiet") == 0) {
            a->quiet = 1;
            continue;
        }
        static const char *const opts[] = {"--profile", "--shapes", "--db", "--out", "--refine",
                                           "--rounds", "--jobs", "--step-M", "--step-kappa",
                                           "--l-min", "--l-max", "--rank", "--top", "--window",
                                           "--ds", "--min-cover"};
        size_t k = 0, nopts = sizeof opts / sizeof *opts;
        for (; k < nopts; ++k)
            if ((m = cli_option(argc, argv, &i, opts[k], &v)) != 0)
                break;
        if (k == nopts) {
            cli_message("fit: unknown argument %s\n%s", argv[i], usage);
            return -1;
        }
        if (m < 0)
            return -1;
        double d = 0.0;
        int bad = 0;
        switch (k) {
        case 0: a->profile_path = v; break;
        case 1: a->shapes_path = v; break;
        case 2: a->db = v; break;
        case 3: a->dir = v; break;
        case 4: bad = parse_size(v, 0, FIT_MAX_REFINE, &a->refine); break;
        case 5: bad = parse_size(v, 1, FIT_MAX_ROUNDS, &a->rounds); break;
        case 6: bad = parse_size(v, 1, 256, &a->jobs); break;
        case 12: bad = parse_size(v, 0, 1000000, &a->top); break;
        case 11:
            bad = fit_rank_parse(v, &a->opts.rank);
            break;
        default:
            bad = campaign_parse_real(v, &d);
            if (k == 7) {
                a->step_M = d;
                bad |= !(d > 0.0);
            } else if (k == 8) {
                a->step_kappa = d;
                bad |= !(d > 0.0);
            } else if (k == 9) {
                a->opts.l_min_um = d;
            } else if (k == 10) {
                a->opts.l_max_um = d;
            } else if (k == 13) {
                a->copts.window_um = d;
            } else if (k == 14) {
                a->copts.ds_um = d;
            } else if (k == 15) {
                a->copts.min_cover = d;
            }
        }
        if (bad) {
            cli_message("fit: %s: bad value '%s' (see archsim fit --help)", opts[k], v);
            return -1;
        }
    }
    if (!a->profile_path == !a->shapes_path) {
        cli_message("fit: give exactly one of --profile CELL.csv and --shapes FRAMES.csv\n%s",
                    usage);
        return -1;
    }
    arch_error err;
    if (fit_opts_validate(&a->opts, &err) != ARCH_OK) {
        cli_message("fit: --%s: %s", strcmp(err.field, "l_min_um") == 0 ? "l-min" : "l-max",
                    err.message);
        return -1;
    }
    return 0;
}

static int open_db(const char *path, int read_only, store **st)
{
    store_config cfg = {.path = path, .read_only = read_only};
    store_error err;
    if (store_open(&cfg, st, &err) != STORE_OK) {
        cli_message("fit: %s: %s", path, err.message);
        return err.code == STORE_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_IO;
    }
    return CLI_EXIT_OK;
}

/* The tracked profile (and the shapes, when given). */
static int load_input(const fit_args *a, fit_profile *prof, fit_shapes *sh)
{
    const char *path = a->profile_path ? a->profile_path : a->shapes_path;
    char *text = NULL;
    size_t len = 0;
    int rc = cli_read_file(path, &text, &len);
    if (rc != CLI_EXIT_OK)
        return rc;
    arch_error err;
    arch_error_clear(&err);
    arch_status st;
    if (a->profile_path) {
        st = fit_profile_parse_csv(text, len, prof, &err);
    } else {
        st = fit_shapes_parse_csv(text, len, sh, &err);
        if (st == ARCH_OK)
            st = fit_shapes_profile(sh, &a->copts, prof, &err);
    }
    free(text);
    if (st == ARCH_OK)
        return CLI_EXIT_OK;
    cli_message("fit: %s: %s%s%s", path, err.message,
                strstr(err.message, err.field) || !err.field[0] ? "" : " (column ",
                strstr(err.message, err.field) || !err.field[0] ? "" : err.field);
    return st == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
}

typedef struct {
    size_t runs, failed, rounds, cached;
    double dM[FIT_MAX_ROUNDS], dk[FIT_MAX_ROUNDS];
    size_t round_runs[FIT_MAX_ROUNDS];
    char note[400]; /* why the refinement stopped early, or "" */
} refine_report;

/* One refinement round around r->c[0]: CLI_EXIT_OK with *ran set, or a CLI exit code. */
static int refine_round(const fit_args *a, const fit_profile *exp, store **st, fit_ranking *r,
                        fit_visited *vs, refine_report *rep, size_t *ran)
{
    *ran = 0;
    fit_round rd;
    arch_error err;
    arch_error_clear(&err);
    arch_status as = fit_round_plan(*st, r, vs, a->step_M, a->step_kappa, a->refine - rep->runs,
                                    &rd, &err);
    if (as != ARCH_OK) {
        cli_message("fit: planning refinement: %s", as == ARCH_ENOMEM ? "out of memory"
                                                                      : err.message);
        fit_round_fini(&rd);
        return as == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_IO;
    }
    rep->dM[rep->rounds] = rd.dM;
    rep->dk[rep->rounds] = rd.dk;
    rep->cached += rd.cached;
    if (rd.stopped[0])
        snprintf(rep->note, sizeof rep->note, "%s", rd.stopped);
    if (rd.out_of_range && !a->quiet)
        cli_message("fit: %zu neighbour%s of M=%g kappa_c=%g outside the scene's range", 
                    rd.out_of_range, rd.out_of_range == 1 ? "" : "s", r->c[0].M, r->c[0].kappa_c);
    int rc = CLI_EXIT_OK;
    if (rd.n > 0) {
        if (!a->quiet)
            cli_message("fit: refinement round %zu: %zu run%s around M=%g kappa_c=%g "
                        "(steps %g, %g), %zu at a time",
                        rep->rounds + 1, rd.n, rd.n == 1 ? "" : "s", r->c[0].M, r->c[0].kappa_c,
                        rd.dM, rd.dk, a->jobs);
        refine_batch b = {.db = a->db, .rd = &rd};
        store_close(*st); /* no SQLite connection crosses a fork */
        *st = NULL;
        size_t tasks[FIT_ROUND_MAX];
        for (size_t i = 0; i < rd.n; ++i)
            tasks[i] = i;
        exec_pool_config pc = {.jobs = a->jobs, .run = refine_run, .done = refine_done,
                               .user = &b};
        exec_status es = exec_pool_run(&pc, tasks, rd.n);
        rc = open_db(a->db, 0, st);
        if (rc == CLI_EXIT_OK && fit_round_collect(*st, &rd, exp, &a->opts, r, NULL) != ARCH_OK)
            rc = CLI_EXIT_INTERNAL;
        rep->failed += b.failed;
        rep->runs += rd.n;
        rep->round_runs[rep->rounds] = rd.n;
        *ran = rd.n;
        if (rc == CLI_EXIT_OK && es == EXEC_CANCELED)
            rc = CLI_EXIT_CANCELED;
    }
    fit_round_fini(&rd);
    return rc;
}

/* The overlay pictures of the best match: profile.svg, waveforms.svg (with the tracked frames
 * when shapes were given). */
static int write_pictures(const fit_args *a, store *st, const fit_ranking *r,
                          const fit_profile *exp, const fit_shapes *sh)
{
    static const char *const names[2] = {"profile.svg", "waveforms.svg"};
    codec_buf buf;
    codec_buf_init(&buf, NULL, NULL);
    int rc = CLI_EXIT_OK;
    for (int k = 0; k < 2 && rc == CLI_EXIT_OK; ++k) {
        arch_error err;
        arch_error_clear(&err);
        codec_buf_reset(&buf);
        arch_status as = fit_draw(st, r, exp, sh, names[k], &buf, &err);
        if (as == ARCH_OK) {
            rc = cli_write_buf(a->dir, names[k], &buf);
        } else {
            cli_message("fit: %s: %s%s%s", names[k], err.field, err.field[0] ? ": " : "",
                        as == ARCH_ENOMEM ? "out of memory" : err.message);
            rc = as == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_FAILURE;
        }
    }
    codec_buf_fini(&buf);
    return rc;
}

static int write_outputs(const fit_args *a, store *st, const fit_ranking *r,
                         const fit_profile *exp, const fit_shapes *sh, const refine_report *rep)
{
    int rc = cli_make_dir(a->dir);
    if (rc != CLI_EXIT_OK)
        return rc;
    json_t *o = fit_ranking_to_json(r, exp, &a->opts, a->top);
    json_t *steps = json_array();
    for (size_t i = 0; steps && i < rep->rounds; ++i)
        json_array_append_new(steps, json_pack("{s:I,s:f,s:f,s:I}", "round", (json_int_t)(i + 1),
                                               "step_M", rep->dM[i], "step_kappa_c", rep->dk[i],
                                               "runs", (json_int_t)rep->round_runs[i]));
    json_t *ref = json_pack("{s:I,s:I,s:I,s:I,s:o,s:s?}", "budget", (json_int_t)a->refine,
                            "runs", (json_int_t)rep->runs, "failed", (json_int_t)rep->failed,
                            "cached", (json_int_t)rep->cached, "rounds", steps ? steps : json_null(),
                            "stopped", rep->note[0] ? rep->note : NULL);
    if (!o || !ref || json_object_set_new(o, "refinement", ref) != 0) {
        json_decref(o);
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    if (a->shapes_path)
        json_object_set_new(o, "curvature", json_pack("{s:s,s:f,s:f,s:f,s:I}", "method",
                                                      "tangent-angle line", "window_um",
                                                      a->copts.window_um, "ds_um", a->copts.ds_um,
                                                      "min_cover", a->copts.min_cover, "frames",
                                                      (json_int_t)sh->n_frames));
    char *text = codec_dumps(o, 2, 0);
    json_decref(o);
    codec_buf buf;
    codec_buf_init(&buf, NULL, NULL);
    if (text) {
        codec_buf_puts(&buf, text);
        codec_buf_putc(&buf, '\n');
    }
    free(text);
    rc = text ? cli_write_buf(a->dir, "ranking.json", &buf) : CLI_EXIT_INTERNAL;
    codec_buf_reset(&buf);
    if (rc == CLI_EXIT_OK && fit_ranking_csv(r, a->top, &buf) == ARCH_OK)
        rc = cli_write_buf(a->dir, "ranking.csv", &buf);
    codec_buf_reset(&buf);
    codec_buf_puts(&buf, FIT_PROFILE_HEADER "\n");
    for (size_t i = 0; i < exp->n; ++i)
        codec_buf_printf(&buf, "%.10g,%.10g\n", exp->s_um[i], exp->kappa_per_um[i]);
    if (rc == CLI_EXIT_OK)
        rc = cli_write_buf(a->dir, "tracked.csv", &buf);
    codec_buf_fini(&buf);
    if (rc == CLI_EXIT_OK)
        rc = write_pictures(a, st, r, exp, sh);
    return rc;
}

static void print_top(const fit_ranking *r, size_t k)
{
    for (size_t i = 0; i < r->n && i < k; ++i) {
        const fit_candidate *c = &r->c[i];
        cli_message("fit: %zu. S=%g rho=%g M=%g kappa_c=%g l=%.2f um  R=%.4f  ssd=%.4g%s", i + 1,
                    c->S, c->rho, c->M, c->kappa_c, c->score.l_um, c->score.rbar, c->score.ssd,
                    c->refined ? "  (refinement run)" : "");
    }
}

int cli_cmd_fit(int argc, char **argv)
{
    fit_args a;
    int pr = parse_args(argc, argv, &a);
    if (pr == -2)
        return CLI_EXIT_OK;
    if (pr != 0)
        return CLI_EXIT_USAGE;
    fit_profile exp;
    fit_shapes sh;
    fit_profile_init(&exp);
    fit_shapes_init(&sh);
    fit_ranking r;
    fit_ranking_init(&r);
    r.include_no_beat = a.include_no_beat;
    fit_visited vs = {0};
    refine_report rep;
    memset(&rep, 0, sizeof rep);
    store *st = NULL;
    int rc = load_input(&a, &exp, &sh);
    if (rc == CLI_EXIT_OK)
        rc = open_db(a.db, a.refine == 0, &st);
    if (rc == CLI_EXIT_OK) {
        store_error serr;
        if (fit_search_store(st, &exp, &a.opts, &r, &serr) != STORE_OK) {
            cli_message("fit: searching %s: %s", a.db, serr.message);
            rc = serr.code == STORE_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_IO;
        }
    }
    if (rc == CLI_EXIT_OK && !a.quiet)
        cli_message("fit: %zu tracked points to %.1f um; %zu stored results, %zu candidates "
                    "(%zu other model version, %zu not ok, %zu no beat, %zu no fit, %zu bad)",
                    exp.n, exp.s_um[exp.n - 1], r.rows, r.n, r.skipped_model, r.skipped_status,
                    r.skipped_beat, r.skipped_fit, r.bad_rows);
    if (rc == CLI_EXIT_OK && r.n == 0) {
        cli_message("fit: no stored result in %s fits the tracked cell (run a sweep into the "
                    "database first: docs/fit.md)", a.db);
        rc = CLI_EXIT_FAILURE;
    }
    while (rc == CLI_EXIT_OK && rep.rounds < a.rounds && rep.runs < a.refine && !rep.note[0]) {
        size_t ran = 0;
        rc = refine_round(&a, &exp, &st, &r, &vs, &rep, &ran);
        if (rc != CLI_EXIT_OK || ran == 0)
            break;
        rep.rounds++;
    }
    if (rc == CLI_EXIT_OK && !a.quiet)
        print_top(&r, 5);
    if ((rc == CLI_EXIT_OK || rc == CLI_EXIT_CANCELED) && st && r.n > 0) {
        int wrc = write_outputs(&a, st, &r, &exp, &sh, &rep);
        rc = rc == CLI_EXIT_OK ? wrc : rc;
    }
    if (rc == CLI_EXIT_OK && !a.quiet)
        cli_message("fit: %zu refinement run%s (%zu failed); wrote %s/ranking.json", rep.runs,
                    rep.runs == 1 ? "" : "s", rep.failed, a.dir);
    store_close(st);
    fit_visited_fini(&vs);
    fit_ranking_fini(&r);
    fit_shapes_fini(&sh);
    fit_profile_fini(&exp);
    return rc;
}

#else /* built without the result store */

int cli_cmd_fit(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    cli_message("fit: this archsim was built without the result store (ARCHSIM_BUILD_SERVER=OFF)");
    return CLI_EXIT_FAILURE;
}

#endif
