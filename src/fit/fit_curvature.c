/*
 * fit_curvature.c — curvature of tracked flagellum shapes and their mean |kappa| profile (fit.h).
 *
 * DESIGN. Tracking software gives points along the flagellum with pixel noise (sub-um to a few
 * tenths of a um), and curvature is a second derivative: differencing the points directly
 * multiplies the noise by 1/ds^2. The tangent angle phi is a first derivative of the points,
 * and kappa = dphi/ds its slope, so the slope of a least-squares line through phi over a window
 * of arclength estimates kappa with the noise averaged over the window's chords. The window
 * trades noise for resolution: a curvature that varies over a length comparable to the window
 * is smoothed (for kappa ~ sin(2 pi s / lambda) the window w attenuates by about
 * 1 - (pi w / lambda)^2 / 6 at the middle). Near the ends the window is cut by the curve's end
 * and the line is fitted one-sided. The mean over frames of |kappa| rectifies the noise, so a
 * noisy curve's mean |kappa| is biased upwards where kappa is small; tests/unit/test_fit.c
 * measures both effects on analytic curves.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit.h"

#define MIN_CHORDS 3 /* a line through fewer chord angles has no meaningful slope */
#define FIT_PI 3.14159265358979323846

void fit_curvature_opts_default(fit_curvature_opts *o)
{
    o->window_um = 5.0;
    o->ds_um = 1.0;
    o->min_cover = 0.5;
}

double fit_curve_length(const double *x, const double *y, size_t n)
{
    double L = 0.0;
    for (size_t i = 1; i < n; ++i)
        L += hypot(x[i] - x[i - 1], y[i] - y[i - 1]);
    return L;
}

arch_status fit_curve_curvature(const double *x, const double *y, size_t n, double window_um,
                                const double *s, size_t m, double *kappa, arch_error *err)
{
    if (n < 3)
        return arch_error_set(err, ARCH_EINVAL, "point", "a curve needs at least 3 points");
    if (!(window_um > 0.0) || !isfinite(window_um))
        return arch_error_set(err, ARCH_EINVAL, "window_um", "window_um must be a positive length");
    size_t nc = n - 1;
    double *sm = malloc(nc * sizeof *sm), *ph = malloc(nc * sizeof *ph);
    if (!sm || !ph) {
        free(sm);
        free(ph);
        return arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    }
    double acc = 0.0;
    arch_status rc = ARCH_OK;
    for (size_t i = 0; i < nc; ++i) {
        double dx = x[i + 1] - x[i], dy = y[i + 1] - y[i], d = hypot(dx, dy);
        if (!(d > 0.0)) {
            rc = arch_error_set(err, ARCH_EINVAL, "point", "two consecutive points coincide");
            break;
        }
        sm[i] = acc + 0.5 * d;
        acc += d;
        double a = atan2(dy, dx);
        if (i > 0) { /* unwrap: the angle changes by less than pi between chords */
            double da = a - ph[i - 1];
            da -= 2.0 * FIT_PI * floor((da + FIT_PI) / (2.0 * FIT_PI));
            a = ph[i - 1] + da;
        }
        ph[i] = a;
    }
    if (rc == ARCH_OK) {
        double h = 0.5 * window_um;
        size_t lo = 0;
        for (size_t k = 0; k < m; ++k) {
            /* s[] need not be sorted, so the window start is searched afresh when it moves back */
            if (k > 0 && s[k] < s[k - 1])
                lo = 0;
            while (lo < nc && sm[lo] < s[k] - h)
                ++lo;
            double S0 = 0, S1 = 0, S2 = 0, P0 = 0, P1 = 0;
            size_t c = 0;
            for (size_t i = lo; i < nc && sm[i] <= s[k] + h; ++i) {
                double u = sm[i] - s[k];
                S0 += 1.0;
                S1 += u;
                S2 += u * u;
                P0 += ph[i];
                P1 += u * ph[i];
                ++c;
            }
            double det = S0 * S2 - S1 * S1;
            kappa[k] = c >= MIN_CHORDS && det > 0.0 ? (S0 * P1 - S1 * P0) / det : NAN;
        }
    }
    free(sm);
    free(ph);
    return rc;
}

arch_status fit_shapes_profile(const fit_shapes *sh, const fit_curvature_opts *o,
                               fit_profile *out, arch_error *err)
{
    fit_profile_init(out);
    if (!(o->window_um > 0.0 && o->window_um <= 1000.0))
        return arch_error_set(err, ARCH_EINVAL, "window_um", "window_um must be in (0, 1000] um");
    if (!(o->ds_um > 0.0 && o->ds_um <= 100.0))
        return arch_error_set(err, ARCH_EINVAL, "ds_um", "ds_um must be in (0, 100] um");
    if (!(o->min_cover > 0.0 && o->min_cover <= 1.0))
        return arch_error_set(err, ARCH_EINVAL, "min_cover", "min_cover must be in (0, 1]");
    if (!sh || sh->n_frames == 0)
        return arch_error_set(err, ARCH_EINVAL, "frame", "no frames");
    double Lmax = 0.0;
    for (size_t f = 0; f < sh->n_frames; ++f) {
        size_t a = sh->start[f], n = sh->start[f + 1] - a;
        double L = fit_curve_length(sh->x_um + a, sh->y_um + a, n);
        Lmax = L > Lmax ? L : Lmax;
    }
    size_t m = (size_t)floor(Lmax / o->ds_um) + 1;
    if (m > FIT_MAX_ROWS)
        return arch_error_set(err, ARCH_EINVAL, "ds_um",
                              "ds_um gives more than 2000000 grid points");
    double *s = malloc(m * sizeof *s), *k = malloc(m * sizeof *k), *sum = calloc(m, sizeof *sum);
    size_t *cnt = calloc(m, sizeof *cnt);
    arch_status rc =
        (s && k && sum && cnt) ? ARCH_OK : arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    for (size_t j = 0; rc == ARCH_OK && j < m; ++j)
        s[j] = (double)j * o->ds_um;
    for (size_t f = 0; rc == ARCH_OK && f < sh->n_frames; ++f) {
        size_t a = sh->start[f], n = sh->start[f + 1] - a;
        double L = fit_curve_length(sh->x_um + a, sh->y_um + a, n);
        size_t mf = (size_t)floor(L / o->ds_um) + 1;
        mf = mf > m ? m : mf;
        rc = fit_curve_curvature(sh->x_um + a, sh->y_um + a, n, o->window_um, s, mf, k, err);
        for (size_t j = 0; rc == ARCH_OK && j < mf; ++j) {
            if (isfinite(k[j])) {
                sum[j] += fabs(k[j]);
                cnt[j]++;
            }
        }
    }
    /* the covered run of grid points: from the first covered one (the window may be too short
     * for the first points) while covered */
    size_t first = 0, used = 0;
    double need = o->min_cover * (double)sh->n_frames;
#define COVERED(j) ((double)cnt[j] >= need && cnt[j] > 0)
    while (rc == ARCH_OK && first < m && !COVERED(first))
        ++first;
    while (rc == ARCH_OK && first + used < m && COVERED(first + used))
        ++used;
#undef COVERED
    if (rc == ARCH_OK && used < FIT_MIN_POINTS)
        rc = arch_error_set(err, ARCH_EINVAL, "frame",
                  "the frames cover fewer than 4 points of the arclength grid (shorter than "
                  "3 ds_um, or fewer points than the window needs)");
    if (rc == ARCH_OK) {
        out->s_um = malloc(used * sizeof *out->s_um);
        out->kappa_per_um = malloc(used * sizeof *out->kappa_per_um);
        if (!out->s_um || !out->kappa_per_um) {
            fit_profile_fini(out);
            rc = arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
        }
    }
    if (rc == ARCH_OK) {
        out->n = used;
        for (size_t j = 0; j < used; ++j) {
            out->s_um[j] = s[first + j];
            out->kappa_per_um[j] = sum[first + j] / (double)cnt[first + j];
        }
    }
    free(s);
    free(k);
    free(sum);
    free(cnt);
    return rc;
}
