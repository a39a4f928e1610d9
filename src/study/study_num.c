/*
 * study_num.c — interpolation, profile norms, body-frame shapes and order fits for the accuracy
 * study (contracts in study_num.h).
 */
#include "study_num.h"

#include <math.h>

double study_interp(const double *x, const double *y, size_t n, double xq)
{
    if (n == 0)
        return NAN;
    if (xq <= x[0])
        return y[0];
    if (xq >= x[n - 1])
        return y[n - 1];
    size_t lo = 0, hi = n - 1; /* x[lo] < xq < x[hi] */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (x[mid] <= xq)
            lo = mid;
        else
            hi = mid;
    }
    double w = (xq - x[lo]) / (x[hi] - x[lo]);
    return (1.0 - w) * y[lo] + w * y[hi];
}

double study_l2_rel(const double *s, const double *f, size_t n, const double *sr, const double *fr,
                    size_t nr)
{
    if (nr < 2 || n == 0)
        return NAN;
    double num = 0.0, den = 0.0, dprev = 0.0, rprev = 0.0;
    for (size_t i = 0; i < nr; ++i) {
        double d = study_interp(s, f, n, sr[i]) - fr[i];
        double r = fr[i];
        if (i > 0) {
            double w = 0.5 * (sr[i] - sr[i - 1]);
            num += w * (d * d + dprev * dprev);
            den += w * (r * r + rprev * rprev);
        }
        dprev = d;
        rprev = r;
    }
    return den > 0.0 ? sqrt(num / den) : NAN;
}

int study_shape_at(const arch_samples *s, double t, double *psi)
{
    if (!s || s->n == 0 || s->Q == 0 || !(t >= s->t[0]) || !(t <= s->t[s->n - 1]))
        return -1;
    size_t i = 0;
    while (i + 1 < s->n && s->t[i + 1] < t)
        ++i;
    size_t j = i + 1 < s->n ? i + 1 : i;
    double w = j == i || s->t[j] == s->t[i] ? 0.0 : (t - s->t[i]) / (s->t[j] - s->t[i]);
    const double *a = s->theta + i * s->Q, *b = s->theta + j * s->Q;
    for (size_t k = 0; k < s->Q; ++k)
        psi[k] = (1.0 - w) * (a[k] - a[0]) + w * (b[k] - b[0]);
    return 0;
}

double study_shape_diff(const double *psi, size_t Q, const double *psi_ref, size_t Q_ref)
{
    if (Q == 0 || Q_ref == 0)
        return NAN;
    double worst = 0.0;
    double hq = 1.0 / (double)Q;
    for (size_t k = 0; k < Q_ref; ++k) {
        double sk = ((double)k + 0.5) / (double)Q_ref;
        /* psi is given at (i + 1/2)/Q: position in index units, clamped to the ends. */
        double u = sk / hq - 0.5;
        double v;
        if (u <= 0.0) {
            v = psi[0];
        } else if (u >= (double)(Q - 1)) {
            v = psi[Q - 1];
        } else {
            size_t i = (size_t)u;
            double w = u - (double)i;
            v = (1.0 - w) * psi[i] + w * psi[i + 1];
        }
        double d = fabs(v - psi_ref[k]);
        if (!(d <= worst)) /* NaN propagates */
            worst = d;
    }
    return worst;
}

int study_order_fit(const double *h, const double *err, size_t n, double *p, double *logC)
{
    double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0;
    int m = 0;
    *p = NAN;
    *logC = NAN;
    for (size_t i = 0; i < n; ++i) {
        if (!(h[i] > 0.0) || !(err[i] > 0.0) || !isfinite(h[i]) || !isfinite(err[i]))
            continue;
        double x = log(h[i]), y = log(err[i]);
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
        ++m;
    }
    if (m < 2)
        return -1;
    double den = (double)m * sxx - sx * sx;
    if (!(fabs(den) > 1e-12 * (double)m * sxx)) /* all h equal (to rounding) */
        return -1;
    *p = ((double)m * sxy - sx * sy) / den;
    *logC = (sy - *p * sx) / (double)m;
    return m;
}
