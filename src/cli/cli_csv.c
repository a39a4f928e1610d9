/*
 * cli_csv.c — reading the CSV tables the CLI writes (sweep's table.csv, chain's chain.csv) for
 * `archsim phase` and `archsim hysteresis`.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdlib.h>
#include <string.h>

#include "cli.h"


void cli_csv_fini(cli_csv *c)
{
    for (size_t k = 0; k < c->n_cells; ++k)
        free(c->cells[k]);
    free(c->cells);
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

/* Returns CLI_EXIT_OK, CLI_EXIT_USAGE (ragged or empty table; message printed) or
 * CLI_EXIT_INTERNAL. c is always csv_fini-able. */
int cli_csv_parse(const char *text, const char *name, cli_csv *c)
{
    size_t cap = 0, col = 0;
    memset(c, 0, sizeof *c);
    for (const char *p = text; *p;) {
        int eor = 0;
        char *v = csv_field(&p, &eor);
        if (!v)
            return CLI_EXIT_INTERNAL;
        if (c->n_cells == cap) {
            size_t ncap = cap ? 2 * cap : 1024;
            char **grown = realloc(c->cells, ncap * sizeof *grown);
            if (!grown) {
                free(v);
                return CLI_EXIT_INTERNAL;
            }
            c->cells = grown;
            cap = ncap;
        }
        c->cells[c->n_cells++] = v;
        ++col;
        if (!eor)
            continue;
        if (c->n_rows == 0)
            c->n_cols = col;
        if (col != c->n_cols) {
            cli_message("%s: line %zu has %zu cells, the header %zu", name,
                        c->n_rows + 1, col, c->n_cols);
            return CLI_EXIT_USAGE;
        }
        c->n_rows++;
        col = 0;
    }
    if (col != 0 || c->n_rows < 2) {
        cli_message("%s: empty or truncated table", name);
        return CLI_EXIT_USAGE;
    }
    return CLI_EXIT_OK;
}

const char *cli_csv_cell(const cli_csv *c, size_t row, int col)
{
    return col < 0 ? "" : c->cells[row * c->n_cols + (size_t)col];
}

int cli_csv_column(const cli_csv *c, const char *name)
{
    for (size_t j = 0; j < c->n_cols; ++j)
        if (strcmp(c->cells[j], name) == 0)
            return (int)j;
    return -1;
}

