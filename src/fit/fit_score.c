/*
 * fit_score.c — the comparison of a simulated mean |kappa| profile with a tracked one, the
 * search over the flagellum length, the ranking and the refinement plan (fit.h).
 *
 * DESIGN. The simulated profile is Q + 1 values on s = j/Q in flagellum lengths; at length l it
 * is the function s_um -> kappa(s_um / l) / l, piecewise linear between the joints. It is read
 * at the tracked points only, so a tracking that lost the distal end compares the proximal part
 * alone, as the paper does ("subsample up to the length of the experimental flagellum"). The
 * length enters both the arclength scale and the curvature scale, so the objective is not
 * convex in l; a 0.1 um scan finds the basin and a golden-section search polishes it (the
 * objective is smooth between the joints' crossings of the tracked points).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit.h"

#define SCAN_STEP_UM 0.1  /* length scan spacing */
#define GOLDEN_ITERS 40   /* golden-section steps: 0.2 um * 0.618^40, far below rounding */
#define SAME_REL 1e-9     /* two axis values closer than this (relative) are one grid value */

int fit_rank_parse(const char *name, fit_rank *out)
{
    if (strcmp(name, "ssd") == 0)
        *out = FIT_RANK_SSD;
    else if (strcmp(name, "rbar") == 0)
        *out = FIT_RANK_RBAR;
    else
        return -1;
    return 0;
}

const char *fit_rank_name(fit_rank r)
{
    return r == FIT_RANK_RBAR ? "rbar" : "ssd";
}

void fit_opts_default(fit_opts *o)
{
    o->l_min_um = FIT_L_MIN_UM;
    o->l_max_um = FIT_L_MAX_UM;
    o->rank = FIT_RANK_SSD;
}

arch_status fit_opts_validate(const fit_opts *o, arch_error *err)
{
    const char *field = NULL;
    if (!(isfinite(o->l_min_um) && o->l_min_um > 0.0 && o->l_min_um <= 1e4))
        field = "l_min_um";
    else if (!(isfinite(o->l_max_um) && o->l_max_um >= o->l_min_um && o->l_max_um <= 1e4))
        field = "l_max_um";
    if (!field)
        return ARCH_OK;
    if (err) {
        arch_error_clear(err);
        err->code = ARCH_EINVAL;
        strncpy(err->field, field, sizeof err->field - 1);
        strncpy(err->message, "the length range needs 0 < l_min_um <= l_max_um <= 10000 (um)",
                sizeof err->message - 1);
    }
    return ARCH_EINVAL;
}

/* The simulated profile at arclength u (in L), linear between points; u inside [s0, s_{n-1}]. */
static double interp(const double *s, const double *k, size_t n, double u, size_t *hint)
{
    size_t i = *hint;
    if (i >= n - 1 || s[i] > u)
        i = 0;
    while (i + 2 < n && s[i + 1] < u)
        ++i;
    *hint = i;
    double w = s[i + 1] > s[i] ? (u - s[i]) / (s[i + 1] - s[i]) : 0.0;
    w = w < 0.0 ? 0.0 : w > 1.0 ? 1.0 : w;
    return (1.0 - w) * k[i] + w * k[i + 1];
}

int fit_score_at(const double *s_L, const double *kappa_per_L, size_t n, const fit_profile *exp,
                 double l_um, fit_score *out)
{
    if (n < 2 || !exp || exp->n == 0 || !(l_um > 0.0))
        return -1;
    /* 1e-12 relative: a tracked point exactly at the tip survives the division */
    if (exp->s_um[exp->n - 1] / l_um > s_L[n - 1] * (1.0 + 1e-12) ||
        exp->s_um[0] / l_um < s_L[0] * (1.0 - 1e-12) - 1e-15)
        return -1;
    double ssd = 0.0, norm = 0.0;
    size_t hint = 0;
    for (size_t i = 0; i < exp->n; ++i) {
        double ks = fabs(interp(s_L, kappa_per_L, n, exp->s_um[i] / l_um, &hint)) / l_um;
        double d = ks - exp->kappa_per_um[i];
        ssd += d * d;
        norm += ks * ks;
    }
    if (!(norm > 0.0) || !isfinite(ssd))
        return -1;
    out->l_um = l_um;
    out->ssd = ssd;
    out->rbar = sqrt(ssd) / sqrt(norm);
    out->n_used = exp->n;
    return 0;
}

double fit_score_value(const fit_score *s, fit_rank rank)
{
    return rank == FIT_RANK_RBAR ? s->rbar : s->ssd;
}

/* The objective at l, +inf where infeasible. */
static double objective(const double *s_L, const double *k, size_t n, const fit_profile *exp,
                        double l, fit_rank rank, fit_score *sc)
{
    return fit_score_at(s_L, k, n, exp, l, sc) == 0 ? fit_score_value(sc, rank) : INFINITY;
}

int fit_score_best(const double *s_L, const double *kappa_per_L, size_t n,
                   const fit_profile *exp, const fit_opts *o, fit_score *out)
{
    double lo = o->l_min_um, hi = o->l_max_um;
    size_t steps = (size_t)ceil((hi - lo) / SCAN_STEP_UM);
    double best = INFINITY, best_l = lo;
    fit_score sc;
    for (size_t i = 0; i <= steps; ++i) {
        double l = i == steps ? hi : lo + (double)i * SCAN_STEP_UM;
        double v = objective(s_L, kappa_per_L, n, exp, l, o->rank, &sc);
        if (v < best) {
            best = v;
            best_l = l;
        }
    }
    if (!isfinite(best))
        return -1;
    /* Golden section on [best_l - step, best_l + step] within the range; keep the scan's point
     * unless the polished one is better. */
    double a = fmax(lo, best_l - SCAN_STEP_UM), b = fmin(hi, best_l + SCAN_STEP_UM);
    const double g = 0.5 * (sqrt(5.0) - 1.0);
    double c = b - g * (b - a), d = a + g * (b - a);
    double fc = objective(s_L, kappa_per_L, n, exp, c, o->rank, &sc);
    double fd = objective(s_L, kappa_per_L, n, exp, d, o->rank, &sc);
    for (int it = 0; it < GOLDEN_ITERS; ++it) {
        if (fc <= fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = objective(s_L, kappa_per_L, n, exp, c, o->rank, &sc);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = objective(s_L, kappa_per_L, n, exp, d, o->rank, &sc);
        }
    }
    double lg = fc <= fd ? c : d;
    if (fmin(fc, fd) < best)
        best_l = lg;
    return fit_score_at(s_L, kappa_per_L, n, exp, best_l, out);
}

/* ---- ranking ------------------------------------------------------------------------------- */

static int cmp_candidates(const void *pa, const void *pb)
{
    const fit_candidate *a = pa, *b = pb;
    if (a->objective < b->objective)
        return -1;
    if (a->objective > b->objective)
        return 1;
    return strcmp(a->key, b->key);
}

void fit_candidates_sort(fit_candidate *c, size_t n, fit_rank rank)
{
    for (size_t i = 0; i < n; ++i)
        c[i].objective = fit_score_value(&c[i].score, rank);
    if (n > 1)
        qsort(c, n, sizeof *c, cmp_candidates);
}

/* ---- refinement ---------------------------------------------------------------------------- */

static int same_value(double a, double b)
{
    return fabs(a - b) <= SAME_REL * fmax(fabs(a), fabs(b));
}

/* Half the distance from v to the nearest other value of the axis among the family, or 0. */
static double half_gap(const fit_candidate *c, size_t n, const char *family, double v, int axis)
{
    double gap = INFINITY;
    for (size_t i = 0; i < n; ++i) {
        if (strcmp(c[i].family, family) != 0)
            continue;
        double u = axis ? c[i].kappa_c : c[i].M;
        if (!same_value(u, v))
            gap = fmin(gap, fabs(u - v));
    }
    return isfinite(gap) ? 0.5 * gap : 0.0;
}

void fit_plan_neighbours(const fit_candidate *c, size_t n, size_t best, double default_dM,
                         double default_dk, fit_point out[8], size_t *n_out, double *dM_out,
                         double *dk_out)
{
    *n_out = 0;
    if (best >= n)
        return;
    const fit_candidate *b = &c[best];
    double dM = half_gap(c, n, b->family, b->M, 0), dk = half_gap(c, n, b->family, b->kappa_c, 1);
    if (!(dM > 0.0))
        dM = default_dM;
    if (!(dk > 0.0))
        dk = default_dk;
    if (dM_out)
        *dM_out = dM;
    if (dk_out)
        *dk_out = dk;
    for (int i = -1; i <= 1; ++i) {
        for (int j = -1; j <= 1; ++j) {
            if (i == 0 && j == 0)
                continue;
            fit_point p = {b->M + i * dM, b->kappa_c + j * dk};
            out[(*n_out)++] = p;
        }
    }
}
