/*
 * render_hysteresis.c — the hysteresis picture (paper Fig. 3c, contract in render.h): a
 * quantity against the stepped parameter, the up and down branches of each continuation path
 * drawn apart. It draws what it is given and knows nothing of chains, tables or the CLI.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "render.h"
#include "render_svg.h"

#define W 780.0
#define H 500.0
#define LEFT 78.0
#define RIGHT 200.0
#define TOP 52.0
#define BOTTOM 58.0

static const char *const palette[] = {"#1b6ca8", "#c0392b", "#2e8b57",
                                      "#8e44ad", "#d35400", "#34495e"};
#define N_PALETTE (sizeof palette / sizeof palette[0])

/* A step of 1, 2 or 5 times a power of ten giving about n intervals over span. */
static double nice_step(double span, int n)
{
    double raw = span / n, p = pow(10.0, floor(log10(raw)));
    double m = raw / p;
    return (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
}

typedef struct {
    double x0, x1, y0, y1;
} frame;

static double px(const frame *f, double x)
{
    return LEFT + (x - f->x0) / (f->x1 - f->x0) * (W - LEFT - RIGHT);
}

static double py(const frame *f, double y)
{
    return H - BOTTOM - (y - f->y0) / (f->y1 - f->y0) * (H - TOP - BOTTOM);
}

/* One branch: a polyline, a marker per point (filled for up, open for down) and an arrowhead
 * at the middle of each segment pointing the way the path went. */
static void branch(codec_buf *b, const frame *f, const render_hyst_point *p, size_t n,
                   const char *colour, int down)
{
    if (n == 0)
        return;
    codec_buf_printf(b, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"%s\"%s points=\"",
                     colour, down ? "1.6" : "2.2", down ? " stroke-dasharray=\"6 4\"" : "");
    for (size_t i = 0; i < n; ++i)
        codec_buf_printf(b, "%s%.2f,%.2f", i ? " " : "", px(f, p[i].x), py(f, p[i].y));
    codec_buf_puts(b, "\"/>\n");
    for (size_t i = 0; i + 1 < n; ++i) {
        double ax = px(f, p[i].x), ay = py(f, p[i].y), bx = px(f, p[i + 1].x),
               by = py(f, p[i + 1].y);
        double len = hypot(bx - ax, by - ay);
        if (len < 12)
            continue;
        double ux = (bx - ax) / len, uy = (by - ay) / len, mx = 0.5 * (ax + bx),
               my = 0.5 * (ay + by);
        codec_buf_printf(b, "<polygon fill=\"%s\" points=\"%.2f,%.2f %.2f,%.2f %.2f,%.2f\"/>\n",
                         colour, mx + 6 * ux, my + 6 * uy, mx - 5 * ux - 4 * uy,
                         my - 5 * uy + 4 * ux, mx - 5 * ux + 4 * uy, my - 5 * uy - 4 * ux);
    }
    for (size_t i = 0; i < n; ++i)
        codec_buf_printf(b,
                         "<circle cx=\"%.2f\" cy=\"%.2f\" r=\"%s\" fill=\"%s\" stroke=\"%s\" "
                         "stroke-width=\"1.5\"/>\n",
                         px(f, p[i].x), py(f, p[i].y), down ? "4.5" : "3.5",
                         down ? "white" : colour, colour);
}

arch_status render_hysteresis_svg(const render_hyst_series *s, size_t n, const char *title,
                                  const char *xlabel, const char *ylabel, codec_buf *b,
                                  arch_error *err)
{
    frame f = {INFINITY, -INFINITY, 0.0, -INFINITY};
    for (size_t k = 0; k < n; ++k)
        for (int d = 0; d < 2; ++d)
            for (size_t i = 0; i < (d ? s[k].n_down : s[k].n_up); ++i) {
                const render_hyst_point *p = d ? &s[k].down[i] : &s[k].up[i];
                f.x0 = fmin(f.x0, p->x);
                f.x1 = fmax(f.x1, p->x);
                f.y1 = fmax(f.y1, p->y);
                f.y0 = fmin(f.y0, p->y);
            }
    if (!(f.x1 >= f.x0) || !(f.y1 >= f.y0))
        return arch_error_set(err, ARCH_EINVAL, NULL, "no point to draw");
    double xs = nice_step(f.x1 - f.x0 > 0 ? f.x1 - f.x0 : 1.0, 6);
    double ys = nice_step(f.y1 - f.y0 > 0 ? f.y1 - f.y0 : 1.0, 6);
    f.x0 = floor(f.x0 / xs) * xs - 0.25 * xs;
    f.x1 = ceil(f.x1 / xs) * xs + 0.25 * xs;
    f.y0 = f.y0 >= 0 ? 0.0 : floor(f.y0 / ys) * ys;
    f.y1 = ceil(f.y1 * 1.05 / ys) * ys;
    codec_buf_printf(b,
                     "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                     "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%.0f\" "
                     "height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" font-family=\"Helvetica, Arial, "
                     "sans-serif\" font-size=\"13\">\n"
                     "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
                     W, H, W, H);
    codec_buf_printf(b, "<text x=\"%.1f\" y=\"28\" text-anchor=\"middle\" font-size=\"15\">",
                     0.5 * W);
    render_svg_put_escaped(b, title);
    codec_buf_puts(b, "</text>\n");
    /* Grid and ticks. */
    for (double x = ceil(f.x0 / xs) * xs; x <= f.x1 + 1e-9 * xs; x += xs) {
        codec_buf_printf(
            b,
            "<line x1=\"%.2f\" y1=\"%.1f\" x2=\"%.2f\" y2=\"%.1f\" stroke=\"#e3e3e3\"/>\n"
            "<text x=\"%.2f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n",
            px(&f, x), TOP, px(&f, x), H - BOTTOM, px(&f, x), H - BOTTOM + 18,
            fabs(x) < 1e-12 ? 0.0 : x);
    }
    for (double y = f.y0; y <= f.y1 + 1e-9 * ys; y += ys) {
        codec_buf_printf(
            b,
            "<line x1=\"%.1f\" y1=\"%.2f\" x2=\"%.1f\" y2=\"%.2f\" stroke=\"#e3e3e3\"/>\n"
            "<text x=\"%.1f\" y=\"%.2f\" text-anchor=\"end\">%g</text>\n",
            LEFT, py(&f, y), W - RIGHT, py(&f, y), LEFT - 6, py(&f, y) + 4,
            fabs(y) < 1e-12 ? 0.0 : y);
    }
    codec_buf_printf(b,
                     "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
                     "stroke=\"#333\"/>\n",
                     LEFT, TOP, W - LEFT - RIGHT, H - TOP - BOTTOM);
    codec_buf_printf(b, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">",
                     0.5 * (LEFT + W - RIGHT), H - 16);
    render_svg_put_escaped(b, xlabel);
    codec_buf_printf(b,
                     "</text>\n<text transform=\"translate(20 %.1f) rotate(-90)\" "
                     "text-anchor=\"middle\">",
                     0.5 * (TOP + H - BOTTOM));
    render_svg_put_escaped(b, ylabel);
    codec_buf_puts(b, "</text>\n");
    /* Branches, then the legend. */
    for (size_t k = 0; k < n; ++k) {
        const char *c = palette[k % N_PALETTE];
        branch(b, &f, s[k].up, s[k].n_up, c, 0);
        branch(b, &f, s[k].down, s[k].n_down, c, 1);
    }
    double lx = W - RIGHT + 18, ly = TOP + 8;
    for (size_t k = 0; k < n; ++k, ly += 46) {
        const char *c = palette[k % N_PALETTE];
        codec_buf_printf(b, "<text x=\"%.1f\" y=\"%.1f\" font-weight=\"bold\">", lx, ly + 4);
        render_svg_put_escaped(b, s[k].label);
        codec_buf_printf(
            b,
            "</text>\n"
            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
            "stroke-width=\"2.2\"/><circle cx=\"%.1f\" cy=\"%.1f\" r=\"3.5\" fill=\"%s\"/>"
            "<text x=\"%.1f\" y=\"%.1f\">up</text>\n"
            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
            "stroke-width=\"1.6\" stroke-dasharray=\"6 4\"/><circle cx=\"%.1f\" cy=\"%.1f\" "
            "r=\"4.5\" fill=\"white\" stroke=\"%s\" stroke-width=\"1.5\"/>"
            "<text x=\"%.1f\" y=\"%.1f\">down</text>\n",
            lx, ly + 18, lx + 30, ly + 18, c, lx + 15, ly + 18, c, lx + 38, ly + 22, lx + 80,
            ly + 18, lx + 110, ly + 18, c, lx + 95, ly + 18, c, lx + 118, ly + 22);
    }
    codec_buf_puts(b, "</svg>\n");
    arch_status rc = codec_buf_status(b);
    return rc == ARCH_OK ? ARCH_OK : arch_error_set(err, rc, NULL, "could not write the SVG");
}
