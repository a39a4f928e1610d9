/*
 * analysis.c — beat detection and the metrics of the stable beat (arch.h, "Analysis").
 *
 * DESIGN. Both the incremental tracker and the after-the-fact metrics read the same phase signal
 * (kappa or m at s*, interpolated along s with the model.md 0 D10 end conventions) and find beats
 * as upward zero crossings, linearly interpolated in t [model.md 4.2]. The tracker keeps only the
 * last stable_beats + 1 crossing times and per-beat comparisons in fixed arrays, reading earlier
 * samples back from the caller's append-only arch_samples, so a push never allocates. The
 * metrics recompute everything from the samples, so a saved result gives the same answer as the
 * live run. Formulas are in docs/metrics.md.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis_int.h"

#define TWO_PI 6.28318530717958647692

/* ---- small shared helpers ----------------------------------------------------------------- */

size_t arch_an_interval(const double *t, size_t n, double tq)
{
    size_t lo = 0, hi = n - 1; /* invariant: answer in [lo, hi) */
    if (tq <= t[0])
        return 0;
    if (tq >= t[n - 1])
        return n - 2;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (t[mid] <= tq)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

double arch_an_profile(const double *v, size_t Q, double u)
{
    /* Knots at u = 0..Q: value v[0] at u = 0 and u = 1 (D10: kappa(0) := kappa_2), v[u-1] at
     * interior joints, 0 at u = Q (free end). */
    if (u <= 1.0)
        return v[0];
    if (u >= (double)Q)
        return 0.0;
    size_t k = (size_t)floor(u);
    double w = u - (double)k;
    double a = v[k - 1];
    double b = (k + 1 >= Q) ? 0.0 : v[k];
    return (1.0 - w) * a + w * b;
}

static double phase_signal(const arch_samples *s, size_t i, const arch_beat_opts *o)
{
    const double *base = (o->phase_signal == ARCH_PHASE_M) ? s->m : s->kappa;
    return arch_an_profile(base + i * (s->Q - 1), s->Q, o->phase_s * (double)s->Q);
}

/* One step of the crossing detector between (t0, s0) and (t1, s1). *armed is set when the signal
 * falls below -h and cleared by a crossing. Returns 1 and *tc on an upward crossing. */
static int crossing_step(int *armed, double h, double t0, double s0, double t1, double s1,
                         double *tc)
{
    if (*armed && s0 < 0.0 && s1 >= 0.0) {
        *tc = t0 + (-s0) / (s1 - s0) * (t1 - t0);
        *armed = 0;
        return 1;
    }
    if (s1 < -h)
        *armed = 1;
    return 0;
}

/* Body-frame shape psi_k = theta_k - theta_1 at time tq by linear interpolation (k = 1..Q-1,
 * 0-based). */
static double psi_at(const arch_samples *s, size_t a, double w, size_t k)
{
    const double *r0 = s->theta + a * s->Q, *r1 = r0 + s->Q;
    return (1.0 - w) * (r0[k] - r0[0]) + w * (r1[k] - r1[0]);
}

/* max over samples j in [j0, j1) with t_j in [c1, c2) and over k of |psi(t_j) - psi(c0 + f (c1 -
 * c0))|, f = (t_j - c1)/(c2 - c1): beat [c1, c2] against beat [c0, c1] at equal phase. Uses rows
 * 0..n_avail-1. NaN when no sample falls in the later beat (nothing to compare). */
static double shape_residual(const arch_samples *s, size_t n_avail, double c0, double c1, double c2,
                             size_t j0, size_t j1)
{
    double r = NAN;
    size_t Q = s->Q;
    for (size_t j = j0; j < j1; ++j) {
        double tj = s->t[j];
        if (tj < c1 || tj >= c2)
            continue;
        double ta = c0 + (tj - c1) / (c2 - c1) * (c1 - c0);
        size_t a = arch_an_interval(s->t, n_avail, ta);
        double w = (ta - s->t[a]) / (s->t[a + 1] - s->t[a]);
        const double *rb = s->theta + j * Q;
        double m = 0.0;
        for (size_t k = 1; k < Q; ++k) {
            double d = fabs((rb[k] - rb[0]) - psi_at(s, a, w, k));
            if (d > m)
                m = d;
        }
        if (!(r >= m))
            r = m;
    }
    return r;
}

/* ---- options ------------------------------------------------------------------------------ */

/* The options that are not scene fields, at their documented defaults (docs/metrics.md). */
static void beat_opts_fixed(arch_beat_opts *o)
{
    memset(o, 0, sizeof *o);
    o->phase_hysteresis = 0.0;
    o->still_windows = 3;
    o->sustain_periods = 2.0;
    o->casa_cross_tol = 1e-6;
    o->class_hyper_vcl = 150.0;
    o->class_hyper_lin = 0.5;
    o->class_hyper_alh = 7.0;
    o->class_rapid_vap = 25.0;
    o->class_progressive_vap = 5.0;
    o->branch = ARCH_BRANCH_UNKNOWN;
    o->class_penetrative_wavenumber = 1.5;
    o->class_penetrative_yaw = 0.45;
}

void arch_scene_beat_opts(const arch_scene *sc, arch_beat_opts *bo)
{
    const arch_run_opts *ro = &sc->run;
    beat_opts_fixed(bo);
    bo->phase_signal = ro->phase_signal;
    bo->phase_s = ro->phase_s;
    bo->stable_beats = ro->stable_beats;
    bo->period_tol = ro->period_tol;
    bo->periodicity_tol = ro->periodicity_tol;
    bo->amplitude_tol = ro->amplitude_tol;
    bo->max_beats = ro->max_beats;
    bo->still_window = ro->still_window;
    bo->still_psi_tol = ro->still_psi_tol;
    bo->still_m_tol = ro->still_m_tol;
    bo->still_x0_tol = ro->still_x0_tol;
    /* The CASA track follows the head centroid, a1 behind the joint (model.md 2.2). */
    bo->head_offset = sc->effects.head == ARCH_HEAD_ELLIPSOID ? sc->params.head_a1 : 0.0;
    bo->length_um = sc->units.length_um;
    bo->tau_d = sc->units.tau_d;
    bo->frame_rate = sc->units.frame_rate;
}

/* The defaults of the members that are scene fields (stop rules, units, the head offset) live
 * once, in the scene's field table (scene.c): the default options are those of the default
 * scene. */
void arch_beat_opts_init(arch_beat_opts *o)
{
    if (!o)
        return;
    arch_scene sc;
    arch_scene_init(&sc);
    arch_scene_beat_opts(&sc, o);
    arch_scene_fini(&sc);
}

static int nonneg(double v)
{
    return isfinite(v) && v >= 0.0;
}

static int positive(double v)
{
    return isfinite(v) && v > 0.0;
}

arch_status arch_beat_opts_validate(const arch_beat_opts *o, arch_error *err)
{
    if (!o)
        return arch_error_set(err, ARCH_EINVAL, "", "options are NULL");
    if (o->phase_signal != ARCH_PHASE_KAPPA && o->phase_signal != ARCH_PHASE_M)
        return arch_error_set(err, ARCH_EINVAL, "phase_signal", "phase_signal must be kappa or m");
    if (!(o->phase_s >= 0.0 && o->phase_s <= 1.0))
        return arch_error_set(err, ARCH_EINVAL, "phase_s", "phase_s must lie in [0, 1]");
    if (!(isfinite(o->phase_hysteresis) && o->phase_hysteresis >= 0.0))
        return arch_error_set(err, ARCH_EINVAL, "phase_hysteresis",
                              "phase_hysteresis must be >= 0");
    if (o->stable_beats < 2 || o->stable_beats > ARCH_BEAT_MAX_WINDOW)
        return arch_error_set(err, ARCH_EINVAL, "stable_beats", "stable_beats must lie in [2, 16]");
    if (!positive(o->period_tol))
        return arch_error_set(err, ARCH_EINVAL, "period_tol", "period_tol must be > 0");
    if (!positive(o->periodicity_tol))
        return arch_error_set(err, ARCH_EINVAL, "periodicity_tol", "periodicity_tol must be > 0");
    if (!positive(o->amplitude_tol))
        return arch_error_set(err, ARCH_EINVAL, "amplitude_tol", "amplitude_tol must be > 0");
    if (!positive(o->still_window))
        return arch_error_set(err, ARCH_EINVAL, "still_window", "still_window must be > 0");
    if (!positive(o->still_psi_tol))
        return arch_error_set(err, ARCH_EINVAL, "still_psi_tol", "still_psi_tol must be > 0");
    if (!positive(o->still_m_tol))
        return arch_error_set(err, ARCH_EINVAL, "still_m_tol", "still_m_tol must be > 0");
    if (!positive(o->still_x0_tol))
        return arch_error_set(err, ARCH_EINVAL, "still_x0_tol", "still_x0_tol must be > 0");
    if (o->still_windows < 1)
        return arch_error_set(err, ARCH_EINVAL, "still_windows", "still_windows must be >= 1");
    if (!positive(o->sustain_periods))
        return arch_error_set(err, ARCH_EINVAL, "sustain_periods", "sustain_periods must be > 0");
    if (!nonneg(o->head_offset))
        return arch_error_set(err, ARCH_EINVAL, "head_offset", "head_offset must be >= 0");
    if (!positive(o->length_um))
        return arch_error_set(err, ARCH_EINVAL, "length_um", "length_um must be > 0");
    if (!positive(o->tau_d))
        return arch_error_set(err, ARCH_EINVAL, "tau_d", "tau_d must be > 0");
    if (!nonneg(o->frame_rate))
        return arch_error_set(err, ARCH_EINVAL, "frame_rate", "frame_rate must be >= 0");
    if (!nonneg(o->casa_cross_tol))
        return arch_error_set(err, ARCH_EINVAL, "casa_cross_tol", "casa_cross_tol must be >= 0");
    const struct {
        const char *name;
        double v;
    } thresholds[] = {{"class_hyper_vcl", o->class_hyper_vcl},
                      {"class_hyper_lin", o->class_hyper_lin},
                      {"class_hyper_alh", o->class_hyper_alh},
                      {"class_rapid_vap", o->class_rapid_vap},
                      {"class_progressive_vap", o->class_progressive_vap},
                      {"class_penetrative_wavenumber", o->class_penetrative_wavenumber},
                      {"class_penetrative_yaw", o->class_penetrative_yaw}};
    for (size_t k = 0; k < sizeof thresholds / sizeof thresholds[0]; ++k)
        if (!positive(thresholds[k].v))
            return arch_error_set(err, ARCH_EINVAL, thresholds[k].name, "%s must be > 0",
                                  thresholds[k].name);
    if (o->class_progressive_vap > o->class_rapid_vap)
        return arch_error_set(err, ARCH_EINVAL, "class_progressive_vap",
                              "class_progressive_vap must not exceed class_rapid_vap");
    if (o->branch != ARCH_BRANCH_UNKNOWN && o->branch != ARCH_BRANCH_LOWER &&
        o->branch != ARCH_BRANCH_UPPER)
        return arch_error_set(err, ARCH_EINVAL, "branch", "branch must be unknown, lower or upper");
    return ARCH_OK;
}

/* ---- stop reasons and classes ------------------------------------------------------------- */

static const char *const stop_names[] = {
#define ARCH_X_SLUG(name, slug) slug,
    ARCH_STOP_TABLE(ARCH_X_SLUG)
#undef ARCH_X_SLUG
};

static const char *const class_names[] = {
#define ARCH_X_SLUG(name, slug) slug,
    ARCH_BEAT_CLASS_TABLE(ARCH_X_SLUG)
#undef ARCH_X_SLUG
};

/* Index of name in names[0..count-1], or -1. */
static int name_index(const char *const *names, int count, const char *name)
{
    for (int k = 0; name && k < count; ++k)
        if (strcmp(name, names[k]) == 0)
            return k;
    return -1;
}

const char *arch_stop_reason_name(arch_stop_reason r)
{
    return ((int)r < 0 || r >= ARCH_STOP_COUNT) ? "unknown" : stop_names[r];
}

arch_status arch_stop_reason_from_name(const char *name, arch_stop_reason *out)
{
    int k = name_index(stop_names, ARCH_STOP_COUNT, name);
    if (k < 0 || !out)
        return ARCH_EINVAL;
    *out = (arch_stop_reason)k;
    return ARCH_OK;
}

arch_stop_reason arch_stop_reason_from(arch_status st, arch_beat_state bs)
{
    switch (st) {
    case ARCH_OK:
        if (bs == ARCH_BEAT_PERIODIC)
            return ARCH_STOP_PERIODIC;
        if (bs == ARCH_BEAT_NO_BEAT)
            return ARCH_STOP_NO_BEAT;
        if (bs == ARCH_BEAT_MAX_BEATS)
            return ARCH_STOP_MAX_BEATS;
        return ARCH_STOP_T_END;
    case ARCH_ECONTACT:
        return ARCH_STOP_SELF_CONTACT;
    case ARCH_EWALL:
        return ARCH_STOP_WALL_BUDGET;
    case ARCH_ECANCELED:
        return ARCH_STOP_CANCELED;
    default:
        return ARCH_STOP_NUMERICAL_FAILURE;
    }
}

const char *arch_beat_class_name(arch_beat_class c)
{
    return ((int)c < 0 || c >= ARCH_CLASS_COUNT) ? "unknown" : class_names[c];
}

arch_status arch_beat_class_from_name(const char *name, arch_beat_class *out)
{
    int k = name_index(class_names, ARCH_CLASS_COUNT, name);
    if (k < 0 || !out)
        return ARCH_EINVAL;
    *out = (arch_beat_class)k;
    return ARCH_OK;
}

static const char *const motility_names[] = {
#define ARCH_X_NAME(name, slug) slug,
    ARCH_MOTILITY_TABLE(ARCH_X_NAME)
#undef ARCH_X_NAME
};

const char *arch_motility_name(arch_motility c)
{
    return ((int)c < 0 || c >= ARCH_MOTILITY_COUNT) ? "unknown" : motility_names[c];
}

arch_status arch_motility_from_name(const char *name, arch_motility *out)
{
    int k = name_index(motility_names, ARCH_MOTILITY_COUNT, name);
    if (k < 0 || !out)
        return ARCH_EINVAL;
    *out = (arch_motility)k;
    return ARCH_OK;
}

/* ---- incremental tracker ------------------------------------------------------------------ */

arch_status arch_beat_tracker_init(arch_beat_tracker *tr, const arch_beat_opts *opts,
                                   arch_error *err)
{
    if (!tr)
        return arch_error_set(err, ARCH_EINVAL, "", "tracker is NULL");
    memset(tr, 0, sizeof *tr);
    if (opts)
        tr->opts = *opts;
    else
        arch_beat_opts_init(&tr->opts);
    arch_status rc = arch_beat_opts_validate(&tr->opts, err);
    if (rc != ARCH_OK)
        return rc;
    tr->state = ARCH_BEAT_CONTINUE;
    tr->info.period = NAN;
    tr->info.residual = NAN;
    tr->info.period_change = NAN;
    tr->info.amplitude_change = NAN;
    tr->info.t_crossing = NAN;
    tr->rms_prev = NAN;
    return ARCH_OK;
}

void arch_beat_tracker_fini(arch_beat_tracker *tr)
{
    (void)tr;
}

/* Append one beat-to-beat comparison, dropping the oldest when full. */
static void push_cmp(arch_beat_tracker *tr, double resid, double pc, double ac)
{
    if (tr->n_cmp == ARCH_BEAT_MAX_WINDOW) {
        memmove(tr->cmp_resid, tr->cmp_resid + 1, (ARCH_BEAT_MAX_WINDOW - 1) * sizeof(double));
        memmove(tr->cmp_period, tr->cmp_period + 1, (ARCH_BEAT_MAX_WINDOW - 1) * sizeof(double));
        memmove(tr->cmp_amp, tr->cmp_amp + 1, (ARCH_BEAT_MAX_WINDOW - 1) * sizeof(double));
        tr->n_cmp--;
    }
    tr->cmp_resid[tr->n_cmp] = resid;
    tr->cmp_period[tr->n_cmp] = pc;
    tr->cmp_amp[tr->n_cmp] = ac;
    tr->n_cmp++;
}

static double nan_max(double a, double b)
{
    if (isnan(a) || isnan(b))
        return NAN;
    return a > b ? a : b;
}

/* The stable-beat test over the last stable_beats beats: each of their stable_beats - 1
 * consecutive comparisons within all three tolerances. Also refreshes the info maxima. */
static void evaluate_window(arch_beat_tracker *tr)
{
    const arch_beat_opts *o = &tr->opts;
    size_t want = o->stable_beats - 1;
    size_t have = tr->n_cmp < want ? tr->n_cmp : want;
    double r = have ? 0.0 : NAN, pc = have ? 0.0 : NAN, ac = have ? 0.0 : NAN;
    for (size_t q = tr->n_cmp - have; q < tr->n_cmp; ++q) {
        r = nan_max(r, tr->cmp_resid[q]);
        pc = nan_max(pc, tr->cmp_period[q]);
        ac = nan_max(ac, tr->cmp_amp[q]);
    }
    tr->info.residual = r;
    tr->info.period_change = pc;
    tr->info.amplitude_change = ac;
    tr->periodic =
        have == want && r < o->periodicity_tol && pc < o->period_tol && ac < o->amplitude_tol;
}

/* Handle an upward crossing at tc found between samples i-1 and i. */
static void on_crossing(arch_beat_tracker *tr, const arch_samples *s, size_t i, double tc,
                        double sig)
{
    const double *t = s->t;
    size_t W = tr->opts.stable_beats;
    if (tr->n_cross >= 1) {
        size_t last = (tr->n_cross < W + 1 ? tr->n_cross : W + 1) - 1;
        double c1 = tr->cross_t[last];
        double T = tc - c1;
        tr->sq_acc += 0.5 * tr->sig_prev * tr->sig_prev * (tc - t[i - 1]);
        double rms = sqrt(tr->sq_acc / T);
        if (tr->n_cross >= 2) {
            double c0 = tr->cross_t[last - 1];
            double Tp = c1 - c0;
            double resid = shape_residual(s, i + 1, c0, c1, tc, tr->beat_start, i);
            push_cmp(tr, resid, fabs(T - Tp) / T, fabs(rms - tr->rms_prev) / rms);
        }
        tr->rms_prev = rms;
        tr->info.beats++;
        tr->info.period = T;
    }
    if (tr->n_cross >= W + 1) /* full: drop the oldest */
        memmove(tr->cross_t, tr->cross_t + 1, W * sizeof(double));
    size_t slot = tr->n_cross < W + 1 ? tr->n_cross : W;
    tr->cross_t[slot] = tc;
    tr->n_cross++;
    tr->beat_start = i;
    tr->sq_acc = 0.5 * sig * sig * (t[i] - tc);
    tr->info.t_crossing = tc;
    evaluate_window(tr);
}

/* The windowed stagnation rule of model.md 4.2 at sample i. */
static void still_check(arch_beat_tracker *tr, const arch_samples *s, size_t i)
{
    const arch_beat_opts *o = &tr->opts;
    const double *t = s->t;
    double D = o->still_window;
    if (t[i] - t[0] < 2.0 * D)
        return;
    double tq = t[i] - D;
    while (tr->lag + 1 < i && t[tr->lag + 1] <= tq)
        tr->lag++;
    size_t a = tr->lag, Q = s->Q;
    double w = (tq - t[a]) / (t[a + 1] - t[a]);
    double dpsi = 0.0, dm = 0.0;
    const double *ri = s->theta + i * Q;
    for (size_t k = 1; k < Q; ++k) {
        double d = fabs((ri[k] - ri[0]) - psi_at(s, a, w, k));
        dpsi = d > dpsi ? d : dpsi;
    }
    if (s->m) {
        const double *m0 = s->m + a * (Q - 1), *m1 = m0 + (Q - 1), *mi = s->m + i * (Q - 1);
        for (size_t j = 0; j + 1 < Q; ++j) {
            double d = fabs(mi[j] - ((1.0 - w) * m0[j] + w * m1[j]));
            dm = d > dm ? d : dm;
        }
    }
    double dx = s->x0[i] - ((1.0 - w) * s->x0[a] + w * s->x0[a + 1]);
    double dy = s->y0[i] - ((1.0 - w) * s->y0[a] + w * s->y0[a + 1]);
    int ok = dpsi < o->still_psi_tol && dm < o->still_m_tol && hypot(dx, dy) < o->still_x0_tol;
    if (!ok) {
        tr->still = 0;
        tr->info.t_still = 0.0;
        return;
    }
    if (!tr->still) {
        tr->still = 1;
        tr->still_since = t[i];
    }
    tr->info.t_still = t[i] - tr->still_since;
}

arch_status arch_beat_tracker_push(arch_beat_tracker *tr, const arch_samples *s, size_t i,
                                   arch_error *err)
{
    if (!tr || !s || !s->t || !s->theta || !s->kappa || !s->x0 || !s->y0)
        return arch_error_set(err, ARCH_EINVAL, "", "tracker or samples missing");
    if (s->Q < 2 || i >= s->n || i != tr->next)
        return arch_error_set(err, ARCH_EINVAL, "", "samples must be pushed in order, once each");
    if (tr->opts.phase_signal == ARCH_PHASE_M && !s->m)
        return arch_error_set(err, ARCH_EINVAL, "phase_signal", "phase signal m but no m samples");
    double sig = phase_signal(s, i, &tr->opts);
    if (!isfinite(sig))
        return arch_error_set(err, ARCH_ENONFINITE, "", "non-finite phase signal");
    double h = tr->opts.phase_hysteresis;
    if (i == 0) {
        tr->sig_prev = sig;
        tr->armed = sig < -h;
        tr->next = 1;
        return ARCH_OK;
    }
    const double *t = s->t;
    if (!(t[i] > t[i - 1]))
        return arch_error_set(err, ARCH_EINVAL, "", "sample times must increase strictly");

    double tc;
    if (crossing_step(&tr->armed, h, t[i - 1], tr->sig_prev, t[i], sig, &tc))
        on_crossing(tr, s, i, tc, sig);
    else if (tr->n_cross >= 1)
        tr->sq_acc += 0.5 * (tr->sig_prev * tr->sig_prev + sig * sig) * (t[i] - t[i - 1]);
    still_check(tr, s, i);
    tr->sig_prev = sig;
    tr->next = i + 1;

    const arch_beat_opts *o = &tr->opts;
    double need = (double)(o->still_windows - 1) * o->still_window;
    if (tr->still && tr->info.t_still >= need)
        tr->state = ARCH_BEAT_NO_BEAT;
    else if (tr->periodic)
        tr->state = ARCH_BEAT_PERIODIC;
    else if (o->max_beats > 0 && tr->info.beats >= o->max_beats)
        tr->state = ARCH_BEAT_MAX_BEATS;
    else
        tr->state = ARCH_BEAT_CONTINUE;
    return ARCH_OK;
}

arch_beat_state arch_beat_tracker_state(const arch_beat_tracker *tr, arch_beat_info *info)
{
    if (!tr)
        return ARCH_BEAT_CONTINUE;
    if (info)
        *info = tr->info;
    return tr->state;
}

/* ---- metrics ------------------------------------------------------------------------------ */

void arch_metrics_init(arch_metrics *m)
{
    if (!m)
        return;
    memset(m, 0, sizeof *m);
    m->period = m->frequency = m->vsl_per_beat = m->vap_per_beat = NAN;
    m->yaw = m->lateral_amplitude = m->amplitude = m->wavenumber = NAN;
    m->periodicity_residual = m->period_change = NAN;
    m->t_begin = m->t_end = NAN;
    m->beat_class = ARCH_CLASS_NONE;
    m->stop_reason = ARCH_STOP_T_END;
    arch_an_casa_init(&m->casa);
}

void arch_metrics_fini(arch_metrics *m)
{
    if (!m)
        return;
    free(m->mean_abs_curvature);
    free(m->per_beat.t);
    arch_metrics_init(m);
}

/* Linear interpolation of per-sample values v[i*stride] at time tq. */
static double interp(const arch_samples *s, const double *v, size_t stride, double tq)
{
    size_t a = arch_an_interval(s->t, s->n, tq);
    double w = (tq - s->t[a]) / (s->t[a + 1] - s->t[a]);
    return (1.0 - w) * v[a * stride] + w * v[(a + 1) * stride];
}

/* Quadrature weights w[0..n-1] such that sum w_i f_i is the exact integral over [ta, tb] of the
 * piecewise-linear interpolant of f (the trapezoid rule with interpolated ends). */
static void window_weights(const double *t, size_t n, double ta, double tb, double *w)
{
    memset(w, 0, n * sizeof *w);
    size_t a = arch_an_interval(t, n, ta);
    for (size_t i = a; i + 1 < n && t[i] < tb; ++i) {
        double h = t[i + 1] - t[i];
        double p = ta > t[i] ? ta : t[i];
        double q = tb < t[i + 1] ? tb : t[i + 1];
        if (q <= p)
            continue;
        double ap = (p - t[i]) / h, aq = (q - t[i]) / h; /* local coordinates of the ends */
        double len = q - p;
        /* f(p) = (1-ap) f_i + ap f_{i+1}; integral = len (f(p) + f(q)) / 2 */
        w[i] += 0.5 * len * ((1.0 - ap) + (1.0 - aq));
        w[i + 1] += 0.5 * len * (ap + aq);
    }
}

/* Integral of v over [t0, tq] for the piecewise-linear interpolant, given the cumulative
 * trapezoid sums C[i] = integral over [t0, t_i]. */
static double cumint(const arch_samples *s, const double *v, const double *C, double tq)
{
    size_t a = arch_an_interval(s->t, s->n, tq);
    double h = s->t[a + 1] - s->t[a];
    double w = (tq - s->t[a]) / h;
    double vq = (1.0 - w) * v[a] + w * v[a + 1];
    return C[a] + 0.5 * (tq - s->t[a]) * (v[a] + vq);
}

/* Half the peak-to-peak of g over [ta, tb] (samples inside plus interpolated ends), after
 * subtracting the straight line between the end values when detrend is set. */
static double half_range(const arch_samples *s, const double *g, double ta, double tb, int detrend)
{
    double ga = interp(s, g, 1, ta), gb = interp(s, g, 1, tb);
    double slope = detrend ? (gb - ga) / (tb - ta) : 0.0;
    double lo = ga, hi = ga;
    double ge = gb - slope * (tb - ta);
    lo = ge < lo ? ge : lo;
    hi = ge > hi ? ge : hi;
    for (size_t i = arch_an_interval(s->t, s->n, ta) + 1; i < s->n && s->t[i] < tb; ++i) {
        double v = g[i] - slope * (s->t[i] - ta);
        lo = v < lo ? v : lo;
        hi = v > hi ? v : hi;
    }
    return 0.5 * (hi - lo);
}

/* Mean half-range per beat of the lateral excursion of X0 from the chord of each beat. */
static double lateral_amplitude(const arch_samples *s, const double *c, size_t nb, double *g)
{
    double sum = 0.0;
    for (size_t b = 0; b < nb; ++b) {
        double ta = c[b], tb = c[b + 1];
        double xa = interp(s, s->x0, 1, ta), ya = interp(s, s->y0, 1, ta);
        double ex = interp(s, s->x0, 1, tb) - xa, ey = interp(s, s->y0, 1, tb) - ya;
        double len = hypot(ex, ey);
        if (len > 0.0) {
            ex /= len;
            ey /= len;
        } else { /* no net displacement: measure across the mean head axis */
            double ph = interp(s, s->phi, 1, 0.5 * (ta + tb));
            ex = cos(ph);
            ey = sin(ph);
        }
        for (size_t i = 0; i < s->n; ++i)
            g[i] = ex * (s->y0[i] - ya) - ey * (s->x0[i] - xa);
        sum += half_range(s, g, ta, tb, 0);
    }
    return sum / (double)nb;
}

/* Path length per beat of P(t) = (1/T) integral_{t-T}^{t} X0, over the part of [ta, tb] where P is
 * defined (t - T >= t_0), divided by that span in periods. */
static double vap(const arch_samples *s, const double *Cx, const double *Cy, double ta, double tb,
                  double T)
{
    double start = ta > s->t[0] + T ? ta : s->t[0] + T;
    if (!(tb - start > 0.0))
        return NAN;
    double len = 0.0, px = 0.0, py = 0.0;
    int have = 0;
    size_t i = arch_an_interval(s->t, s->n, start) + 1;
    for (double tq = start;;) {
        double qx = (cumint(s, s->x0, Cx, tq) - cumint(s, s->x0, Cx, tq - T)) / T;
        double qy = (cumint(s, s->y0, Cy, tq) - cumint(s, s->y0, Cy, tq - T)) / T;
        if (have)
            len += hypot(qx - px, qy - py);
        px = qx;
        py = qy;
        have = 1;
        if (tq >= tb)
            break;
        while (i < s->n && s->t[i] <= tq)
            ++i;
        tq = (i < s->n && s->t[i] < tb) ? s->t[i] : tb;
    }
    return len / ((tb - start) / T);
}

/* Slope of the unwrapped phase of the first temporal Fourier mode of kappa along s, over the
 * window with weights w and angular frequency om, weighted by the mode's magnitude; in waves/L. */
static double wavenumber(const arch_samples *s, const double *w, double ta, double om)
{
    size_t Q = s->Q;
    double sw = 0.0, ss = 0.0, sp = 0.0, sss = 0.0, ssp = 0.0, phase = 0.0, prev = 0.0;
    for (size_t j = 0; j + 1 < Q; ++j) {
        double re = 0.0, im = 0.0;
        for (size_t i = 0; i < s->n; ++i) {
            if (w[i] == 0.0)
                continue;
            double k = s->kappa[i * (Q - 1) + j];
            double a = om * (s->t[i] - ta);
            re += w[i] * k * cos(a);
            im += w[i] * k * sin(a);
        }
        double arg = atan2(im, re), mag = hypot(re, im);
        if (j == 0) {
            phase = arg;
        } else {
            double d = arg - prev;
            d -= TWO_PI * floor((d + 0.5 * TWO_PI) / TWO_PI); /* wrap to [-pi, pi) */
            phase += d;
        }
        prev = arg;
        double sj = (double)(j + 1) / (double)Q;
        sw += mag;
        ss += mag * sj;
        sp += mag * phase;
        sss += mag * sj * sj;
        ssp += mag * sj * phase;
    }
    double den = sw * sss - ss * ss;
    if (!(den > 0.0))
        return NAN;
    return (sw * ssp - ss * sp) / den / TWO_PI;
}

/* The beat-by-beat series of the nc crossings cross[] of the signal sig (docs/metrics.md 3.3):
 * the tracker's three comparisons of each beat with the one before, and each beat's rotation and
 * displacement. ARCH_OK or ARCH_ENOMEM. */
static arch_status beat_series(const arch_samples *s, const double *sig, const double *cross,
                               size_t nc, arch_beat_series *out)
{
    const size_t nb = nc >= 2 ? nc - 1 : 0, n = s->n;
    memset(out, 0, sizeof *out);
    if (nb == 0)
        return ARCH_OK;
    double *block = malloc(ARCH_BEAT_SERIES_ARRAYS * nb * sizeof *block);
    if (!block)
        return ARCH_ENOMEM;
    double *const arrays[ARCH_BEAT_SERIES_ARRAYS] = {
        block,          block + nb,     block + 2 * nb, block + 3 * nb,
        block + 4 * nb, block + 5 * nb, block + 6 * nb, block + 7 * nb};
    out->n = nb;
    out->t = arrays[0];
    out->period = arrays[1];
    out->residual = arrays[2];
    out->period_change = arrays[3];
    out->amplitude_change = arrays[4];
    out->rotation = arrays[5];
    out->dx = arrays[6];
    out->dy = arrays[7];
    double rms_prev = NAN;
    for (size_t b = 0; b < nb; ++b) {
        const double c1 = cross[b], c2 = cross[b + 1], T = c2 - c1;
        /* RMS of the signal over the beat, split at the crossings (where it is 0), as the tracker */
        const size_t i0 = arch_an_interval(s->t, n, c1) + 1, i1 = arch_an_interval(s->t, n, c2);
        double sq = 0.5 * sig[i0] * sig[i0] * (s->t[i0] - c1) +
                    0.5 * sig[i1] * sig[i1] * (c2 - s->t[i1]);
        for (size_t i = i0 + 1; i <= i1; ++i)
            sq += 0.5 * (sig[i - 1] * sig[i - 1] + sig[i] * sig[i]) * (s->t[i] - s->t[i - 1]);
        const double rms = sqrt(sq / T);
        out->t[b] = c1;
        out->period[b] = T;
        out->residual[b] = out->period_change[b] = out->amplitude_change[b] = NAN;
        if (b > 0) {
            const double Tp = c1 - cross[b - 1];
            size_t j1 = i1 + 2;
            out->residual[b] = shape_residual(s, n, cross[b - 1], c1, c2, i0, j1 < n ? j1 : n);
            out->period_change[b] = fabs(T - Tp) / T;
            out->amplitude_change[b] = fabs(rms - rms_prev) / rms;
        }
        rms_prev = rms;
        out->rotation[b] = interp(s, s->phi, 1, c2) - interp(s, s->phi, 1, c1);
        out->dx[b] = interp(s, s->x0, 1, c2) - interp(s, s->x0, 1, c1);
        out->dy[b] = interp(s, s->y0, 1, c2) - interp(s, s->y0, 1, c1);
    }
    return ARCH_OK;
}

/* docs/metrics.md section 4: the CASA hyperactivation criteria first, then the cusp branch when
 * a continuation has established it, else the provisional rule from the measured step. */
static int classify(const arch_metrics *m, const arch_beat_opts *o)
{
    if (!m->beating)
        return ARCH_CLASS_NONE;
    const arch_casa *c = &m->casa;
    if (c->vcl_um_s >= o->class_hyper_vcl && c->lin <= o->class_hyper_lin &&
        c->alh_um >= o->class_hyper_alh)
        return ARCH_CLASS_HYPERACTIVATED;
    arch_beat_class provisional =
        m->wavenumber >= o->class_penetrative_wavenumber && m->yaw < o->class_penetrative_yaw
            ? ARCH_CLASS_PENETRATIVE
            : ARCH_CLASS_ACTIVATED;
    return (int)arch_beat_class_on_branch(provisional, o->branch);
}

arch_beat_class arch_beat_class_on_branch(arch_beat_class c, int branch)
{
    if (c == ARCH_CLASS_NONE || c == ARCH_CLASS_HYPERACTIVATED)
        return c;
    if (branch == ARCH_BRANCH_LOWER)
        return ARCH_CLASS_PENETRATIVE;
    if (branch == ARCH_BRANCH_UPPER)
        return ARCH_CLASS_ACTIVATED;
    return c;
}

/* WHO motility category from the CASA vap (docs/metrics.md section 4). */
static int motility(const arch_metrics *m, const arch_beat_opts *o)
{
    if (m->stop_reason == ARCH_STOP_NO_BEAT || m->beats_simulated == 0)
        return ARCH_MOTILITY_IMMOTILE;
    double v = m->casa.vap_um_s;
    if (!m->beating || isnan(v))
        return ARCH_MOTILITY_UNDETERMINED;
    if (v >= o->class_rapid_vap)
        return ARCH_MOTILITY_RAPID_PROGRESSIVE;
    if (v >= o->class_progressive_vap)
        return ARCH_MOTILITY_SLOW_PROGRESSIVE;
    return ARCH_MOTILITY_NON_PROGRESSIVE;
}

arch_status arch_metrics_compute(const arch_samples *s, const arch_beat_opts *opts,
                                 arch_stop_reason stop, arch_metrics *out, arch_error *err)
{
    arch_beat_opts o;
    double *sig = NULL, *cross = NULL, *work = NULL, *w = NULL, *Cx = NULL, *Cy = NULL;
    arch_status rc = ARCH_OK;
    if (!out)
        return arch_error_set(err, ARCH_EINVAL, "", "metrics output is NULL");
    arch_metrics_fini(out);
    out->stop_reason = (int)stop;
    if (!s || s->n < 2 || s->Q < 2 || !s->t || !s->theta || !s->kappa || !s->x0 || !s->y0 ||
        !s->phi)
        return arch_error_set(err, ARCH_EINVAL, "", "metrics need at least 2 samples with Q >= 2");
    if (opts)
        o = *opts;
    else
        arch_beat_opts_init(&o);
    rc = arch_beat_opts_validate(&o, err);
    if (rc != ARCH_OK)
        return rc;
    if (o.phase_signal == ARCH_PHASE_M && !s->m)
        return arch_error_set(err, ARCH_EINVAL, "phase_signal", "phase signal m but no m samples");

    size_t n = s->n, Q = s->Q;
    sig = malloc(n * sizeof *sig);
    cross = malloc(n * sizeof *cross);
    work = malloc(n * sizeof *work);
    w = malloc(n * sizeof *w);
    Cx = malloc(n * sizeof *Cx);
    Cy = malloc(n * sizeof *Cy);
    out->mean_abs_curvature = calloc(Q + 1, sizeof(double));
    if (!sig || !cross || !work || !w || !Cx || !Cy || !out->mean_abs_curvature) {
        rc = arch_error_set(err, ARCH_ENOMEM, "", "out of memory in arch_metrics_compute");
        goto cleanup;
    }
    out->n_curvature = Q + 1;

    /* Crossings of the phase signal, by the same rule as the tracker. */
    size_t nc = 0;
    int armed = 0;
    for (size_t i = 0; i < n; ++i) {
        sig[i] = phase_signal(s, i, &o);
        if (i == 0) {
            armed = sig[0] < -o.phase_hysteresis;
            continue;
        }
        double tc;
        if (crossing_step(&armed, o.phase_hysteresis, s->t[i - 1], sig[i - 1], s->t[i], sig[i],
                          &tc))
            cross[nc++] = tc;
    }
    size_t found = nc >= 2 ? nc - 1 : 0;
    size_t N = found < o.stable_beats ? found : o.stable_beats;
    out->beats_simulated = found;
    out->beats_averaged = N;
    if (beat_series(s, sig, cross, nc, &out->per_beat) != ARCH_OK) {
        rc = arch_error_set(err, ARCH_ENOMEM, "", "out of memory in arch_metrics_compute");
        goto cleanup;
    }

    if (N == 0) { /* no complete beat: the profile of the last sample */
        const double *kr = s->kappa + (n - 1) * (Q - 1);
        for (size_t j = 0; j <= Q; ++j)
            out->mean_abs_curvature[j] = fabs(arch_an_profile(kr, Q, (double)j));
        out->beating = 0;
        out->beat_class = ARCH_CLASS_NONE;
        out->casa.motility = motility(out, &o);
        goto cleanup;
    }

    const double *c = cross + (nc - 1 - N); /* c[0..N]: the averaged window's crossings */
    double ta = c[0], tb = c[N], T = (tb - ta) / (double)N;
    out->t_begin = ta;
    out->t_end = tb;
    out->period = T;
    out->frequency = 1.0 / T;

    /* Periodicity over the window (the tracker's test, recomputed). */
    if (N >= 2) {
        double r = 0.0, pc = 0.0;
        for (size_t b = 1; b < N; ++b) {
            size_t j0 = arch_an_interval(s->t, n, c[b]);
            size_t j1 = arch_an_interval(s->t, n, c[b + 1]) + 2;
            j1 = j1 < n ? j1 : n;
            r = nan_max(r, shape_residual(s, n, c[b - 1], c[b], c[b + 1], j0, j1));
            double Tb = c[b + 1] - c[b], Ta = c[b] - c[b - 1];
            pc = nan_max(pc, fabs(Tb - Ta) / Tb);
        }
        out->periodicity_residual = r;
        out->period_change = pc;
    }

    /* Mean |kappa| over the window (trapezoid), D10 ends. */
    window_weights(s->t, n, ta, tb, w);
    for (size_t j = 0; j + 1 < Q; ++j) {
        double acc = 0.0;
        for (size_t i = 0; i < n; ++i)
            if (w[i] != 0.0)
                acc += w[i] * fabs(s->kappa[i * (Q - 1) + j]);
        out->mean_abs_curvature[j + 1] = acc / (tb - ta);
    }
    out->mean_abs_curvature[0] = out->mean_abs_curvature[1];
    out->mean_abs_curvature[Q] = 0.0;

    out->wavenumber = wavenumber(s, w, ta, TWO_PI / T);

    double dx = interp(s, s->x0, 1, tb) - interp(s, s->x0, 1, ta);
    double dy = interp(s, s->y0, 1, tb) - interp(s, s->y0, 1, ta);
    out->vsl_per_beat = hypot(dx, dy) / (double)N;

    Cx[0] = Cy[0] = 0.0;
    for (size_t i = 1; i < n; ++i) {
        double h = s->t[i] - s->t[i - 1];
        Cx[i] = Cx[i - 1] + 0.5 * h * (s->x0[i] + s->x0[i - 1]);
        Cy[i] = Cy[i - 1] + 0.5 * h * (s->y0[i] + s->y0[i - 1]);
    }
    out->vap_per_beat = vap(s, Cx, Cy, ta, tb, T);

    /* Per-beat amplitudes, averaged over the window. */
    double yaw = 0.0, amp = 0.0;
    for (size_t i = 0; i < n; ++i) { /* body-frame lateral tip coordinate */
        const double *th = s->theta + i * Q;
        double acc = 0.0;
        for (size_t k = 0; k < Q; ++k)
            acc += sin(th[k] - th[0]);
        work[i] = acc / (double)Q;
    }
    for (size_t b = 0; b < N; ++b) {
        yaw += half_range(s, s->phi, c[b], c[b + 1], 1);
        amp += half_range(s, work, c[b], c[b + 1], 0);
    }
    out->yaw = yaw / (double)N;
    out->amplitude = amp / (double)N;
    out->lateral_amplitude = lateral_amplitude(s, c, N, work);
    rc = arch_an_casa(s, &o, c, N, &out->casa, err);
    if (rc != ARCH_OK)
        goto cleanup;

    int sustained = s->t[n - 1] - tb <= o.sustain_periods * T;
    out->beating = stop != ARCH_STOP_NO_BEAT && found >= o.stable_beats && sustained;
    out->beat_class = classify(out, &o);
    out->casa.motility = motility(out, &o);

cleanup:
    free(Cy);
    free(Cx);
    free(w);
    free(work);
    free(cross);
    free(sig);
    return rc;
}

arch_status arch_metrics_at_beat(const arch_samples *s, const arch_beat_opts *opts, size_t beats,
                                 arch_stop_reason stop, arch_metrics *out, arch_error *err)
{
    if (!out)
        return arch_error_set(err, ARCH_EINVAL, "", "metrics output is NULL");
    if (!s || s->n < 2 || s->Q < 2 || !s->t || !s->kappa)
        return arch_error_set(err, ARCH_EINVAL, "", "metrics need at least 2 samples with Q >= 2");
    if (beats == 0)
        return arch_error_set(err, ARCH_EINVAL, "beats",
                              "the window must end after beat 1 or later");
    arch_beat_opts o;
    if (opts)
        o = *opts;
    else
        arch_beat_opts_init(&o);
    arch_status rc = arch_beat_opts_validate(&o, err);
    if (rc != ARCH_OK)
        return rc;
    if (o.phase_signal == ARCH_PHASE_M && !s->m)
        return arch_error_set(err, ARCH_EINVAL, "phase_signal", "phase signal m but no m samples");
    /* Beat b is complete at crossing b + 1, detected at the first sample after it: the record
     * up to that sample is a valid sample set whose last complete beat is b. */
    size_t nc = 0;
    double prev = phase_signal(s, 0, &o);
    int armed = prev < -o.phase_hysteresis;
    for (size_t i = 1; i < s->n; ++i) {
        double cur = phase_signal(s, i, &o), tc;
        if (crossing_step(&armed, o.phase_hysteresis, s->t[i - 1], prev, s->t[i], cur, &tc) &&
            ++nc == beats + 1) {
            arch_samples view = *s;
            view.n = i + 1;
            return arch_metrics_compute(&view, &o, stop, out, err);
        }
        prev = cur;
    }
    arch_metrics_fini(out);
    out->stop_reason = (int)stop;
    return arch_error_set(err, ARCH_EINVAL, "beats", "the record has fewer complete beats");
}
