/*
 * study_text.c — the text outputs of an analysed study (contracts in study.h): the table that
 * `archsim study accuracy` prints, accuracy.csv, orders.csv and the work-precision SVG, all
 * written into memory. The formats are those of docs/accuracy.md ("Output"); undefined numbers
 * are "-" in the table and empty cells in the CSV files.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "render_svg.h"
#include "study_int.h"

/* ---------------------------------------------------------------------------------------------
 * Text helpers (the buffer is codec.h's codec_buf).
 * ------------------------------------------------------------------------------------------- */
void study_text_real(codec_buf *t, double v)
{
    char buf[CODEC_REAL_MAX];
    if (isfinite(v)) {
        codec_format_real(v, buf);
        codec_buf_puts(t, buf);
    }
}


/* ---------------------------------------------------------------------------------------------
 * The table.
 * ------------------------------------------------------------------------------------------- */
static void put_num(codec_buf *t, double v, int width)
{
    if (isfinite(v))
        codec_buf_printf(t, " %*.*g", width, 3, v);
    else
        codec_buf_printf(t, " %*s", width, "-");
}

char *study_table_text(const study *st)
{
    const study_spec *sp = &st->spec;
    const study_run *ref = &st->runs[st->ref_run];
    codec_buf t;
    codec_buf_init(&t, NULL, NULL);
    codec_buf_printf(&t,
                      "reference: Q=%zu head=%zu:%zu rtol=%g atol=%g eps=%g: %s %s, frequency "
                      "%.6g, vsl_per_beat %.6g, %.3g s/beat\n",
                      sp->ref_q, sp->ref_nf, sp->ref_nq, sp->ref_rtol, study_atol_of(sp->ref_rtol),
                      st->base.numerics.eps_flag, ref->status, ref->stop,
                      ref->res.metrics.frequency, ref->res.metrics.vsl_per_beat,
                      ref->wall_per_beat);
    codec_buf_printf(&t, "%-5s %-8s %10s %10s %10s %10s %10s %10s %9s %8s %6s %-10s\n", "knob",
                      "rung", "freq", "vsl", "curv_L2", "wave_rad", "frequency", "s/beat", "rhs",
                      "steps", "jac", "stop");
    for (size_t i = 0; i < st->n_rungs; ++i) {
        const study_rung *g = &st->rungs[i];
        const study_run *r = &st->runs[g->run];
        codec_buf_printf(&t, "%-5s %-8s", study_knob_name(g->knob), g->label);
        if (g->is_ref) {
            codec_buf_printf(&t, " %43s", "(eps reference)");
        } else {
            for (int e = 0; e < STUDY_ERR_MAIN; ++e)
                put_num(&t, g->err[e], 10);
        }
        put_num(&t, r->loaded ? r->res.metrics.frequency : NAN, 10);
        put_num(&t, r->wall_per_beat, 10);
        codec_buf_printf(&t, " %9ld %8ld %6ld %-10s\n", r->loaded ? r->res.cost.rhs_evals : 0L,
                          r->loaded ? r->res.cost.steps : 0L,
                          r->loaded ? r->res.cost.jac_evals : 0L, r->loaded ? r->stop : r->status);
    }
    codec_buf_puts(&t, "\nobserved order (slope of log error vs log h; rungs used; errors against "
                        "the ladder's finest rung or the reference, and its estimated error)\n");
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k)
        for (int e = 0; e < STUDY_ERR_MAIN; ++e) {
            const study_order *o = &st->orders[k][e];
            codec_buf_printf(&t, "  %-4s h=%-9s %-18s ", study_knob_name((study_knob)k),
                              study_knob_h((study_knob)k), study_err_name((study_err)e));
            if (o->used >= 2)
                codec_buf_printf(&t, "order %6.2f  rungs %s%s", o->p, o->rungs,
                                  o->limited ? " (all: none clear of 10x the estimate)" : "");
            else
                codec_buf_printf(&t, "order      -  (fewer than 2 rungs: %s)",
                                  o->rungs[0] ? o->rungs : "none");
            codec_buf_printf(&t, "  vs %s, est %.2g\n", o->own ? "finest rung" : "reference",
                              o->ref_est);
        }
    if (sp->n_ladder[STUDY_KNOB_EPS])
        codec_buf_puts(&t, "eps rungs are compared with the smallest eps (the regularised "
                            "problem itself changes), not with the reference.\n");
    return codec_buf_take(&t);
}

/* ---------------------------------------------------------------------------------------------
 * The CSV files.
 * ------------------------------------------------------------------------------------------- */
char *study_accuracy_csv(const study *st)
{
    codec_buf t;
    codec_buf_init(&t, NULL, NULL);
    codec_buf_puts(&t, "knob,rung,h,metric,unit,error,value,reference_value,reference,fitted,"
                        "wall_per_beat_s,wall_s,steps,rhs_evals,jac_evals,beats_simulated,"
                        "window_end_beat,stop_reason,status,key\n");
    for (size_t i = 0; i < st->n_rungs; ++i) {
        const study_rung *g = &st->rungs[i];
        const study_run *r = &st->runs[g->run], *ref = &st->runs[g->ref];
        for (int e = 0; e < STUDY_ERR_COUNT; ++e) {
            double v = NAN, vr = NAN;
            if (e == STUDY_ERR_FREQ || e == STUDY_ERR_VSL) {
                v = g->win_value[e == STUDY_ERR_VSL];
                vr = g->win_ref_value[e == STUDY_ERR_VSL];
            }
            codec_buf_printf(&t, "%s,%s,", study_knob_name(g->knob), g->label);
            study_text_real(&t, g->h);
            codec_buf_printf(&t, ",%s,%s,", study_err_name((study_err)e),
                              study_err_unit((study_err)e));
            study_text_real(&t, g->err[e]);
            codec_buf_puts(&t, ",");
            study_text_real(&t, v);
            codec_buf_puts(&t, ",");
            study_text_real(&t, vr);
            codec_buf_printf(&t, ",%s,%d,", g->is_ref ? "self" : ref->label,
                              e < STUDY_ERR_MAIN && (g->fitted >> e & 1));
            study_text_real(&t, r->wall_per_beat);
            codec_buf_puts(&t, ",");
            if (r->loaded) {
                study_text_real(&t, r->res.cost.wall);
                codec_buf_printf(&t, ",%ld,%ld,%ld,%zu,", r->res.cost.steps, r->res.cost.rhs_evals,
                                  r->res.cost.jac_evals, r->res.metrics.beats_simulated);
                if (g->window)
                    codec_buf_printf(&t, "%zu", g->window);
                codec_buf_printf(&t, ",%s,", r->stop);
            } else {
                codec_buf_puts(&t, ",,,,,,,");
            }
            codec_buf_printf(&t, "%s,%s\n", r->status, r->key);
        }
    }
    return codec_buf_take(&t);
}

char *study_orders_csv(const study *st)
{
    codec_buf t;
    codec_buf_init(&t, NULL, NULL);
    codec_buf_puts(&t, "knob,h,metric,order,rungs_used,reference_limited,reference_error_estimate,"
                        "compared_with,rungs\n");
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k)
        for (int e = 0; e < STUDY_ERR_MAIN; ++e) {
            const study_order *o = &st->orders[k][e];
            codec_buf_printf(&t, "%s,%s,%s,", study_knob_name((study_knob)k),
                              study_knob_h((study_knob)k), study_err_name((study_err)e));
            study_text_real(&t, o->used >= 2 ? o->p : NAN);
            codec_buf_printf(&t, ",%d,%d,", o->used > 0 ? o->used : 0, o->limited);
            study_text_real(&t, o->ref_est);
            codec_buf_printf(&t, ",%s,%s\n", o->own ? "finest_rung" : "reference", o->rungs);
        }
    return codec_buf_take(&t);
}

/* ---------------------------------------------------------------------------------------------
 * The work-precision diagram: one log-log panel per metric, error against wall s per beat.
 * ------------------------------------------------------------------------------------------- */
#define SVG_PW 420.0 /* panel width and height (px) */
#define SVG_PH 300.0
#define SVG_ML 62.0 /* margins inside a panel */
#define SVG_MB 40.0
#define SVG_MT 26.0
#define SVG_MR 14.0

static const char *const knob_colour[STUDY_KNOB_COUNT] = {"#1f77b4", "#d62728", "#2ca02c",
                                                          "#9467bd"};

/* The point of rung g in panel e, if both coordinates are positive and finite. */
static int rung_point(const study *st, const study_rung *g, int e, double *x, double *y)
{
    *x = st->runs[g->run].wall_per_beat;
    *y = g->err[e];
    return *x > 0.0 && *y > 0.0 && isfinite(*x) && isfinite(*y);
}

/* A panel's log10 axes and its pixel box. */
typedef struct {
    double lx0, lx1, ly0, ly1; /* decades */
    double px0, px1, py0, py1; /* pixels */
} svg_axes;

static double sx(const svg_axes *a, double v)
{
    return a->px0 + (log10(v) - a->lx0) / (a->lx1 - a->lx0) * (a->px1 - a->px0);
}

static double sy(const svg_axes *a, double v)
{
    return a->py0 + (log10(v) - a->ly0) / (a->ly1 - a->ly0) * (a->py1 - a->py0);
}

static void svg_panel_frame(codec_buf *t, const svg_axes *a)
{
    char lbl[32];
    render_svg_el(t, "rect", NULL,
                  "x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
                  "stroke=\"#444\"",
                  a->px0, a->py1, a->px1 - a->px0, a->py0 - a->py1);
    for (double d = a->lx0; d <= a->lx1 + 1e-9; d += 1.0) {
        double x = a->px0 + (d - a->lx0) / (a->lx1 - a->lx0) * (a->px1 - a->px0);
        snprintf(lbl, sizeof lbl, "1e%.0f", d);
        render_svg_el(t, "line", NULL,
                      "x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"", x, a->py0,
                      x, a->py1);
        render_svg_el(t, "text", lbl, "x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\"", x,
                      a->py0 + 14);
    }
    for (double d = a->ly0; d <= a->ly1 + 1e-9; d += 1.0) {
        double y = a->py0 + (d - a->ly0) / (a->ly1 - a->ly0) * (a->py1 - a->py0);
        snprintf(lbl, sizeof lbl, "1e%.0f", d);
        render_svg_el(t, "line", NULL,
                      "x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"", a->px0, y,
                      a->px1, y);
        render_svg_el(t, "text", lbl, "x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\"", a->px0 - 4,
                      y + 4);
    }
    render_svg_el(t, "text", "wall seconds per beat", "x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\"",
                  (a->px0 + a->px1) / 2, SVG_PH - 8.0);
}

static void svg_panel_lines(codec_buf *t, const study *st, int e, const svg_axes *a)
{
    double x, y;
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k) {
        render_svg_polyline_begin(t, "fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\"",
                                  knob_colour[k]);
        for (size_t i = 0; i < st->n_rungs; ++i) {
            const study_rung *g = &st->rungs[i];
            if ((int)g->knob == k && rung_point(st, g, e, &x, &y))
                render_svg_point(t, sx(a, x), sy(a, y));
        }
        render_svg_polyline_end(t);
        for (size_t i = 0; i < st->n_rungs; ++i) {
            const study_rung *g = &st->rungs[i];
            if ((int)g->knob != k || !rung_point(st, g, e, &x, &y))
                continue;
            render_svg_el(t, "circle", NULL, "cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"",
                          sx(a, x), sy(a, y), knob_colour[k]);
            render_svg_el_text(t, "text", g->label,
                               "x=\"%.1f\" y=\"%.1f\" fill=\"%s\" font-size=\"9\"", sx(a, x) + 4,
                               sy(a, y) - 4 - 9.0 * k, knob_colour[k]);
        }
    }
}

char *study_svg(const study *st)
{
    codec_buf t;
    codec_buf_init(&t, NULL, NULL);
    double W = 2 * SVG_PW, H = 2 * SVG_PH + 30.0;
    render_svg_begin(&t, W, H, 11.0);
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k) { /* the legend */
        char lbl[64];
        snprintf(lbl, sizeof lbl, "%s%s", study_knob_name((study_knob)k),
                 k == STUDY_KNOB_EPS ? " (vs smallest eps)" : "");
        render_svg_el(&t, "line", NULL,
                      "x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"%s\" "
                      "stroke-width=\"2\"",
                      20.0 + 150.0 * k, H - 12.0, 44.0 + 150.0 * k, H - 12.0, knob_colour[k]);
        render_svg_el_text(&t, "text", lbl, "x=\"%.0f\" y=\"%.0f\"", 50.0 + 150.0 * k, H - 8.0);
    }
    for (int e = 0; e < STUDY_ERR_MAIN; ++e) {
        double ox = (e % 2) * SVG_PW, oy = (e / 2) * SVG_PH;
        double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY, x, y;
        for (size_t i = 0; i < st->n_rungs; ++i) {
            if (!rung_point(st, &st->rungs[i], e, &x, &y))
                continue;
            xmin = fmin(xmin, x);
            xmax = fmax(xmax, x);
            ymin = fmin(ymin, y);
            ymax = fmax(ymax, y);
        }
        char title[96];
        snprintf(title, sizeof title, "%s error (%s)", study_err_name((study_err)e),
                 study_err_unit((study_err)e));
        render_svg_open(&t, "g", "transform=\"translate(%.0f,%.0f)\"", ox, oy);
        render_svg_el_text(&t, "text", title,
                           "x=\"%.0f\" y=\"16\" text-anchor=\"middle\" font-weight=\"bold\"",
                           SVG_PW / 2);
        if (!(xmax > 0.0)) {
            render_svg_el(&t, "text", "no data", "x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\"",
                          SVG_PW / 2, SVG_PH / 2);
            render_svg_close(&t, "g");
            continue;
        }
        svg_axes a = {.lx0 = floor(log10(xmin)),
                      .lx1 = ceil(log10(xmax)),
                      .ly0 = floor(log10(ymin)),
                      .ly1 = ceil(log10(ymax)),
                      .px0 = SVG_ML,
                      .px1 = SVG_PW - SVG_MR,
                      .py0 = SVG_PH - SVG_MB,
                      .py1 = SVG_MT};
        if (a.lx1 <= a.lx0)
            a.lx1 = a.lx0 + 1;
        if (a.ly1 <= a.ly0)
            a.ly1 = a.ly0 + 1;
        svg_panel_frame(&t, &a);
        svg_panel_lines(&t, st, e, &a);
        render_svg_close(&t, "g");
    }
    render_svg_end(&t);
    return codec_buf_take(&t);
}
