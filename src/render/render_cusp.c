/*
 * render_cusp.c — the cusp surface picture (paper Fig. 3a/b, contract in render.h): a two-sheet
 * map over (kappa_c, M) and a velocity-against-kappa_c panel per M.
 *
 * DESIGN. The map has one row per M (equal heights, M need not be evenly spaced) and kappa_c
 * on a linear axis; each coarse (M, kappa_c) cell is split along its diagonal, the upper-left
 * triangle coloured by the up path's vsl, the lower-right by the down path's, so a cell of two
 * colours is a place with two beats; on it the fold lines: for each M the interval in which
 * the up branch jumps and the one in which the down branch drops, joined from row to row. The
 * panels below are the hysteresis picture per M (up solid with filled markers, down dashed with
 * open ones, the fold intervals shaded, fresh starts as crosses) on one shared vsl scale.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render.h"
#include "render_svg.h"

#define CW 1000.0
#define MAP_L 80.0
#define MAP_R 110.0
#define ROW_H 24.0
#define COLS 4
#define PAN_W 200.0
#define PAN_H 130.0
#define PAN_GX 38.0
#define PAN_GY 58.0
#define PAN_L 70.0

static const char *const up_colour = "#1b6ca8";
static const char *const down_colour = "#c0392b";

typedef struct {
    double k0, k1; /* kappa axis */
    double v1;     /* vsl axis top */
} scales;

static int same(double a, double b)
{
    return fabs(a - b) <= 1e-9 * fmax(1.0, fabs(a));
}

/* A step of 1, 2 or 5 times a power of ten giving about n intervals over span. */
static double nice_step(double span, int n)
{
    double raw = span / n, p = pow(10.0, floor(log10(raw)));
    double m = raw / p;
    return (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
}

/* The point of M m, direction dir at kappa k with the highest pass; NULL if none. */
static const render_cusp_point *find(const render_cusp_point *p, size_t n, double m, int dir,
                                     double k)
{
    const render_cusp_point *best = NULL;
    for (size_t i = 0; i < n; ++i)
        if (same(p[i].m, m) && p[i].dir == dir && same(p[i].kappa, k) &&
            (!best || p[i].pass > best->pass))
            best = &p[i];
    return best;
}

static int by_kappa(const void *a, const void *b)
{
    const render_cusp_point *x = *(const render_cusp_point *const *)a;
    const render_cusp_point *y = *(const render_cusp_point *const *)b;
    return x->kappa < y->kappa ? -1 : x->kappa > y->kappa;
}

/* The coarse spacing of kappa: the least positive gap between coarse up or down values. */
static double coarse_step(const render_cusp_point *p, size_t n)
{
    double h = INFINITY;
    for (size_t i = 0; i < n; ++i)
        for (size_t k = 0; k < n; ++k)
            if (p[i].pass == 0 && p[k].pass == 0 && same(p[i].m, p[k].m) &&
                p[k].kappa - p[i].kappa > 1e-9)
                h = fmin(h, p[k].kappa - p[i].kappa);
    return isfinite(h) ? h : 1.0;
}

static void fold_mid(double from, double to, double *mid, double *half)
{
    *mid = isnan(to) ? from : 0.5 * (from + to);
    *half = isnan(to) ? 0.0 : 0.5 * fabs(to - from);
}

/* The map: rows of M, cells split by the diagonal, fold lines. Returns the height used. */
static double draw_map(codec_buf *b, double top, const render_cusp_point *p, size_t n,
                       const render_cusp_fold *f, size_t nm, const scales *s)
{
    double W = CW - MAP_L - MAP_R, H = ROW_H * (double)nm;
    double h = coarse_step(p, n);
    double k0 = s->k0 - 0.5 * h, k1 = s->k1 + 0.5 * h;
#define MX(k) (MAP_L + ((k)-k0) / (k1 - k0) * W)
#define MY(i) (top + H - ROW_H * ((double)(i) + 1.0))
    render_svg_el(b, "text",
                  "velocity (vsl per beat, L): upper-left triangle of a cell the up path, "
                  "lower-right the down path; outlined: two beats",
                  "x=\"%.1f\" y=\"%.1f\"", MAP_L, top - 8.0);
    for (size_t mi = 0; mi < nm; ++mi) {
        char lbl[64];
        snprintf(lbl, sizeof lbl, "%g", f[mi].m);
        render_svg_el(b, "text", lbl, "x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\"", MAP_L - 6.0,
                      MY(mi) + ROW_H / 2.0 + 4.0);
        for (size_t i = 0; i < n; ++i) {
            const render_cusp_point *u = &p[i];
            if (!same(u->m, f[mi].m) || u->pass != 0 || u->dir == RENDER_CUSP_FRESH)
                continue;
            if (u->dir == RENDER_CUSP_DOWN && find(p, n, u->m, RENDER_CUSP_UP, u->kappa))
                continue; /* drawn with its up cell */
            const render_cusp_point *up = u->dir == RENDER_CUSP_UP ? u : NULL;
            const render_cusp_point *dn = find(p, n, u->m, RENDER_CUSP_DOWN, u->kappa);
            if (dn && dn->pass != 0) { /* the coarse down point at this kappa */
                dn = NULL;
                for (size_t k = 0; k < n; ++k)
                    if (same(p[k].m, u->m) && p[k].dir == RENDER_CUSP_DOWN && p[k].pass == 0 &&
                        same(p[k].kappa, u->kappa))
                        dn = &p[k];
            }
            double x0 = MX(u->kappa - 0.5 * h), x1 = MX(u->kappa + 0.5 * h);
            double y0 = MY(mi), y1 = MY(mi) + ROW_H;
            char c[8];
            if (up) {
                render_svg_sequential(up->vsl / s->v1, c);
                render_svg_polyline_begin(b, "fill=\"%s\" stroke=\"none\"", c);
                render_svg_point(b, x0, y0);
                render_svg_point(b, x1, y0);
                render_svg_point(b, x0, y1);
                render_svg_polyline_end(b);
            }
            if (dn) {
                render_svg_sequential(dn->vsl / s->v1, c);
                render_svg_polyline_begin(b, "fill=\"%s\" stroke=\"none\"", c);
                render_svg_point(b, x1, y0);
                render_svg_point(b, x1, y1);
                render_svg_point(b, x0, y1);
                render_svg_polyline_end(b);
            }
            if (up && dn && up->two)
                render_svg_el(b, "rect", NULL,
                              "x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"none\" "
                              "stroke=\"black\" stroke-width=\"1.5\"",
                              x0 + 0.75, y0 + 0.75, x1 - x0 - 1.5, ROW_H - 1.5);
        }
    }
    render_svg_el(b, "rect", NULL,
                  "x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
                  "stroke=\"#333\"",
                  MAP_L, top, W, H);
    /* Fold lines: a bar over each interval, the midpoints joined between neighbouring rows. */
    for (int which = 0; which < 2; ++which) {
        const char *colour = which ? down_colour : up_colour;
        int have = 0;
        double px = 0, py = 0;
        for (size_t mi = 0; mi < nm; ++mi) {
            double from = which ? f[mi].down_from : f[mi].up_from;
            double to = which ? f[mi].down_to : f[mi].up_to;
            if (isnan(from)) {
                have = 0;
                continue;
            }
            double mid, half;
            fold_mid(from, to, &mid, &half);
            double y = MY(mi) + ROW_H / 2.0;
            render_svg_el(b, "line", NULL,
                          "x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"%s\" "
                          "stroke-width=\"5\" stroke-opacity=\"0.8\"",
                          MX(mid - half), y, MX(mid + half), y, colour);
            if (have)
                render_svg_el(b, "line", NULL,
                              "x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"%s\" "
                              "stroke-width=\"2\"",
                              px, py, MX(mid), y, colour);
            have = 1;
            px = MX(mid);
            py = y;
        }
    }
    /* kappa axis */
    double ks = nice_step(s->k1 - s->k0 > 0 ? s->k1 - s->k0 : 1.0, 9);
    for (double k = ceil(k0 / ks) * ks; k <= k1 + 1e-9; k += ks) {
        char lbl[32];
        snprintf(lbl, sizeof lbl, "%g", k);
        render_svg_el(b, "line", NULL,
                      "x1=\"%.2f\" y1=\"%.1f\" x2=\"%.2f\" y2=\"%.1f\" stroke=\"#333\"", MX(k),
                      top + H, MX(k), top + H + 5.0);
        render_svg_el(b, "text", lbl, "x=\"%.2f\" y=\"%.1f\" text-anchor=\"middle\"", MX(k),
                      top + H + 18.0);
    }
    render_svg_el(b, "text", "&#954;_c", "x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\"",
                  MAP_L + W / 2.0, top + H + 34.0);
    render_svg_el(b, "text", "M", "x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\"", 24.0,
                  top + H / 2.0);
    /* Legend: colour bar and the fold lines. */
    double lx = CW - MAP_R + 16.0;
    for (int k = 0; k < 32; ++k) {
        char c[8];
        render_svg_sequential((k + 0.5) / 32.0, c);
        double y = top + H - (k + 1) * H / 32.0;
        render_svg_el(b, "rect", NULL,
                      "x=\"%.1f\" y=\"%.2f\" width=\"14\" height=\"%.2f\" fill=\"%s\"", lx, y,
                      H / 32.0 + 0.3, c);
    }
    char lbl[32];
    snprintf(lbl, sizeof lbl, "%.3g", s->v1);
    render_svg_el(b, "text", lbl, "x=\"%.1f\" y=\"%.1f\"", lx + 18.0, top + 10.0);
    render_svg_el(b, "text", "0", "x=\"%.1f\" y=\"%.1f\"", lx + 18.0, top + H);
    render_svg_el(b, "line", NULL,
                  "x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                  "stroke-width=\"5\"",
                  lx, top + H + 18.0, lx + 20.0, top + H + 18.0, up_colour);
    render_svg_el(b, "text", "up jumps", "x=\"%.1f\" y=\"%.1f\"", lx + 24.0, top + H + 22.0);
    render_svg_el(b, "line", NULL,
                  "x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                  "stroke-width=\"5\"",
                  lx, top + H + 36.0, lx + 20.0, top + H + 36.0, down_colour);
    render_svg_el(b, "text", "down drops", "x=\"%.1f\" y=\"%.1f\"", lx + 24.0, top + H + 40.0);
#undef MX
#undef MY
    return H + 50.0;
}

/* Panel coordinates (x0, y0 the panel's corner, s the scales, in scope where used). */
#define PX(k) (x0 + ((k)-s->k0) / (s->k1 - s->k0) * PAN_W)
#define PY(v) (y0 + PAN_H - (v) / s->v1 * PAN_H)

/* One path of a panel: the highest-pass point per kappa, joined within a segment. */
static void draw_path(codec_buf *b, const render_cusp_point *p, size_t n, double m, int dir,
                      double x0, double y0, const scales *s)
{
    const render_cusp_point **q = malloc((n ? n : 1) * sizeof *q);
    if (!q)
        return; /* out of memory: the panel lacks a path (the buffer itself is fine) */
    size_t nq = 0;
    for (size_t i = 0; i < n; ++i)
        if (same(p[i].m, m) && p[i].dir == dir && find(p, n, m, dir, p[i].kappa) == &p[i])
            q[nq++] = &p[i];
    qsort(q, nq, sizeof *q, by_kappa);
    const char *colour = dir == RENDER_CUSP_UP ? up_colour : down_colour;
    for (size_t i = 0; i < nq;) {
        size_t e = i + 1;
        while (e < nq && q[e]->segment == q[i]->segment)
            ++e;
        render_svg_polyline_begin(b, "fill=\"none\" stroke=\"%s\" stroke-width=\"%s\"%s", colour,
                                  dir == RENDER_CUSP_UP ? "1.8" : "1.4",
                                  dir == RENDER_CUSP_UP ? "" : " stroke-dasharray=\"5 3\"");
        for (size_t k = i; k < e; ++k)
            render_svg_point(b, PX(q[k]->kappa), PY(q[k]->vsl));
        render_svg_polyline_end(b);
        i = e;
    }
    for (size_t k = 0; k < nq; ++k)
        render_svg_el(b, "circle", NULL,
                      "cx=\"%.2f\" cy=\"%.2f\" r=\"%s\" fill=\"%s\" stroke=\"%s\"", PX(q[k]->kappa),
                      PY(q[k]->vsl), dir == RENDER_CUSP_UP ? "2.4" : "3.2",
                      dir == RENDER_CUSP_UP ? colour : "white", colour);
    free(q);
}

static void draw_panel(codec_buf *b, const render_cusp_point *p, size_t n,
                       const render_cusp_fold *f, double x0, double y0, const scales *s)
{
    char lbl[64];
    /* fold bands */
    for (int which = 0; which < 2; ++which) {
        double from = which ? f->down_from : f->up_from, to = which ? f->down_to : f->up_to;
        if (isnan(from) || isnan(to))
            continue;
        render_svg_el(b, "rect", NULL,
                      "x=\"%.2f\" y=\"%.1f\" width=\"%.2f\" height=\"%.1f\" fill=\"%s\" "
                      "fill-opacity=\"0.15\"",
                      PX(fmin(from, to)), y0, PX(fmax(from, to)) - PX(fmin(from, to)), PAN_H,
                      which ? down_colour : up_colour);
    }
    render_svg_el(b, "rect", NULL,
                  "x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
                  "stroke=\"#333\"",
                  x0, y0, PAN_W, PAN_H);
    snprintf(lbl, sizeof lbl, "M = %g", f->m);
    render_svg_el(b, "text", lbl, "x=\"%.1f\" y=\"%.1f\" font-weight=\"bold\"", x0 + 6.0,
                  y0 + 15.0);
    double ks = nice_step(s->k1 - s->k0 > 0 ? s->k1 - s->k0 : 1.0, 4);
    for (double k = ceil(s->k0 / ks) * ks; k <= s->k1 + 1e-9; k += ks) {
        snprintf(lbl, sizeof lbl, "%g", k);
        render_svg_el(b, "text", lbl, "x=\"%.2f\" y=\"%.1f\" text-anchor=\"middle\"", PX(k),
                      y0 + PAN_H + 14.0);
    }
    double vs = nice_step(s->v1, 3);
    for (double v = 0.0; v <= s->v1 + 1e-12; v += vs) {
        snprintf(lbl, sizeof lbl, "%g", v);
        render_svg_el(b, "line", NULL,
                      "x1=\"%.1f\" y1=\"%.2f\" x2=\"%.1f\" y2=\"%.2f\" stroke=\"#e3e3e3\"", x0,
                      PY(v), x0 + PAN_W, PY(v));
        render_svg_el(b, "text", lbl, "x=\"%.1f\" y=\"%.2f\" text-anchor=\"end\"", x0 - 4.0,
                      PY(v) + 4.0);
    }
    draw_path(b, p, n, f->m, RENDER_CUSP_UP, x0, y0, s);
    draw_path(b, p, n, f->m, RENDER_CUSP_DOWN, x0, y0, s);
    for (size_t i = 0; i < n; ++i) {
        if (!same(p[i].m, f->m) || p[i].dir != RENDER_CUSP_FRESH)
            continue;
        double x = PX(p[i].kappa), y = PY(p[i].vsl);
        render_svg_el(b, "line", NULL,
                      "x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"black\"", x - 3.5,
                      y - 3.5, x + 3.5, y + 3.5);
        render_svg_el(b, "line", NULL,
                      "x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"black\"", x - 3.5,
                      y + 3.5, x + 3.5, y - 3.5);
    }
#undef PX
#undef PY
}

arch_status render_cusp_svg(const render_cusp_point *p, size_t n, const render_cusp_fold *f,
                            size_t n_m, const char *title, codec_buf *out, arch_error *err)
{
    if (n == 0 || n_m == 0)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no point to draw");
    scales s = {INFINITY, -INFINITY, 0.0};
    for (size_t i = 0; i < n; ++i) {
        if (!isfinite(p[i].kappa) || !isfinite(p[i].vsl))
            return arch_error_set(err, ARCH_EINVAL, NULL, "a point without kappa_c or vsl");
        s.k0 = fmin(s.k0, p[i].kappa);
        s.k1 = fmax(s.k1, p[i].kappa);
        s.v1 = fmax(s.v1, p[i].vsl);
    }
    if (!(s.k1 > s.k0))
        s.k1 = s.k0 + 1.0;
    double vstep = nice_step(s.v1 > 0 ? s.v1 : 1.0, 4);
    s.v1 = ceil(s.v1 * 1.02 / vstep) * vstep;
    if (!(s.v1 > 0))
        s.v1 = 1.0;
    size_t rows = (n_m + COLS - 1) / COLS;
    double map_top = 64.0, map_h = ROW_H * (double)n_m + 50.0;
    double pan_top = map_top + map_h + 40.0;
    double height = pan_top + (double)rows * (PAN_H + PAN_GY) + 20.0;
    render_svg_begin(out, CW, height, 12.0);
    render_svg_el_text(out, "text", title ? title : "", "x=\"%.1f\" y=\"26\" font-size=\"15\"",
                       MAP_L);
    draw_map(out, map_top, p, n, f, n_m, &s);
    render_svg_el(out, "text",
                  "vsl per beat (L) against &#954;_c per M: up solid, filled; down dashed, open; "
                  "fresh starts &#215;; shaded: where each path jumps",
                  "x=\"%.1f\" y=\"%.1f\"", PAN_L, pan_top - 12.0);
    for (size_t mi = 0; mi < n_m; ++mi) {
        double x0 = PAN_L + (double)(mi % COLS) * (PAN_W + PAN_GX);
        double y0 = pan_top + (double)(mi / COLS) * (PAN_H + PAN_GY);
        draw_panel(out, p, n, &f[mi], x0, y0, &s);
    }
    render_svg_end(out);
    arch_status rc = codec_buf_status(out);
    return rc == ARCH_OK ? ARCH_OK : arch_error_set(err, rc, NULL, "could not write the SVG");
}
