/*
 * render_csv.c — the sampled waveform and the metrics as CSV text (render.h, "Tables"; every
 * column in docs/metrics.md, "Pictures and tables").
 *
 * DESIGN. Tidy tables that pandas.read_csv and MATLAB readtable open without options: one header
 * row of plain identifiers whose suffix names the unit (t_tau_d, s_L, kappa_per_L), commas, '\n'
 * line ends, numbers in %.10g, an empty cell where a value is not defined (both tools read it
 * as NaN), text values (class, stop reason) as bare lower-case words. The waveform table, the
 * only large one, is written row by row by a cursor so that a reader can pull it in chunks.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "render.h"

/* A number or an empty cell, followed by sep. */
static void cell(codec_buf *b, double v, char sep)
{
    if (isfinite(v))
        codec_buf_printf(b, "%.10g%c", v, sep);
    else
        codec_buf_putc(b, sep);
}

static int waveform_ok(const arch_samples *s)
{
    return s && s->n >= 1 && s->Q >= 2 && s->t && s->theta && s->kappa && s->x && s->y;
}

arch_status render_csv_waveform_begin(render_csv_cursor *c, const arch_samples *s,
                                      arch_error *err)
{
    memset(c, 0, sizeof *c);
    if (!waveform_ok(s))
        return arch_error_set(err, ARCH_EINVAL, NULL, "no samples to export");
    c->s = s;
    return ARCH_OK;
}

/* Joint j of sample i (0-based, s = j/Q): theta is the mean of the two adjacent segments (one at
 * the ends); kappa and m follow model.md 0 D10 (v(0) := v_2, v(1) := 0). */
static void waveform_row(codec_buf *b, const arch_samples *s, size_t i, size_t j)
{
    const size_t Q = s->Q, np = Q + 1;
    const double *th = s->theta + i * Q, *kr = s->kappa + i * (Q - 1);
    const double *mr = s->m ? s->m + i * (Q - 1) : NULL;
    double theta = j == 0 ? th[0] : j == Q ? th[Q - 1] : 0.5 * (th[j - 1] + th[j]);
    double kap = arch_an_profile(kr, Q, (double)j);
    double mm = mr ? arch_an_profile(mr, Q, (double)j) : NAN;
    codec_buf_printf(b, "%.10g,%.10g,%.10g,%.10g,", s->t[i], (double)j / (double)Q,
                     s->x[i * np + j], s->y[i * np + j]);
    cell(b, theta, ',');
    cell(b, kap, ',');
    cell(b, mm, '\n');
}

int render_csv_waveform_next(render_csv_cursor *c, codec_buf *out, size_t bytes)
{
    const arch_samples *s = c->s;
    size_t written = 0;
    if (!c->started) {
        codec_buf_puts(out, RENDER_WAVEFORM_CSV_HEADER);
        written += strlen(RENDER_WAVEFORM_CSV_HEADER);
        c->started = 1;
    }
    while (s && c->i < s->n && written < bytes && codec_buf_status(out) == ARCH_OK) {
        size_t len0 = out->len;
        waveform_row(out, s, c->i, c->j);
        /* With a sink the buffer may have been flushed: count at least one byte per row. */
        written += out->len > len0 ? out->len - len0 : 1;
        if (++c->j > s->Q) {
            c->j = 0;
            ++c->i;
        }
    }
    if (codec_buf_status(out) != ARCH_OK)
        return -1;
    return s && c->i < s->n ? 1 : 0;
}

arch_status render_csv_waveform(const arch_samples *s, codec_buf *out, arch_error *err)
{
    if (!out)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no samples to export");
    render_csv_cursor c;
    arch_status rc = render_csv_waveform_begin(&c, s, err);
    if (rc != ARCH_OK)
        return rc;
    int more;
    while ((more = render_csv_waveform_next(&c, out, CODEC_BUF_FLUSH)) > 0)
        ;
    if (more < 0)
        return arch_error_set(err, codec_buf_status(out), NULL, "could not write the waveform CSV");
    return ARCH_OK;
}

arch_status render_csv_curvature(const arch_metrics *m, codec_buf *out, arch_error *err)
{
    if (!m || !out || !m->mean_abs_curvature || m->n_curvature < 2)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no curvature profile to export");
    size_t Q = m->n_curvature - 1;
    codec_buf_puts(out, "s_L,mean_abs_kappa_per_L\n");
    for (size_t j = 0; j <= Q; ++j) {
        cell(out, (double)j / (double)Q, ',');
        cell(out, m->mean_abs_curvature[j], '\n');
    }
    if (codec_buf_status(out) != ARCH_OK)
        return arch_error_set(err, codec_buf_status(out), NULL,
                              "could not write the curvature CSV");
    return ARCH_OK;
}

arch_status render_csv_metrics(const arch_metrics *m, codec_buf *out, arch_error *err)
{
    if (!m || !out)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no metrics to export");
    codec_buf_puts(out, "beating,beat_class,stop_reason,period_tau_d,frequency_per_tau_d,"
                        "vsl_per_beat_L,vap_per_beat_L,yaw_rad,lateral_amplitude_L,amplitude_L,"
                        "wavenumber_per_L,periodicity_residual_rad,period_change,beats_simulated,"
                        "beats_averaged,t_begin_tau_d,t_end_tau_d,casa_vcl_per_beat_L,"
                        "casa_vap_per_beat_L,casa_vsl_per_beat_L,casa_lin,casa_str,casa_wob,"
                        "casa_alh_L,casa_bcf_per_beat,beat_frequency_hz,casa_vcl_um_per_s,"
                        "casa_vap_um_per_s,casa_vsl_um_per_s,casa_alh_um,casa_bcf_hz,"
                        "motility\n");
    codec_buf_printf(out, "%d,%s,%s,", m->beating ? 1 : 0,
                     arch_beat_class_name((arch_beat_class)m->beat_class),
                     arch_stop_reason_name((arch_stop_reason)m->stop_reason));
    const double v[] = {m->period,       m->frequency,  m->vsl_per_beat,
                        m->vap_per_beat, m->yaw,        m->lateral_amplitude,
                        m->amplitude,    m->wavenumber, m->periodicity_residual,
                        m->period_change};
    for (size_t k = 0; k < sizeof v / sizeof v[0]; ++k)
        cell(out, v[k], ',');
    codec_buf_printf(out, "%zu,%zu,", m->beats_simulated, m->beats_averaged);
    cell(out, m->t_begin, ',');
    cell(out, m->t_end, ',');
    const arch_casa *c = &m->casa;
    const double casa[] = {c->vcl,      c->vap,      c->vsl,      c->lin,    c->str,
                           c->wob,      c->alh,      c->bcf,      c->beat_frequency_hz,
                           c->vcl_um_s, c->vap_um_s, c->vsl_um_s, c->alh_um, c->bcf_hz};
    for (size_t k = 0; k < sizeof casa / sizeof casa[0]; ++k)
        cell(out, casa[k], ',');
    codec_buf_printf(out, "%s\n", arch_motility_name((arch_motility)c->motility));
    if (codec_buf_status(out) != ARCH_OK)
        return arch_error_set(err, codec_buf_status(out), NULL, "could not write the metrics CSV");
    return ARCH_OK;
}

arch_status render_csv_beats(const arch_samples *s, const arch_beat_opts *opts, codec_buf *out,
                             arch_error *err)
{
    if (!s || !out || s->n < 2 || s->Q < 2)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no samples to export");
    arch_metrics all, w;
    arch_metrics_init(&all);
    arch_metrics_init(&w);
    arch_status rc = arch_metrics_compute(s, opts, ARCH_STOP_T_END, &all, err);
    if (rc == ARCH_OK)
        codec_buf_puts(out, "beat,t_end_tau_d,beat_period_tau_d,window_beats,period_tau_d,"
                            "frequency_per_tau_d,vsl_per_beat_L,amplitude_L,"
                            "periodicity_residual_rad,period_change\n");
    double t_prev = NAN;
    for (size_t b = 1; b <= all.beats_simulated && rc == ARCH_OK; ++b) {
        rc = arch_metrics_at_beat(s, opts, b, ARCH_STOP_T_END, &w, err);
        if (rc != ARCH_OK)
            break;
        const double beat_period = b == 1 ? w.t_end - w.t_begin : w.t_end - t_prev;
        t_prev = w.t_end;
        codec_buf_printf(out, "%zu,", b);
        cell(out, w.t_end, ',');
        cell(out, beat_period, ',');
        codec_buf_printf(out, "%zu,", w.beats_averaged);
        const double u[] = {w.period,    w.frequency,          w.vsl_per_beat,
                            w.amplitude, w.periodicity_residual, w.period_change};
        for (size_t k = 0; k < 6; ++k)
            cell(out, u[k], k == 5 ? '\n' : ',');
    }
    arch_metrics_fini(&w);
    arch_metrics_fini(&all);
    if (rc == ARCH_OK && codec_buf_status(out) != ARCH_OK)
        rc = codec_buf_status(out);
    if (rc != ARCH_OK)
        return arch_error_set(err, rc, NULL, "could not write the beats CSV");
    return ARCH_OK;
}
