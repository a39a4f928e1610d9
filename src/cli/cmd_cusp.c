/*
 * cmd_cusp.c — `archsim cusp`: the cusp surface (paper Fig. 3a/b) by continuation. For each M of
 * a list, the path up in kappa_c and the path down, each step from the previous step's final
 * state (the steps of `archsim chain`), optionally a finer second pass over the kappa_c where
 * the paths jump, then the branches and folds (src/study/cusp.h) and the table and picture.
 *
 *   archsim cusp SCENE.json|--defaults [--set path=value ...] --m LIST [--kappa SPEC]
 *                [--refine H] [--fresh TABLE.csv] [--no-run] [--wall-budget S] [--out DIR]
 *                [--title TEXT] [--markdown] [--quiet]
 *
 * DESIGN. Per M, in this order: the up path over the --kappa values (ascending) from a fresh
 * start, the down path over them descending from a fresh start, and with --refine H the second
 * pass: the largest relative period change between consecutive steps of each path marks where
 * it jumps; over the union of the two jump intervals (lo, hi) an up path from the up step at lo
 * and a down path from the down step at hi visit lo + H, ..., hi - H, the same kappa both ways.
 * A step that does not end ok is recorded; a coarse path then starts afresh at its next kappa
 * (a new segment, so the table says which steps continue which), a fine path stops. Every
 * step is cached in DIR/steps/<key>.json by its lineage key, so two processes given different
 * M lists share DIR, and `--no-run` assembles the table from what is stored without running
 * anything (a step not stored is not_run, and its path cannot go on past it).
 *
 * Outputs, rewritten after every M: DIR/cusp.csv (one row per step, and per fresh-start cell of
 * --fresh, with the branch and the class by branch), DIR/folds.csv (one row per M) and
 * DIR/cusp.svg (render_cusp_svg).
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"
#include "cli.h"
#include "cusp.h"
#include "render.h"

static const char usage[] =
    "usage: archsim cusp [SCENE.json] [--defaults] [--set path=value ...] --m LIST\n"
    "                    [--kappa SPEC] [--refine H] [--fresh TABLE.csv] [--no-run]\n"
    "                    [--wall-budget S] [--out DIR] [--title TEXT] [--markdown] [--quiet]\n"
    "  For each params.M of LIST (a --grid list: 100:200:1900,2000), run params.kappa_c up over\n"
    "  SPEC (default 1:0.5:10) and down again, each step from the previous step's final state,\n"
    "  and with --refine H a second pass at step H between the kappa_c where the two paths\n"
    "  jump. Steps are cached in DIR/steps (DIR defaults to cusp); --no-run only reads them.\n"
    "  Writes DIR/cusp.csv (every step, its branch and class by branch), DIR/folds.csv (the two\n"
    "  folds per M) and DIR/cusp.svg. --fresh adds the cells of a sweep table.csv (fresh starts)\n"
    "  and the branch each is on. --markdown prints the folds and coexisting beats.\n";

static const char *const dir_names[] = {"up", "down", "fresh"};

typedef struct {
    size_t m; /* index into the M list */
    char kappa[64];
    double k;
    int dir;      /* cusp_dir */
    int pass;     /* 0 coarse, 1 fine */
    size_t order; /* position in its path */
    int segment;
    int branch; /* from cusp_analyse */
    cli_step step;
} cusp_rec;

typedef struct {
    campaign_axis ms, ks;
    double *mv; /* the M values */
    json_t *base;
    const char *dir;
    char *steps_dir;
    char budget_set[64];
    double refine;   /* 0: no second pass */
    double same_tol; /* 2 run.period_tol */
    int may_run, quiet;
    const char *title;
    cusp_rec *r;
    size_t n, cap;
    cusp_folds *folds; /* per M */
    double *fine_lo, *fine_hi;
    size_t runs; /* steps computed by this process */
} cusp_job;

static double num(const char *s)
{
    double v;
    return campaign_parse_real(s, &v) == 0 ? v : NAN;
}

static cusp_rec *rec_add(cusp_job *j)
{
    if (j->n == j->cap) {
        size_t cap = j->cap ? 2 * j->cap : 256;
        cusp_rec *g = realloc(j->r, cap * sizeof *g);
        if (!g)
            return NULL;
        j->r = g;
        j->cap = cap;
    }
    cusp_rec *r = &j->r[j->n++];
    memset(r, 0, sizeof *r);
    cli_step_init(&r->step);
    return r;
}

/* Run (or find) one path at M index mi: kappa values vals[0..n) in order, from parent (NULL: a
 * fresh start) in segment seg. A coarse path (pass 0) restarts fresh after a step that did not
 * end ok; a fine path stops there. Returns CLI_EXIT_OK, or CLI_EXIT_CANCELED / IO / INTERNAL,
 * which end the command. */
static int run_path(cusp_job *j, size_t mi, int dir, int pass, char *const *vals, size_t n,
                    const codec_parent *parent, int seg)
{
    codec_parent cur, next;
    codec_parent_init(&cur);
    codec_parent_init(&next);
    int have = 0, stuck = 0, rc = CLI_EXIT_OK;
    char mset[192], kset[192];
    snprintf(mset, sizeof mset, "params.M=%s", j->ms.values[mi]);
    for (size_t i = 0; i < n && rc == CLI_EXIT_OK; ++i) {
        cusp_rec *r = rec_add(j);
        if (!r) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
            break;
        }
        r->m = mi;
        cli_copy_text(r->kappa, sizeof r->kappa, vals[i]);
        r->k = num(vals[i]);
        r->dir = dir;
        r->pass = pass;
        r->order = i;
        r->segment = seg;
        if (stuck || cli_stop_requested()) {
            cli_copy_text(r->step.row.status, sizeof r->step.row.status, "not_run");
            continue;
        }
        const codec_parent *from = i == 0 ? parent : have ? &cur : NULL;
        if (i > 0 && !have) {
            if (pass == 1) { /* a fine path does not restart */
                stuck = 1;
                cli_copy_text(r->step.row.status, sizeof r->step.row.status, "not_run");
                continue;
            }
            r->segment = ++seg;
        }
        snprintf(kset, sizeof kset, "params.kappa_c=%s", vals[i]);
        const char *sets[3] = {mset, kset, j->budget_set};
        arch_callbacks cb = {.progress = cli_stop_progress,
                         .progress_interval = 0.2,
                         .clock = cli_monotonic_clock};
        double t0 = cli_monotonic_clock(NULL);
        int src = cli_step_do(j->base, sets, j->budget_set[0] ? 3 : 2, from, j->steps_dir,
                              j->may_run, &cb, &r->step, &next);
        if (r->step.run && !r->step.cached && src != CLI_EXIT_USAGE)
            ++j->runs;
        if (src == CLI_EXIT_CANCELED || src == CLI_EXIT_IO || src == CLI_EXIT_INTERNAL) {
            rc = src;
            break;
        }
        if (src == CLI_EXIT_FAILURE && !r->step.run) {
            stuck = 1; /* not stored: the path cannot be followed past it */
            continue;
        }
        if (!j->quiet && !r->step.cached)
            cli_message("cusp M=%s %s%s kappa_c=%s: %s %s %s vsl %.4g T %.4g, %.1f s",
                        j->ms.values[mi], dir_names[dir], pass ? " (fine)" : "", vals[i],
                        r->step.row.status, r->step.row.stop_reason, r->step.row.beat_class,
                        r->step.row.vsl, r->step.row.period, cli_monotonic_clock(NULL) - t0);
        have = src == CLI_EXIT_OK;
        codec_parent tmp = cur;
        cur = next;
        next = tmp;
        codec_parent_fini(&next);
        codec_parent_init(&next);
        if (!have) {
            codec_parent_fini(&cur);
            codec_parent_init(&cur);
        }
    }
    codec_parent_fini(&cur);
    codec_parent_fini(&next);
    return rc;
}

/* The record of M index mi, direction dir, pass 0 at kappa k; NULL if none. */
static cusp_rec *find_rec(cusp_job *j, size_t mi, int dir, double k)
{
    for (size_t i = 0; i < j->n; ++i)
        if (j->r[i].m == mi && j->r[i].dir == dir && j->r[i].pass == 0 &&
            fabs(j->r[i].k - k) <= 1e-9 * fmax(1.0, fabs(k)))
            return &j->r[i];
    return NULL;
}

/* The jump interval of the coarse path of M index mi in direction dir: (lo, hi), or 0. */
static int jump_interval(cusp_job *j, size_t mi, int dir, double *lo, double *hi)
{
    double T[1024] = {0}, K[1024] = {0};
    size_t n = 0;
    for (size_t i = 0; i < j->n && n < 1024; ++i) {
        const cusp_rec *r = &j->r[i];
        if (r->m != mi || r->dir != dir || r->pass != 0)
            continue;
        T[n] = arch_status_named(r->step.row.status) == ARCH_OK ? r->step.row.period : NAN;
        K[n++] = r->k;
    }
    size_t at = cusp_largest_jump(T, n);
    if (at >= n)
        return 0;
    *lo = fmin(K[at], K[at + 1]);
    *hi = fmax(K[at], K[at + 1]);
    return 1;
}

/* The second pass at M index mi. */
static int refine_m(cusp_job *j, size_t mi)
{
    double ulo, uhi, dlo, dhi;
    int hu = jump_interval(j, mi, CUSP_UP, &ulo, &uhi);
    int hd = jump_interval(j, mi, CUSP_DOWN, &dlo, &dhi);
    if (!hu && !hd)
        return CLI_EXIT_OK;
    double lo = hu && hd ? fmin(ulo, dlo) : hu ? ulo : dlo;
    double hi = hu && hd ? fmax(uhi, dhi) : hu ? uhi : dhi;
    j->fine_lo[mi] = lo;
    j->fine_hi[mi] = hi;
    double h = j->refine, a = lo + h, b = hi - h;
    if (b < a - 1e-9 * h)
        return CLI_EXIT_OK;
    char spec[256];
    snprintf(spec, sizeof spec, "params.kappa_c=%.12g:%.12g:%.12g", a, h, b);
    campaign_axis up;
    int rc = cli_axis_parse(&up, spec, "cusp: --refine");
    if (rc != CLI_EXIT_OK)
        return rc;
    char **rev = malloc(up.n * sizeof *rev);
    if (!rev) {
        campaign_axis_fini(&up);
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    for (size_t i = 0; i < up.n; ++i)
        rev[i] = up.values[up.n - 1 - i];
    for (int dir = CUSP_UP; dir <= CUSP_DOWN && rc == CLI_EXIT_OK; ++dir) {
        cusp_rec *from = find_rec(j, mi, dir, dir == CUSP_UP ? lo : hi);
        if (!from || arch_status_named(from->step.row.status) != ARCH_OK)
            continue;
        char *path = cli_key_path(j->steps_dir, from->step.key);
        codec_parent p;
        codec_parent_init(&p);
        rc = path ? cli_load_parent(path, NULL, &p) : CLI_EXIT_INTERNAL;
        free(path);
        int seg = from->segment;
        if (rc == CLI_EXIT_OK)
            rc = run_path(j, mi, dir, 1, dir == CUSP_UP ? up.values : rev, up.n, &p, seg);
        codec_parent_fini(&p);
    }
    free(rev);
    campaign_axis_fini(&up);
    return rc;
}

/* Fresh-start cells of a sweep table at the M values of the job. */
static int add_fresh(cusp_job *j, const char *path)
{
    char *text = NULL;
    size_t len = 0;
    int rc = cli_read_file(path, &text, &len);
    if (rc != CLI_EXIT_OK)
        return rc;
    render_table c;
    rc = cli_table_parse(text, path, &c);
    free(text);
    int cm = render_table_column(&c, "params.M"), ck = render_table_column(&c, "params.kappa_c");
    int cs = render_table_column(&c, "status"), cp = render_table_column(&c, "period_tau_d");
    if (rc == CLI_EXIT_OK && (cm < 0 || ck < 0 || cs < 0 || cp < 0)) {
        cli_message("cusp: --fresh %s needs the columns params.M, params.kappa_c, status and "
                    "period_tau_d (a sweep table.csv)",
                    path);
        rc = CLI_EXIT_USAGE;
    }
    for (size_t row = 1; rc == CLI_EXIT_OK && row < c.n_rows; ++row) {
        double m = num(render_table_cell(&c, row, cm));
        size_t mi = 0;
        while (mi < j->ms.n && !(fabs(j->mv[mi] - m) <= 1e-9 * fmax(1.0, fabs(m))))
            ++mi;
        if (mi == j->ms.n)
            continue;
        cusp_rec *r = rec_add(j);
        if (!r) {
            rc = CLI_EXIT_INTERNAL;
            break;
        }
        r->m = mi;
        r->dir = CUSP_FRESH;
        cli_copy_text(r->kappa, sizeof r->kappa, render_table_cell(&c, row, ck));
        r->k = num(r->kappa);
        r->order = row - 1;
        campaign_row *w = &r->step.row;
        r->step.run = 1;
        cli_copy_text(w->status, sizeof w->status, render_table_cell(&c, row, cs));
        cli_copy_text(w->stop_reason, sizeof w->stop_reason,
                      render_table_cell(&c, row, render_table_column(&c, "stop_reason")));
        cli_copy_text(w->beat_class, sizeof w->beat_class,
                      render_table_cell(&c, row, render_table_column(&c, "beat_class")));
        cli_copy_text(r->step.key, sizeof r->step.key,
                      render_table_cell(&c, row, render_table_column(&c, "key")));
        w->period = num(render_table_cell(&c, row, cp));
        w->vsl = num(render_table_cell(&c, row, render_table_column(&c, "vsl_per_beat_L")));
        w->wavenumber =
            num(render_table_cell(&c, row, render_table_column(&c, "wavenumber_per_L")));
        w->yaw = num(render_table_cell(&c, row, render_table_column(&c, "yaw_rad")));
        w->amplitude = num(render_table_cell(&c, row, render_table_column(&c, "amplitude_L")));
        w->beats = num(render_table_cell(&c, row, render_table_column(&c, "beats_simulated")));
        w->wall = num(render_table_cell(&c, row, render_table_column(&c, "wall_s")));
    }
    if (rc == CLI_EXIT_INTERNAL)
        cli_message("out of memory");
    render_table_fini(&c);
    return rc;
}

/* Branches and folds of M index mi (records of that M only). */
static int analyse_m(cusp_job *j, size_t mi)
{
    size_t n = 0;
    for (size_t i = 0; i < j->n; ++i)
        n += j->r[i].m == mi;
    cusp_point *p = calloc(n ? n : 1, sizeof *p);
    size_t *idx = calloc(n ? n : 1, sizeof *idx);
    if (!p || !idx) {
        free(p);
        free(idx);
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    n = 0;
    for (size_t i = 0; i < j->n; ++i) {
        const cusp_rec *r = &j->r[i];
        if (r->m != mi)
            continue;
        idx[n] = i;
        p[n++] = (cusp_point){.kappa = r->k,
                              .dir = r->dir,
                              .pass = r->pass,
                              .ok = arch_status_named(r->step.row.status) == ARCH_OK,
                              .period = r->step.row.period,
                              .vsl = r->step.row.vsl, .period_change = r->step.period_change};
    }
    cusp_analyse(p, n, j->same_tol, &j->folds[mi]);
    for (size_t k = 0; k < n; ++k)
        j->r[idx[k]].branch = p[k].branch;
    free(p);
    free(idx);
    return CLI_EXIT_OK;
}

/* Table order: M, then up (kappa ascending), down (descending), fresh (ascending); at one kappa
 * and direction the coarse row first. */
static int rec_cmp(const void *a, const void *b)
{
    const cusp_rec *x = a, *y = b;
    if (x->m != y->m)
        return x->m < y->m ? -1 : 1;
    if (x->dir != y->dir)
        return x->dir < y->dir ? -1 : 1;
    double sx = x->dir == CUSP_DOWN ? -x->k : x->k, sy = y->dir == CUSP_DOWN ? -y->k : y->k;
    if (sx != sy)
        return sx < sy ? -1 : 1;
    if (x->pass != y->pass)
        return x->pass < y->pass ? -1 : 1;
    return x->order < y->order ? -1 : x->order > y->order;
}

static const char *class_on_branch(const cusp_rec *r)
{
    arch_beat_class c;
    if (arch_beat_class_from_name(r->step.row.beat_class, &c) != ARCH_OK)
        return "";
    return arch_beat_class_name(arch_beat_class_on_branch(
        c, r->branch == CUSP_BRANCH_OTHER ? ARCH_BRANCH_UNKNOWN : r->branch));
}

/* Write b to DIR/name atomically (b finalised here). */
static int write_file(const cusp_job *j, const char *name, codec_buf *b)
{
    int rc = CLI_EXIT_OK;
    size_t len = strlen(j->dir) + strlen(name) + 2;
    char *path = malloc(len);
    cli_output out;
    if (!path || codec_buf_status(b) != ARCH_OK) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
    } else {
        snprintf(path, len, "%s/%s", j->dir, name);
        if ((rc = cli_output_open(&out, path)) == CLI_EXIT_OK) {
            cli_output_write(&out, b->data ? b->data : "", b->len);
            rc = cli_output_commit(&out);
        }
    }
    free(path);
    codec_buf_fini(b);
    return rc;
}

static int write_csv(const cusp_job *j, const cusp_rec *rs, size_t n)
{
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    codec_buf_puts(&b, "params.M,params.kappa_c,direction,pass,step,segment,start,status,"
                       "stop_reason,period_tau_d,vsl_per_beat_L,wavenumber_per_L,yaw_rad,"
                       "amplitude_L,beats_simulated,run_class,branch,class,wall_s,cached,key,"
                       "parent,error\n");
    for (size_t i = 0; i < n; ++i) {
        const cusp_rec *r = &rs[i];
        const campaign_row *w = &r->step.row;
        int fresh = r->dir == CUSP_FRESH;
        codec_buf_printf(&b, "%s,%s,%s,%s,", j->ms.values[r->m], r->kappa, dir_names[r->dir],
                         fresh     ? ""
                         : r->pass ? "fine"
                                   : "coarse");
        if (!fresh)
            codec_buf_printf(&b, "%zu,%d,%s", r->order, r->segment,
                             !r->step.run        ? ""
                             : r->step.parent[0] ? "continued"
                                                 : "fresh");
        else
            codec_buf_puts(&b, ",,fresh");
        codec_buf_putc(&b, ',');
        campaign_csv_text(&b, w->status);
        codec_buf_putc(&b, ',');
        campaign_csv_text(&b, w->stop_reason);
        const double v[] = {w->period, w->vsl, w->wavenumber, w->yaw, w->amplitude, w->beats};
        for (size_t k = 0; k < sizeof v / sizeof v[0]; ++k) {
            codec_buf_putc(&b, ',');
            campaign_csv_real(&b, v[k]);
        }
        codec_buf_putc(&b, ',');
        campaign_csv_text(&b, w->beat_class);
        codec_buf_printf(&b, ",%s,%s,", cusp_branch_name(r->branch), class_on_branch(r));
        campaign_csv_real(&b, w->wall);
        codec_buf_printf(&b, ",%s,", fresh || !r->step.run ? "" : r->step.cached ? "1" : "0");
        campaign_csv_text(&b, r->step.key);
        codec_buf_putc(&b, ',');
        campaign_csv_text(&b, r->step.parent);
        codec_buf_putc(&b, ',');
        campaign_csv_text(&b, w->error);
        codec_buf_putc(&b, '\n');
    }
    int rc = write_file(j, "cusp.csv", &b);
    if (rc != CLI_EXIT_OK)
        return rc;
    codec_buf_init(&b, NULL, NULL);
    codec_buf_puts(&b, "params.M,two_beats,loops,two_lo,two_hi,reversed,up_fold_from,"
                       "up_fold_to,down_fold_from,down_fold_to,other_loops,refined_lo,"
                       "refined_hi\n");
    for (size_t mi = 0; mi < j->ms.n; ++mi) {
        const cusp_folds *f = &j->folds[mi];
        codec_buf_printf(&b, "%s,%zu,%zu,", j->ms.values[mi], f->n_two, f->loops);
        campaign_csv_real(&b, f->two_lo);
        codec_buf_putc(&b, ',');
        campaign_csv_real(&b, f->two_hi);
        codec_buf_printf(&b, ",%d", f->reversed);
        const double v[] = {f->up_from, f->up_to, f->down_from, f->down_to};
        for (size_t k = 0; k < sizeof v / sizeof v[0]; ++k) {
            codec_buf_putc(&b, ',');
            campaign_csv_real(&b, v[k]);
        }
        codec_buf_putc(&b, ',');
        for (size_t k = 0; k < f->n_other; ++k)
            codec_buf_printf(&b, "%s%.12g-%.12g", k ? ";" : "", f->other_lo[k], f->other_hi[k]);
        codec_buf_putc(&b, ',');
        campaign_csv_real(&b, j->fine_lo[mi]);
        codec_buf_putc(&b, ',');
        campaign_csv_real(&b, j->fine_hi[mi]);
        codec_buf_putc(&b, '\n');
    }
    return write_file(j, "folds.csv", &b);
}

/* The picture: render_cusp_svg's input from the sorted records. */
static int write_svg(const cusp_job *j, const cusp_rec *rs, size_t n)
{
    render_cusp_point *pts = calloc(n ? n : 1, sizeof *pts);
    render_cusp_fold *fl = calloc(j->ms.n, sizeof *fl);
    if (!pts || !fl) {
        free(pts);
        free(fl);
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    size_t np = 0;
    for (size_t i = 0; i < n; ++i) {
        const cusp_rec *r = &rs[i];
        if (arch_status_named(r->step.row.status) != ARCH_OK || !isfinite(r->step.row.vsl))
            continue;
        int two = 0;
        if (r->dir == CUSP_UP && r->pass == 0)
            for (size_t k = 0; k < n; ++k)
                if (rs[k].m == r->m && rs[k].dir == CUSP_DOWN && rs[k].pass == 0 &&
                    fabs(rs[k].k - r->k) <= 1e-9 * fmax(1.0, fabs(r->k)) &&
                    arch_status_named(rs[k].step.row.status) == ARCH_OK)
                    two = cusp_distinct(r->step.row.period, rs[k].step.row.period, j->same_tol);
        pts[np++] = (render_cusp_point){.m = j->mv[r->m],
                                        .kappa = r->k,
                                        .vsl = r->step.row.vsl,
                                        .dir = r->dir,
                                        .pass = r->pass,
                                        .segment = r->segment,
                                        .two = two};
    }
    for (size_t mi = 0; mi < j->ms.n; ++mi) {
        const cusp_folds *f = &j->folds[mi];
        fl[mi] = (render_cusp_fold){.m = j->mv[mi],
                                    .up_from = f->up_from,
                                    .up_to = f->up_to,
                                    .down_from = f->down_from,
                                    .down_to = f->down_to};
    }
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    arch_error err;
    arch_error_clear(&err);
    arch_status st = render_cusp_svg(pts, np, fl, j->ms.n, j->title, &b, &err);
    int rc = CLI_EXIT_OK;
    if (st == ARCH_OK) {
        rc = write_file(j, "cusp.svg", &b);
    } else {
        if (st != ARCH_EINVAL) { /* EINVAL: nothing to draw yet */
            cli_message("cusp: the picture: %s", err.message);
            rc = CLI_EXIT_INTERNAL;
        }
        codec_buf_fini(&b);
    }
    free(pts);
    free(fl);
    return rc;
}

static void fold_text(FILE *md, double from, double to)
{
    if (isnan(from))
        fputs(" — |", md);
    else if (isnan(to))
        fprintf(md, " beyond %g (the path ends) |", from);
    else
        fprintf(md, " %g – %g (%g) |", fmin(from, to), fmax(from, to), fabs(to - from));
}

/* Per M: the folds, then the kappa with two beats and the two beats. */
static void markdown(FILE *md, const cusp_job *j, const cusp_rec *rs, size_t n)
{
    fputs("| M | κ_c with two beats (the cusp's loop; others) | the up branch jumps between "
          "(resolution) | the down branch "
          "drops between (resolution) |\n|---|---|---|---|\n",
          md);
    for (size_t mi = 0; mi < j->ms.n; ++mi) {
        const cusp_folds *f = &j->folds[mi];
        fprintf(md, "| %s |", j->ms.values[mi]);
        if (f->n_two == 0) {
            fputs(" none | — | — |\n", md);
            continue;
        }
        fprintf(md, " %g … %g%s", f->two_lo, f->two_hi, f->reversed ? " (reversed)" : "");
        for (size_t k = 0; k < f->n_other; ++k)
            fprintf(md, "%s%g … %g", k ? ", " : "; another loop: ", f->other_lo[k], f->other_hi[k]);
        fputs(" |", md);
        fold_text(md, f->up_from, f->up_to);
        fold_text(md, f->down_from, f->down_to);
        fputc('\n', md);
    }
    fputs("\n| M | κ_c | up: vsl (T, k, class) | down: vsl (T, k, class) |\n|---|---|---|---|\n",
          md);
    for (size_t i = 0; i < n; ++i) {
        const cusp_rec *u = &rs[i];
        if (u->dir != CUSP_UP || arch_status_named(u->step.row.status) != ARCH_OK)
            continue;
        for (size_t k = 0; k < n; ++k) {
            const cusp_rec *d = &rs[k];
            if (d->m != u->m || d->dir != CUSP_DOWN || d->pass != u->pass ||
                fabs(d->k - u->k) > 1e-9 * fmax(1.0, u->k) ||
                arch_status_named(d->step.row.status) != ARCH_OK)
                continue;
            if (!cusp_distinct(u->step.row.period, d->step.row.period, j->same_tol))
                continue;
            fprintf(md, "| %s | %s | %.4g (T %.3g, k %.3g, %s) | %.4g (T %.3g, k %.3g, %s) |\n",
                    j->ms.values[u->m], u->kappa, u->step.row.vsl, u->step.row.period,
                    u->step.row.wavenumber, class_on_branch(u), d->step.row.vsl, d->step.row.period,
                    d->step.row.wavenumber, class_on_branch(d));
        }
    }
}

/* Per M: the fresh-start cells by the sheet they are on. */
static void markdown_fresh(FILE *md, const cusp_job *j, const cusp_rec *rs, size_t n)
{
    static const int order[] = {ARCH_BRANCH_LOWER, ARCH_BRANCH_UPPER, CUSP_BRANCH_OTHER,
                                ARCH_BRANCH_UNKNOWN};
    fputs("\n| M | fresh starts on the lower sheet | on the upper sheet | equal to no "
          "continuation beat | no sheet to compare with |\n|---|---|---|---|---|\n",
          md);
    for (size_t mi = 0; mi < j->ms.n; ++mi) {
        fprintf(md, "| %s |", j->ms.values[mi]);
        for (size_t o = 0; o < sizeof order / sizeof order[0]; ++o) {
            int any = 0;
            for (size_t i = 0; i < n; ++i)
                if (rs[i].m == mi && rs[i].dir == CUSP_FRESH && rs[i].branch == order[o]) {
                    fprintf(md, "%s%s", any ? ", " : " ", rs[i].kappa);
                    any = 1;
                }
            fputs(any ? " |" : " — |", md);
        }
        fputc('\n', md);
    }
}

/* Analyse every M, sort a copy of the records, write the tables and the picture. */
static int write_outputs(cusp_job *j, FILE *md)
{
    int rc = CLI_EXIT_OK;
    for (size_t mi = 0; mi < j->ms.n && rc == CLI_EXIT_OK; ++mi)
        rc = analyse_m(j, mi);
    cusp_rec *rs = malloc((j->n ? j->n : 1) * sizeof *rs);
    if (!rs) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    memcpy(rs, j->r, j->n * sizeof *rs);
    qsort(rs, j->n, sizeof *rs, rec_cmp);
    if (rc == CLI_EXIT_OK)
        rc = write_csv(j, rs, j->n);
    if (rc == CLI_EXIT_OK)
        rc = write_svg(j, rs, j->n);
    if (rc == CLI_EXIT_OK && md)
        markdown(md, j, rs, j->n);
    int fresh = 0;
    for (size_t i = 0; i < j->n; ++i)
        fresh |= j->r[i].dir == CUSP_FRESH;
    if (rc == CLI_EXIT_OK && md && fresh)
        markdown_fresh(md, j, rs, j->n);
    free(rs);
    return rc;
}

static int execute(cusp_job *j, const char *fresh, FILE *md)
{
    int rc = CLI_EXIT_OK;
    double t0 = cli_monotonic_clock(NULL);
    char **down = malloc(j->ks.n * sizeof *down);
    if (!down) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    for (size_t i = 0; i < j->ks.n; ++i)
        down[i] = j->ks.values[j->ks.n - 1 - i];
    for (size_t mi = 0; mi < j->ms.n && rc == CLI_EXIT_OK; ++mi) {
        rc = run_path(j, mi, CUSP_UP, 0, j->ks.values, j->ks.n, NULL, 0);
        if (rc == CLI_EXIT_OK)
            rc = run_path(j, mi, CUSP_DOWN, 0, down, j->ks.n, NULL, 0);
        if (rc == CLI_EXIT_OK && j->refine > 0)
            rc = refine_m(j, mi);
        if (rc == CLI_EXIT_OK && mi + 1 < j->ms.n)
            rc = write_outputs(j, NULL);
        if (!j->quiet)
            cli_message("cusp: M=%s done (%zu of %zu), %zu steps run, %.0f s", j->ms.values[mi],
                        mi + 1, j->ms.n, j->runs, cli_monotonic_clock(NULL) - t0);
    }
    free(down);
    if (rc == CLI_EXIT_OK && fresh)
        rc = add_fresh(j, fresh);
    int wrc = write_outputs(j, md);
    if (cli_stop_requested() && rc == CLI_EXIT_OK)
        rc = CLI_EXIT_CANCELED;
    return rc != CLI_EXIT_OK ? rc : wrc;
}

static void job_fini(cusp_job *j)
{
    campaign_axis_fini(&j->ms);
    campaign_axis_fini(&j->ks);
    free(j->mv);
    free(j->r);
    free(j->folds);
    free(j->fine_lo);
    free(j->fine_hi);
    free(j->steps_dir);
    json_decref(j->base);
}

int cli_cmd_cusp(int argc, char **argv)
{
    cli_scene_args args;
    cusp_job j;
    const char *value, *m_list = NULL, *k_list = "1:0.5:10", *fresh = NULL;
    int rc = CLI_EXIT_OK, md = 0;
    memset(&j, 0, sizeof j);
    j.dir = "cusp";
    j.may_run = 1;
    j.title = "Velocity by continuation: up (solid) and down (dashed) in kappa_c, per M";
    cli_scene_args_init(&args);
    for (int i = 1; i < argc && rc == CLI_EXIT_OK; ++i) {
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--quiet") == 0 || strcmp(argv[i], "-q") == 0) {
            j.quiet = 1;
        } else if (strcmp(argv[i], "--no-run") == 0) {
            j.may_run = 0;
        } else if (strcmp(argv[i], "--markdown") == 0) {
            md = 1;
        } else if ((m = cli_option(argc, argv, &i, "--m", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            m_list = value;
        } else if ((m = cli_option(argc, argv, &i, "--kappa", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            k_list = value;
        } else if ((m = cli_option(argc, argv, &i, "--refine", &value)) != 0) {
            if (m < 0 || campaign_parse_real(value, &j.refine) || !(j.refine > 0)) {
                cli_message("cusp: --refine takes a kappa_c step > 0");
                rc = CLI_EXIT_USAGE;
            }
        } else if ((m = cli_option(argc, argv, &i, "--fresh", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            fresh = value;
        } else if ((m = cli_option(argc, argv, &i, "--title", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            j.title = value;
        } else if ((m = cli_option(argc, argv, &i, "--wall-budget", &value)) != 0) {
            double wb = 0;
            if (m < 0 || campaign_parse_real(value, &wb) || wb < 0) {
                cli_message("cusp: --wall-budget takes seconds >= 0");
                rc = CLI_EXIT_USAGE;
            } else if (wb > 0) {
                snprintf(j.budget_set, sizeof j.budget_set, "run.wall_budget=%s", value);
            }
        } else if ((m = cli_option(argc, argv, &i, "--out", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            j.dir = value;
        } else if ((m = cli_scene_arg(&args, "cusp", argc, argv, &i)) != 0) {
            if (m < 0)
                rc = CLI_EXIT_USAGE;
        } else {
            cli_message("cusp: unknown option %s\n%s", argv[i], usage);
            rc = CLI_EXIT_USAGE;
        }
    }
    if (rc == CLI_EXIT_OK && !m_list) {
        cli_message("cusp: needs --m LIST (the params.M values)\n%s", usage);
        rc = CLI_EXIT_USAGE;
    }
    char mspec[4096], kspec[4096]; /* the axes borrow them */
    if (rc == CLI_EXIT_OK) {
        snprintf(mspec, sizeof mspec, "params.M=%s", m_list);
        rc = cli_axis_parse(&j.ms, mspec, "cusp: --m");
    }
    if (rc == CLI_EXIT_OK) {
        snprintf(kspec, sizeof kspec, "params.kappa_c=%s", k_list);
        rc = cli_axis_parse(&j.ks, kspec, "cusp: --kappa");
    }
    for (size_t i = 1; rc == CLI_EXIT_OK && i < j.ks.n; ++i)
        if (!(num(j.ks.values[i]) > num(j.ks.values[i - 1]))) {
            cli_message("cusp: --kappa values must increase (%s after %s)", j.ks.values[i],
                        j.ks.values[i - 1]);
            rc = CLI_EXIT_USAGE;
        }
    if (rc == CLI_EXIT_OK && j.ks.n < 2) {
        cli_message("cusp: --kappa needs at least two values");
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK && j.ks.n > 1024) {
        cli_message("cusp: --kappa has %zu values, at most 1024", j.ks.n);
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK)
        rc = cli_scene_args_finish(&args, "cusp");
    if (rc == CLI_EXIT_OK && args.src.path && strcmp(args.src.path, "-") == 0) {
        cli_message("cusp: the scene must be a file or --defaults");
        rc = CLI_EXIT_USAGE;
    }
    if (rc == CLI_EXIT_OK) {
        arch_scene sc;
        if ((rc = cli_load_scene(&args.src, &sc)) == CLI_EXIT_OK) {
            j.same_tol = 2.0 * sc.run.period_tol;
            rc = cli_scene_root(&args.src, &j.base);
        }
        arch_scene_fini(&sc);
    }
    if (rc == CLI_EXIT_OK) {
        size_t n = strlen(j.dir) + sizeof "/steps";
        j.mv = calloc(j.ms.n, sizeof *j.mv);
        j.folds = calloc(j.ms.n, sizeof *j.folds);
        j.fine_lo = malloc(j.ms.n * sizeof *j.fine_lo);
        j.fine_hi = malloc(j.ms.n * sizeof *j.fine_hi);
        j.steps_dir = malloc(n);
        if (!j.mv || !j.folds || !j.fine_lo || !j.fine_hi || !j.steps_dir) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
        } else {
            snprintf(j.steps_dir, n, "%s/steps", j.dir);
            for (size_t i = 0; i < j.ms.n; ++i) {
                j.mv[i] = num(j.ms.values[i]);
                j.fine_lo[i] = j.fine_hi[i] = NAN;
            }
        }
    }
    if (rc == CLI_EXIT_OK && (rc = cli_make_dir(j.dir)) == CLI_EXIT_OK)
        rc = cli_make_dir(j.steps_dir);
    if (rc == CLI_EXIT_OK) {
        cli_stop_catch();
        rc = execute(&j, fresh, md ? stdout : NULL);
        cli_stop_release();
    }
    job_fini(&j);
    return rc;
}
