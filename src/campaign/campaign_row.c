/*
 * campaign_row.c — one row of the sweep and chain tables, read from a result as JSON (the
 * metrics and metrics.casa members, named in the table as in metrics.csv), the sweep
 * table's lines, and a continuation step's record.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"
#include "store_codec.h"

static void copy_text(char *dst, size_t cap, const char *src)
{
    snprintf(dst, cap, "%s", src ? src : "");
}

void campaign_row_init(campaign_row *row)
{
    memset(row, 0, sizeof *row);
    row->period = row->frequency = row->vsl = row->vap = row->yaw = NAN;
    row->amplitude = row->wavenumber = row->beats = row->wall = NAN;
    row->vcl = row->casa_vap = row->casa_vsl = row->lin = row->str = row->wob = NAN;
    row->alh = row->bcf = row->beat_frequency_hz = row->vcl_um_s = row->vap_um_s = NAN;
    row->vsl_um_s = row->alh_um = row->bcf_hz = NAN;
}

void campaign_step_init(campaign_step *s)
{
    memset(s, 0, sizeof *s);
    campaign_row_init(&s->row);
    s->period_change = NAN;
}

void campaign_row_invalid(campaign_row *row, const arch_error *err)
{
    copy_text(row->status, sizeof row->status, "invalid");
    if (err->field[0] && strncmp(err->message, err->field, strlen(err->field)) != 0)
        snprintf(row->error, sizeof row->error, "%s: %s", err->field, err->message);
    else
        copy_text(row->error, sizeof row->error, err->message);
}

static double member_real(const json_t *obj, const char *name)
{
    const json_t *v = json_object_get(obj, name);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

void campaign_row_from_json(const json_t *root, campaign_row *row)
{
    const json_t *m = json_object_get(root, "metrics");
    const json_t *e = json_object_get(root, "error");
    copy_text(row->status, sizeof row->status, json_string_value(json_object_get(root, "status")));
    copy_text(row->stop_reason, sizeof row->stop_reason,
              json_string_value(json_object_get(root, "stop_reason")));
    copy_text(row->beat_class, sizeof row->beat_class,
              json_string_value(json_object_get(m, "beat_class")));
    row->period = member_real(m, "period");
    row->frequency = member_real(m, "frequency");
    row->vsl = member_real(m, "vsl_per_beat");
    row->vap = member_real(m, "vap_per_beat");
    row->yaw = member_real(m, "yaw");
    row->amplitude = member_real(m, "amplitude");
    row->wavenumber = member_real(m, "wavenumber");
    row->beats = member_real(m, "beats_simulated");
    const json_t *c = json_object_get(m, "casa");
    row->vcl = member_real(c, "vcl");
    row->casa_vap = member_real(c, "vap");
    row->casa_vsl = member_real(c, "vsl");
    row->lin = member_real(c, "lin");
    row->str = member_real(c, "str");
    row->wob = member_real(c, "wob");
    row->alh = member_real(c, "alh");
    row->bcf = member_real(c, "bcf");
    row->beat_frequency_hz = member_real(c, "beat_frequency_hz");
    row->vcl_um_s = member_real(c, "vcl_um_s");
    row->vap_um_s = member_real(c, "vap_um_s");
    row->vsl_um_s = member_real(c, "vsl_um_s");
    row->alh_um = member_real(c, "alh_um");
    row->bcf_hz = member_real(c, "bcf_hz");
    copy_text(row->motility, sizeof row->motility,
              json_string_value(json_object_get(c, "motility")));
    row->wall = round(1e3 * member_real(json_object_get(root, "cost"), "wall")) / 1e3;
    copy_text(row->error, sizeof row->error, json_string_value(json_object_get(e, "message")));
}

arch_status campaign_row_from_store(const store_result *r, campaign_row *row)
{
    campaign_row_init(row);
    arch_scene sc;
    arch_result res;
    arch_error err;
    arch_error_clear(&err);
    arch_status rc = store_result_decode(r, &sc, &res, &err);
    if (rc != ARCH_OK) {
        copy_text(row->status, sizeof row->status, "unreadable");
        snprintf(row->error, sizeof row->error, "%s: %s", err.field, err.message);
        return rc;
    }
    json_t *j = codec_result_summary_json(&sc, &res);
    campaign_row_from_json(j, row);
    rc = j ? ARCH_OK : ARCH_ENOMEM;
    json_decref(j);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return rc;
}

void campaign_csv_text(codec_buf *b, const char *s)
{
    if (!strpbrk(s, ",\"\n\r")) {
        codec_buf_puts(b, s);
        return;
    }
    codec_buf_putc(b, '"');
    for (; *s; ++s) {
        if (*s == '"')
            codec_buf_putc(b, '"');
        codec_buf_putc(b, *s == '\n' || *s == '\r' ? ' ' : *s);
    }
    codec_buf_putc(b, '"');
}

void campaign_csv_real(codec_buf *b, double v)
{
    char buf[CODEC_REAL_MAX];
    if (isfinite(v)) {
        size_t n = codec_format_real(v, buf);
        codec_buf_put(b, buf, n);
    }
}

void campaign_row_csv(codec_buf *b, const campaign_row *row)
{
    campaign_csv_text(b, row->stop_reason);
    codec_buf_putc(b, ',');
    campaign_csv_text(b, row->beat_class);
    const double nums[] = {row->period,   row->frequency, row->vsl,        row->vap,
                           row->yaw,      row->amplitude, row->wavenumber, row->beats,
                           row->vcl,      row->casa_vap,  row->casa_vsl,   row->lin,
                           row->str,      row->wob,       row->alh,        row->bcf,
                           row->beat_frequency_hz, row->vcl_um_s, row->vap_um_s,
                           row->vsl_um_s, row->alh_um,    row->bcf_hz};
    for (size_t k = 0; k < sizeof nums / sizeof nums[0]; ++k) {
        codec_buf_putc(b, ',');
        campaign_csv_real(b, nums[k]);
    }
    codec_buf_putc(b, ',');
    campaign_csv_text(b, row->motility);
    codec_buf_putc(b, ',');
    campaign_csv_real(b, row->wall);
}

void campaign_table_head(codec_buf *b, const char *const *paths, const size_t *lens, size_t n)
{
    for (size_t a = 0; a < n; ++a) {
        char name[160];
        snprintf(name, sizeof name, "%.*s", (int)lens[a], paths[a]);
        campaign_csv_text(b, name);
        codec_buf_putc(b, ',');
    }
    codec_buf_puts(b, CAMPAIGN_ROW_HEADER ",status,key,error\n");
}

void campaign_table_line(codec_buf *b, const char *const *values, size_t n,
                         const campaign_row *row, const char *status, const char *key)
{
    for (size_t a = 0; a < n; ++a) {
        campaign_csv_text(b, values[a] ? values[a] : "");
        codec_buf_putc(b, ',');
    }
    campaign_row_csv(b, row);
    codec_buf_putc(b, ',');
    campaign_csv_text(b, status);
    codec_buf_putc(b, ',');
    campaign_csv_text(b, key);
    codec_buf_putc(b, ',');
    campaign_csv_text(b, row->error);
    codec_buf_putc(b, '\n');
}
