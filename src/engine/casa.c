/*
 * casa.c — CASA kinematics of the simulated head track (docs/metrics.md section 3.1).
 *
 * DESIGN. A CASA instrument follows the centroid of the head's image and reports, from that
 * track alone: VCL (length of the track per time), VAP (length of a smoothed "average path"),
 * VSL (first-to-last distance), their ratios, ALH (the lateral excursion of the head about the
 * average path) and BCF (how often the track crosses the average path). Here the track is the
 * head centroid X0 - a1 (cos phi, sin phi), piecewise linear between the stored samples; the
 * average path is the centred running mean over one beat period T,
 *   P(u) = (1/T) integral_{u-T/2}^{u+T/2} c(t) dt,
 * integrated exactly for the piecewise-linear track; its direction is P'(u) = (c(u+T/2) -
 * c(u-T/2))/T. The window is the metrics' averaged beats moved back by half a period, [c_0 -
 * T/2, c_N - T/2], so that P is defined over it from the record (the run stops just after the
 * last crossing). The track is read at the stored samples or, with a frame rate, at frames
 * spaced as near 1/(frame_rate tau_d) as tiles the window, as a camera would see it.
 * Pure: reads the samples and options, writes *out; allocates two work arrays per call.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis_int.h"

/* Cumulative trapezoid integral of v over [t_0, t_i] (C[0] = 0). */
static void cumulate(const double *t, const double *v, size_t n, double *C)
{
    C[0] = 0.0;
    for (size_t i = 1; i < n; ++i)
        C[i] = C[i - 1] + 0.5 * (t[i] - t[i - 1]) * (v[i] + v[i - 1]);
}

/* Value and running integral of the piecewise-linear interpolant of v at tq. */
static double lin_at(const double *t, const double *v, size_t n, double tq)
{
    size_t a = arch_an_interval(t, n, tq);
    double w = (tq - t[a]) / (t[a + 1] - t[a]);
    return (1.0 - w) * v[a] + w * v[a + 1];
}

static double int_at(const double *t, const double *v, const double *C, size_t n, double tq)
{
    size_t a = arch_an_interval(t, n, tq);
    return C[a] + 0.5 * (tq - t[a]) * (v[a] + lin_at(t, v, n, tq));
}

typedef struct {
    const double *t;
    size_t n;
    const double *hx, *hy, *Cx, *Cy;
    double T;
} track;

/* The track point c(u), the average path P(u) and the unit direction g of P'(u) (0, 0 when the
 * track has no net displacement over the period around u). */
static void track_at(const track *k, double u, double c[2], double P[2], double g[2])
{
    double a = u - 0.5 * k->T, b = u + 0.5 * k->T;
    c[0] = lin_at(k->t, k->hx, k->n, u);
    c[1] = lin_at(k->t, k->hy, k->n, u);
    P[0] = (int_at(k->t, k->hx, k->Cx, k->n, b) - int_at(k->t, k->hx, k->Cx, k->n, a)) / k->T;
    P[1] = (int_at(k->t, k->hy, k->Cy, k->n, b) - int_at(k->t, k->hy, k->Cy, k->n, a)) / k->T;
    double gx = lin_at(k->t, k->hx, k->n, b) - lin_at(k->t, k->hx, k->n, a);
    double gy = lin_at(k->t, k->hy, k->n, b) - lin_at(k->t, k->hy, k->n, a);
    double len = hypot(gx, gy);
    g[0] = len > 0.0 ? gx / len : 0.0;
    g[1] = len > 0.0 ? gy / len : 0.0;
}

static void casa_nan(arch_casa *c)
{
    c->t_begin = c->t_end = NAN;
    c->points = 0;
    c->vcl = c->vap = c->vsl = c->lin = c->str = c->wob = c->alh = c->bcf = NAN;
    c->beat_frequency_hz = NAN;
    c->vcl_um_s = c->vap_um_s = c->vsl_um_s = c->alh_um = c->bcf_hz = NAN;
    c->motility = ARCH_MOTILITY_UNDETERMINED;
}

void arch_an_casa_init(arch_casa *c)
{
    casa_nan(c);
}

/* Per-beat accumulators of the lateral displacement. */
typedef struct {
    double first, last, max_riser;
    int seen;
} beat_acc;

arch_status arch_an_casa(const arch_samples *s, const arch_beat_opts *o, const double *cross,
                         size_t N, arch_casa *out, arch_error *err)
{
    casa_nan(out);
    if (N == 0 || N > ARCH_BEAT_MAX_WINDOW)
        return ARCH_OK;
    const size_t n = s->n;
    const double *t = s->t;
    const double T = (cross[N] - cross[0]) / (double)N;
    out->beat_frequency_hz = 1.0 / (T * o->tau_d);
    double w0 = cross[0] - 0.5 * T, w1 = cross[N] - 0.5 * T;
    if (w0 < t[0] + 0.5 * T)
        w0 = t[0] + 0.5 * T;
    if (!(w1 - w0 >= T * (1.0 - 1e-9)))
        return ARCH_OK; /* less than one period of track with an average path */

    double *hx = malloc(4 * n * sizeof *hx);
    if (!hx)
        return arch_error_set(err, ARCH_ENOMEM, "", "out of memory in the CASA kinematics");
    double *hy = hx + n, *Cx = hy + n, *Cy = Cx + n;
    for (size_t i = 0; i < n; ++i) {
        hx[i] = s->x0[i] - o->head_offset * cos(s->phi[i]);
        hy[i] = s->y0[i] - o->head_offset * sin(s->phi[i]);
    }
    cumulate(t, hx, n, Cx);
    cumulate(t, hy, n, Cy);
    const track k = {t, n, hx, hy, Cx, Cy, T};

    /* The points: frames u_j = w0 + j dt_f, or w0, every sample inside, w1. The frame spacing is
     * the one nearest 1/frame_rate that tiles [w0, w1] (whole periods), so that the first and
     * last frames sit at the same phase of the beat and VSL carries no end-phase error. */
    double dtf = 0.0;
    size_t n_frames = 0;
    if (o->frame_rate > 0.0) {
        double frames = floor((w1 - w0) * o->frame_rate * o->tau_d + 0.5);
        n_frames = frames < 2.0 ? 3 : (size_t)frames + 1;
        dtf = (w1 - w0) / (double)(n_frames - 1);
    }
    size_t i = arch_an_interval(t, n, w0) + 1;

    beat_acc acc[ARCH_BEAT_MAX_WINDOW];
    memset(acc, 0, sizeof acc);
    double vcl = 0.0, vap = 0.0, c_first[2] = {0}, c[2], P[2], g[2], cp[2] = {0}, Pp[2] = {0};
    double u = w0, u_last = w0;
    size_t points = 0, crossings = 0, b = 0;
    int sign = 0;
    for (size_t j = 0;; ++j) {
        track_at(&k, u, c, P, g);
        if (points == 0) {
            c_first[0] = c[0];
            c_first[1] = c[1];
        } else {
            vcl += hypot(c[0] - cp[0], c[1] - cp[1]);
            vap += hypot(P[0] - Pp[0], P[1] - Pp[1]);
        }
        ++points;
        u_last = u;
        /* riser and its side of the average path */
        double rx = c[0] - P[0], ry = c[1] - P[1], riser = hypot(rx, ry);
        double side = g[0] * ry - g[1] * rx;
        int sg = side > o->casa_cross_tol ? 1 : side < -o->casa_cross_tol ? -1 : 0;
        if (sg != 0) {
            crossings += sign != 0 && sg != sign;
            sign = sg;
        }
        /* the beat (shifted back by T/2) this point belongs to */
        while (b + 1 < N && u > cross[b + 1] - 0.5 * T)
            ++b;
        beat_acc *a = &acc[b];
        if (!a->seen) {
            a->first = u;
            a->seen = 1;
        }
        a->last = u;
        a->max_riser = riser > a->max_riser ? riser : a->max_riser;
        cp[0] = c[0];
        cp[1] = c[1];
        Pp[0] = P[0];
        Pp[1] = P[1];

        if (dtf > 0.0) {
            if (j + 1 >= n_frames)
                break;
            u = w0 + (double)(j + 1) * dtf;
        } else {
            if (u >= w1)
                break;
            while (i < n && t[i] <= u)
                ++i;
            u = (i < n && t[i] < w1) ? t[i] : w1;
        }
    }
    free(hx);

    const double span = u_last - w0;
    if (points < 3 || !(span > 0.0))
        return ARCH_OK;
    const double periods = span / T;
    out->t_begin = w0;
    out->t_end = u_last;
    out->points = points;
    out->vcl = vcl / periods;
    out->vap = vap / periods;
    out->vsl = hypot(cp[0] - c_first[0], cp[1] - c_first[1]) / periods;
    out->lin = out->vsl / out->vcl;
    out->str = out->vsl / out->vap;
    out->wob = out->vap / out->vcl;
    out->bcf = (double)crossings / periods;
    /* ALH: twice the largest riser of each beat the window covers for at least half of it */
    double alh = 0.0;
    size_t beats = 0;
    for (size_t q = 0; q < N; ++q) {
        double len = cross[q + 1] - cross[q];
        if (acc[q].seen && acc[q].last - acc[q].first >= 0.5 * len) {
            alh += 2.0 * acc[q].max_riser;
            ++beats;
        }
    }
    out->alh = beats ? alh / (double)beats : NAN;
    const double f = out->beat_frequency_hz;
    out->vcl_um_s = out->vcl * o->length_um * f;
    out->vap_um_s = out->vap * o->length_um * f;
    out->vsl_um_s = out->vsl * o->length_um * f;
    out->alh_um = out->alh * o->length_um;
    out->bcf_hz = out->bcf * f;
    return ARCH_OK;
}
