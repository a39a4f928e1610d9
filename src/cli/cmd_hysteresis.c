/*
 * cmd_hysteresis.c — `archsim hysteresis`: the up and down branches of continuation paths
 * (`archsim chain` tables) drawn apart, and where they coexist (docs/hysteresis.md).
 *
 *   archsim hysteresis OUT.svg CHAIN.csv[=LABEL] ... [--x COL] [--y COL] [--title TEXT]
 *                      [--markdown] [--period-gap F]
 *
 * Each table is one path through parameter space (a chain.csv of `archsim chain`): its up
 * branch is the steps up to the first largest value of the x column, its down branch that step
 * and the ones after it. A step that did not end ok is not drawn (the markdown names it). At an
 * x that both branches visit, the two beats are counted as two coexisting beats when their
 * periods differ by more than the fraction F (--period-gap, default 0.1) of the smaller: a
 * limit cycle reached from two sides is one beat up to the integration tolerance (periods equal
 * to 10^-3 here), two branches of a fold differ by a factor (docs/hysteresis.md).
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define HYST_MAX_TABLES 16

static const char usage[] =
    "usage: archsim hysteresis OUT.svg CHAIN.csv[=LABEL] ... [--x COL] [--y COL]\n"
    "                          [--title TEXT] [--markdown] [--period-gap F]\n"
    "  Draw the chain.csv tables of `archsim chain` (one continuation path each): y (default\n"
    "  vsl_per_beat_L) against x (default params.kappa_c), the up branch (steps up to the\n"
    "  largest x) solid, the down branch dashed. --markdown prints, per table and x visited\n"
    "  both ways, the two beats (y, period, wavenumber) and whether they are two beats: periods\n"
    "  more than F apart (default 0.1).\n";

typedef struct {
    const char *path, *label;
    render_table csv;
    render_hyst_point *pts; /* [n_rows - 1], ok rows only in up/down */
    size_t n_up, n_down;
    render_hyst_point *up, *down;
    size_t turn; /* row (1-based) of the largest x */
} hyst_table;

static double num(const char *s)
{
    double v;
    return campaign_parse_real(s, &v) == 0 ? v : NAN;
}

static int table_load(hyst_table *t, const char *xcol, const char *ycol)
{
    char *text = NULL;
    size_t len = 0;
    int rc = cli_read_file(t->path, &text, &len);
    if (rc != CLI_EXIT_OK)
        return rc;
    rc = cli_table_parse(text, t->path, &t->csv);
    free(text);
    if (rc != CLI_EXIT_OK)
        return rc;
    int xc = render_table_column(&t->csv, xcol), yc = render_table_column(&t->csv, ycol);
    int sc = render_table_column(&t->csv, "status");
    if (xc < 0 || yc < 0 || sc < 0) {
        cli_message("hysteresis: %s has no column %s", t->path,
                    xc < 0 ? xcol : yc < 0 ? ycol : "status");
        return CLI_EXIT_USAGE;
    }
    size_t n = t->csv.n_rows - 1;
    t->up = calloc(n, sizeof *t->up);
    t->down = calloc(n, sizeof *t->down);
    if (!t->up || !t->down) {
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    t->turn = 1;
    for (size_t r = 1; r <= n; ++r)
        if (num(render_table_cell(&t->csv, r, xc)) > num(render_table_cell(&t->csv, t->turn, xc)))
            t->turn = r;
    for (size_t r = 1; r <= n; ++r) {
        double x = num(render_table_cell(&t->csv, r, xc)), y = num(render_table_cell(&t->csv, r, yc));
        if (arch_status_named(render_table_cell(&t->csv, r, sc)) != ARCH_OK || !isfinite(x) ||
            !isfinite(y))
            continue;
        if (r <= t->turn)
            t->up[t->n_up++] = (render_hyst_point){x, y};
        if (r >= t->turn)
            t->down[t->n_down++] = (render_hyst_point){x, y};
    }
    return CLI_EXIT_OK;
}

/* Row (1-based) of x on the up (down = 0) or down branch, 0 if none. */
static size_t branch_row(const hyst_table *t, int xc, double x, int down)
{
    size_t lo = down ? t->turn : 1, hi = down ? t->csv.n_rows - 1 : t->turn;
    for (size_t r = lo; r <= hi; ++r)
        if (fabs(num(render_table_cell(&t->csv, r, xc)) - x) < 1e-9 * fmax(1.0, fabs(x)))
            return r;
    return 0;
}

static void beat_cell(FILE *md, const hyst_table *t, size_t r, const char *ycol)
{
    const render_table *c = &t->csv;
    const char *status = render_table_cell(c, r, render_table_column(c, "status"));
    if (arch_status_named(status) != ARCH_OK) {
        fprintf(md, " %s |", status[0] ? status : "—");
        return;
    }
    double y = num(render_table_cell(c, r, render_table_column(c, ycol)));
    double T = num(render_table_cell(c, r, render_table_column(c, "period_tau_d")));
    double k = num(render_table_cell(c, r, render_table_column(c, "wavenumber_per_L")));
    const char *stop = render_table_cell(c, r, render_table_column(c, "stop_reason"));
    int periodic = strcmp(stop, arch_stop_reason_name(ARCH_STOP_PERIODIC)) == 0;
    if (isfinite(T))
        fprintf(md, " %.4g (T %.3g, k %.3g%s%s) |", y, T, k, periodic ? "" : ", ",
                periodic ? "" : stop);
    else
        fprintf(md, " %.4g (no complete beat, %s) |", y, stop);
}

static void table_markdown(FILE *md, const hyst_table *t, const char *xcol, const char *ycol,
                           double gap)
{
    const render_table *c = &t->csv;
    int xc = render_table_column(c, xcol), tc = render_table_column(c, "period_tau_d");
    fprintf(md, "\n%s (%s):\n\n| %s | up: %s (period, wavenumber) | down | beats |\n|---|---|---|---|\n",
            t->label, t->path, xcol, ycol);
    size_t both = 0, two = 0;
    for (size_t r = 1; r <= t->turn; ++r) {
        double x = num(render_table_cell(c, r, xc));
        size_t d = branch_row(t, xc, x, 1);
        fprintf(md, "| %s |", render_table_cell(c, r, xc));
        beat_cell(md, t, r, ycol);
        if (d && d != r) {
            beat_cell(md, t, d, ycol);
            double tu = num(render_table_cell(c, r, tc)), td = num(render_table_cell(c, d, tc));
            int ok = isfinite(tu) && isfinite(td);
            double rel = ok ? fabs(tu - td) / fmin(tu, td) : NAN;
            ++both;
            two += ok && rel > gap;
            if (ok && rel > gap)
                fprintf(md, " **two** (period ratio %.2f) |\n", fmax(tu, td) / fmin(tu, td));
            else
                fprintf(md, " %s |\n", ok ? "one" : "—");
        } else {
            fputs(d == r ? " (turning step) | |\n" : " — | |\n", md);
        }
    }
    fprintf(md, "\n%zu values visited both ways, %zu with two coexisting beats.\n", both, two);
}

int cli_cmd_hysteresis(int argc, char **argv)
{
    const char *out_path = NULL, *xcol = "params.kappa_c", *ycol = "vsl_per_beat_L";
    const char *title = "Continuation: up and down branches", *value;
    double gap = 0.1;
    int markdown = 0, rc = CLI_EXIT_OK;
    hyst_table t[HYST_MAX_TABLES];
    char *labels[HYST_MAX_TABLES];
    size_t n = 0;
    memset(t, 0, sizeof t);
    memset(labels, 0, sizeof labels);
    for (int i = 1; i < argc && rc == CLI_EXIT_OK; ++i) {
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage, stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--markdown") == 0) {
            markdown = 1;
        } else if ((m = cli_option(argc, argv, &i, "--x", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            xcol = value;
        } else if ((m = cli_option(argc, argv, &i, "--y", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            ycol = value;
        } else if ((m = cli_option(argc, argv, &i, "--title", &value)) != 0) {
            rc = m < 0 ? CLI_EXIT_USAGE : rc;
            title = value;
        } else if ((m = cli_option(argc, argv, &i, "--period-gap", &value)) != 0) {
            if (m < 0 || campaign_parse_real(value, &gap) || gap <= 0) {
                cli_message("hysteresis: --period-gap takes a fraction > 0");
                rc = CLI_EXIT_USAGE;
            }
        } else if (argv[i][0] == '-' && argv[i][1]) {
            cli_message("hysteresis: unknown option %s\n%s", argv[i], usage);
            rc = CLI_EXIT_USAGE;
        } else if (!out_path) {
            out_path = argv[i];
        } else if (n == HYST_MAX_TABLES) {
            cli_message("hysteresis: at most %d tables", HYST_MAX_TABLES);
            rc = CLI_EXIT_USAGE;
        } else {
            labels[n] = strdup(argv[i]);
            if (!labels[n]) {
                rc = CLI_EXIT_INTERNAL;
                break;
            }
            char *eq = strchr(labels[n], '=');
            if (eq)
                *eq = '\0';
            t[n].path = labels[n];
            t[n].label = eq ? eq + 1 : labels[n];
            ++n;
        }
    }
    if (rc == CLI_EXIT_OK && (!out_path || n == 0)) {
        cli_message("hysteresis: needs OUT.svg and at least one chain table\n%s", usage);
        rc = CLI_EXIT_USAGE;
    }
    for (size_t k = 0; k < n && rc == CLI_EXIT_OK; ++k)
        rc = table_load(&t[k], xcol, ycol);
    render_hyst_series s[HYST_MAX_TABLES];
    for (size_t k = 0; k < n; ++k)
        s[k] = (render_hyst_series){t[k].label, t[k].up, t[k].n_up, t[k].down, t[k].n_down};
    cli_output out;
    codec_buf svg;
    codec_buf_init(&svg, NULL, NULL);
    if (rc == CLI_EXIT_OK) {
        char xlabel[160];
        arch_error err;
        arch_error_clear(&err);
        snprintf(xlabel, sizeof xlabel, "%s (up: solid, filled; down: dashed, open)", xcol);
        arch_status st = render_hysteresis_svg(s, n, title, xlabel, ycol, &svg, &err);
        if (st == ARCH_EINVAL) {
            cli_message("hysteresis: nothing to draw (no step ended ok)");
            rc = CLI_EXIT_FAILURE;
        } else if (st != ARCH_OK) {
            cli_message("out of memory");
            rc = CLI_EXIT_INTERNAL;
        } else if ((rc = cli_output_open(&out, out_path)) == CLI_EXIT_OK) {
            cli_output_write(&out, svg.data ? svg.data : "", svg.len);
            rc = cli_output_commit(&out);
        }
    }
    codec_buf_fini(&svg);
    for (size_t k = 0; k < n && rc == CLI_EXIT_OK && markdown; ++k)
        table_markdown(stdout, &t[k], xcol, ycol, gap);
    for (size_t k = 0; k < n; ++k) {
        render_table_fini(&t[k].csv);
        free(t[k].up);
        free(t[k].down);
        free(labels[k]);
    }
    return rc;
}
