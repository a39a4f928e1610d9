/*
 * cli_row.c — one row of the sweep and chain tables, read back from a stored result file.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

void cli_copy_text(char *dst, size_t cap, const char *src)
{
    snprintf(dst, cap, "%s", src ? src : "");
}

void cli_row_init(cli_row *row)
{
    memset(row, 0, sizeof *row);
    row->period = row->frequency = row->vsl = row->vap = row->yaw = NAN;
    row->amplitude = row->wavenumber = row->beats = row->wall = NAN;
}

void cli_row_invalid(cli_row *row, const arch_error *err)
{
    cli_copy_text(row->status, sizeof row->status, "invalid");
    if (err->field[0] && strncmp(err->message, err->field, strlen(err->field)) != 0)
        snprintf(row->error, sizeof row->error, "%s: %s", err->field, err->message);
    else
        cli_copy_text(row->error, sizeof row->error, err->message);
}

static double member_real(const json_t *obj, const char *name)
{
    const json_t *v = json_object_get(obj, name);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

int cli_row_read(const char *path, cli_row *row)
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
        const json_t *m = json_object_get(root, "metrics");
        const json_t *e = json_object_get(root, "error");
        cli_copy_text(row->status, sizeof row->status,
                      json_string_value(json_object_get(root, "status")));
        cli_copy_text(row->stop_reason, sizeof row->stop_reason,
                      json_string_value(json_object_get(root, "stop_reason")));
        cli_copy_text(row->beat_class, sizeof row->beat_class,
                      json_string_value(json_object_get(m, "beat_class")));
        row->period = member_real(m, "period");
        row->frequency = member_real(m, "frequency");
        row->vsl = member_real(m, "vsl_per_beat");
        row->vap = member_real(m, "vap_per_beat");
        row->yaw = member_real(m, "yaw");
        row->amplitude = member_real(m, "amplitude");
        row->wavenumber = member_real(m, "wavenumber");
        row->beats = member_real(m, "beats_simulated");
        row->wall = round(1e3 * member_real(json_object_get(root, "cost"), "wall")) / 1e3;
        cli_copy_text(row->error, sizeof row->error,
                      json_string_value(json_object_get(e, "message")));
        rc = 0;
    }
    json_decref(root);
    if (fp)
        fclose(fp);
    return rc;
}

void cli_csv_text(FILE *fp, const char *s)
{
    if (!strpbrk(s, ",\"\n\r")) {
        fputs(s, fp);
        return;
    }
    fputc('"', fp);
    for (; *s; ++s) {
        if (*s == '"')
            fputc('"', fp);
        fputc(*s == '\n' || *s == '\r' ? ' ' : *s, fp);
    }
    fputc('"', fp);
}

void cli_csv_real(FILE *fp, double v)
{
    char buf[CODEC_REAL_MAX];
    if (isfinite(v)) {
        codec_format_real(v, buf);
        fputs(buf, fp);
    }
}

void cli_row_csv(FILE *fp, const cli_row *row)
{
    cli_csv_text(fp, row->stop_reason);
    fputc(',', fp);
    cli_csv_text(fp, row->beat_class);
    const double nums[] = {row->period,    row->frequency,  row->vsl,   row->vap, row->yaw,
                           row->amplitude, row->wavenumber, row->beats, row->wall};
    for (size_t k = 0; k < sizeof nums / sizeof nums[0]; ++k) {
        fputc(',', fp);
        cli_csv_real(fp, nums[k]);
    }
}
