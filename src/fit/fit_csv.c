/*
 * fit_csv.c — the two input tables of a fit (fit.h): a mean |kappa| profile and tracked shapes.
 *
 * DESIGN. Both tables are plain numbers, so the reader is a line splitter, not a general CSV
 * parser: no quoting, a comma between cells, \n or \r\n at the end of a line, blank lines only
 * at the end. Every refusal names the 1-based line and the column, because the user has to find
 * the bad cell in a file exported by tracking software.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit.h"

/* A cursor over the lines of a text. */
typedef struct {
    const char *p, *end;
    size_t line; /* 1-based number of the line last returned */
} lines;

/* The next line [*b, *e) without its line end; 0 at the end of the text. */
static int next_line(lines *ls, const char **b, const char **e)
{
    if (ls->p >= ls->end)
        return 0;
    const char *nl = memchr(ls->p, '\n', (size_t)(ls->end - ls->p));
    const char *stop = nl ? nl : ls->end;
    *b = ls->p;
    *e = stop > ls->p && stop[-1] == '\r' ? stop - 1 : stop;
    ls->p = nl ? nl + 1 : ls->end;
    ls->line++;
    return 1;
}

static int blank(const char *b, const char *e)
{
    for (; b < e; ++b)
        if (*b != ' ' && *b != '\t')
            return 0;
    return 1;
}

/* Split [b, e) at commas into at most cap cells (trimmed of blanks). Returns the number of
 * cells, or cap + 1 when there are more. */
static size_t split(const char *b, const char *e, const char **cb, const char **ce, size_t cap)
{
    size_t n = 0;
    for (;;) {
        const char *c = memchr(b, ',', (size_t)(e - b));
        const char *stop = c ? c : e;
        if (n == cap)
            return cap + 1;
        const char *x = b, *y = stop;
        while (x < y && (*x == ' ' || *x == '\t'))
            ++x;
        while (y > x && (y[-1] == ' ' || y[-1] == '\t'))
            --y;
        cb[n] = x;
        ce[n] = y;
        ++n;
        if (!c)
            return n;
        b = c + 1;
    }
}

/* A finite number filling the whole cell: 0 and *out, or -1. */
static int cell_real(const char *b, const char *e, double *out)
{
    char buf[64];
    size_t n = (size_t)(e - b);
    if (n == 0 || n >= sizeof buf)
        return -1;
    memcpy(buf, b, n);
    buf[n] = '\0';
    char *end = NULL;
    errno = 0;
    double v = strtod(buf, &end);
    if (end != buf + n || errno == ERANGE || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

/* A cell quoted for a message: at most 24 printable ASCII characters. */
static void cell_text(const char *b, const char *e, char out[32])
{
    size_t k = 0;
    for (; b < e && k < 24; ++b)
        out[k++] = (*b >= 0x20 && *b < 0x7f) ? *b : '?';
    if (b < e) {
        out[k++] = '.';
        out[k++] = '.';
        out[k++] = '.';
    }
    out[k] = '\0';
}

/* The header line: must equal want (cells trimmed). */
static arch_status read_header(lines *ls, const char *want, const char *kind, arch_error *err)
{
    const char *b, *e;
    if (!next_line(ls, &b, &e) || blank(b, e))
        return arch_error_set(err, ARCH_EINVAL, "header",
                              "line 1: the %s table is empty; its first line "
                              "must be the header %s",
                              kind, want);
    /* The cells trimmed and joined again; compared whole with want. */
    const char *cb[8], *ce[8];
    size_t n = split(b, e, cb, ce, 8);
    char joined[256], got[256];
    size_t k = 0, g = 0;
    int fits = n <= 8;
    for (size_t i = 0; i < n && i < 8; ++i) {
        size_t len = (size_t)(ce[i] - cb[i]);
        if (k + len + 2 > sizeof joined) {
            fits = 0;
            break;
        }
        if (i)
            joined[k++] = ',';
        memcpy(joined + k, cb[i], len);
        k += len;
    }
    joined[k] = '\0';
    for (size_t i = 0; i < n && i < 8 && g + 34 < sizeof got; ++i) {
        char t[32];
        cell_text(cb[i], ce[i], t);
        g += (size_t)snprintf(got + g, sizeof got - g, "%s%s", i ? "," : "", t);
    }
    int same = fits && strcmp(joined, want) == 0;
    if (same)
        return ARCH_OK;
    if (strstr(got, "_L") && strcmp(kind, "profile") == 0)
        return arch_error_set(
            err, ARCH_EINVAL, "units",
            "line 1: header '%s' is in flagellum lengths (a simulation's curvature.csv); "
            "a tracked profile is in um: the header must be %s",
            got, want);
    return arch_error_set(err, ARCH_EINVAL, "header",
                          "line 1: header '%s'; the %s table's header must be %s", got, kind, want);
}

/* Growable arrays of doubles (and frames). */
typedef struct {
    double *v;
    size_t n, cap;
} reals;

static int reals_push(reals *r, double x)
{
    if (r->n == r->cap) {
        size_t cap = r->cap ? 2 * r->cap : 256;
        double *v = realloc(r->v, cap * sizeof *v);
        if (!v)
            return -1;
        r->v = v;
        r->cap = cap;
    }
    r->v[r->n++] = x;
    return 0;
}

void fit_profile_init(fit_profile *p)
{
    memset(p, 0, sizeof *p);
}

void fit_profile_fini(fit_profile *p)
{
    if (!p)
        return;
    free(p->s_um);
    free(p->kappa_per_um);
    memset(p, 0, sizeof *p);
}

/* Read a data row of ncol numbers into v. ARCH_OK, ARCH_EINVAL (message names line and column),
 * or 1 for a blank line. */
static int read_row(lines *ls, const char *b, const char *e, const char *const *cols, size_t ncol,
                    double *v, arch_error *err)
{
    const char *cb[8], *ce[8];
    size_t n = split(b, e, cb, ce, ncol);
    if (n != ncol) {
        arch_error_set(err, ARCH_EINVAL, cols[n < ncol ? n : ncol - 1],
                       "line %zu: %s cells; every row needs %zu (%s)", ls->line,
                       n > ncol ? "more than the header's" : "fewer than the header's", ncol,
                       ncol == 2 ? FIT_PROFILE_HEADER : FIT_SHAPES_HEADER);
        return ARCH_EINVAL;
    }
    for (size_t i = 0; i < ncol; ++i) {
        if (cell_real(cb[i], ce[i], &v[i]) != 0) {
            char t[32];
            cell_text(cb[i], ce[i], t);
            arch_error_set(err, ARCH_EINVAL, cols[i],
                           "line %zu: %s must be a finite number (got '%s')", ls->line, cols[i], t);
            return ARCH_EINVAL;
        }
    }
    return ARCH_OK;
}

/* After a blank line only blank lines may follow. */
static arch_status rest_blank(lines *ls, const char *field, arch_error *err)
{
    const char *b, *e;
    size_t blank_line = ls->line;
    while (next_line(ls, &b, &e))
        if (!blank(b, e))
            return arch_error_set(err, ARCH_EINVAL, field,
                                  "line %zu: a blank line (line %zu) inside the "
                                  "table; blank lines are allowed only at the end",
                                  ls->line, blank_line);
    return ARCH_OK;
}

arch_status fit_profile_parse_csv(const char *text, size_t len, fit_profile *p, arch_error *err)
{
    static const char *const cols[2] = {"s_um", "mean_abs_kappa_per_um"};
    fit_profile_init(p);
    if (!text)
        return arch_error_set(err, ARCH_EINVAL, "header", "line 1: no profile table");
    lines ls = {.p = text, .end = text + len, .line = 0};
    arch_status rc = read_header(&ls, FIT_PROFILE_HEADER, "profile", err);
    reals s = {0}, k = {0};
    const char *b, *e;
    while (rc == ARCH_OK && next_line(&ls, &b, &e)) {
        if (blank(b, e)) {
            rc = rest_blank(&ls, cols[0], err);
            break;
        }
        if (s.n >= FIT_MAX_ROWS) {
            rc = arch_error_set(err, ARCH_EINVAL, cols[0], "line %zu: more than %d rows", ls.line,
                                FIT_MAX_ROWS);
            break;
        }
        double v[2];
        rc = read_row(&ls, b, e, cols, 2, v, err);
        if (rc != ARCH_OK)
            break;
        if (v[0] < 0.0)
            rc = arch_error_set(err, ARCH_EINVAL, cols[0], "line %zu: s_um must be >= 0 (got %g)",
                                ls.line, v[0]);
        else if (s.n > 0 && !(v[0] > s.v[s.n - 1]))
            rc = arch_error_set(err, ARCH_EINVAL, cols[0],
                                "line %zu: s_um must increase from row to row (got %g after %g)",
                                ls.line, v[0], s.v[s.n - 1]);
        else if (v[1] < 0.0)
            rc = arch_error_set(
                err, ARCH_EINVAL, cols[1],
                "line %zu: mean_abs_kappa_per_um is a mean of |kappa| and must be >= 0 "
                "(got %g)",
                ls.line, v[1]);
        else if (reals_push(&s, v[0]) || reals_push(&k, v[1]))
            rc = arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    }
    if (rc == ARCH_OK && s.n < FIT_MIN_POINTS)
        rc = arch_error_set(err, ARCH_EINVAL, cols[0],
                            "line %zu: the profile has %zu rows; it needs at "
                            "least %d",
                            ls.line, s.n, FIT_MIN_POINTS);
    if (rc != ARCH_OK) {
        free(s.v);
        free(k.v);
        return rc;
    }
    p->n = s.n;
    p->s_um = s.v;
    p->kappa_per_um = k.v;
    return ARCH_OK;
}

void fit_shapes_init(fit_shapes *sh)
{
    memset(sh, 0, sizeof *sh);
}

void fit_shapes_fini(fit_shapes *sh)
{
    if (!sh)
        return;
    free(sh->start);
    free(sh->frame_id);
    free(sh->x_um);
    free(sh->y_um);
    memset(sh, 0, sizeof *sh);
}

/* An integral value of a cell already read as a number. */
static int integral(double v, double lo)
{
    return v >= lo && v <= 1e15 && floor(v) == v;
}

arch_status fit_shapes_parse_csv(const char *text, size_t len, fit_shapes *sh, arch_error *err)
{
    static const char *const cols[4] = {"frame", "point", "x_um", "y_um"};
    fit_shapes_init(sh);
    if (!text)
        return arch_error_set(err, ARCH_EINVAL, "header", "line 1: no shapes table");
    lines ls = {.p = text, .end = text + len, .line = 0};
    arch_status rc = read_header(&ls, FIT_SHAPES_HEADER, "shapes", err);
    reals x = {0}, y = {0}, starts = {0}, ids = {0};
    long cur = -1;
    double last_point = -1.0;
    size_t frame_line = 0;
    const char *b, *e;
    while (rc == ARCH_OK && next_line(&ls, &b, &e)) {
        if (blank(b, e)) {
            rc = rest_blank(&ls, cols[0], err);
            break;
        }
        if (x.n >= FIT_MAX_ROWS) {
            rc = arch_error_set(err, ARCH_EINVAL, cols[0], "line %zu: more than %d rows", ls.line,
                                FIT_MAX_ROWS);
            break;
        }
        double v[4];
        rc = read_row(&ls, b, e, cols, 4, v, err);
        if (rc != ARCH_OK)
            break;
        if (!integral(v[0], 0.0)) {
            rc = arch_error_set(err, ARCH_EINVAL, cols[0],
                                "line %zu: frame must be an integer >= 0 (got %g)", ls.line, v[0]);
            break;
        }
        if (!integral(v[1], 0.0)) {
            rc = arch_error_set(err, ARCH_EINVAL, cols[1],
                                "line %zu: point must be an integer >= 0 (got %g)", ls.line, v[1]);
            break;
        }
        long f = (long)v[0];
        if (f != cur) {
            if (f < cur) {
                rc = arch_error_set(err, ARCH_EINVAL, cols[0],
                                    "line %zu: frames must be in increasing "
                                    "order (frame %ld after frame %ld)",
                                    ls.line, f, cur);
                break;
            }
            if (cur >= 0 && x.n - (size_t)starts.v[starts.n - 1] < FIT_MIN_POINTS) {
                rc = arch_error_set(err, ARCH_EINVAL, cols[1],
                                    "line %zu: frame %ld has %zu points; a frame "
                                    "needs at least %d",
                                    frame_line, cur, x.n - (size_t)starts.v[starts.n - 1],
                                    FIT_MIN_POINTS);
                break;
            }
            if (reals_push(&starts, (double)x.n) || reals_push(&ids, (double)f)) {
                rc = arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
                break;
            }
            cur = f;
            last_point = -1.0;
            frame_line = ls.line;
        }
        if (v[1] != last_point + 1.0) {
            rc = arch_error_set(err, ARCH_EINVAL, cols[1],
                                "line %zu: point %g of frame %ld; points of a "
                                "frame must be numbered 0, 1, 2, ... in order (expected %g)",
                                ls.line, v[1], f, last_point + 1.0);
            break;
        }
        if (last_point >= 0.0 && v[2] == x.v[x.n - 1] && v[3] == y.v[y.n - 1]) {
            rc = arch_error_set(err, ARCH_EINVAL, cols[2],
                                "line %zu: point %g of frame %ld repeats the "
                                "previous point (a zero-length step has no tangent)",
                                ls.line, v[1], f);
            break;
        }
        last_point = v[1];
        if (reals_push(&x, v[2]) || reals_push(&y, v[3]))
            rc = arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    }
    if (rc == ARCH_OK && starts.n == 0)
        rc = arch_error_set(err, ARCH_EINVAL, cols[0], "line %zu: the shapes table has no rows",
                            ls.line);
    if (rc == ARCH_OK && x.n - (size_t)starts.v[starts.n - 1] < FIT_MIN_POINTS)
        rc = arch_error_set(err, ARCH_EINVAL, cols[1],
                            "line %zu: frame %ld has %zu points; a frame needs "
                            "at least %d",
                            frame_line, cur, x.n - (size_t)starts.v[starts.n - 1], FIT_MIN_POINTS);
    if (rc == ARCH_OK) {
        sh->start = malloc((starts.n + 1) * sizeof *sh->start);
        sh->frame_id = malloc(starts.n * sizeof *sh->frame_id);
        if (!sh->start || !sh->frame_id)
            rc = arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    }
    if (rc != ARCH_OK) {
        fit_shapes_fini(sh);
        free(x.v);
        free(y.v);
        free(starts.v);
        free(ids.v);
        return rc;
    }
    for (size_t f = 0; f < starts.n; ++f) {
        sh->start[f] = (size_t)starts.v[f];
        sh->frame_id[f] = (long)ids.v[f];
    }
    sh->start[starts.n] = x.n;
    sh->n_frames = starts.n;
    sh->n_points = x.n;
    sh->x_um = x.v;
    sh->y_um = y.v;
    free(starts.v);
    free(ids.v);
    return ARCH_OK;
}
