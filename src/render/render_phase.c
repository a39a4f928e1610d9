/*
 * render_phase.c — the phase map (render.h): a sweep table drawn as one cell per (x, y) grid
 * point, coloured by beat class, with vsl_per_beat printed in it. Drawn by `archsim phase` from
 * a table.csv and by archsimd's GET /v1/sweeps/{id}/phase.svg from the same table.
 *
 * The table is read by header name, so any two grid columns can be drawn; rows that share
 * (x, y) — a sweep over a third axis — are an error, as one cell cannot show them. A point whose
 * run did not end cleanly (status other than ok) keeps its class colour but gets a dashed
 * outline and its status on the cell's third line; otherwise a stop other than `periodic` goes
 * there, because a class read from a non-periodic record (t_end, wall_budget) is provisional.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render.h"
#include "render_svg.h"

#define PHASE_CELL_W 92
#define PHASE_CELL_H 62
#define PHASE_LEFT 96
#define PHASE_TOP 56
#define PHASE_BOTTOM 64
#define PHASE_LEGEND_W 170

/* Distinct values of a column, in increasing numeric order (text order if not numbers). */
typedef struct {
    const char **v;
    size_t n;
} phase_axis;

static int value_cmp(const void *a, const void *b)
{
    const char *x = *(const char *const *)a, *y = *(const char *const *)b;
    char *ex, *ey;
    double dx = strtod(x, &ex), dy = strtod(y, &ey);
    if (*ex == '\0' && *ey == '\0' && ex != x && ey != y)
        return (dx > dy) - (dx < dy);
    return strcmp(x, y);
}

static int axis_collect(const render_table *c, int col, phase_axis *ax)
{
    ax->n = 0;
    ax->v = malloc((c->n_rows ? c->n_rows : 1) * sizeof *ax->v);
    if (!ax->v)
        return -1;
    for (size_t r = 1; r < c->n_rows; ++r) {
        const char *s = render_table_cell(c, r, col);
        size_t k = 0;
        while (k < ax->n && strcmp(ax->v[k], s) != 0)
            ++k;
        if (k == ax->n)
            ax->v[ax->n++] = s;
    }
    qsort(ax->v, ax->n, sizeof *ax->v, value_cmp);
    return 0;
}

static size_t axis_find(const phase_axis *ax, const char *s)
{
    for (size_t k = 0; k < ax->n; ++k)
        if (strcmp(ax->v[k], s) == 0)
            return k;
    return ax->n;
}

static const struct {
    const char *name, *fill;
} class_colours[] = {{"none", "#c7c7c7"},
                     {"penetrative", "#6baed6"},
                     {"activated", "#74c476"},
                     {"hyperactivated", "#fd8d3c"}};
#define N_CLASS_COLOURS (sizeof class_colours / sizeof class_colours[0])

static const char *class_fill(const char *cls)
{
    for (size_t k = 0; k < N_CLASS_COLOURS; ++k)
        if (strcmp(cls, class_colours[k].name) == 0)
            return class_colours[k].fill;
    return "#ffffff";
}

/* The short name of a column for the axis label ("params.kappa_c" -> "kappa_c"). */
static const char *short_name(const char *col)
{
    const char *dot = strrchr(col, '.');
    return dot ? dot + 1 : col;
}

/* The three text lines of a cell: vsl_per_beat to three decimals (num, 32 bytes) or a dash, the
 * class (or the status when there is none), and a status other than ok, else a stop other than
 * periodic, else "". */
static void cell_lines(const render_table *c, size_t r, const int cols[4], char *num,
                       const char *lines[3])
{
    const char *cls = render_table_cell(c, r, cols[0]), *vsl = render_table_cell(c, r, cols[1]);
    const char *status = render_table_cell(c, r, cols[2]), *stop = render_table_cell(c, r, cols[3]);
    int ok = arch_status_named(status) == ARCH_OK || cols[2] < 0;
    char *end;
    double v = strtod(vsl, &end);
    num[0] = '\0';
    if (vsl[0] && *end == '\0')
        snprintf(num, 32, "%.3f", v);
    lines[0] = num[0] ? num : "—";
    lines[1] = cls[0] ? cls : status;
    lines[2] = !ok && cls[0] ? status
               : stop[0] && strcmp(stop, arch_stop_reason_name(ARCH_STOP_PERIODIC)) ? stop
                                                                                     : "";
}

/* One cell: the class colour, vsl_per_beat, the class, and on a third line what makes the cell
 * provisional (a status other than ok, else a stop other than periodic). A row without a status
 * (a point still pending in a running sweep) is an empty outline. */
static void draw_cell(codec_buf *b, const render_table *c, size_t r, double x, double y,
                      const int cols[4])
{
    const char *cls = render_table_cell(c, r, cols[0]), *status = render_table_cell(c, r, cols[2]);
    int ok = arch_status_named(status) == ARCH_OK;
    if (status[0] == '\0' && cols[2] >= 0) {
        render_svg_el(b, "rect", NULL,
                      "x=\"%.1f\" y=\"%.1f\" width=\"%d\" height=\"%d\" fill=\"none\" "
                      "stroke=\"#bbb\"",
                      x, y, PHASE_CELL_W, PHASE_CELL_H);
        return;
    }
    render_svg_el(b, "rect", NULL,
                  "x=\"%.1f\" y=\"%.1f\" width=\"%d\" height=\"%d\" fill=\"%s\" stroke=\"#333\"%s",
                  x, y, PHASE_CELL_W, PHASE_CELL_H, class_fill(cls),
                  ok || cols[2] < 0 ? "" : " stroke-dasharray=\"4 3\" stroke-width=\"1.5\"");
    double cx = x + PHASE_CELL_W / 2.0;
    char num[32];
    const char *lines[3];
    cell_lines(c, r, cols, num, lines);
    static const int size[3] = {15, 10, 9};
    static const double dy[3] = {22.0, 38.0, 52.0};
    for (int k = 0; k < 3; ++k) {
        if (!lines[k][0])
            continue;
        render_svg_el_text(b, "text", lines[k],
                           "x=\"%.1f\" y=\"%.1f\" font-size=\"%d\" text-anchor=\"middle\"", cx,
                           y + dy[k], size[k]);
    }
}

/* The map as a Markdown table on md: one row per y value (largest first, as in the SVG), one
 * column per x value, each cell "class vsl" plus the third line in parentheses. */
static void phase_markdown(codec_buf *md, const render_table *c, const phase_axis *ax,
                           const phase_axis *ay, const size_t *owner, const char *xcol,
                           const char *ycol, const int cols[4])
{
    codec_buf_printf(md, "| %s \\ %s |", short_name(ycol), short_name(xcol));
    for (size_t ix = 0; ix < ax->n; ++ix)
        codec_buf_printf(md, " %s |", ax->v[ix]);
    codec_buf_puts(md, "\n|---|");
    for (size_t ix = 0; ix < ax->n; ++ix)
        codec_buf_puts(md, "---|");
    codec_buf_putc(md, '\n');
    for (size_t iy = ay->n; iy-- > 0;) {
        codec_buf_printf(md, "| **%s** |", ay->v[iy]);
        for (size_t ix = 0; ix < ax->n; ++ix) {
            size_t r = owner[iy * ax->n + ix];
            char num[32];
            const char *lines[3];
            if (!r || !render_table_cell(c, r, cols[2])[0]) {
                codec_buf_puts(md, " |");
                continue;
            }
            cell_lines(c, r, cols, num, lines);
            codec_buf_printf(md, " %s %s%s%s%s |", lines[1], lines[0], lines[2][0] ? " (" : "", lines[2],
                    lines[2][0] ? ")" : "");
        }
        codec_buf_putc(md, '\n');
    }
}

arch_status render_svg_phase(const render_table *c, const char *xcol, const char *ycol,
                             const char *title, codec_buf *b, codec_buf *md, arch_error *err)
{
    int xc = render_table_column(c, xcol), yc = render_table_column(c, ycol);
    int cols[4] = {render_table_column(c, "beat_class"), render_table_column(c, "vsl_per_beat_L"),
                   render_table_column(c, "status"), render_table_column(c, "stop_reason")};
    arch_error_clear(err);
    if (xc < 0 || yc < 0 || cols[0] < 0 || cols[1] < 0) {
        err->code = ARCH_EINVAL;
        snprintf(err->field, sizeof err->field, "%s",
                 xc < 0 ? "x" : yc < 0 ? "y" : cols[0] < 0 ? "beat_class" : "vsl_per_beat_L");
        snprintf(err->message, sizeof err->message,
                 "the table needs columns %.100s, %.100s, beat_class and vsl_per_beat_L", xcol,
                 ycol);
        return ARCH_EINVAL;
    }
    phase_axis ax = {0}, ay = {0};
    size_t *owner = NULL;
    arch_status rc = ARCH_OK;
    if (axis_collect(c, xc, &ax) || axis_collect(c, yc, &ay) ||
        !(owner = calloc(ax.n * ay.n + 1, sizeof *owner))) {
        rc = err->code = ARCH_ENOMEM;
        snprintf(err->message, sizeof err->message, "out of memory");
        goto done;
    }
    for (size_t r = 1; r < c->n_rows && rc == ARCH_OK; ++r) {
        size_t k = axis_find(&ay, render_table_cell(c, r, yc)) * ax.n +
                   axis_find(&ax, render_table_cell(c, r, xc));
        if (owner[k]) {
            rc = err->code = ARCH_EINVAL;
            snprintf(err->message, sizeof err->message,
                     "rows %zu and %zu share %.60s = %.60s, %.60s = %.60s (a third grid axis?)",
                     owner[k], r, xcol, render_table_cell(c, r, xc), ycol,
                     render_table_cell(c, r, yc));
        }
        owner[k] = r;
    }
    if (rc != ARCH_OK)
        goto done;
    if (md)
        phase_markdown(md, c, &ax, &ay, owner, xcol, ycol, cols);

    int width = PHASE_LEFT + (int)ax.n * PHASE_CELL_W + PHASE_LEGEND_W;
    int height = PHASE_TOP + (int)ay.n * PHASE_CELL_H + PHASE_BOTTOM;
    render_svg_begin(b, width, height, 12.0);
    render_svg_el_text(b, "text", title, "x=\"%d\" y=\"26\" font-size=\"15\"", PHASE_LEFT);
    for (size_t iy = 0; iy < ay.n; ++iy) {
        double y = PHASE_TOP + (double)(ay.n - 1 - iy) * PHASE_CELL_H; /* y increases upwards */
        render_svg_el_text(b, "text", ay.v[iy],
                           "x=\"%d\" y=\"%.1f\" font-size=\"13\" text-anchor=\"end\"",
                           PHASE_LEFT - 8, y + PHASE_CELL_H / 2.0 + 4.0);
        for (size_t ix = 0; ix < ax.n; ++ix) {
            double x = PHASE_LEFT + (double)ix * PHASE_CELL_W;
            size_t r = owner[iy * ax.n + ix];
            if (r)
                draw_cell(b, c, r, x, y, cols);
            else
                render_svg_el(b, "rect", NULL,
                              "x=\"%.1f\" y=\"%.1f\" width=\"%d\" height=\"%d\" fill=\"none\" "
                              "stroke=\"#bbb\"",
                              x, y, PHASE_CELL_W, PHASE_CELL_H);
        }
    }
    double ybase = PHASE_TOP + (double)ay.n * PHASE_CELL_H;
    for (size_t ix = 0; ix < ax.n; ++ix)
        render_svg_el_text(b, "text", ax.v[ix],
                           "x=\"%.1f\" y=\"%.1f\" font-size=\"13\" text-anchor=\"middle\"",
                           PHASE_LEFT + (ix + 0.5) * PHASE_CELL_W, ybase + 18.0);
    render_svg_el_text(b, "text", short_name(xcol),
                       "x=\"%.1f\" y=\"%.1f\" font-size=\"14\" text-anchor=\"middle\"",
                       PHASE_LEFT + ax.n * PHASE_CELL_W / 2.0, ybase + 44.0);
    render_svg_el_text(b, "text", short_name(ycol),
                       "x=\"18\" y=\"%.1f\" font-size=\"14\" text-anchor=\"middle\" "
                       "transform=\"rotate(-90 18 %.1f)\"",
                       PHASE_TOP + ay.n * PHASE_CELL_H / 2.0, PHASE_TOP + ay.n * PHASE_CELL_H / 2.0);
    double lx = PHASE_LEFT + ax.n * PHASE_CELL_W + 20.0;
    for (size_t k = 0; k < N_CLASS_COLOURS; ++k) {
        double ly = PHASE_TOP + 6.0 + 24.0 * (double)k;
        render_svg_el(b, "rect", NULL,
                      "x=\"%.1f\" y=\"%.1f\" width=\"16\" height=\"16\" fill=\"%s\" stroke=\"#333\"",
                      lx, ly, class_colours[k].fill);
        render_svg_el_text(b, "text", class_colours[k].name,
                           "x=\"%.1f\" y=\"%.1f\" font-size=\"12\"", lx + 22.0, ly + 12.5);
    }
    static const char *const legend[4] = {"number: vsl_per_beat (L)", "then: class; stop if not",
                                          "periodic, or status; dashed:", "status not ok"};
    double ly = PHASE_TOP + 6.0 + 24.0 * N_CLASS_COLOURS + 10.0;
    for (int k = 0; k < 4; ++k)
        render_svg_el_text(b, "text", legend[k], "x=\"%.1f\" y=\"%.1f\" font-size=\"11\"", lx,
                           ly + 15.0 * k);
    render_svg_end(b);
    if ((rc = codec_buf_status(b)) == ARCH_OK && md)
        rc = codec_buf_status(md);
    if (rc != ARCH_OK) {
        err->code = rc;
        snprintf(err->message, sizeof err->message, "the picture could not be written");
    }
done:
    free(owner);
    free(ax.v);
    free(ay.v);
    return rc;
}

