/*
 * cli_table.c — the CLI's side of the campaign tables (campaign.h, render.h): grid axes with
 * their messages, table rows read from result files, cells written to files, tables read back.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

void cli_copy_text(char *dst, size_t cap, const char *src)
{
    snprintf(dst, cap, "%s", src ? src : "");
}

int cli_axis_parse(campaign_axis *ax, const char *spec, const char *what)
{
    arch_error err;
    arch_status st = campaign_axis_parse(ax, spec, &err);
    if (st == ARCH_OK)
        return CLI_EXIT_OK;
    cli_message("%s %s", what, err.message);
    return st == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
}

int cli_row_read(const char *path, campaign_row *row)
{
    FILE *fp = fopen(path, "rb");
    json_error_t jerr;
    json_t *root = fp ? json_loadf(fp, 0, &jerr) : NULL;
    int rc = -1;
    if (!fp) {
        cli_copy_text(row->status, sizeof row->status, "io");
        snprintf(row->error, sizeof row->error, "no result file: %s", strerror(errno));
    } else if (!root) {
        cli_copy_text(row->status, sizeof row->status, "io");
        snprintf(row->error, sizeof row->error, "unreadable result file: line %d: %s", jerr.line,
                 jerr.text);
    } else {
        campaign_row_from_json(root, row);
        rc = 0;
    }
    json_decref(root);
    if (fp)
        fclose(fp);
    return rc;
}

/* Write what a campaign writer put into a small buffer to fp. */
static void put_buf(FILE *fp, codec_buf *b)
{
    if (b->data)
        fputs(b->data, fp);
    codec_buf_fini(b);
}

void cli_csv_text(FILE *fp, const char *s)
{
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    campaign_csv_text(&b, s);
    put_buf(fp, &b);
}

void cli_row_csv(FILE *fp, const campaign_row *row)
{
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    campaign_row_csv(&b, row);
    put_buf(fp, &b);
}

int cli_table_parse(const char *text, const char *name, render_table *t)
{
    arch_error err;
    arch_status st = render_table_parse(text, t, &err);
    if (st == ARCH_OK)
        return CLI_EXIT_OK;
    cli_message("%s: %s", name, err.message);
    return st == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
}
