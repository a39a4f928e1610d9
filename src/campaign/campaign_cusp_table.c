/*
 * campaign_cusp_table.c — what the cusp surface's steps are shown as (contract in cusp.h, "The
 * surface"): the branches and folds of each M, the steps in table order, cusp.csv, folds.csv,
 * the picture's input for render_cusp_svg and the Markdown summary. Columns in docs/cli.md
 * "cusp"; the definitions in docs/cusp.md.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cusp.h"

static const char *const dir_names[] = {"up", "down", "fresh"};

const char *cusp_dir_name(int dir)
{
    return dir >= 0 && dir <= CUSP_FRESH ? dir_names[dir] : "";
}

static int step_ok(const cusp_step *r)
{
    return arch_status_named(r->step.row.status) == ARCH_OK;
}

/* Branches and folds of M index mi (the steps of that M only). */
static arch_status analyse_m(cusp_surface *s, size_t mi)
{
    size_t n = 0;
    for (size_t i = 0; i < s->n; ++i)
        n += s->steps[i].m == mi;
    cusp_point *p = calloc(n ? n : 1, sizeof *p);
    size_t *idx = calloc(n ? n : 1, sizeof *idx);
    if (!p || !idx) {
        free(p);
        free(idx);
        return ARCH_ENOMEM;
    }
    n = 0;
    for (size_t i = 0; i < s->n; ++i) {
        const cusp_step *r = &s->steps[i];
        if (r->m != mi)
            continue;
        idx[n] = i;
        p[n++] = (cusp_point){.kappa = r->k,
                              .dir = r->dir,
                              .pass = r->pass,
                              .ok = step_ok(r),
                              .period = r->step.row.period,
                              .vsl = r->step.row.vsl,
                              .period_change = r->step.period_change};
    }
    cusp_analyse(p, n, s->same_tol, &s->folds[mi]);
    for (size_t k = 0; k < n; ++k)
        s->steps[idx[k]].branch = p[k].branch;
    free(p);
    free(idx);
    return ARCH_OK;
}

arch_status cusp_surface_analyse(cusp_surface *s)
{
    arch_status st = ARCH_OK;
    for (size_t mi = 0; mi < s->ms.n && st == ARCH_OK; ++mi)
        st = analyse_m(s, mi);
    return st;
}

/* Table order: M, then up (kappa ascending), down (descending), fresh (ascending); at one kappa
 * and direction the coarse row first. */
static int step_cmp(const void *a, const void *b)
{
    const cusp_step *x = a, *y = b;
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

cusp_step *cusp_surface_sorted(const cusp_surface *s)
{
    cusp_step *rs = malloc((s->n ? s->n : 1) * sizeof *rs);
    if (!rs)
        return NULL;
    if (s->n)
        memcpy(rs, s->steps, s->n * sizeof *rs);
    qsort(rs, s->n, sizeof *rs, step_cmp);
    return rs;
}

static const char *class_on_branch(const cusp_step *r)
{
    arch_beat_class c;
    if (arch_beat_class_from_name(r->step.row.beat_class, &c) != ARCH_OK)
        return "";
    return arch_beat_class_name(arch_beat_class_on_branch(
        c, r->branch == CUSP_BRANCH_OTHER ? ARCH_BRANCH_UNKNOWN : r->branch));
}

void cusp_table_csv(const cusp_surface *s, const cusp_step *rs, size_t n, codec_buf *b)
{
    codec_buf_puts(b, "params.M,params.kappa_c,direction,pass,step,segment,start,status,"
                      "stop_reason,period_tau_d,vsl_per_beat_L,wavenumber_per_L,yaw_rad,"
                      "amplitude_L,beats_simulated,run_class,branch,class,wall_s,cached,key,"
                      "parent,error\n");
    for (size_t i = 0; i < n; ++i) {
        const cusp_step *r = &rs[i];
        const campaign_row *w = &r->step.row;
        int fresh = r->dir == CUSP_FRESH;
        codec_buf_printf(b, "%s,%s,%s,%s,", s->ms.values[r->m], r->kappa, dir_names[r->dir],
                         fresh     ? ""
                         : r->pass ? "fine"
                                   : "coarse");
        if (!fresh)
            codec_buf_printf(b, "%zu,%d,%s", r->order, r->segment,
                             !r->step.run        ? ""
                             : r->step.parent[0] ? "continued"
                                                 : "fresh");
        else
            codec_buf_puts(b, ",,fresh");
        codec_buf_putc(b, ',');
        campaign_csv_text(b, w->status);
        codec_buf_putc(b, ',');
        campaign_csv_text(b, w->stop_reason);
        const double v[] = {w->period, w->vsl, w->wavenumber, w->yaw, w->amplitude, w->beats};
        for (size_t k = 0; k < sizeof v / sizeof v[0]; ++k) {
            codec_buf_putc(b, ',');
            campaign_csv_real(b, v[k]);
        }
        codec_buf_putc(b, ',');
        campaign_csv_text(b, w->beat_class);
        codec_buf_printf(b, ",%s,%s,", cusp_branch_name(r->branch), class_on_branch(r));
        campaign_csv_real(b, w->wall);
        codec_buf_printf(b, ",%s,", fresh || !r->step.run ? "" : r->step.cached ? "1" : "0");
        campaign_csv_text(b, r->step.key);
        codec_buf_putc(b, ',');
        campaign_csv_text(b, r->step.parent);
        codec_buf_putc(b, ',');
        campaign_csv_text(b, w->error);
        codec_buf_putc(b, '\n');
    }
}

void cusp_folds_csv(const cusp_surface *s, codec_buf *b)
{
    codec_buf_puts(b, "params.M,two_beats,loops,two_lo,two_hi,reversed,up_fold_from,"
                      "up_fold_to,down_fold_from,down_fold_to,other_loops,refined_lo,"
                      "refined_hi\n");
    for (size_t mi = 0; mi < s->ms.n; ++mi) {
        const cusp_folds *f = &s->folds[mi];
        codec_buf_printf(b, "%s,%zu,%zu,", s->ms.values[mi], f->n_two, f->loops);
        campaign_csv_real(b, f->two_lo);
        codec_buf_putc(b, ',');
        campaign_csv_real(b, f->two_hi);
        codec_buf_printf(b, ",%d", f->reversed);
        const double v[] = {f->up_from, f->up_to, f->down_from, f->down_to};
        for (size_t k = 0; k < sizeof v / sizeof v[0]; ++k) {
            codec_buf_putc(b, ',');
            campaign_csv_real(b, v[k]);
        }
        codec_buf_putc(b, ',');
        for (size_t k = 0; k < f->n_other; ++k)
            codec_buf_printf(b, "%s%.12g-%.12g", k ? ";" : "", f->other_lo[k], f->other_hi[k]);
        codec_buf_putc(b, ',');
        campaign_csv_real(b, s->fine_lo[mi]);
        codec_buf_putc(b, ',');
        campaign_csv_real(b, s->fine_hi[mi]);
        codec_buf_putc(b, '\n');
    }
}

arch_status cusp_surface_svg(const cusp_surface *s, const cusp_step *rs, size_t n,
                             const char *title, codec_buf *b, arch_error *err)
{
    render_cusp_point *pts = calloc(n ? n : 1, sizeof *pts);
    render_cusp_fold *fl = calloc(s->ms.n ? s->ms.n : 1, sizeof *fl);
    if (!pts || !fl) {
        free(pts);
        free(fl);
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
    }
    size_t np = 0;
    for (size_t i = 0; i < n; ++i) {
        const cusp_step *r = &rs[i];
        if (!step_ok(r) || !isfinite(r->step.row.vsl))
            continue;
        int two = 0;
        if (r->dir == CUSP_UP && r->pass == 0)
            for (size_t k = 0; k < n; ++k)
                if (rs[k].m == r->m && rs[k].dir == CUSP_DOWN && rs[k].pass == 0 &&
                    fabs(rs[k].k - r->k) <= 1e-9 * fmax(1.0, fabs(r->k)) && step_ok(&rs[k]))
                    two = cusp_distinct(r->step.row.period, rs[k].step.row.period, s->same_tol);
        pts[np++] = (render_cusp_point){.m = s->mv[r->m],
                                        .kappa = r->k,
                                        .vsl = r->step.row.vsl,
                                        .dir = r->dir,
                                        .pass = r->pass,
                                        .segment = r->segment,
                                        .two = two};
    }
    for (size_t mi = 0; mi < s->ms.n; ++mi) {
        const cusp_folds *f = &s->folds[mi];
        fl[mi] = (render_cusp_fold){.m = s->mv[mi],
                                    .up_from = f->up_from,
                                    .up_to = f->up_to,
                                    .down_from = f->down_from,
                                    .down_to = f->down_to};
    }
    if (err)
        arch_error_clear(err);
    arch_status st = render_cusp_svg(pts, np, fl, s->ms.n, title, b, err);
    free(pts);
    free(fl);
    return st;
}

static void fold_text(codec_buf *b, double from, double to)
{
    if (isnan(from))
        codec_buf_puts(b, " — |");
    else if (isnan(to))
        codec_buf_printf(b, " beyond %g (the path ends) |", from);
    else
        codec_buf_printf(b, " %g – %g (%g) |", fmin(from, to), fmax(from, to), fabs(to - from));
}

/* Per M: the folds, then the kappa with two beats and the two beats. */
static void markdown_folds(const cusp_surface *s, const cusp_step *rs, size_t n, codec_buf *b)
{
    codec_buf_puts(b, "| M | κ_c with two beats (the cusp's loop; others) | the up branch jumps "
                      "between (resolution) | the down branch "
                      "drops between (resolution) |\n|---|---|---|---|\n");
    for (size_t mi = 0; mi < s->ms.n; ++mi) {
        const cusp_folds *f = &s->folds[mi];
        codec_buf_printf(b, "| %s |", s->ms.values[mi]);
        if (f->n_two == 0) {
            codec_buf_puts(b, " none | — | — |\n");
            continue;
        }
        codec_buf_printf(b, " %g … %g%s", f->two_lo, f->two_hi,
                         f->reversed ? " (reversed)" : "");
        for (size_t k = 0; k < f->n_other; ++k)
            codec_buf_printf(b, "%s%g … %g", k ? ", " : "; another loop: ", f->other_lo[k],
                             f->other_hi[k]);
        codec_buf_puts(b, " |");
        fold_text(b, f->up_from, f->up_to);
        fold_text(b, f->down_from, f->down_to);
        codec_buf_putc(b, '\n');
    }
    codec_buf_puts(b, "\n| M | κ_c | up: vsl (T, k, class) | down: vsl (T, k, class) "
                      "|\n|---|---|---|---|\n");
    for (size_t i = 0; i < n; ++i) {
        const cusp_step *u = &rs[i];
        if (u->dir != CUSP_UP || !step_ok(u))
            continue;
        for (size_t k = 0; k < n; ++k) {
            const cusp_step *d = &rs[k];
            if (d->m != u->m || d->dir != CUSP_DOWN || d->pass != u->pass ||
                fabs(d->k - u->k) > 1e-9 * fmax(1.0, u->k) || !step_ok(d))
                continue;
            if (!cusp_distinct(u->step.row.period, d->step.row.period, s->same_tol))
                continue;
            codec_buf_printf(b,
                             "| %s | %s | %.4g (T %.3g, k %.3g, %s) | %.4g (T %.3g, k %.3g, %s) "
                             "|\n",
                             s->ms.values[u->m], u->kappa, u->step.row.vsl, u->step.row.period,
                             u->step.row.wavenumber, class_on_branch(u), d->step.row.vsl,
                             d->step.row.period, d->step.row.wavenumber, class_on_branch(d));
        }
    }
}

/* Per M: the fresh-start cells by the sheet they are on. */
static void markdown_fresh(const cusp_surface *s, const cusp_step *rs, size_t n, codec_buf *b)
{
    static const int order[] = {ARCH_BRANCH_LOWER, ARCH_BRANCH_UPPER, CUSP_BRANCH_OTHER,
                                ARCH_BRANCH_UNKNOWN};
    codec_buf_puts(b, "\n| M | fresh starts on the lower sheet | on the upper sheet | equal to no "
                      "continuation beat | no sheet to compare with |\n|---|---|---|---|---|\n");
    for (size_t mi = 0; mi < s->ms.n; ++mi) {
        codec_buf_printf(b, "| %s |", s->ms.values[mi]);
        for (size_t o = 0; o < sizeof order / sizeof order[0]; ++o) {
            int any = 0;
            for (size_t i = 0; i < n; ++i)
                if (rs[i].m == mi && rs[i].dir == CUSP_FRESH && rs[i].branch == order[o]) {
                    codec_buf_printf(b, "%s%s", any ? ", " : " ", rs[i].kappa);
                    any = 1;
                }
            codec_buf_puts(b, any ? " |" : " — |");
        }
        codec_buf_putc(b, '\n');
    }
}

void cusp_markdown(const cusp_surface *s, const cusp_step *rs, size_t n, codec_buf *b)
{
    markdown_folds(s, rs, n, b);
    int fresh = 0;
    for (size_t i = 0; i < n; ++i)
        fresh |= rs[i].dir == CUSP_FRESH;
    if (fresh)
        markdown_fresh(s, rs, n, b);
}
