/*
 * cmd_phase.c — `archsim phase TABLE.csv OUT.svg`: a sweep table (cmd_sweep.c) drawn as a phase
 * map, one cell per (x, y) grid point, coloured by beat class, with vsl_per_beat printed in it.
 *
 * Defaults are the paper's Fig. 2b axes: x = params.kappa_c, y = params.M (increasing upwards).
 * The table is read by header name, so any two grid columns can be drawn (--x COL --y COL); rows
 * that share (x, y) — a sweep over a third axis — are an error, as one cell cannot show them.
 * A point whose run did not end cleanly (status other than ok) keeps its class colour but gets a
 * dashed outline and its status on the cell's third line; otherwise a stop other than `periodic`
 * goes there, because a class read from a non-periodic record (t_end, wall_budget) is
 * provisional. A point without metrics is white; a pending one (no status yet) an empty outline.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "render_svg.h"

#define PHASE_CELL_W 92
#define PHASE_CELL_H 62
#define PHASE_LEFT 96
#define PHASE_TOP 56
#define PHASE_BOTTOM 64
#define PHASE_LEGEND_W 170

static const char usage[] =
    "usage: archsim phase TABLE.csv OUT.svg [--x COLUMN] [--y COLUMN] [--title TEXT] [--markdown]\n"
    "  Draw the table.csv of `archsim sweep` as a grid of cells: x = params.kappa_c and\n"
    "  y = params.M by default, each cell coloured by beat_class with vsl_per_beat_L printed.\n"
    "  --markdown also prints the same grid as a Markdown table on stdout.\n";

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

static int axis_collect(const cli_csv *c, int col, phase_axis *ax)
{
    ax->n = 0;
    ax->v = malloc((c->n_rows ? c->n_rows : 1) * sizeof *ax->v);
    if (!ax->v)
        return -1;
    for (size_t r = 1; r < c->n_rows; ++r) {
        const char *s = cli_csv_cell(c, r, col);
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
static void cell_lines(const cli_csv *c, size_t r, const int cols[4], char *num,
                       const char *lines[3])
{
    const char *cls = cli_csv_cell(c, r, cols[0]), *vsl = cli_csv_cell(c, r, cols[1]);
    const char *status = cli_csv_cell(c, r, cols[2]), *stop = cli_csv_cell(c, r, cols[3]);
    int ok = strcmp(status, "ok") == 0 || cols[2] < 0;
    char *end;
    double v = strtod(vsl, &end);
    num[0] = '\0';
    if (vsl[0] && *end == '\0')
        snprintf(num, 32, "%.3f", v);
    lines[0] = num[0] ? num : "—";
    lines[1] = cls[0] ? cls : status;
    lines[2] = !ok && cls[0] ? status : stop[0] && strcmp(stop, "periodic") ? stop : "";
}

/* One cell: the class colour, vsl_per_beat, the class, and on a third line what makes the cell
 * provisional (a status other than ok, else a stop other than periodic). A row without a status
 * (a point still pending in a running sweep) is an empty outline. */
static void draw_cell(codec_buf *b, const cli_csv *c, size_t r, double x, double y,
                      const int cols[4])
{
    const char *cls = cli_csv_cell(c, r, cols[0]), *status = cli_csv_cell(c, r, cols[2]);
    int ok = strcmp(status, "ok") == 0;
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
static void phase_markdown(FILE *md, const cli_csv *c, const phase_axis *ax,
                           const phase_axis *ay, const size_t *owner, const char *xcol,
                           const char *ycol, const int cols[4])
{
    fprintf(md, "| %s \\ %s |", short_name(ycol), short_name(xcol));
    for (size_t ix = 0; ix < ax->n; ++ix)
        fprintf(md, " %s |", ax->v[ix]);
    fputs("\n|---|", md);
    for (size_t ix = 0; ix < ax->n; ++ix)
        fputs("---|", md);
    fputc('\n', md);
    for (size_t iy = ay->n; iy-- > 0;) {
        fprintf(md, "| **%s** |", ay->v[iy]);
        for (size_t ix = 0; ix < ax->n; ++ix) {
            size_t r = owner[iy * ax->n + ix];
            char num[32];
            const char *lines[3];
            if (!r || !cli_csv_cell(c, r, cols[2])[0]) {
                fputs(" |", md);
                continue;
            }
            cell_lines(c, r, cols, num, lines);
            fprintf(md, " %s %s%s%s%s |", lines[1], lines[0], lines[2][0] ? " (" : "", lines[2],
                    lines[2][0] ? ")" : "");
        }
        fputc('\n', md);
    }
}

static int phase_svg(codec_buf *b, FILE *md, const cli_csv *c, const char *xcol,
                     const char *ycol, const char *title)
{
    int xc = cli_csv_column(c, xcol), yc = cli_csv_column(c, ycol);
    int cols[4] = {cli_csv_column(c, "beat_class"), cli_csv_column(c, "vsl_per_beat_L"), cli_csv_column(c, "status"),
                   cli_csv_column(c, "stop_reason")};
    if (xc < 0 || yc < 0 || cols[0] < 0 || cols[1] < 0) {
        cli_message("phase: the table needs columns %s, %s, beat_class and vsl_per_beat_L", xcol,
                    ycol);
        return CLI_EXIT_USAGE;
    }
    phase_axis ax = {0}, ay = {0};
    size_t *owner = NULL;
    int rc = CLI_EXIT_OK;
    if (axis_collect(c, xc, &ax) || axis_collect(c, yc, &ay) ||
        !(owner = calloc(ax.n * ay.n + 1, sizeof *owner))) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
        goto done;
    }
    for (size_t r = 1; r < c->n_rows && rc == CLI_EXIT_OK; ++r) {
        size_t k = axis_find(&ay, cli_csv_cell(c, r, yc)) * ax.n + axis_find(&ax, cli_csv_cell(c, r, xc));
        if (owner[k]) {
            cli_message("phase: rows %zu and %zu share %s = %s, %s = %s (a third grid axis?)",
                        owner[k], r, xcol, cli_csv_cell(c, r, xc), ycol, cli_csv_cell(c, r, yc));
            rc = CLI_EXIT_USAGE;
        }
        owner[k] = r;
    }
    if (rc != CLI_EXIT_OK)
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
    if (codec_buf_status(b) != ARCH_OK) {
        cli_message("out of memory");
        rc = CLI_EXIT_INTERNAL;
    }
done:
    free(owner);
    free(ax.v);
    free(ay.v);
    return rc;
}

int cli_cmd_phase(int argc, char **argv)
{
    const char *pos[2], *xcol = "params.kappa_c", *ycol = "params.M", *value;
    const char *title = "Beat class and vsl_per_beat";
    int npos = 0, markdown = 0;
    for (int i = 1; i < argc; ++i) {
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--markdown") == 0) {
            markdown = 1;
        } else if ((m = cli_option(argc, argv, &i, "--x", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            xcol = value;
        } else if ((m = cli_option(argc, argv, &i, "--y", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            ycol = value;
        } else if ((m = cli_option(argc, argv, &i, "--title", &value)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
            title = value;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            cli_message("phase: unknown option %s\n%s", argv[i], usage);
            return CLI_EXIT_USAGE;
        } else if (npos == 2) {
            cli_message("phase: too many arguments\n%s", usage);
            return CLI_EXIT_USAGE;
        } else {
            pos[npos++] = argv[i];
        }
    }
    if (npos != 2) {
        cli_message("phase: needs TABLE.csv and OUT.svg\n%s", usage);
        return CLI_EXIT_USAGE;
    }
    char *text = NULL;
    size_t len = 0;
    int rc = cli_read_file(pos[0], &text, &len);
    if (rc != CLI_EXIT_OK)
        return rc;
    cli_csv c;
    rc = cli_csv_parse(text, pos[0], &c);
    if (rc == CLI_EXIT_INTERNAL)
        cli_message("out of memory");
    cli_output out;
    codec_buf svg;
    codec_buf_init(&svg, NULL, NULL);
    if (rc == CLI_EXIT_OK)
        rc = phase_svg(&svg, markdown ? stdout : NULL, &c, xcol, ycol, title);
    if (rc == CLI_EXIT_OK && (rc = cli_output_open(&out, pos[1])) == CLI_EXIT_OK) {
        cli_output_write(&out, svg.data ? svg.data : "", svg.len);
        rc = cli_output_commit(&out);
    }
    codec_buf_fini(&svg);
    cli_csv_fini(&c);
    free(text);
    return rc;
}
