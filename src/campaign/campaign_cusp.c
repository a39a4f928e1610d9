/*
 * cusp.c — the branches and folds of continuation paths (contract and definitions in cusp.h).
 */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>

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

/* The step of direction dir at kappa: its usable point of the highest pass (the first of them),
 * whatever its segment (a path restarted after a failed step goes on from its restart); NULL if
 * none. */
static const cusp_point *at(const cusp_point *p, size_t n, int dir, double kappa)
{
    const cusp_point *best = NULL;
    for (size_t i = 0; i < n; ++i)
        if (p[i].dir == dir && same_kappa(p[i].kappa, kappa) &&
            usable(&p[i]) && (!best || p[i].pass > best->pass))
            best = &p[i];
    return best;
}

/* A point of an up or down path that is the step of its direction at its kappa. */
static int is_step(const cusp_point *p, size_t n, const cusp_point *q)
{
    return q->dir != CUSP_FRESH && at(p, n, q->dir, q->kappa) == q;
}

/* The nearest kappa direction dir (a step that ended ok) visited beyond k: above (sign +1) or
 * below (-1). */
static double next_visited(const cusp_point *p, size_t n, int dir, double k, int sign)
{
    double best = NAN;
    for (size_t i = 0; i < n; ++i) {
        if (p[i].dir != dir || !usable(&p[i]))
            continue; /* a step not run (or failed) does not bound a fold */
        double d = sign * (p[i].kappa - k);
        if (d > 1e-9 * fmax(1.0, fabs(k)) && (isnan(best) || d < sign * (best - k)))
            best = p[i].kappa;
    }
    return best;
}

/* The tolerance two points' periods are compared to: tol, or the sum of the two runs' own
 * period drift (period_change of a run that stopped before it was periodic) when larger. */
static double pair_tol(const cusp_point *a, const cusp_point *b, double tol)
{
    double da = isfinite(a->period_change) ? a->period_change : 0.0;
    double db = isfinite(b->period_change) ? b->period_change : 0.0;
    return fmax(tol, da + db);
}

/* A point that is not a path's step: the sheet of a continuation beat at its kappa that it
 * equals; unknown when there is none to compare with or none has a sheet. */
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
        if (!cusp_distinct(c->period, q->period, pair_tol(c, q, tol)))
            return c->branch;
    }
    return compared ? CUSP_BRANCH_OTHER : ARCH_BRANCH_UNKNOWN;
}

typedef struct {
    double kappa, ratio; /* ratio: the longer period over the shorter (two beats) */
    int two, up_slower;
} pair;

static int pair_cmp(const void *a, const void *b)
{
    const pair *x = a, *y = b;
    return x->kappa < y->kappa ? -1 : x->kappa > y->kappa;
}

/* The kappa visited both ways (by steps that ended ok with a period), ascending, into q (n
 * entries at most); returns how many. */
static size_t pairs(const cusp_point *p, size_t n, double tol, pair *q)
{
    size_t m = 0;
    for (size_t i = 0; i < n; ++i) {
        if (p[i].dir != CUSP_UP || !is_step(p, n, &p[i]))
            continue;
        const cusp_point *d = at(p, n, CUSP_DOWN, p[i].kappa);
        if (!d)
            continue;
        pair *e = &q[m++];
        e->kappa = p[i].kappa;
        e->two = cusp_distinct(p[i].period, d->period, pair_tol(&p[i], d, tol));
        e->up_slower = p[i].vsl < d->vsl;
        e->ratio = fmax(p[i].period, d->period) / fmin(p[i].period, d->period);
    }
    qsort(q, m, sizeof *q, pair_cmp);
    return m;
}

void cusp_analyse(cusp_point *p, size_t n, double same_tol, cusp_folds *f)
{
    f->n_two = f->loops = f->n_other = 0;
    f->two_lo = f->two_hi = NAN;
    f->reversed = 0;
    f->up_from = f->up_to = f->down_from = f->down_to = NAN;
    for (size_t i = 0; i < n; ++i)
        p[i].branch = ARCH_BRANCH_UNKNOWN;
    pair *q = malloc((n ? n : 1) * sizeof *q);
    if (!q)
        return; /* out of memory: nothing resolved, every branch unknown */
    size_t m = pairs(p, n, same_tol, q);
    /* Loops: maximal runs of kappa with two beats among the kappa visited both ways; the
     * cusp's is the one with the largest period ratio. */
    double best = -1.0;
    for (size_t i = 0; i < m;) {
        if (!q[i].two) {
            ++i;
            continue;
        }
        size_t e = i;
        double r = 0.0;
        while (e < m && q[e].two)
            r = fmax(r, q[e++].ratio);
        f->n_two += e - i;
        f->loops++;
        if (r > best) {
            if (best >= 0.0 && f->n_other < CUSP_MAX_LOOPS) {
                f->other_lo[f->n_other] = f->two_lo;
                f->other_hi[f->n_other++] = f->two_hi;
            }
            best = r;
            f->two_lo = q[i].kappa;
            f->two_hi = q[e - 1].kappa;
            f->reversed = 0;
            for (size_t k = i; k < e; ++k)
                f->reversed |= !q[k].up_slower;
        } else if (f->n_other < CUSP_MAX_LOOPS) {
            f->other_lo[f->n_other] = q[i].kappa;
            f->other_hi[f->n_other++] = q[e - 1].kappa;
        }
        i = e;
    }
    free(q);
    if (f->loops == 0)
        return;
    f->up_from = f->two_hi;
    f->up_to = next_visited(p, n, CUSP_UP, f->two_hi, +1);
    f->down_from = f->two_lo;
    f->down_to = next_visited(p, n, CUSP_DOWN, f->two_lo, -1);
    if (f->reversed)
        return;
    for (size_t i = 0; i < n; ++i) {
        cusp_point *c = &p[i];
        if (!is_step(p, n, c))
            continue;
        if (c->dir == CUSP_UP)
            c->branch = c->kappa <= f->two_hi ? ARCH_BRANCH_LOWER : ARCH_BRANCH_UPPER;
        else
            c->branch = c->kappa >= f->two_lo ? ARCH_BRANCH_UPPER : ARCH_BRANCH_LOWER;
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
