/*
 * render_plots.c — the four pictures of a run as standalone SVG 1.1 text (render.h), written
 * with the SVG writer (render_svg.h).
 *
 * DESIGN. Each picture is a fixed-size canvas with one plot area: a frame maps data to pixels
 * (y up), axes get "nice" ticks (1, 2, 5 x 10^k) with %g labels, shapes use equal aspect.
 * Colours: the sequential map for phase and arclength, the diverging map for the sign of
 * curvature. Pixel sizes, margins and point caps below are layout choices, not model constants.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render.h"
#include "render_svg.h"

#define CANVAS_W 640.0
#define CANVAS_H 480.0
#define MARGIN_L 72.0
#define MARGIN_R 24.0
#define MARGIN_R_BAR 96.0 /* room for a colour bar */
#define MARGIN_T 40.0
#define MARGIN_B 56.0
#define MAX_TRACK_POINTS 4000 /* the X0 track is thinned to at most this many vertices */
#define MAX_KYMO_COLUMNS 400  /* kymograph columns (time) */
#define N_WAVEFORM_SHAPES 12  /* shapes drawn over one beat */
#define N_CYCLE_CURVES 9      /* m-kappa loops at s = 0.1 ... 0.9 */

/* ---- drawing context ---------------------------------------------------------------------- */

/* A picture being written: the buffer (its failure is sticky), the frame of the plot area. */
typedef struct {
    codec_buf *b;
    double x0, x1, y0, y1; /* data range */
    double L, T, W, H;     /* plot area in pixels */
} pic;

static double px(const pic *p, double x)
{
    return p->L + (x - p->x0) / (p->x1 - p->x0) * p->W;
}

static double py(const pic *p, double y)
{
    return p->T + p->H - (y - p->y0) / (p->y1 - p->y0) * p->H;
}

/* Pad a range by 5 % each side; widen a degenerate one. */
static void pad_range(double *lo, double *hi)
{
    if (!(isfinite(*lo) && isfinite(*hi))) {
        *lo = -1.0;
        *hi = 1.0;
        return;
    }
    double d = *hi - *lo;
    if (!(d > 1e-12 * (fabs(*lo) + fabs(*hi)) && d > 1e-300)) {
        double m = fabs(*lo) > 0.0 ? 0.1 * fabs(*lo) : 1.0;
        *lo -= m;
        *hi += m;
        return;
    }
    *lo -= 0.05 * d;
    *hi += 0.05 * d;
}

static void pic_begin(pic *p, codec_buf *b, double margin_r, const char *title)
{
    memset(p, 0, sizeof *p);
    p->b = b;
    p->L = MARGIN_L;
    p->T = MARGIN_T;
    p->W = CANVAS_W - MARGIN_L - margin_r;
    p->H = CANVAS_H - MARGIN_T - MARGIN_B;
    render_svg_begin(b, CANVAS_W, CANVAS_H, 12.0);
    render_svg_el(b, "text", title, "x=\"%.1f\" y=\"24\" text-anchor=\"middle\" font-size=\"15\"",
                  CANVAS_W / 2.0);
}

/* Set the data range (padded); with equal set, widen one axis so one unit is as long in x as y. */
static void pic_range(pic *p, double x0, double x1, double y0, double y1, int equal)
{
    pad_range(&x0, &x1);
    pad_range(&y0, &y1);
    if (equal) {
        double sx = (x1 - x0) / p->W, sy = (y1 - y0) / p->H;
        if (sx > sy) {
            double c = 0.5 * (y0 + y1), h = 0.5 * sx * p->H;
            y0 = c - h;
            y1 = c + h;
        } else {
            double c = 0.5 * (x0 + x1), h = 0.5 * sy * p->W;
            x0 = c - h;
            x1 = c + h;
        }
    }
    p->x0 = x0;
    p->x1 = x1;
    p->y0 = y0;
    p->y1 = y1;
}

static double nice_step(double range)
{
    double raw = range / 6.0;
    double e = pow(10.0, floor(log10(raw)));
    double f = raw / e;
    return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * e;
}

/* A tick label: %g of v, 0 for a value within rounding of it. */
static void tick_label(double v, double step, char out[32])
{
    snprintf(out, 32, "%g", fabs(v) < 1e-9 * step ? 0.0 : v);
}

/* Frame, ticks with labels, axis titles. */
static void pic_axes(pic *p, const char *xlabel, const char *ylabel)
{
    codec_buf *b = p->b;
    char lbl[32];
    render_svg_el(b, "rect", NULL,
                  "x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"none\" "
                  "stroke=\"black\" stroke-width=\"1\"",
                  p->L, p->T, p->W, p->H);
    render_svg_open(b, "g", "stroke=\"black\" stroke-width=\"1\"");
    double st = nice_step(p->x1 - p->x0);
    for (double v = ceil(p->x0 / st) * st; v <= p->x1 + 1e-9 * st; v += st) {
        double x = px(p, v);
        render_svg_el(b, "line", NULL, "x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"", x,
                      p->T + p->H, x, p->T + p->H + 5.0);
    }
    double sy = nice_step(p->y1 - p->y0);
    for (double v = ceil(p->y0 / sy) * sy; v <= p->y1 + 1e-9 * sy; v += sy) {
        double y = py(p, v);
        render_svg_el(b, "line", NULL, "x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\"",
                      p->L - 5.0, y, p->L, y);
    }
    render_svg_close(b, "g");
    render_svg_open(b, "g", "text-anchor=\"middle\"");
    for (double v = ceil(p->x0 / st) * st; v <= p->x1 + 1e-9 * st; v += st) {
        tick_label(v, st, lbl);
        render_svg_el(b, "text", lbl, "x=\"%.2f\" y=\"%.2f\"", px(p, v), p->T + p->H + 19.0);
    }
    render_svg_close(b, "g");
    render_svg_open(b, "g", "text-anchor=\"end\"");
    for (double v = ceil(p->y0 / sy) * sy; v <= p->y1 + 1e-9 * sy; v += sy) {
        tick_label(v, sy, lbl);
        render_svg_el(b, "text", lbl, "x=\"%.2f\" y=\"%.2f\"", p->L - 8.0, py(p, v) + 4.0);
    }
    render_svg_close(b, "g");
    render_svg_el(b, "text", xlabel, "x=\"%.2f\" y=\"%.2f\" text-anchor=\"middle\"",
                  p->L + p->W / 2.0, CANVAS_H - 14.0);
    render_svg_el(b, "text", ylabel,
                  "x=\"18\" y=\"%.2f\" text-anchor=\"middle\" transform=\"rotate(-90 18 %.2f)\"",
                  p->T + p->H / 2.0, p->T + p->H / 2.0);
}

static arch_status pic_end(pic *p, arch_error *err)
{
    render_svg_end(p->b);
    arch_status rc = codec_buf_status(p->b);
    if (rc != ARCH_OK)
        return arch_error_set(err, rc, NULL, "could not write the SVG");
    return ARCH_OK;
}

/* Vertical colour bar at the right of the plot area with labels at the ends and the middle. */
static void colour_bar(pic *p, int div, double lo, double hi, const char *label)
{
    codec_buf *b = p->b;
    double x = p->L + p->W + 16.0, w = 14.0;
    const int steps = 64;
    for (int k = 0; k < steps; ++k) {
        char col[8];
        double v = (k + 0.5) / steps;
        if (div)
            render_svg_diverging(2.0 * v - 1.0, col);
        else
            render_svg_sequential(v, col);
        double y = p->T + p->H * (1.0 - (double)(k + 1) / steps);
        render_svg_el(b, "rect", NULL, "x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"%s\"",
                      x, y, w, p->H / steps + 0.5, col);
    }
    render_svg_el(b, "rect", NULL,
                  "x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"none\" stroke=\"black\"", x,
                  p->T, w, p->H);
    const double at[3] = {p->T + 4.0, p->T + p->H / 2.0 + 4.0, p->T + p->H + 4.0};
    const double val[3] = {hi, 0.5 * (lo + hi), lo};
    for (int k = 0; k < 3; ++k) {
        char lbl[32];
        snprintf(lbl, sizeof lbl, "%.3g", val[k]);
        render_svg_el(b, "text", lbl, "x=\"%.2f\" y=\"%.2f\"", x + w + 4.0, at[k]);
    }
    render_svg_el(b, "text", label, "x=\"%.2f\" y=\"%.2f\" text-anchor=\"middle\"", x + w / 2.0,
                  p->T - 8.0);
}

/* ---- data helpers ------------------------------------------------------------------------- */

static int samples_ok(const arch_samples *s)
{
    return s && s->n >= 1 && s->Q >= 2 && s->t && s->theta && s->kappa && s->x0 && s->y0;
}

/* The final beat [*ta, *tb] from the metrics; 0 when there is none. */
static int final_beat(const arch_samples *s, const arch_metrics *m, double *ta, double *tb)
{
    if (!m || !isfinite(m->t_end) || !isfinite(m->period) || s->n < 2)
        return 0;
    *tb = m->t_end;
    *ta = m->t_end - m->period;
    if (*ta < s->t[0])
        *ta = s->t[0];
    return *tb > *ta;
}

/* theta row at time tq, linearly interpolated, into th[Q]. */
static void theta_at(const arch_samples *s, double tq, double *th)
{
    size_t Q = s->Q;
    if (s->n < 2) {
        memcpy(th, s->theta, Q * sizeof *th);
        return;
    }
    size_t a = arch_an_interval(s->t, s->n, tq);
    double w = (tq - s->t[a]) / (s->t[a + 1] - s->t[a]);
    w = w < 0.0 ? 0.0 : w > 1.0 ? 1.0 : w;
    for (size_t k = 0; k < Q; ++k)
        th[k] = (1.0 - w) * s->theta[a * Q + k] + w * s->theta[(a + 1) * Q + k];
}

/* Body-frame joint positions (X - X0 rotated by -theta_1) from a theta row: xy[2(Q+1)]. */
static void body_shape(const double *th, size_t Q, double *xy)
{
    double ds = 1.0 / (double)Q;
    xy[0] = xy[1] = 0.0;
    for (size_t k = 0; k < Q; ++k) {
        xy[2 * (k + 1)] = xy[2 * k] + ds * cos(th[k] - th[0]);
        xy[2 * (k + 1) + 1] = xy[2 * k + 1] + ds * sin(th[k] - th[0]);
    }
}

static void polyline(pic *p, const double *xy, size_t npts, const char *col, double width)
{
    render_svg_polyline_begin(p->b,
                              "fill=\"none\" stroke=\"%s\" stroke-width=\"%.2f\" "
                              "stroke-linejoin=\"round\"",
                              col, width);
    for (size_t k = 0; k < npts; ++k)
        render_svg_point(p->b, px(p, xy[2 * k]), py(p, xy[2 * k + 1]));
    render_svg_polyline_end(p->b);
}

static void extend(double v, double *lo, double *hi)
{
    if (!isfinite(v))
        return;
    *lo = v < *lo ? v : *lo;
    *hi = v > *hi ? v : *hi;
}

/* ---- (a) waveform overlay ----------------------------------------------------------------- */

arch_status render_svg_waveform(const arch_samples *s, const arch_metrics *m, codec_buf *out,
                              arch_error *err)
{
    if (!samples_ok(s) || !out)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no samples to draw");
    size_t Q = s->Q, np = Q + 1;
    double ta = 0.0, tb = 0.0;
    int beat = final_beat(s, m, &ta, &tb);
    size_t nshape = beat ? N_WAVEFORM_SHAPES : 1;
    double *th = malloc(Q * sizeof *th);
    double *xy = malloc(nshape * 2 * np * sizeof *xy);
    if (!th || !xy) {
        free(th);
        free(xy);
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory drawing the waveform");
    }
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (size_t q = 0; q < nshape; ++q) {
        double tq = beat ? ta + (tb - ta) * (double)q / (double)nshape : s->t[s->n - 1];
        theta_at(s, tq, th);
        body_shape(th, Q, xy + q * 2 * np);
        for (size_t k = 0; k < np; ++k) {
            extend(xy[q * 2 * np + 2 * k], &x0, &x1);
            extend(xy[q * 2 * np + 2 * k + 1], &y0, &y1);
        }
    }
    pic p;
    char title[160];
    if (beat)
        snprintf(title, sizeof title, "Waveform over one beat, body frame (T = %.4g &#964;d)",
                 m->period);
    else
        snprintf(title, sizeof title, "Final shape, body frame (no complete beat)");
    pic_begin(&p, out, beat ? MARGIN_R_BAR : MARGIN_R, title);
    pic_range(&p, x0, x1, y0, y1, 1);
    pic_axes(&p, "body-frame x / L", "body-frame y / L");
    for (size_t q = 0; q < nshape; ++q) {
        char col[8];
        render_svg_sequential(nshape > 1 ? (double)q / (double)(nshape - 1) : 0.0, col);
        polyline(&p, xy + q * 2 * np, np, col, 1.6);
    }
    render_svg_el(out, "circle", NULL, "cx=\"%.2f\" cy=\"%.2f\" r=\"4\" fill=\"black\"", px(&p, 0.0),
                  py(&p, 0.0));
    if (beat)
        colour_bar(&p, 0, 0.0, 1.0, "phase");
    free(xy);
    free(th);
    return pic_end(&p, err);
}

/* ---- fit pictures (render.h) -------------------------------------------------------------- */

#define FIT_SIM_COLOUR "#1f5fbf"
#define FIT_EXP_COLOUR "#d62728"

/* Legend lines at the top left of the plot area: colour swatch and text. */
static void legend(pic *p, int row, const char *col, const char *dash, const char *text)
{
    double y = p->T + 16.0 + 16.0 * row, x = p->L + 10.0;
    render_svg_el(p->b, "line", NULL,
                  "x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"%s\" "
                  "stroke-width=\"2\"%s",
                  x, y - 4.0, x + 22.0, y - 4.0, col, dash);
    render_svg_el_text(p->b, "text", text, "x=\"%.2f\" y=\"%.2f\"", x + 28.0, y);
}

arch_status render_svg_fit_profile(const render_fit_profiles *f, codec_buf *out, arch_error *err)
{
    if (!f || !out || f->n < 2 || f->n_sim < 2 || !(f->l_um > 0.0) || !f->s_um ||
        !f->kappa_per_um || !f->sim_s_L || !f->sim_kappa_per_L)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no profiles to draw");
    double x1 = f->sim_s_L[f->n_sim - 1] * f->l_um, y1 = 0.0;
    for (size_t i = 0; i < f->n; ++i) {
        x1 = fmax(x1, f->s_um[i]);
        y1 = fmax(y1, f->kappa_per_um[i]);
    }
    for (size_t j = 0; j < f->n_sim; ++j)
        if (isfinite(f->sim_kappa_per_L[j]))
            y1 = fmax(y1, f->sim_kappa_per_L[j] / f->l_um);
    pic p;
    pic_begin(&p, out, MARGIN_R, "Mean |&#954;| along the flagellum");
    pic_range(&p, 0.0, x1, 0.0, y1 > 0.0 ? y1 : 1.0, 0);
    pic_axes(&p, "arclength s / &#181;m", "mean |&#954;| / (1/&#181;m)");
    double *xy = malloc(2 * (f->n_sim > f->n ? f->n_sim : f->n) * sizeof *xy);
    if (!xy)
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory drawing the profiles");
    /* the simulation: solid over the tracked arclength, dashed beyond it */
    double s_end = f->s_um[f->n - 1];
    size_t n_in = 0;
    for (size_t j = 0; j < f->n_sim; ++j) {
        xy[2 * j] = f->sim_s_L[j] * f->l_um;
        xy[2 * j + 1] = f->sim_kappa_per_L[j] / f->l_um;
        n_in += xy[2 * j] <= s_end;
    }
    if (n_in < f->n_sim)
        render_svg_polyline_begin(out, "fill=\"none\" stroke=\"%s\" stroke-width=\"1.4\" "
                                  "stroke-dasharray=\"5 4\"", FIT_SIM_COLOUR);
    for (size_t j = n_in ? n_in - 1 : 0; n_in < f->n_sim && j < f->n_sim; ++j)
        render_svg_point(out, px(&p, xy[2 * j]), py(&p, xy[2 * j + 1]));
    if (n_in < f->n_sim)
        render_svg_polyline_end(out);
    polyline(&p, xy, n_in, FIT_SIM_COLOUR, 2.0);
    for (size_t i = 0; i < f->n; ++i) {
        xy[2 * i] = f->s_um[i];
        xy[2 * i + 1] = f->kappa_per_um[i];
    }
    polyline(&p, xy, f->n, FIT_EXP_COLOUR, 2.0);
    free(xy);
    legend(&p, 0, FIT_EXP_COLOUR, "", "tracked");
    legend(&p, 1, FIT_SIM_COLOUR, "", f->label ? f->label : "simulation");
    return pic_end(&p, err);
}

arch_status render_svg_fit_waveforms(const render_fit_waveforms *w, codec_buf *out,
                                     arch_error *err)
{
    int have_sim = w && w->sim && samples_ok(w->sim) && w->l_um > 0.0;
    int have_exp = w && w->n_frames > 0 && w->start && w->x_um && w->y_um;
    if (!out || (!have_sim && !have_exp))
        return arch_error_set(err, ARCH_EINVAL, NULL, "no shapes to draw");
    size_t Q = have_sim ? w->sim->Q : 0, np = Q + 1;
    double ta = 0.0, tb = 0.0;
    int beat = have_sim && final_beat(w->sim, w->sim_metrics, &ta, &tb);
    size_t nsim = have_sim ? (beat ? N_WAVEFORM_SHAPES : 1) : 0;
    size_t nexp = have_exp ? (w->n_frames < N_WAVEFORM_SHAPES ? w->n_frames : N_WAVEFORM_SHAPES)
                           : 0;
    size_t max_np = np;
    for (size_t f = 0; have_exp && f < w->n_frames; ++f)
        max_np = w->start[f + 1] - w->start[f] > max_np ? w->start[f + 1] - w->start[f] : max_np;
    double *th = malloc((Q ? Q : 1) * sizeof *th);
    double *xy = malloc((nsim * np + nexp * max_np + 1) * 2 * sizeof *xy);
    if (!th || !xy) {
        free(th);
        free(xy);
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory drawing the waveforms");
    }
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    double *at = xy;
    for (size_t q = 0; q < nsim; ++q, at += 2 * np) {
        double tq = beat ? ta + (tb - ta) * (double)q / (double)nsim : w->sim->t[w->sim->n - 1];
        theta_at(w->sim, tq, th);
        body_shape(th, Q, at);
        for (size_t k = 0; k < 2 * np; ++k)
            at[k] *= w->l_um;
    }
    for (size_t q = 0; q < nexp; ++q) {
        size_t f = nexp > 1 ? q * (w->n_frames - 1) / (nexp - 1) : 0;
        size_t a = w->start[f], n = w->start[f + 1] - a;
        const double *x = w->x_um + a, *y = w->y_um + a;
        size_t k = 1; /* the head axis: the chord from point 0 to RENDER_FIT_AXIS_UM along */
        double acc = 0.0;
        while (k + 1 < n && (acc += hypot(x[k] - x[k - 1], y[k] - y[k - 1])) < RENDER_FIT_AXIS_UM)
            ++k;
        double ang = atan2(y[k] - y[0], x[k] - x[0]), c = cos(ang), sn = sin(ang);
        for (size_t i = 0; i < n; ++i, at += 2) {
            double dx = x[i] - x[0], dy = y[i] - y[0];
            at[0] = c * dx + sn * dy;
            at[1] = -sn * dx + c * dy;
        }
    }
    for (double *v = xy; v < at; v += 2) {
        extend(v[0], &x0, &x1);
        extend(v[1], &y0, &y1);
    }
    pic p;
    pic_begin(&p, out, MARGIN_R, "Waveforms, body frame (&#181;m)");
    pic_range(&p, x0, x1, y0, y1, 1);
    pic_axes(&p, "body-frame x / &#181;m", "body-frame y / &#181;m");
    at = xy;
    for (size_t q = 0; q < nsim; ++q, at += 2 * np)
        polyline(&p, at, np, FIT_SIM_COLOUR, 1.4);
    for (size_t q = 0; q < nexp; ++q) {
        size_t f = nexp > 1 ? q * (w->n_frames - 1) / (nexp - 1) : 0;
        size_t n = w->start[f + 1] - w->start[f];
        polyline(&p, at, n, FIT_EXP_COLOUR, 1.4);
        at += 2 * n;
    }
    render_svg_el(out, "circle", NULL, "cx=\"%.2f\" cy=\"%.2f\" r=\"4\" fill=\"black\"",
                  px(&p, 0.0), py(&p, 0.0));
    int row = 0;
    if (nexp)
        legend(&p, row++, FIT_EXP_COLOUR, "", "tracked frames");
    if (nsim)
        legend(&p, row, FIT_SIM_COLOUR, "", beat ? "simulation, final beat"
                                                  : "simulation, final shape (no beat)");
    free(xy);
    free(th);
    return pic_end(&p, err);
}

/* ---- (b) swimming track ------------------------------------------------------------------- */

arch_status render_svg_track(const arch_samples *s, const arch_metrics *m, codec_buf *out,
                           arch_error *err)
{
    if (!samples_ok(s) || !out)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no samples to draw");
    size_t Q = s->Q, n = s->n, np = Q + 1;
    size_t stride = (n + MAX_TRACK_POINTS - 1) / MAX_TRACK_POINTS;
    size_t nt = (n - 1) / stride + 2; /* thinned points plus the last */
    double *tr = malloc(2 * nt * sizeof *tr), *fl = malloc(2 * np * sizeof *fl);
    if (!tr || !fl) {
        free(tr);
        free(fl);
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory drawing the track");
    }
    size_t k = 0;
    for (size_t i = 0; i < n; i += stride, ++k) {
        tr[2 * k] = s->x0[i];
        tr[2 * k + 1] = s->y0[i];
    }
    if ((n - 1) % stride != 0) {
        tr[2 * k] = s->x0[n - 1];
        tr[2 * k + 1] = s->y0[n - 1];
        ++k;
    }
    for (size_t j = 0; j < np; ++j) {
        if (s->x && s->y) {
            fl[2 * j] = s->x[(n - 1) * np + j];
            fl[2 * j + 1] = s->y[(n - 1) * np + j];
        } else { /* rebuild from theta */
            const double *th = s->theta + (n - 1) * Q;
            fl[2 * j] = j ? fl[2 * j - 2] + cos(th[j - 1]) / (double)Q : s->x0[n - 1];
            fl[2 * j + 1] = j ? fl[2 * j - 1] + sin(th[j - 1]) / (double)Q : s->y0[n - 1];
        }
    }
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (size_t q = 0; q < k; ++q) {
        extend(tr[2 * q], &x0, &x1);
        extend(tr[2 * q + 1], &y0, &y1);
    }
    for (size_t q = 0; q < np; ++q) {
        extend(fl[2 * q], &x0, &x1);
        extend(fl[2 * q + 1], &y0, &y1);
    }
    pic p;
    char title[160];
    if (m && m->beats_simulated > 0)
        snprintf(title, sizeof title, "Track of X0 over %zu beats, final flagellum",
                 m->beats_simulated);
    else
        snprintf(title, sizeof title, "Track of X0, final flagellum");
    pic_begin(&p, out, MARGIN_R, title);
    pic_range(&p, x0, x1, y0, y1, 1);
    pic_axes(&p, "x / L", "y / L");
    polyline(&p, tr, k, "#3b528b", 1.0);
    polyline(&p, fl, np, "black", 2.0);
    render_svg_el(out, "circle", NULL, "cx=\"%.2f\" cy=\"%.2f\" r=\"4\" fill=\"#b2182b\"",
                  px(&p, fl[0]), py(&p, fl[1]));
    free(fl);
    free(tr);
    return pic_end(&p, err);
}

/* ---- (c) m against kappa ------------------------------------------------------------------ */

arch_status render_svg_limit_cycle(const arch_samples *s, const arch_metrics *m, codec_buf *out,
                                 arch_error *err)
{
    if (!samples_ok(s) || !s->m || !out)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no samples (with m) to draw");
    size_t Q = s->Q, n = s->n;
    double ta = s->t[0], tb = s->t[n - 1];
    int beat = final_beat(s, m, &ta, &tb);
    size_t i0 = 0, i1 = n; /* samples drawn: [i0, i1) */
    if (beat) {
        i0 = arch_an_interval(s->t, n, ta);
        i1 = arch_an_interval(s->t, n, tb) + 2;
        i1 = i1 < n ? i1 : n;
    }
    size_t cols[N_CYCLE_CURVES];
    for (size_t c = 0; c < N_CYCLE_CURVES; ++c) {
        long u = lround((double)(c + 1) / (N_CYCLE_CURVES + 1) * (double)Q); /* joint u: s = u/Q */
        u = u < 1 ? 1 : u > (long)Q - 1 ? (long)Q - 1 : u;
        cols[c] = (size_t)u - 1;
    }
    double *xy = malloc(2 * (i1 - i0) * sizeof *xy);
    if (!xy)
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory drawing the limit cycles");
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (size_t c = 0; c < N_CYCLE_CURVES; ++c)
        for (size_t i = i0; i < i1; ++i) {
            extend(s->kappa[i * (Q - 1) + cols[c]], &x0, &x1);
            extend(s->m[i * (Q - 1) + cols[c]], &y0, &y1);
        }
    pic p;
    pic_begin(&p, out, MARGIN_R_BAR,
              beat ? "Active moment against curvature over one beat"
                   : "Active moment against curvature (no complete beat)");
    pic_range(&p, x0, x1, y0, y1, 0);
    pic_axes(&p, "curvature &#954; (1/L)", "active moment m");
    for (size_t c = 0; c < N_CYCLE_CURVES; ++c) {
        for (size_t i = i0; i < i1; ++i) {
            xy[2 * (i - i0)] = s->kappa[i * (Q - 1) + cols[c]];
            xy[2 * (i - i0) + 1] = s->m[i * (Q - 1) + cols[c]];
        }
        char col[8];
        render_svg_sequential((double)(cols[c] + 1) / (double)Q, col);
        polyline(&p, xy, i1 - i0, col, 1.4);
    }
    colour_bar(&p, 0, 0.0, 1.0, "s / L");
    free(xy);
    return pic_end(&p, err);
}

/* ---- (d) curvature kymograph -------------------------------------------------------------- */

arch_status render_svg_kymograph(const arch_samples *s, const arch_metrics *m, codec_buf *out,
                               arch_error *err)
{
    if (!samples_ok(s) || !out)
        return arch_error_set(err, ARCH_EINVAL, NULL, "no samples to draw");
    size_t Q = s->Q, n = s->n;
    size_t i0 = 0;
    if (m && isfinite(m->period) && m->period > 0.0) /* the last six periods at most */
        i0 = n >= 2 ? arch_an_interval(s->t, n, s->t[n - 1] - 6.0 * m->period) : 0;
    size_t count = n - i0;
    size_t stride = (count + MAX_KYMO_COLUMNS - 1) / MAX_KYMO_COLUMNS;
    double kmax = 0.0;
    for (size_t i = i0; i < n; ++i)
        for (size_t j = 0; j + 1 < Q; ++j) {
            double v = fabs(s->kappa[i * (Q - 1) + j]);
            kmax = (isfinite(v) && v > kmax) ? v : kmax;
        }
    if (!(kmax > 0.0))
        kmax = 1.0;
    double t0 = s->t[i0], t1 = s->t[n - 1];
    if (!(t1 > t0))
        t1 = t0 + 1.0;
    pic p;
    pic_begin(&p, out, MARGIN_R_BAR, "Curvature kymograph &#954;(s, t)");
    p.x0 = t0;
    p.x1 = t1;
    p.y0 = 0.0;
    p.y1 = 1.0;
    render_svg_open(out, "g", "shape-rendering=\"crispEdges\"");
    for (size_t i = i0; i < n; i += stride) {
        size_t inext = i + stride < n ? i + stride : n - 1;
        double xa = px(&p, s->t[i]);
        double xb = inext > i ? px(&p, s->t[inext]) : p.L + p.W;
        for (size_t j = 0; j + 1 < Q; ++j) {
            double sj = (double)(j + 1) / (double)Q, h = 0.5 / (double)Q;
            char col[8];
            render_svg_diverging(s->kappa[i * (Q - 1) + j] / kmax, col);
            double ya = py(&p, sj + h), yb = py(&p, sj - h);
            render_svg_el(out, "rect", NULL,
                          "x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"%s\"", xa, ya,
                          xb - xa + 0.3, yb - ya + 0.3, col);
        }
    }
    render_svg_close(out, "g");
    pic_axes(&p, "t / &#964;d", "s / L");
    colour_bar(&p, 1, -kmax, kmax, "&#954; (1/L)");
    return pic_end(&p, err);
}

/* ---- the table of pictures ---------------------------------------------------------------- */

const render_plot render_plots[RENDER_PLOT_COUNT] = {
    {"waveform", render_svg_waveform},
    {"track", render_svg_track},
    {"limit_cycle", render_svg_limit_cycle},
    {"kymograph", render_svg_kymograph},
};

const render_plot *render_plot_find(const char *name)
{
    for (size_t k = 0; name && k < RENDER_PLOT_COUNT; ++k)
        if (strcmp(render_plots[k].name, name) == 0)
            return &render_plots[k];
    return NULL;
}

const char *render_plot_names(void)
{
    return "waveform, track, limit_cycle, kymograph";
}
