/*
 * render_table.c — reading back the CSV tables the project writes (a sweep's table.csv, a
 * chain's chain.csv) for the pictures drawn from them: the phase map (`archsim phase`, GET
 * /v1/sweeps/{id}/phase.svg) and the hysteresis plot.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render.h"

void render_table_fini(render_table *t)
{
    for (size_t k = 0; k < t->n_cells; ++k)
        free(t->cells[k]);
    free(t->cells);
    memset(t, 0, sizeof *t);
}

/* Parse one CSV field starting at *p (RFC 4180 quoting); advances *p past its separator and
 * sets *end_of_row when the field was the last of its line. NULL on ENOMEM. */
static char *csv_field(const char **p, int *end_of_row)
{
    const char *s = *p;
    size_t cap = 16, n = 0;
    char *out = malloc(cap);
    if (!out)
        return NULL;
    int quoted = *s == '"';
    if (quoted)
        ++s;
    for (;; ++s) {
        char ch = *s;
        if (ch == '\0')
            break;
        if (quoted && ch == '"') {
            if (s[1] != '"') {
                quoted = 0;
                continue;
            }
            ++s;
        } else if (!quoted && (ch == ',' || ch == '\n' || ch == '\r')) {
            break;
        }
        if (n + 2 > cap) {
            char *grown = realloc(out, cap *= 2);
            if (!grown) {
                free(out);
                return NULL;
            }
            out = grown;
        }
        out[n++] = ch;
    }
    out[n] = '\0';
    if (*s == '\r')
        ++s;
    *end_of_row = *s != ',';
    if (*s)
        ++s;
    *p = s;
    return out;
}

arch_status render_table_parse(const char *text, render_table *t, arch_error *err)
{
    size_t cap = 0, col = 0;
    memset(t, 0, sizeof *t);
    for (const char *p = text; *p;) {
        int eor = 0;
        char *v = csv_field(&p, &eor);
        if (!v)
            return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
        if (t->n_cells == cap) {
            size_t ncap = cap ? 2 * cap : 1024;
            char **grown = realloc(t->cells, ncap * sizeof *grown);
            if (!grown) {
                free(v);
                return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
            }
            t->cells = grown;
            cap = ncap;
        }
        t->cells[t->n_cells++] = v;
        ++col;
        if (!eor)
            continue;
        if (t->n_rows == 0)
            t->n_cols = col;
        if (col != t->n_cols)
            return arch_error_set(err, ARCH_EINVAL, NULL, "line %zu has %zu cells, the header %zu",
                                  t->n_rows + 1, col, t->n_cols);
        t->n_rows++;
        col = 0;
    }
    if (col != 0 || t->n_rows < 2)
        return arch_error_set(err, ARCH_EINVAL, NULL, "empty or truncated table");
    return ARCH_OK;
}

const char *render_table_cell(const render_table *t, size_t row, int col)
{
    return col < 0 ? "" : t->cells[row * t->n_cols + (size_t)col];
}

int render_table_column(const render_table *t, const char *name)
{
    for (size_t j = 0; j < t->n_cols; ++j)
        if (strcmp(t->cells[j], name) == 0)
            return (int)j;
    return -1;
}
