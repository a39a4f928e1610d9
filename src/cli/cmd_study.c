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
 * DESIGN. As in `archsim sweep`, runs go to forked worker processes (at most --jobs at a time):
 * a crashing run cannot take the study with it, and the CLI stays single-threaded. The parent
 * reads every result back from its file, the same path for a fresh and a cached run. A failed
 * run still gives its rung a row (errors NaN when metrics are missing).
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
#include "study_num.h"

#define STUDY_MAX_RUNGS 16 /* per knob */
#define STUDY_MAX_RUNS 80
#define STUDY_REF_FACTOR 10.0 /* fit only rungs with error above this times the ref's estimate */
#define STUDY_N_PHASES 4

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

typedef enum { KNOB_Q = 0, KNOB_HEAD, KNOB_EPS, KNOB_RTOL, KNOB_COUNT } study_knob;
static const char *const knob_name[KNOB_COUNT] = {"Q", "head", "eps", "rtol"};
static const char *const knob_h[KNOB_COUNT] = {"1/Q", "1/head_nf", "eps", "rtol"};

/* Errors of a rung. ERR_WAVE is the largest of the four phases. */
typedef enum {
    ERR_FREQ = 0,
    ERR_VSL,
    ERR_CURV,
    ERR_WAVE,
    ERR_WAVE0,
    ERR_WAVE1,
    ERR_WAVE2,
    ERR_WAVE3,
    ERR_COUNT
} study_err;
static const char *const err_name[ERR_COUNT] = {
    "frequency",        "vsl_per_beat",        "mean_abs_curvature", "waveform",
    "waveform_phase_0", "waveform_phase_0.25", "waveform_phase_0.5", "waveform_phase_0.75"};
static const char *const err_unit[ERR_COUNT] = {"relative", "relative", "relative_L2", "rad",
                                                "rad",      "rad",      "rad",         "rad"};
#define ERR_MAIN 4 /* the first four are tabled, fitted and drawn */

typedef enum { RUN_PENDING = 0, RUN_RUNNING, RUN_DONE } run_state;

/* One distinct run (rungs of different ladders share the scene's own values). */
typedef struct {
    arch_scene sc; /* as run (wall budget and t_end set); owned */
    char key[65];
    char label[48]; /* "Q=60", "reference", ... */
    run_state state;
    pid_t pid;
    int cached; /* found on disk */
    int loaded; /* rsc and res hold the stored result */
    arch_scene rsc;
    arch_result res;
    char status[32]; /* arch status slug, or io / crashed */
    char stop[32];
    double wall_per_beat;
} study_run;

typedef struct {
    study_knob knob;
    double value;   /* Q, head_nf, eps or rtol */
    size_t nq;      /* head_nq (KNOB_HEAD) */
    char label[32]; /* "60", "4:10", "0.005", "1e-05" */
    double h;
    size_t run, ref; /* indices into runs */
    int is_ref;      /* the eps ladder's reference rung */
    int fitted;      /* used in the order fit of the knob's ERR_FREQ ... (bit per metric) */
    double err[ERR_COUNT];
} study_rung;

typedef struct {
    double p, logC;  /* fit over the selected rungs */
    double ref_est;  /* the reference's estimated error in this metric */
    int used;        /* rungs used (>= 2 for a fit) */
    int limited;     /* fewer than 2 rungs clear of 10x ref_est: the fit is over all rungs */
    char rungs[160]; /* their labels */
} study_order;

typedef struct {
    /* ladders */
    double lad[KNOB_COUNT][STUDY_MAX_RUNGS];
    size_t lad_nq[STUDY_MAX_RUNGS];
    size_t n_lad[KNOB_COUNT];
    size_t ref_q, ref_nf, ref_nq;
    double ref_rtol;
    double t_end, wall_budget;
    /* runs and rungs */
    arch_scene base;
    study_run runs[STUDY_MAX_RUNS];
    size_t n_runs;
    size_t ref_run;
    study_rung rungs[KNOB_COUNT * STUDY_MAX_RUNGS];
    size_t n_rungs;
    study_order orders[KNOB_COUNT][ERR_MAIN];
    double ref_est[ERR_MAIN]; /* the main reference's estimated error */
    const char *dir;
    char *runs_dir;
    size_t jobs;
    int quiet;
} study;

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

/* rtol / 100 rounded to 12 significant digits, so that 1e-5 gives atol 1e-07, the same double
 * the scene text "1e-07" decodes to. */
static double atol_of(double rtol)
{
    char tmp[40];
    snprintf(tmp, sizeof tmp, "%.12g", rtol / 100.0);
    return strtod(tmp, NULL);
}

static void format_value(char *buf, size_t cap, double v)
{
    char tmp[CODEC_REAL_MAX];
    codec_format_real(v, tmp);
    snprintf(buf, cap, "%s", tmp);
}

/* ---------------------------------------------------------------------------------------------
 * Building the runs.
 * ------------------------------------------------------------------------------------------- */

/* Index of the run with sc's key, adding it (sc taken) when new. Returns STUDY_MAX_RUNS on
 * failure (message printed; sc finalised). */
static size_t add_run(study *st, arch_scene *sc, const char *label)
{
    arch_error err;
    arch_scene keyed;
    char key[65];
    arch_error_clear(&err);
    if (arch_scene_validate(sc, &err) != ARCH_OK) {
        cli_message("study: run %s: %s: %s", label, err.field, err.message);
        arch_scene_fini(sc);
        return STUDY_MAX_RUNS;
    }
    /* The key ignores the wall budget: a budget does not change a finished result. */
    if (arch_scene_copy(&keyed, sc) != ARCH_OK) {
        cli_message("out of memory");
        arch_scene_fini(sc);
        return STUDY_MAX_RUNS;
    }
    keyed.run.wall_budget = 0.0;
    arch_status ks = codec_cache_key(&keyed, NULL, key);
    arch_scene_fini(&keyed);
    if (ks != ARCH_OK) {
        cli_message("study: run %s: cannot compute its cache key", label);
        arch_scene_fini(sc);
        return STUDY_MAX_RUNS;
    }
    for (size_t i = 0; i < st->n_runs; ++i)
        if (strcmp(st->runs[i].key, key) == 0) {
            arch_scene_fini(sc);
            return i;
        }
    if (st->n_runs == STUDY_MAX_RUNS) {
        cli_message("study: more than %d runs", STUDY_MAX_RUNS);
        arch_scene_fini(sc);
        return STUDY_MAX_RUNS;
    }
    study_run *r = &st->runs[st->n_runs];
    memset(r, 0, sizeof *r);
    r->sc = *sc;
    memcpy(r->key, key, sizeof key);
    snprintf(r->label, sizeof r->label, "%s", label);
    r->wall_per_beat = NAN;
    return st->n_runs++;
}

/* The base scene with the knob of rung (knob, value, nq) set; new scene in *out. */
static int rung_scene(const study *st, study_knob knob, double value, size_t nq, arch_scene *out)
{
    if (arch_scene_copy(out, &st->base) != ARCH_OK)
        return -1;
    switch (knob) {
    case KNOB_Q:
        out->numerics.Q = (size_t)value;
        break;
    case KNOB_HEAD:
        out->numerics.head_nf = (size_t)value;
        out->numerics.head_nq = nq;
        break;
    case KNOB_EPS:
        out->numerics.eps_flag = out->numerics.eps_head = value;
        break;
    case KNOB_RTOL:
        out->numerics.rtol = value;
        out->numerics.atol = atol_of(value);
        break;
    case KNOB_COUNT:
        break;
    }
    return 0;
}

static int study_build(study *st)
{
    arch_scene sc;
    /* The main reference: finest Q, head and rtol together, the scene's eps. */
    if (arch_scene_copy(&sc, &st->base) != ARCH_OK)
        goto nomem;
    sc.numerics.Q = st->ref_q;
    sc.numerics.head_nf = st->ref_nf;
    sc.numerics.head_nq = st->ref_nq;
    sc.numerics.rtol = st->ref_rtol;
    sc.numerics.atol = atol_of(st->ref_rtol);
    if ((st->ref_run = add_run(st, &sc, "reference")) == STUDY_MAX_RUNS)
        return CLI_EXIT_USAGE;
    /* The eps ladder's own reference is its smallest eps. */
    size_t eps_min = 0;
    for (size_t i = 1; i < st->n_lad[KNOB_EPS]; ++i)
        if (st->lad[KNOB_EPS][i] < st->lad[KNOB_EPS][eps_min])
            eps_min = i;
    size_t eps_ref_run = STUDY_MAX_RUNS;
    if (st->n_lad[KNOB_EPS]) {
        if (rung_scene(st, KNOB_EPS, st->lad[KNOB_EPS][eps_min], 0, &sc))
            goto nomem;
        char label[48] = "eps=";
        format_value(label + 4, sizeof label - 4, st->lad[KNOB_EPS][eps_min]);
        if ((eps_ref_run = add_run(st, &sc, label)) == STUDY_MAX_RUNS)
            return CLI_EXIT_USAGE;
    }
    for (int k = 0; k < KNOB_COUNT; ++k)
        for (size_t i = 0; i < st->n_lad[k]; ++i) {
            int is_eps_ref = k == KNOB_EPS && i == eps_min;
            study_rung *g = &st->rungs[st->n_rungs];
            memset(g, 0, sizeof *g);
            g->knob = (study_knob)k;
            g->value = st->lad[k][i];
            g->nq = k == KNOB_HEAD ? st->lad_nq[i] : 0;
            if (k == KNOB_HEAD)
                snprintf(g->label, sizeof g->label, "%zu:%zu", (size_t)g->value, g->nq);
            else
                format_value(g->label, sizeof g->label, g->value);
            g->h = k == KNOB_Q || k == KNOB_HEAD ? 1.0 / g->value : g->value;
            g->is_ref = is_eps_ref;
            char label[48];
            snprintf(label, sizeof label, "%s=%s", knob_name[k], g->label);
            if (rung_scene(st, g->knob, g->value, g->nq, &sc))
                goto nomem;
            if ((g->run = add_run(st, &sc, label)) == STUDY_MAX_RUNS)
                return CLI_EXIT_USAGE;
            g->ref = k == KNOB_EPS ? eps_ref_run : st->ref_run;
            for (int e = 0; e < ERR_COUNT; ++e)
                g->err[e] = NAN;
            st->n_rungs++;
        }
    return CLI_EXIT_OK;
nomem:
    cli_message("out of memory");
    return CLI_EXIT_INTERNAL;
}

/* ---------------------------------------------------------------------------------------------
 * Running and loading.
 * ------------------------------------------------------------------------------------------- */
static char *run_path(const study *st, const study_run *r)
{
    return cli_key_path(st->runs_dir, r->key);
}

/* Read the stored result of r. Returns 1 when loaded, 0 when there is none (or it must run
 * again: canceled, or a wall-budget stop under a smaller budget), -1 when unreadable. */
static int run_load(const study *st, study_run *r)
{
    char *path = run_path(st, r);
    FILE *fp = path ? fopen(path, "rb") : NULL;
    int rc = 0;
    free(path);
    if (!fp)
        return 0;
    json_error_t jerr;
    json_t *root = json_loadf(fp, 0, &jerr);
    fclose(fp);
    arch_error err;
    arch_error_clear(&err);
    if (!root || codec_result_from_json(root, &r->rsc, &r->res, &err) != ARCH_OK) {
        json_decref(root);
        snprintf(r->status, sizeof r->status, "io");
        return -1;
    }
    json_decref(root);
    double had = r->rsc.run.wall_budget, want = r->sc.run.wall_budget;
    int again = r->res.status == ARCH_ECANCELED ||
                (r->res.status == ARCH_EWALL && (want == 0.0 || want > had));
    if (again) {
        arch_result_fini(&r->res);
        arch_scene_fini(&r->rsc);
        return 0;
    }
    r->loaded = 1;
    snprintf(r->status, sizeof r->status, "%s", arch_status_name(r->res.status));
    snprintf(r->stop, sizeof r->stop, "%s",
             arch_stop_reason_name((arch_stop_reason)r->res.stop_reason));
    double T = r->res.metrics.period;
    r->wall_per_beat =
        T > 0.0 && r->res.t_final > 0.0 ? r->res.cost.wall * T / r->res.t_final : NAN;
    rc = 1;
    return rc;
}

static void worker_run(const study *st, const study_run *r)
{
    arch_result res;
    cli_output out;
    int rc;
    arch_result_init(&res);
    arch_run(&r->sc, NULL, &res);
    char *path = run_path(st, r);
    rc = path ? cli_output_open(&out, path) : CLI_EXIT_INTERNAL;
    if (rc == CLI_EXIT_OK) {
        arch_status wrc = codec_result_write(&r->sc, &res, cli_output_write, &out);
        if (wrc == ARCH_OK || wrc == ARCH_EINTERNAL) {
            rc = cli_output_commit(&out);
        } else {
            cli_output_abort(&out);
            rc = CLI_EXIT_INTERNAL;
        }
    }
    free(path);
    arch_result_fini(&res);
    fflush(stderr);
    _exit(rc);
}

static void report_run(const study *st, const study_run *r, size_t done, size_t total)
{
    if (st->quiet)
        return;
    if (r->loaded)
        cli_message("study: %zu/%zu %s%s: %s %s, t = %.4g, %ld steps, %.1f s, %.3g s/beat", done,
                    total, r->label, r->cached ? " (cached)" : "", r->status, r->stop,
                    r->res.t_final, r->res.cost.steps, r->res.cost.wall, r->wall_per_beat);
    else
        cli_message("study: %zu/%zu %s: %s", done, total, r->label, r->status);
}

static int study_execute(study *st)
{
    size_t todo = 0, done = 0, running = 0, next = 0;
    for (size_t i = 0; i < st->n_runs; ++i) {
        study_run *r = &st->runs[i];
        int l = run_load(st, r);
        if (l == 1) {
            r->cached = 1;
            r->state = RUN_DONE;
            report_run(st, r, ++done, st->n_runs);
        } else {
            ++todo;
        }
    }
    if (todo && !st->quiet)
        cli_message("study: %zu of %zu runs to do, %zu at a time, results in %s", todo, st->n_runs,
                    st->jobs, st->runs_dir);
    fflush(stderr);
    while (done < st->n_runs) {
        while (running < st->jobs && next < st->n_runs) {
            study_run *r = &st->runs[next++];
            if (r->state != RUN_PENDING)
                continue;
            fflush(NULL);
            pid_t pid = fork();
            if (pid < 0) {
                cli_message("study: fork: %s", strerror(errno));
                return CLI_EXIT_INTERNAL;
            }
            if (pid == 0)
                worker_run(st, r);
            r->pid = pid;
            r->state = RUN_RUNNING;
            ++running;
        }
        int ws;
        pid_t pid = waitpid(-1, &ws, 0);
        if (pid < 0) {
            if (errno == EINTR)
                continue;
            cli_message("study: wait: %s", strerror(errno));
            return CLI_EXIT_INTERNAL;
        }
        for (size_t i = 0; i < st->n_runs; ++i) {
            study_run *r = &st->runs[i];
            if (r->state != RUN_RUNNING || r->pid != pid)
                continue;
            r->state = RUN_DONE;
            --running;
            if (WIFSIGNALED(ws)) {
                snprintf(r->status, sizeof r->status, "crashed");
            } else if (run_load(st, r) != 1) {
                snprintf(r->status, sizeof r->status, "no result (exit %d)",
                         WIFEXITED(ws) ? WEXITSTATUS(ws) : -1);
            }
            report_run(st, r, ++done, st->n_runs);
        }
    }
    return CLI_EXIT_OK;
}

/* ---------------------------------------------------------------------------------------------
 * Errors and orders.
 * ------------------------------------------------------------------------------------------- */
static double rel_err(double v, double ref)
{
    return isfinite(v) && isfinite(ref) && ref != 0.0 ? fabs(v - ref) / fabs(ref) : NAN;
}

/* Shape error of run a against run b at each phase; err[0..3] and the max in *worst. */
static void shape_errors(const study_run *a, const study_run *b, double *err, double *worst)
{
    const arch_samples *sa = &a->res.samples, *sb = &b->res.samples;
    const arch_metrics *ma = &a->res.metrics, *mb = &b->res.metrics;
    double *pa = malloc(sa->Q * sizeof *pa), *pb = malloc(sb->Q * sizeof *pb);
    *worst = NAN;
    for (int f = 0; f < STUDY_N_PHASES; ++f) {
        double ph = 0.25 * f;
        err[f] = NAN;
        if (!pa || !pb || !isfinite(ma->t_begin) || !isfinite(mb->t_begin))
            continue;
        if (study_shape_at(sa, ma->t_begin + ph * ma->period, pa) ||
            study_shape_at(sb, mb->t_begin + ph * mb->period, pb))
            continue;
        err[f] = study_shape_diff(pa, sa->Q, pb, sb->Q);
        if (isfinite(err[f]) && !(err[f] <= *worst))
            *worst = err[f];
    }
    free(pa);
    free(pb);
}

static double curvature_error(const study_run *a, const study_run *b)
{
    const arch_metrics *ma = &a->res.metrics, *mb = &b->res.metrics;
    size_t na = ma->n_curvature, nb = mb->n_curvature;
    if (na < 2 || nb < 2 || !ma->mean_abs_curvature || !mb->mean_abs_curvature)
        return NAN;
    double *sa = malloc(na * sizeof *sa), *sb = malloc(nb * sizeof *sb);
    double e = NAN;
    if (sa && sb) {
        for (size_t j = 0; j < na; ++j)
            sa[j] = (double)j / (double)(na - 1);
        for (size_t j = 0; j < nb; ++j)
            sb[j] = (double)j / (double)(nb - 1);
        e = study_l2_rel(sa, ma->mean_abs_curvature, na, sb, mb->mean_abs_curvature, nb);
    }
    free(sa);
    free(sb);
    return e;
}

static void rung_errors(const study *st, study_rung *g)
{
    const study_run *a = &st->runs[g->run], *b = &st->runs[g->ref];
    if (g->is_ref) {
        for (int e = 0; e < ERR_COUNT; ++e)
            g->err[e] = 0.0;
        return;
    }
    if (!a->loaded || !b->loaded)
        return;
    g->err[ERR_FREQ] = rel_err(a->res.metrics.frequency, b->res.metrics.frequency);
    g->err[ERR_VSL] = rel_err(a->res.metrics.vsl_per_beat, b->res.metrics.vsl_per_beat);
    g->err[ERR_CURV] = curvature_error(a, b);
    shape_errors(a, b, &g->err[ERR_WAVE0], &g->err[ERR_WAVE]);
}

/* Fit knob k's metric e over rungs whose error exceeds floor (NaN floor: all rungs). */
static void fit_knob(study *st, int k, int e, double floor)
{
    double h[STUDY_MAX_RUNGS], y[STUDY_MAX_RUNGS];
    size_t n = 0;
    study_order *o = &st->orders[k][e];
    o->rungs[0] = '\0';
    size_t used = 0;
    for (size_t i = 0; i < st->n_rungs; ++i) {
        study_rung *g = &st->rungs[i];
        if ((int)g->knob != k || g->is_ref)
            continue;
        g->fitted &= ~(1 << e);
        if (!(g->err[e] > 0.0) || (isfinite(floor) && !(g->err[e] > STUDY_REF_FACTOR * floor)))
            continue;
        h[n] = g->h;
        y[n] = g->err[e];
        ++n;
        g->fitted |= 1 << e;
        size_t len = strlen(o->rungs);
        snprintf(o->rungs + len, sizeof o->rungs - len, "%s%s", used++ ? " " : "", g->label);
    }
    o->used = study_order_fit(h, y, n, &o->p, &o->logC);
}

/* C h^p of a fit at h (0 when the fit is missing or not converging). */
static double fit_at(const study_order *o, double h)
{
    return o->used >= 2 && o->p > 0.0 ? exp(o->logC + o->p * log(h)) : 0.0;
}

static void study_analyse(study *st)
{
    for (size_t i = 0; i < st->n_rungs; ++i)
        rung_errors(st, &st->rungs[i]);
    double h_ref[KNOB_COUNT] = {1.0 / (double)st->ref_q, 1.0 / (double)st->ref_nf, NAN,
                                st->ref_rtol};
    double eps_min = INFINITY;
    for (size_t i = 0; i < st->n_lad[KNOB_EPS]; ++i)
        eps_min = fmin(eps_min, st->lad[KNOB_EPS][i]);
    h_ref[KNOB_EPS] = eps_min;
    for (int e = 0; e < ERR_MAIN; ++e) {
        /* First fit over every rung, the reference's estimated error from it, then the fit over
         * the rungs clear of that estimate. */
        st->ref_est[e] = 0.0;
        for (int k = 0; k < KNOB_COUNT; ++k) {
            fit_knob(st, k, e, NAN);
            double est = fit_at(&st->orders[k][e], h_ref[k]);
            if (k != KNOB_EPS)
                st->ref_est[e] += est;
            fit_knob(st, k, e, est);
            if (st->orders[k][e].used < 2) { /* the reference is not fine enough: say so */
                fit_knob(st, k, e, NAN);
                st->orders[k][e].limited = st->orders[k][e].used >= 2;
            }
            st->orders[k][e].ref_est = est;
        }
    }
}

/* ---------------------------------------------------------------------------------------------
 * Output.
 * ------------------------------------------------------------------------------------------- */
static void print_num(FILE *fp, double v, int width)
{
    if (isfinite(v))
        fprintf(fp, " %*.*g", width, 3, v);
    else
        fprintf(fp, " %*s", width, "-");
}

static void print_table(const study *st, FILE *fp)
{
    const study_run *ref = &st->runs[st->ref_run];
    fprintf(fp,
            "reference: Q=%zu head=%zu:%zu rtol=%g atol=%g eps=%g: %s %s, frequency %.6g, "
            "vsl_per_beat %.6g, %.3g s/beat\n",
            st->ref_q, st->ref_nf, st->ref_nq, st->ref_rtol, atol_of(st->ref_rtol),
            st->base.numerics.eps_flag, ref->status, ref->stop, ref->res.metrics.frequency,
            ref->res.metrics.vsl_per_beat, ref->wall_per_beat);
    fprintf(fp, "%-5s %-8s %10s %10s %10s %10s %10s %10s %9s %8s %6s %-10s\n", "knob", "rung",
            "freq", "vsl", "curv_L2", "wave_rad", "frequency", "s/beat", "rhs", "steps", "jac",
            "stop");
    for (size_t i = 0; i < st->n_rungs; ++i) {
        const study_rung *g = &st->rungs[i];
        const study_run *r = &st->runs[g->run];
        fprintf(fp, "%-5s %-8s", knob_name[g->knob], g->label);
        if (g->is_ref) {
            fprintf(fp, " %43s", "(eps reference)");
        } else {
            for (int e = 0; e < ERR_MAIN; ++e)
                print_num(fp, g->err[e], 10);
        }
        print_num(fp, r->loaded ? r->res.metrics.frequency : NAN, 10);
        print_num(fp, r->wall_per_beat, 10);
        fprintf(fp, " %9ld %8ld %6ld %-10s\n", r->loaded ? r->res.cost.rhs_evals : 0L,
                r->loaded ? r->res.cost.steps : 0L, r->loaded ? r->res.cost.jac_evals : 0L,
                r->loaded ? r->stop : r->status);
    }
    fprintf(fp, "\nobserved order (slope of log error vs log h; rungs used; reference's estimated "
                "error)\n");
    for (int k = 0; k < KNOB_COUNT; ++k)
        for (int e = 0; e < ERR_MAIN; ++e) {
            const study_order *o = &st->orders[k][e];
            fprintf(fp, "  %-4s h=%-9s %-18s ", knob_name[k], knob_h[k], err_name[e]);
            if (o->used >= 2)
                fprintf(fp, "order %6.2f  rungs %s%s", o->p, o->rungs,
                        o->limited ? " (all: none clear of 10x the estimate)" : "");
            else
                fprintf(fp, "order      -  (fewer than 2 rungs: %s)",
                        o->rungs[0] ? o->rungs : "none");
            fprintf(fp, "  est %.2g\n", o->ref_est);
        }
    if (st->n_lad[KNOB_EPS])
        fprintf(fp, "eps rungs are compared with the smallest eps (the regularised problem "
                    "itself changes), not with the reference.\n");
}

static void csv_real(FILE *fp, double v)
{
    char buf[CODEC_REAL_MAX];
    if (isfinite(v)) {
        codec_format_real(v, buf);
        fputs(buf, fp);
    }
}

/* Open DIR/name as an all-or-nothing output. Returns CLI_EXIT_OK or an exit code (printed). */
static int open_dir_file(const study *st, const char *name, cli_output *out)
{
    size_t n = strlen(st->dir) + strlen(name) + 2;
    char *path = malloc(n);
    if (!path) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    snprintf(path, n, "%s/%s", st->dir, name);
    int rc = cli_output_open(out, path);
    free(path);
    return rc;
}

/* Note a stream error, then commit. */
static int close_dir_file(cli_output *out)
{
    if (ferror(out->fp)) {
        out->failed = 1;
        out->errno_saved = errno;
    }
    return cli_output_commit(out);
}

static int write_csv(const study *st)
{
    cli_output out;
    int rc = open_dir_file(st, "accuracy.csv", &out);
    if (rc != CLI_EXIT_OK)
        return rc;
    FILE *fp = out.fp;
    fputs("knob,rung,h,metric,unit,error,value,reference_value,reference,fitted,"
          "wall_per_beat_s,wall_s,steps,rhs_evals,jac_evals,beats_simulated,stop_reason,status,"
          "key\n",
          fp);
    for (size_t i = 0; i < st->n_rungs; ++i) {
        const study_rung *g = &st->rungs[i];
        const study_run *r = &st->runs[g->run], *ref = &st->runs[g->ref];
        for (int e = 0; e < ERR_COUNT; ++e) {
            double v = NAN, vr = NAN;
            if (e == ERR_FREQ) {
                v = r->res.metrics.frequency;
                vr = ref->res.metrics.frequency;
            } else if (e == ERR_VSL) {
                v = r->res.metrics.vsl_per_beat;
                vr = ref->res.metrics.vsl_per_beat;
            }
            if (!r->loaded)
                v = NAN;
            if (!ref->loaded)
                vr = NAN;
            fprintf(fp, "%s,%s,", knob_name[g->knob], g->label);
            csv_real(fp, g->h);
            fprintf(fp, ",%s,%s,", err_name[e], err_unit[e]);
            csv_real(fp, g->err[e]);
            fputc(',', fp);
            csv_real(fp, v);
            fputc(',', fp);
            csv_real(fp, vr);
            fprintf(fp, ",%s,%d,", g->is_ref ? "self" : st->runs[g->ref].label,
                    e < ERR_MAIN && (g->fitted >> e & 1));
            csv_real(fp, r->wall_per_beat);
            fputc(',', fp);
            if (r->loaded) {
                csv_real(fp, r->res.cost.wall);
                fprintf(fp, ",%ld,%ld,%ld,%zu,%s,", r->res.cost.steps, r->res.cost.rhs_evals,
                        r->res.cost.jac_evals, r->res.metrics.beats_simulated, r->stop);
            } else {
                fputs(",,,,,,", fp);
            }
            fprintf(fp, "%s,%s\n", r->status, r->key);
        }
    }
    if ((rc = close_dir_file(&out)) != CLI_EXIT_OK)
        return rc;

    if ((rc = open_dir_file(st, "orders.csv", &out)) != CLI_EXIT_OK)
        return rc;
    fp = out.fp;
    fputs("knob,h,metric,order,rungs_used,reference_limited,reference_error_estimate,rungs\n", fp);
    for (int k = 0; k < KNOB_COUNT; ++k)
        for (int e = 0; e < ERR_MAIN; ++e) {
            const study_order *o = &st->orders[k][e];
            fprintf(fp, "%s,%s,%s,", knob_name[k], knob_h[k], err_name[e]);
            csv_real(fp, o->used >= 2 ? o->p : NAN);
            fprintf(fp, ",%d,%d,", o->used > 0 ? o->used : 0, o->limited);
            csv_real(fp, o->ref_est);
            fprintf(fp, ",%s\n", o->rungs);
        }
    return close_dir_file(&out);
}

/* The work-precision diagram: one log-log panel per metric, error against wall s per beat. */
#define SVG_PW 420.0 /* panel width and height (px) */
#define SVG_PH 300.0
#define SVG_ML 62.0 /* margins inside a panel */
#define SVG_MB 40.0
#define SVG_MT 26.0
#define SVG_MR 14.0

static const char *const knob_colour[KNOB_COUNT] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};

static double log_floor(double v)
{
    return floor(log10(v));
}
static double log_ceil(double v)
{
    return ceil(log10(v));
}

static int write_svg(const study *st)
{
    cli_output out;
    int rc = open_dir_file(st, "work_precision.svg", &out);
    if (rc != CLI_EXIT_OK)
        return rc;
    FILE *fp = out.fp;
    double W = 2 * SVG_PW, H = 2 * SVG_PH + 30.0;
    fprintf(fp,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
            "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%.0f\" "
            "height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" font-family=\"sans-serif\" "
            "font-size=\"11\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
            W, H, W, H);
    /* Legend. */
    for (int k = 0; k < KNOB_COUNT; ++k)
        fprintf(fp,
                "<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"%s\" "
                "stroke-width=\"2\"/><text x=\"%.0f\" y=\"%.0f\">%s%s</text>\n",
                20.0 + 150.0 * k, H - 12.0, 44.0 + 150.0 * k, H - 12.0, knob_colour[k],
                50.0 + 150.0 * k, H - 8.0, knob_name[k], k == KNOB_EPS ? " (vs smallest eps)" : "");
    for (int e = 0; e < ERR_MAIN; ++e) {
        double ox = (e % 2) * SVG_PW, oy = (e / 2) * SVG_PH;
        double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
        for (size_t i = 0; i < st->n_rungs; ++i) {
            const study_rung *g = &st->rungs[i];
            double x = st->runs[g->run].wall_per_beat, y = g->err[e];
            if (!(x > 0.0) || !(y > 0.0) || !isfinite(x) || !isfinite(y))
                continue;
            xmin = fmin(xmin, x);
            xmax = fmax(xmax, x);
            ymin = fmin(ymin, y);
            ymax = fmax(ymax, y);
        }
        fprintf(fp,
                "<g transform=\"translate(%.0f,%.0f)\">\n<text x=\"%.0f\" y=\"16\" "
                "text-anchor=\"middle\" font-weight=\"bold\">%s error (%s)</text>\n",
                ox, oy, SVG_PW / 2, err_name[e], err_unit[e]);
        if (!(xmax > 0.0)) {
            fprintf(fp, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">no data</text>\n</g>\n",
                    SVG_PW / 2, SVG_PH / 2);
            continue;
        }
        double lx0 = log_floor(xmin), lx1 = log_ceil(xmax), ly0 = log_floor(ymin),
               ly1 = log_ceil(ymax);
        if (lx1 <= lx0)
            lx1 = lx0 + 1;
        if (ly1 <= ly0)
            ly1 = ly0 + 1;
        double px0 = SVG_ML, px1 = SVG_PW - SVG_MR, py0 = SVG_PH - SVG_MB, py1 = SVG_MT;
#define SX(v) (px0 + (log10(v) - lx0) / (lx1 - lx0) * (px1 - px0))
#define SY(v) (py0 + (log10(v) - ly0) / (ly1 - ly0) * (py1 - py0))
        fprintf(fp,
                "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
                "stroke=\"#444\"/>\n",
                px0, py1, px1 - px0, py0 - py1);
        for (double d = lx0; d <= lx1 + 1e-9; d += 1.0) {
            double x = px0 + (d - lx0) / (lx1 - lx0) * (px1 - px0);
            fprintf(fp,
                    "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                    "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">1e%.0f</text>\n",
                    x, py0, x, py1, x, py0 + 14, d);
        }
        for (double d = ly0; d <= ly1 + 1e-9; d += 1.0) {
            double y = py0 + (d - ly0) / (ly1 - ly0) * (py1 - py0);
            fprintf(fp,
                    "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                    "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">1e%.0f</text>\n",
                    px0, y, px1, y, px0 - 4, y + 4, d);
        }
        fprintf(fp,
                "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">wall seconds per beat"
                "</text>\n",
                (px0 + px1) / 2, SVG_PH - 8.0);
        for (int k = 0; k < KNOB_COUNT; ++k) {
            fprintf(fp, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\" points=\"",
                    knob_colour[k]);
            for (size_t i = 0; i < st->n_rungs; ++i) {
                const study_rung *g = &st->rungs[i];
                double x = st->runs[g->run].wall_per_beat, y = g->err[e];
                if ((int)g->knob == k && x > 0.0 && y > 0.0 && isfinite(x) && isfinite(y))
                    fprintf(fp, "%.1f,%.1f ", SX(x), SY(y));
            }
            fputs("\"/>\n", fp);
            for (size_t i = 0; i < st->n_rungs; ++i) {
                const study_rung *g = &st->rungs[i];
                double x = st->runs[g->run].wall_per_beat, y = g->err[e];
                if ((int)g->knob != k || !(x > 0.0 && y > 0.0 && isfinite(x) && isfinite(y)))
                    continue;
                fprintf(fp,
                        "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/><text "
                        "x=\"%.1f\" y=\"%.1f\" fill=\"%s\" font-size=\"9\">%s</text>\n",
                        SX(x), SY(y), knob_colour[k], SX(x) + 4, SY(y) - 4 - 9.0 * k,
                        knob_colour[k], g->label);
            }
        }
#undef SX
#undef SY
        fputs("</g>\n", fp);
    }
    fputs("</svg>\n", fp);
    return close_dir_file(&out);
}

/* ---------------------------------------------------------------------------------------------
 * The subcommand.
 * ------------------------------------------------------------------------------------------- */
static void study_fini(study *st)
{
    for (size_t i = 0; i < st->n_runs; ++i) {
        study_run *r = &st->runs[i];
        arch_scene_fini(&r->sc);
        if (r->loaded) {
            arch_result_fini(&r->res);
            arch_scene_fini(&r->rsc);
        }
    }
    arch_scene_fini(&st->base);
    free(st->runs_dir);
}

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

/* A set of ladders with their reference (the defaults and --quick; docs/accuracy.md). */
typedef struct {
    double v[KNOB_COUNT][STUDY_MAX_RUNGS]; /* Q, head_nf, eps, rtol */
    size_t n[KNOB_COUNT];
    size_t head_nq[STUDY_MAX_RUNGS];
    size_t ref_q, ref_nf, ref_nq;
    double ref_rtol;
    double t_end; /* tau_d */
} study_ladders;

static const study_ladders ladders_full = {
    .v = {{20, 40, 60, 80, 120}, {2, 4, 6}, {0.02, 0.01, 0.005}, {1e-3, 1e-4, 1e-5, 1e-6}},
    .n = {5, 3, 3, 4},
    .head_nq = {6, 10, 16},
    .ref_q = 160,
    .ref_nf = 8,
    .ref_nq = 24,
    .ref_rtol = 1e-8,
    .t_end = 300};

static const study_ladders ladders_quick = {.v = {{20, 40}, {2}, {0.02, 0.01}, {1e-3, 1e-4}},
                                            .n = {2, 1, 2, 2},
                                            .head_nq = {6},
                                            .ref_q = 60,
                                            .ref_nf = 4,
                                            .ref_nq = 10,
                                            .ref_rtol = 1e-5,
                                            .t_end = 40};

static void set_ladder(study *st, int k, const double *v, size_t n)
{
    memcpy(st->lad[k], v, n * sizeof *v);
    st->n_lad[k] = n;
}

/* The study in *st (zeroed by the caller, finalised here once the scene is loaded). */
static int study_accuracy_run(study *st, int argc, char **argv)
{
    cli_scene_args sa;
    int rc = CLI_EXIT_OK, quick = 0, plan = 0;
    const char *opt_q = NULL, *opt_head = NULL, *opt_eps = NULL, *opt_rtol = NULL;
    const char *opt_ref_q = NULL, *opt_ref_head = NULL, *opt_ref_rtol = NULL, *opt_jobs = NULL;
    const char *opt_wall = NULL, *opt_tend = NULL;
    st->dir = "accuracy";
    const study_option options[] = {
        {"--out", &st->dir},          {"--jobs", &opt_jobs},         {"--q", &opt_q},
        {"--head", &opt_head},        {"--eps", &opt_eps},           {"--rtol", &opt_rtol},
        {"--ref-q", &opt_ref_q},      {"--ref-head", &opt_ref_head}, {"--ref-rtol", &opt_ref_rtol},
        {"--wall-budget", &opt_wall}, {"--t-end", &opt_tend},        {NULL, NULL}};
    cli_scene_args_init(&sa);
    for (int i = 1; i < argc; ++i) {
        int r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--quick") == 0) {
            quick = 1;
        } else if (strcmp(argv[i], "--quiet") == 0) {
            st->quiet = 1;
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
    const study_ladders *lad = quick ? &ladders_quick : &ladders_full;
    for (int k = 0; k < KNOB_COUNT; ++k)
        set_ladder(st, k, lad->v[k], lad->n[k]);
    memcpy(st->lad_nq, lad->head_nq, sizeof st->lad_nq);
    st->ref_q = lad->ref_q;
    st->ref_nf = lad->ref_nf;
    st->ref_nq = lad->ref_nq;
    st->ref_rtol = lad->ref_rtol;
    st->t_end = lad->t_end;
    int n;
    const char *bad = NULL;
    size_t jobs = 1;
    double tmp;
    if (opt_q && (n = parse_list(opt_q, st->lad[KNOB_Q], NULL, STUDY_MAX_RUNGS)) > 0)
        st->n_lad[KNOB_Q] = (size_t)n;
    else if (opt_q)
        bad = "--q";
    if (opt_head && (n = parse_list(opt_head, st->lad[KNOB_HEAD], st->lad_nq, STUDY_MAX_RUNGS)) > 0)
        st->n_lad[KNOB_HEAD] = (size_t)n;
    else if (opt_head)
        bad = "--head";
    if (opt_eps && (n = parse_list(opt_eps, st->lad[KNOB_EPS], NULL, STUDY_MAX_RUNGS)) > 0)
        st->n_lad[KNOB_EPS] = (size_t)n;
    else if (opt_eps)
        bad = "--eps";
    if (opt_rtol && (n = parse_list(opt_rtol, st->lad[KNOB_RTOL], NULL, STUDY_MAX_RUNGS)) > 0)
        st->n_lad[KNOB_RTOL] = (size_t)n;
    else if (opt_rtol)
        bad = "--rtol";
    if (opt_ref_q && parse_count(opt_ref_q, &st->ref_q))
        bad = "--ref-q";
    if (opt_ref_head) {
        double nf;
        size_t nq;
        if (parse_list(opt_ref_head, &nf, &nq, 1) != 1)
            bad = "--ref-head";
        st->ref_nf = (size_t)nf;
        st->ref_nq = nq;
    }
    if (opt_ref_rtol && (parse_real(opt_ref_rtol, &st->ref_rtol) || !(st->ref_rtol > 0.0)))
        bad = "--ref-rtol";
    if (opt_jobs && (parse_count(opt_jobs, &jobs) || jobs > 64))
        bad = "--jobs";
    if (opt_wall && (parse_real(opt_wall, &st->wall_budget) || st->wall_budget < 0.0))
        bad = "--wall-budget";
    if (opt_tend && (parse_real(opt_tend, &tmp) || !(tmp > 0.0)))
        bad = "--t-end";
    else if (opt_tend)
        st->t_end = tmp;
    if (bad) {
        cli_message("study accuracy: bad value for %s\n%s", bad, usage);
        return CLI_EXIT_USAGE;
    }
    st->jobs = jobs;

    if ((rc = cli_load_scene(&sa.src, &st->base)) != CLI_EXIT_OK)
        return rc;
    if (quick) {
        st->base.numerics.Q = 20;
        st->base.numerics.head_nf = 2;
        st->base.numerics.head_nq = 6;
    }
    st->base.run.t_end = st->t_end;
    st->base.run.wall_budget = st->wall_budget;
    {
        size_t nrun = strlen(st->dir) + sizeof "/runs";
        if (!(st->runs_dir = malloc(nrun))) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
            goto done;
        }
        snprintf(st->runs_dir, nrun, "%s/runs", st->dir);
    }
    if ((rc = study_build(st)) != CLI_EXIT_OK)
        goto done;
    if ((rc = cli_make_dir(st->dir)) != CLI_EXIT_OK ||
        (rc = cli_make_dir(st->runs_dir)) != CLI_EXIT_OK)
        goto done;
    if (plan) { /* the runs, their keys and what is stored; nothing runs */
        for (size_t i = 0; i < st->n_runs; ++i) {
            study_run *r = &st->runs[i];
            int l = run_load(st, r);
            printf("%-12s %s %s\n", r->label, r->key,
                   l == 1   ? r->stop
                   : l == 0 ? "to run"
                            : "unreadable");
        }
        rc = fflush(stdout) == 0 ? CLI_EXIT_OK : CLI_EXIT_IO;
        goto done;
    }
    if ((rc = study_execute(st)) != CLI_EXIT_OK)
        goto done;
    study_analyse(st);
    print_table(st, stdout);
    if ((rc = write_csv(st)) != CLI_EXIT_OK || (rc = write_svg(st)) != CLI_EXIT_OK)
        goto done;
    if (fflush(stdout) != 0)
        rc = CLI_EXIT_IO;
    else if (!st->runs[st->ref_run].loaded)
        rc = CLI_EXIT_FAILURE; /* no reference: every error is undefined */
done:
    study_fini(st);
    return rc;
}

static int study_accuracy(int argc, char **argv)
{
    study *st = calloc(1, sizeof *st); /* large: the runs and their results */
    if (!st) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    int rc = study_accuracy_run(st, argc, argv);
    free(st);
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
