/*
 * cusp.c — the branches and folds of continuation paths (contract and definitions in cusp.h).
 */
#include <math.h>
#include <stddef.h>

#include "cusp.h"

int cusp_distinct(double a, double b, double tol)
{
    if (!isfinite(a) || !isfinite(b) || !(a > 0.0) || !(b > 0.0))
        return 0;
    return fabs(a - b) > tol * fmin(a, b);
}

static int same_kappa(double a, double b)
{
    return fabs(a - b) <= 1e-9 * fmax(1.0, fabs(a));
}

static int usable(const cusp_point *q)
{
    return q->ok && isfinite(q->period) && q->period > 0.0;
}

/* The step of direction dir at kappa: its usable point of segment 0 and the highest pass (the
 * first of them); NULL if none. */
static const cusp_point *at(const cusp_point *p, size_t n, int dir, double kappa)
{
    const cusp_point *best = NULL;
    for (size_t i = 0; i < n; ++i)
        if (p[i].dir == dir && p[i].segment == 0 && same_kappa(p[i].kappa, kappa) &&
            usable(&p[i]) && (!best || p[i].pass > best->pass))
            best = &p[i];
    return best;
}

/* A point of an up or down path that is the step of its direction at its kappa. */
static int is_step(const cusp_point *p, size_t n, const cusp_point *q)
{
    return q->dir != CUSP_FRESH && at(p, n, q->dir, q->kappa) == q;
}

/* The nearest kappa direction dir (segment 0) visited beyond k: above (sign +1) or below (-1). */
static double next_visited(const cusp_point *p, size_t n, int dir, double k, int sign)
{
    double best = NAN;
    for (size_t i = 0; i < n; ++i) {
        if (p[i].dir != dir || p[i].segment != 0)
            continue;
        double d = sign * (p[i].kappa - k);
        if (d > 1e-9 * fmax(1.0, fabs(k)) && (isnan(best) || d < sign * (best - k)))
            best = p[i].kappa;
    }
    return best;
}

/* A point that is not on a segment-0 path: the sheet of a continuation beat at its kappa that
 * it equals; unknown when there is none to compare with or none has a sheet. */
static int match(const cusp_point *p, size_t n, const cusp_point *q, double tol)
{
    if (!usable(q))
        return ARCH_BRANCH_UNKNOWN;
    int compared = 0;
    for (int dir = CUSP_UP; dir <= CUSP_DOWN; ++dir) {
        const cusp_point *c = at(p, n, dir, q->kappa);
        if (!c || c->branch == ARCH_BRANCH_UNKNOWN)
            continue;
        compared = 1;
        if (!cusp_distinct(c->period, q->period, tol))
            return c->branch;
    }
    return compared ? CUSP_BRANCH_OTHER : ARCH_BRANCH_UNKNOWN;
}

void cusp_analyse(cusp_point *p, size_t n, double same_tol, cusp_folds *f)
{
    f->n_two = 0;
    f->two_lo = f->two_hi = NAN;
    f->contiguous = 1;
    f->reversed = 0;
    f->up_from = f->up_to = f->down_from = f->down_to = NAN;
    for (size_t i = 0; i < n; ++i)
        p[i].branch = ARCH_BRANCH_UNKNOWN;
    /* Kappa values with two beats: each up point against the down point at its kappa. */
    for (size_t i = 0; i < n; ++i) {
        if (p[i].dir != CUSP_UP || !is_step(p, n, &p[i]))
            continue;
        const cusp_point *d = at(p, n, CUSP_DOWN, p[i].kappa);
        if (!d || !cusp_distinct(p[i].period, d->period, same_tol))
            continue;
        ++f->n_two;
        if (isnan(f->two_lo) || p[i].kappa < f->two_lo)
            f->two_lo = p[i].kappa;
        if (isnan(f->two_hi) || p[i].kappa > f->two_hi)
            f->two_hi = p[i].kappa;
        if (!(p[i].vsl < d->vsl))
            f->reversed = 1;
    }
    if (f->n_two == 0)
        return;
    /* Inside [two_lo, two_hi]: a kappa visited both ways with one beat breaks the interval. */
    for (size_t i = 0; i < n; ++i) {
        if (p[i].dir != CUSP_UP || !is_step(p, n, &p[i]) || p[i].kappa < f->two_lo ||
            p[i].kappa > f->two_hi)
            continue;
        const cusp_point *d = at(p, n, CUSP_DOWN, p[i].kappa);
        if (d && !cusp_distinct(p[i].period, d->period, same_tol))
            f->contiguous = 0;
    }
    f->up_from = f->two_hi;
    f->up_to = next_visited(p, n, CUSP_UP, f->two_hi, +1);
    f->down_from = f->two_lo;
    f->down_to = next_visited(p, n, CUSP_DOWN, f->two_lo, -1);
    if (f->reversed)
        return;
    for (size_t i = 0; i < n; ++i) {
        cusp_point *q = &p[i];
        if (!is_step(p, n, q))
            continue;
        if (q->kappa >= f->two_lo && q->kappa <= f->two_hi) {
            const cusp_point *o = at(p, n, q->dir == CUSP_UP ? CUSP_DOWN : CUSP_UP, q->kappa);
            if (o && !cusp_distinct(q->period, o->period, same_tol))
                continue; /* one beat inside the interval: no sheet */
        }
        if (q->dir == CUSP_UP)
            q->branch = q->kappa <= f->two_hi ? ARCH_BRANCH_LOWER : ARCH_BRANCH_UPPER;
        else
            q->branch = q->kappa >= f->two_lo ? ARCH_BRANCH_UPPER : ARCH_BRANCH_LOWER;
    }
    for (size_t i = 0; i < n; ++i)
        if (!is_step(p, n, &p[i]))
            p[i].branch = match(p, n, &p[i], same_tol);
}

size_t cusp_largest_jump(const double *period, size_t n)
{
    size_t best = n;
    double big = -1.0;
    for (size_t i = 0; i + 1 < n; ++i) {
        double a = period[i], b = period[i + 1];
        if (!isfinite(a) || !isfinite(b) || !(a > 0.0) || !(b > 0.0))
            continue;
        double j = fabs(log(b / a));
        if (j > big) {
            big = j;
            best = i;
        }
    }
    return best;
}

const char *cusp_branch_name(int branch)
{
    switch (branch) {
    case ARCH_BRANCH_LOWER:
        return "lower";
    case ARCH_BRANCH_UPPER:
        return "upper";
    case CUSP_BRANCH_OTHER:
        return "other";
    default:
        return "unknown";
    }
}
