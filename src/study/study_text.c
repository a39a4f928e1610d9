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
#include "study_int.h"

/* ---------------------------------------------------------------------------------------------
 * The text buffer.
 * ------------------------------------------------------------------------------------------- */
void study_text_init(study_text *t)
{
    arch_buf_init(&t->buf);
    t->oom = 0;
}

static int text_reserve(study_text *t, size_t more)
{
    arch_buf *b = &t->buf;
    if (b->len + more + 1 <= b->cap)
        return 0;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < b->len + more + 1)
        cap *= 2;
    char *nd = realloc(b->data, cap);
    if (!nd) {
        t->oom = 1;
        return -1;
    }
    b->data = nd;
    b->cap = cap;
    return 0;
}

void study_text_printf(study_text *t, const char *fmt, ...)
{
    if (t->oom)
        return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n < 0) {
        t->oom = 1;
        return;
    }
    if (text_reserve(t, (size_t)n) != 0)
        return;
    va_start(ap, fmt);
    vsnprintf(t->buf.data + t->buf.len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    t->buf.len += (size_t)n;
}

void study_text_puts(study_text *t, const char *s)
{
    size_t n = strlen(s);
    if (t->oom || text_reserve(t, n) != 0)
        return;
    memcpy(t->buf.data + t->buf.len, s, n + 1);
    t->buf.len += n;
}

void study_text_real(study_text *t, double v)
{
    char buf[CODEC_REAL_MAX];
    if (isfinite(v)) {
        codec_format_real(v, buf);
        study_text_puts(t, buf);
    }
}

char *study_text_take(study_text *t)
{
    char *out = NULL;
    if (!t->oom) {
        if (text_reserve(t, 0) == 0) { /* an empty text is "" */
            out = t->buf.data;
            out[t->buf.len] = '\0';
            arch_buf_init(&t->buf);
        }
    }
    arch_buf_fini(&t->buf);
    arch_buf_init(&t->buf);
    return out;
}

void study_format_value(char *buf, size_t cap, double v)
{
    char tmp[CODEC_REAL_MAX];
    codec_format_real(v, tmp);
    snprintf(buf, cap, "%s", tmp);
}

/* ---------------------------------------------------------------------------------------------
 * The table.
 * ------------------------------------------------------------------------------------------- */
static void put_num(study_text *t, double v, int width)
{
    if (isfinite(v))
        study_text_printf(t, " %*.*g", width, 3, v);
    else
        study_text_printf(t, " %*s", width, "-");
}

char *study_table_text(const study *st)
{
    const study_spec *sp = &st->spec;
    const study_run *ref = &st->runs[st->ref_run];
    study_text t;
    study_text_init(&t);
    study_text_printf(&t,
                      "reference: Q=%zu head=%zu:%zu rtol=%g atol=%g eps=%g: %s %s, frequency "
                      "%.6g, vsl_per_beat %.6g, %.3g s/beat\n",
                      sp->ref_q, sp->ref_nf, sp->ref_nq, sp->ref_rtol, study_atol_of(sp->ref_rtol),
                      st->base.numerics.eps_flag, ref->status, ref->stop,
                      ref->res.metrics.frequency, ref->res.metrics.vsl_per_beat,
                      ref->wall_per_beat);
    study_text_printf(&t, "%-5s %-8s %10s %10s %10s %10s %10s %10s %9s %8s %6s %-10s\n", "knob",
                      "rung", "freq", "vsl", "curv_L2", "wave_rad", "frequency", "s/beat", "rhs",
                      "steps", "jac", "stop");
    for (size_t i = 0; i < st->n_rungs; ++i) {
        const study_rung *g = &st->rungs[i];
        const study_run *r = &st->runs[g->run];
        study_text_printf(&t, "%-5s %-8s", study_knob_name(g->knob), g->label);
        if (g->is_ref) {
            study_text_printf(&t, " %43s", "(eps reference)");
        } else {
            for (int e = 0; e < STUDY_ERR_MAIN; ++e)
                put_num(&t, g->err[e], 10);
        }
        put_num(&t, r->loaded ? r->res.metrics.frequency : NAN, 10);
        put_num(&t, r->wall_per_beat, 10);
        study_text_printf(&t, " %9ld %8ld %6ld %-10s\n", r->loaded ? r->res.cost.rhs_evals : 0L,
                          r->loaded ? r->res.cost.steps : 0L,
                          r->loaded ? r->res.cost.jac_evals : 0L, r->loaded ? r->stop : r->status);
    }
    study_text_puts(&t, "\nobserved order (slope of log error vs log h; rungs used; errors against "
                        "the ladder's finest rung or the reference, and its estimated error)\n");
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k)
        for (int e = 0; e < STUDY_ERR_MAIN; ++e) {
            const study_order *o = &st->orders[k][e];
            study_text_printf(&t, "  %-4s h=%-9s %-18s ", study_knob_name((study_knob)k),
                              study_knob_h((study_knob)k), study_err_name((study_err)e));
            if (o->used >= 2)
                study_text_printf(&t, "order %6.2f  rungs %s%s", o->p, o->rungs,
                                  o->limited ? " (all: none clear of 10x the estimate)" : "");
            else
                study_text_printf(&t, "order      -  (fewer than 2 rungs: %s)",
                                  o->rungs[0] ? o->rungs : "none");
            study_text_printf(&t, "  vs %s, est %.2g\n", o->own ? "finest rung" : "reference",
                              o->ref_est);
        }
    if (sp->n_ladder[STUDY_KNOB_EPS])
        study_text_puts(&t, "eps rungs are compared with the smallest eps (the regularised "
                            "problem itself changes), not with the reference.\n");
    return study_text_take(&t);
}

/* ---------------------------------------------------------------------------------------------
 * The CSV files.
 * ------------------------------------------------------------------------------------------- */
char *study_accuracy_csv(const study *st)
{
    study_text t;
    study_text_init(&t);
    study_text_puts(&t, "knob,rung,h,metric,unit,error,value,reference_value,reference,fitted,"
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
            study_text_printf(&t, "%s,%s,", study_knob_name(g->knob), g->label);
            study_text_real(&t, g->h);
            study_text_printf(&t, ",%s,%s,", study_err_name((study_err)e),
                              study_err_unit((study_err)e));
            study_text_real(&t, g->err[e]);
            study_text_puts(&t, ",");
            study_text_real(&t, v);
            study_text_puts(&t, ",");
            study_text_real(&t, vr);
            study_text_printf(&t, ",%s,%d,", g->is_ref ? "self" : ref->label,
                              e < STUDY_ERR_MAIN && (g->fitted >> e & 1));
            study_text_real(&t, r->wall_per_beat);
            study_text_puts(&t, ",");
            if (r->loaded) {
                study_text_real(&t, r->res.cost.wall);
                study_text_printf(&t, ",%ld,%ld,%ld,%zu,", r->res.cost.steps, r->res.cost.rhs_evals,
                                  r->res.cost.jac_evals, r->res.metrics.beats_simulated);
                if (g->window)
                    study_text_printf(&t, "%zu", g->window);
                study_text_printf(&t, ",%s,", r->stop);
            } else {
                study_text_puts(&t, ",,,,,,,");
            }
            study_text_printf(&t, "%s,%s\n", r->status, r->key);
        }
    }
    return study_text_take(&t);
}

char *study_orders_csv(const study *st)
{
    study_text t;
    study_text_init(&t);
    study_text_puts(&t, "knob,h,metric,order,rungs_used,reference_limited,reference_error_estimate,"
                        "compared_with,rungs\n");
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k)
        for (int e = 0; e < STUDY_ERR_MAIN; ++e) {
            const study_order *o = &st->orders[k][e];
            study_text_printf(&t, "%s,%s,%s,", study_knob_name((study_knob)k),
                              study_knob_h((study_knob)k), study_err_name((study_err)e));
            study_text_real(&t, o->used >= 2 ? o->p : NAN);
            study_text_printf(&t, ",%d,%d,", o->used > 0 ? o->used : 0, o->limited);
            study_text_real(&t, o->ref_est);
            study_text_printf(&t, ",%s,%s\n", o->own ? "finest_rung" : "reference", o->rungs);
        }
    return study_text_take(&t);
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

static void svg_panel_frame(study_text *t, const svg_axes *a)
{
    study_text_printf(t,
                      "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
                      "stroke=\"#444\"/>\n",
                      a->px0, a->py1, a->px1 - a->px0, a->py0 - a->py1);
    for (double d = a->lx0; d <= a->lx1 + 1e-9; d += 1.0) {
        double x = a->px0 + (d - a->lx0) / (a->lx1 - a->lx0) * (a->px1 - a->px0);
        study_text_printf(t,
                          "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                          "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">1e%.0f</text>\n",
                          x, a->py0, x, a->py1, x, a->py0 + 14, d);
    }
    for (double d = a->ly0; d <= a->ly1 + 1e-9; d += 1.0) {
        double y = a->py0 + (d - a->ly0) / (a->ly1 - a->ly0) * (a->py1 - a->py0);
        study_text_printf(t,
                          "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                          "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">1e%.0f</text>\n",
                          a->px0, y, a->px1, y, a->px0 - 4, y + 4, d);
    }
    study_text_printf(t,
                      "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">wall seconds per beat"
                      "</text>\n",
                      (a->px0 + a->px1) / 2, SVG_PH - 8.0);
}

static void svg_panel_lines(study_text *t, const study *st, int e, const svg_axes *a)
{
    double x, y;
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k) {
        study_text_printf(t, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\" points=\"",
                          knob_colour[k]);
        for (size_t i = 0; i < st->n_rungs; ++i) {
            const study_rung *g = &st->rungs[i];
            if ((int)g->knob == k && rung_point(st, g, e, &x, &y))
                study_text_printf(t, "%.1f,%.1f ", sx(a, x), sy(a, y));
        }
        study_text_puts(t, "\"/>\n");
        for (size_t i = 0; i < st->n_rungs; ++i) {
            const study_rung *g = &st->rungs[i];
            if ((int)g->knob != k || !rung_point(st, g, e, &x, &y))
                continue;
            study_text_printf(t,
                              "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/><text "
                              "x=\"%.1f\" y=\"%.1f\" fill=\"%s\" font-size=\"9\">%s</text>\n",
                              sx(a, x), sy(a, y), knob_colour[k], sx(a, x) + 4,
                              sy(a, y) - 4 - 9.0 * k, knob_colour[k], g->label);
        }
    }
}

char *study_svg(const study *st)
{
    study_text t;
    study_text_init(&t);
    double W = 2 * SVG_PW, H = 2 * SVG_PH + 30.0;
    study_text_printf(
        &t,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%.0f\" "
        "height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" font-family=\"sans-serif\" "
        "font-size=\"11\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
        W, H, W, H);
    for (int k = 0; k < STUDY_KNOB_COUNT; ++k) /* the legend */
        study_text_printf(&t,
                          "<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" stroke=\"%s\" "
                          "stroke-width=\"2\"/><text x=\"%.0f\" y=\"%.0f\">%s%s</text>\n",
                          20.0 + 150.0 * k, H - 12.0, 44.0 + 150.0 * k, H - 12.0, knob_colour[k],
                          50.0 + 150.0 * k, H - 8.0, study_knob_name((study_knob)k),
                          k == STUDY_KNOB_EPS ? " (vs smallest eps)" : "");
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
        study_text_printf(&t,
                          "<g transform=\"translate(%.0f,%.0f)\">\n<text x=\"%.0f\" y=\"16\" "
                          "text-anchor=\"middle\" font-weight=\"bold\">%s error (%s)</text>\n",
                          ox, oy, SVG_PW / 2, study_err_name((study_err)e),
                          study_err_unit((study_err)e));
        if (!(xmax > 0.0)) {
            study_text_printf(
                &t, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">no data</text>\n</g>\n",
                SVG_PW / 2, SVG_PH / 2);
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
        study_text_puts(&t, "</g>\n");
    }
    study_text_puts(&t, "</svg>\n");
    return study_text_take(&t);
}
