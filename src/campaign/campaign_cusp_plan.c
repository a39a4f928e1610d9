/*
 * campaign_cusp_plan.c — the cusp surface's plan: which continuation step comes next, from
 * which parent, and what a step that did not end ok does to its path (contract in cusp.h,
 * "The surface"); the fresh-start cells of a sweep table.
 *
 * DESIGN
 *   The plan is a cursor over the paths of one M at a time (coarse up, coarse down, then the
 *   second pass's up and down), handing out one step and waiting for how it ended, so the
 *   caller decides how a step is made (in process from a steps directory, or as a job) and the
 *   order of steps, their parents and hence their keys are the same whoever makes them. The
 *   steps are kept in the order they were handed out: the second pass reads each coarse path
 *   back in its own order.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cusp.h"

/* What comes after the path in progress (cusp_surface.phase). */
enum { PH_UP = 0, PH_DOWN, PH_REFINE, PH_FINE_UP, PH_FINE_DOWN, PH_M_END };

static double num(const char *s)
{
    double v;
    return campaign_parse_real(s, &v) == 0 ? v : NAN;
}

static int same_kappa(double a, double b)
{
    return fabs(a - b) <= 1e-9 * fmax(1.0, fabs(b));
}

arch_status cusp_kappa_check(const campaign_axis *ks, arch_error *err)
{
    for (size_t i = 1; i < ks->n; ++i)
        if (!(num(ks->values[i]) > num(ks->values[i - 1])))
            return arch_error_set(err, ARCH_EINVAL, "kappa",
                                  "values must increase (%s after %s)", ks->values[i],
                                  ks->values[i - 1]);
    if (ks->n < 2)
        return arch_error_set(err, ARCH_EINVAL, "kappa", "needs at least two values");
    if (ks->n > CUSP_MAX_KAPPA)
        return arch_error_set(err, ARCH_EINVAL, "kappa", "has %zu values, at most %d", ks->n,
                              CUSP_MAX_KAPPA);
    return ARCH_OK;
}

arch_status cusp_surface_init(cusp_surface *s, campaign_axis *ms, campaign_axis *ks,
                              double refine, double same_tol, arch_error *err)
{
    memset(s, 0, sizeof *s);
    s->ms = *ms;
    s->ks = *ks;
    memset(ms, 0, sizeof *ms);
    memset(ks, 0, sizeof *ks);
    s->refine = refine;
    s->same_tol = same_tol;
    s->pending = s->start = s->cur = CUSP_NO_STEP;
    size_t n_m = s->ms.n ? s->ms.n : 1;
    s->mv = calloc(n_m, sizeof *s->mv);
    s->folds = calloc(n_m, sizeof *s->folds);
    s->fine_lo = malloc(n_m * sizeof *s->fine_lo);
    s->fine_hi = malloc(n_m * sizeof *s->fine_hi);
    s->down = malloc((s->ks.n ? s->ks.n : 1) * sizeof *s->down);
    if (!s->mv || !s->folds || !s->fine_lo || !s->fine_hi || !s->down)
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
    for (size_t i = 0; i < s->ms.n; ++i) {
        s->mv[i] = num(s->ms.values[i]);
        s->fine_lo[i] = s->fine_hi[i] = NAN;
    }
    for (size_t i = 0; i < s->ks.n; ++i)
        s->down[i] = s->ks.values[s->ks.n - 1 - i];
    return ARCH_OK;
}

void cusp_surface_fini(cusp_surface *s)
{
    campaign_axis_fini(&s->ms);
    campaign_axis_fini(&s->ks);
    campaign_axis_fini(&s->fine);
    free(s->mv);
    free(s->steps);
    free(s->folds);
    free(s->fine_lo);
    free(s->fine_hi);
    free(s->down);
    free(s->fine_down);
    memset(s, 0, sizeof *s);
}

/* A new step (zeroed, its outcome unknown) at the end: its index, or CUSP_NO_STEP. */
static size_t step_add(cusp_surface *s)
{
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 256;
        cusp_step *g = realloc(s->steps, cap * sizeof *g);
        if (!g)
            return CUSP_NO_STEP;
        s->steps = g;
        s->cap = cap;
    }
    cusp_step *r = &s->steps[s->n];
    memset(r, 0, sizeof *r);
    campaign_step_init(&r->step);
    return s->n++;
}

static void not_run(cusp_step *r)
{
    snprintf(r->step.row.status, sizeof r->step.row.status, "%s", "not_run");
}

static void path_begin(cusp_surface *s, int dir, int pass, char **vals, size_t n, size_t start,
                       int segment)
{
    s->dir = dir;
    s->pass = pass;
    s->vals = vals;
    s->n_vals = n;
    s->i = 0;
    s->start = start;
    s->cur = CUSP_NO_STEP;
    s->have = s->stuck = 0;
    s->segment = segment;
}

/* The coarse step of M index mi, direction dir, at kappa k; NULL if none. */
static const cusp_step *find_coarse(const cusp_surface *s, size_t mi, int dir, double k)
{
    for (size_t i = 0; i < s->n; ++i)
        if (s->steps[i].m == mi && s->steps[i].dir == dir && s->steps[i].pass == 0 &&
            same_kappa(s->steps[i].k, k))
            return &s->steps[i];
    return NULL;
}

/* The jump interval of the coarse path of M index mi in direction dir: (lo, hi), or 0. */
static int jump_interval(const cusp_surface *s, size_t mi, int dir, double *lo, double *hi)
{
    double T[CUSP_MAX_KAPPA] = {0}, K[CUSP_MAX_KAPPA] = {0};
    size_t n = 0;
    for (size_t i = 0; i < s->n && n < CUSP_MAX_KAPPA; ++i) {
        const cusp_step *r = &s->steps[i];
        if (r->m != mi || r->dir != dir || r->pass != 0)
            continue;
        T[n] = arch_status_named(r->step.row.status) == ARCH_OK ? r->step.row.period : NAN;
        K[n++] = r->k;
    }
    size_t at = cusp_largest_jump(T, n);
    if (at >= n)
        return 0;
    *lo = fmin(K[at], K[at + 1]);
    *hi = fmax(K[at], K[at + 1]);
    return 1;
}

/* The second pass at the current M: its interval and values, *run 1 when there is one to run.
 * ARCH_OK, or the failure of making its values (err filled). */
static arch_status refine_plan(cusp_surface *s, int *run, arch_error *err)
{
    size_t mi = s->at_m;
    double ulo, uhi, dlo, dhi;
    *run = 0;
    int hu = jump_interval(s, mi, CUSP_UP, &ulo, &uhi);
    int hd = jump_interval(s, mi, CUSP_DOWN, &dlo, &dhi);
    if (!hu && !hd)
        return ARCH_OK;
    s->lo = hu && hd ? fmin(ulo, dlo) : hu ? ulo : dlo;
    s->hi = hu && hd ? fmax(uhi, dhi) : hu ? uhi : dhi;
    s->fine_lo[mi] = s->lo;
    s->fine_hi[mi] = s->hi;
    double h = s->refine, a = s->lo + h, b = s->hi - h;
    if (b < a - 1e-9 * h)
        return ARCH_OK;
    char spec[256];
    snprintf(spec, sizeof spec, "params.kappa_c=%.12g:%.12g:%.12g", a, h, b);
    campaign_axis_fini(&s->fine);
    free(s->fine_down);
    s->fine_down = NULL;
    arch_error local;
    arch_status st = campaign_axis_parse(&s->fine, spec, err ? err : &local);
    s->fine.path = NULL; /* it pointed into spec; only the values are used */
    s->fine.path_len = 0;
    if (st != ARCH_OK)
        return st;
    s->fine_down = malloc((s->fine.n ? s->fine.n : 1) * sizeof *s->fine_down);
    if (!s->fine_down)
        return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
    for (size_t i = 0; i < s->fine.n; ++i)
        s->fine_down[i] = s->fine.values[s->fine.n - 1 - i];
    *run = 1;
    return ARCH_OK;
}

/* Begin the second pass's path of direction dir from the coarse step at its end of the
 * interval, when that step ended ok. */
static void fine_begin(cusp_surface *s, int dir)
{
    const cusp_step *from = find_coarse(s, s->at_m, dir, dir == CUSP_UP ? s->lo : s->hi);
    if (!from || arch_status_named(from->step.row.status) != ARCH_OK)
        return;
    path_begin(s, dir, 1, dir == CUSP_UP ? s->fine.values : s->fine_down, s->fine.n,
               (size_t)(from - s->steps), from->segment);
}

arch_status cusp_surface_next(cusp_surface *s, cusp_next *next, arch_error *err)
{
    memset(next, 0, sizeof *next);
    next->from = next->step = CUSP_NO_STEP;
    for (;;) {
        if (s->at_m >= s->ms.n) {
            next->kind = CUSP_NEXT_DONE;
            return ARCH_OK;
        }
        if (s->i < s->n_vals) { /* the path in progress */
            size_t k = step_add(s);
            if (k == CUSP_NO_STEP)
                return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
            cusp_step *r = &s->steps[k];
            r->m = s->at_m;
            snprintf(r->kappa, sizeof r->kappa, "%s", s->vals[s->i]);
            r->k = num(s->vals[s->i]);
            r->dir = s->dir;
            r->pass = s->pass;
            r->order = s->i;
            r->segment = s->segment;
            if (s->stuck || s->stopping) {
                not_run(r);
                ++s->i;
                continue;
            }
            size_t from = s->i == 0 ? s->start : s->have ? s->cur : CUSP_NO_STEP;
            if (s->i > 0 && !s->have) {
                if (s->pass == 1) { /* a fine path does not restart */
                    s->stuck = 1;
                    not_run(r);
                    ++s->i;
                    continue;
                }
                r->segment = ++s->segment;
            }
            s->pending = k;
            *next = (cusp_next){.kind = CUSP_NEXT_STEP,
                                .m = s->at_m,
                                .step = k,
                                .from = from,
                                .m_value = s->ms.values[s->at_m],
                                .kappa = r->kappa};
            return ARCH_OK;
        }
        s->n_vals = 0;
        switch (s->phase) {
        case PH_UP:
            path_begin(s, CUSP_UP, 0, s->ks.values, s->ks.n, CUSP_NO_STEP, 0);
            s->phase = PH_DOWN;
            break;
        case PH_DOWN:
            path_begin(s, CUSP_DOWN, 0, s->down, s->ks.n, CUSP_NO_STEP, 0);
            s->phase = s->refine > 0 ? PH_REFINE : PH_M_END;
            break;
        case PH_REFINE: {
            int run;
            arch_status st = refine_plan(s, &run, err);
            if (st != ARCH_OK)
                return st;
            s->phase = run ? PH_FINE_UP : PH_M_END;
            break;
        }
        case PH_FINE_UP:
            fine_begin(s, CUSP_UP);
            s->phase = PH_FINE_DOWN;
            break;
        case PH_FINE_DOWN:
            fine_begin(s, CUSP_DOWN);
            s->phase = PH_M_END;
            break;
        default: /* PH_M_END */
            *next = (cusp_next){.kind = CUSP_NEXT_M_DONE,
                                .m = s->at_m,
                                .step = CUSP_NO_STEP,
                                .from = CUSP_NO_STEP};
            ++s->at_m;
            s->phase = PH_UP;
            return ARCH_OK;
        }
    }
}

void cusp_surface_ended(cusp_surface *s, cusp_step_end how)
{
    size_t k = s->pending;
    s->pending = CUSP_NO_STEP;
    if (k == CUSP_NO_STEP)
        return;
    ++s->i;
    switch (how) {
    case CUSP_STEP_OK:
        s->have = 1;
        s->cur = k;
        break;
    case CUSP_STEP_FAILED:
        s->have = 0;
        s->cur = CUSP_NO_STEP;
        break;
    default: /* CUSP_STEP_MISSING: the step says not_run already */
        s->stuck = 1;
        break;
    }
}

void cusp_surface_stop(cusp_surface *s)
{
    s->stopping = 1;
}

static void copy_cell(char *dst, size_t cap, const render_table *t, size_t row, int col)
{
    snprintf(dst, cap, "%s", render_table_cell(t, row, col));
}

static double num_cell(const render_table *t, size_t row, const char *name)
{
    return num(render_table_cell(t, row, render_table_column(t, name)));
}

arch_status cusp_surface_add_fresh(cusp_surface *s, const render_table *t, arch_error *err)
{
    int cm = render_table_column(t, "params.M"), ck = render_table_column(t, "params.kappa_c");
    int cs = render_table_column(t, "status"), cp = render_table_column(t, "period_tau_d");
    if (cm < 0 || ck < 0 || cs < 0 || cp < 0)
        return arch_error_set(err, ARCH_EINVAL, NULL,
                              "needs the columns params.M, params.kappa_c, status and "
                              "period_tau_d (a sweep table.csv)");
    for (size_t row = 1; row < t->n_rows; ++row) {
        double m = num(render_table_cell(t, row, cm));
        size_t mi = 0;
        while (mi < s->ms.n && !(fabs(s->mv[mi] - m) <= 1e-9 * fmax(1.0, fabs(m))))
            ++mi;
        if (mi == s->ms.n)
            continue;
        size_t k = step_add(s);
        if (k == CUSP_NO_STEP)
            return arch_error_set(err, ARCH_ENOMEM, NULL, "out of memory");
        cusp_step *r = &s->steps[k];
        r->m = mi;
        r->dir = CUSP_FRESH;
        copy_cell(r->kappa, sizeof r->kappa, t, row, ck);
        r->k = num(r->kappa);
        r->order = row - 1;
        campaign_row *w = &r->step.row;
        r->step.run = 1;
        copy_cell(w->status, sizeof w->status, t, row, cs);
        copy_cell(w->stop_reason, sizeof w->stop_reason, t, row,
                  render_table_column(t, "stop_reason"));
        copy_cell(w->beat_class, sizeof w->beat_class, t, row,
                  render_table_column(t, "beat_class"));
        copy_cell(r->step.key, sizeof r->step.key, t, row, render_table_column(t, "key"));
        w->period = num(render_table_cell(t, row, cp));
        w->vsl = num_cell(t, row, "vsl_per_beat_L");
        w->wavenumber = num_cell(t, row, "wavenumber_per_L");
        w->yaw = num_cell(t, row, "yaw_rad");
        w->amplitude = num_cell(t, row, "amplitude_L");
        w->beats = num_cell(t, row, "beats_simulated");
        w->wall = num_cell(t, row, "wall_s");
    }
    return ARCH_OK;
}
