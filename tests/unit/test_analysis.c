/*
 * test_analysis.c — beat tracker, metrics, SVG and CSV writers on synthetic trajectories with
 * known answers (arch.h "Analysis"; docs/metrics.md):
 *   - a travelling wave theta = A sin(k s - w t) with a drifting, side-swaying X0: period,
 *     wavenumber, vsl/vap per beat, yaw, lateral amplitude, mean |kappa| and class are known;
 *   - a decaying wave and a non-oscillating relaxation that must end as NO_BEAT;
 *   - a wave whose period changes part-way: no PERIODIC until the new period has repeated, and
 *     the metrics report the new period;
 *   - circle, star and straight head tracks: their progression over whole turns (track.c);
 *   - every documented error return, the SVG structure and the CSV shapes of src/render (render.h),
 *     and that the waveform table written a chunk at a time by its cursor is the whole table.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis_int.h"
#include "arch.h"
#include "check.h"
#include "render.h"

#define PI 3.14159265358979323846
static const size_t Q = 40; /* segments of every synthetic trajectory */

typedef enum { SYN_TRAVEL, SYN_DECAY, SYN_RELAX } syn_kind;

/* A synthetic trajectory: theta(s, t) and X0(t), sampled every dt on Q segments. */
typedef struct {
    syn_kind kind;
    double A, k;     /* amplitude (rad), wavenumber (rad / L) */
    double T1, T2;   /* period before and after t_switch (tau_d) */
    double t_switch; /* where the period changes (INFINITY: never) */
    double tau;      /* decay time (DECAY, RELAX) */
    double v, b;     /* X0 drift speed along x (L / tau_d) and lateral sway amplitude (L) */
    double g;        /* TRAVEL: amplitude growth rate, A (1 + g t) (1 / tau_d) */
    double ripple;   /* TRAVEL: amplitude of a fast ripple (rad) ... */
    double ripple_n; /* ... at ripple_n times the beat frequency, same wavenumber */
} syn;

/* A travelling wave of amplitude A (rad), `waves` waves per L, period T, drift v, sway b. */
static syn travel(double A, double waves, double T, double v, double b)
{
    syn p = {0};
    p.kind = SYN_TRAVEL;
    p.A = A;
    p.k = 2.0 * PI * waves;
    p.T1 = p.T2 = T;
    p.t_switch = INFINITY;
    p.v = v;
    p.b = b;
    return p;
}

static double syn_phase(const syn *p, double t)
{
    if (t < p->t_switch)
        return 2.0 * PI * t / p->T1;
    return 2.0 * PI * (p->t_switch / p->T1 + (t - p->t_switch) / p->T2);
}

static double syn_theta(const syn *p, double s, double t)
{
    switch (p->kind) {
    case SYN_TRAVEL:
        return p->A * (1.0 + p->g * t) * sin(p->k * s - syn_phase(p, t)) +
               p->ripple * sin(p->k * s - p->ripple_n * syn_phase(p, t));
    case SYN_DECAY:
        return p->A * exp(-t / p->tau) * sin(p->k * s - syn_phase(p, t));
    case SYN_RELAX:
        return 1.7 * s * s +
               p->A * exp(-t / p->tau) * s; /* kappa = 3.4 s + decaying, no crossing */
    }
    return 0.0;
}

static double syn_m(const syn *p, double s, double t)
{
    if (p->kind == SYN_RELAX)
        return 1.0 + 0.5 * exp(-t / p->tau) * s;
    double dec = p->kind == SYN_TRAVEL ? 1.0 : exp(-t / p->tau);
    return 1.3 * dec * cos(p->k * s - syn_phase(p, t));
}

static void syn_x0(const syn *p, double t, double *x, double *y)
{
    double dec = p->kind == SYN_TRAVEL ? 1.0 : exp(-t / p->tau);
    *x = 0.21 + p->v * t + (p->kind == SYN_TRAVEL ? 0.0 : 0.01 * dec * sin(syn_phase(p, t)));
    *y = -0.13 + p->b * dec * sin(syn_phase(p, t) + 0.3);
}

static void samples_free(arch_samples *S)
{
    free(S->t);
    free(S->x0);
    free(S->y0);
    free(S->phi);
    free(S->theta);
    free(S->m);
    free(S->kappa);
    free(S->x);
    free(S->y);
    memset(S, 0, sizeof *S);
}

/* Fill n samples t_i = i dt. theta at segment midpoints, kappa and m at joints 2..Q, positions
 * from X0 and theta, as the engine stores them. */
static void samples_make(arch_samples *S, const syn *p, size_t n, double dt)
{
    memset(S, 0, sizeof *S);
    S->n = S->cap = n;
    S->Q = Q;
    S->n_m = Q - 1;
    S->t = malloc(n * sizeof(double));
    S->x0 = malloc(n * sizeof(double));
    S->y0 = malloc(n * sizeof(double));
    S->phi = malloc(n * sizeof(double));
    S->theta = malloc(n * Q * sizeof(double));
    S->m = malloc(n * (Q - 1) * sizeof(double));
    S->kappa = malloc(n * (Q - 1) * sizeof(double));
    S->x = malloc(n * (Q + 1) * sizeof(double));
    S->y = malloc(n * (Q + 1) * sizeof(double));
    double ds = 1.0 / (double)Q;
    for (size_t i = 0; i < n; ++i) {
        double t = (double)i * dt;
        S->t[i] = t;
        syn_x0(p, t, &S->x0[i], &S->y0[i]);
        double *th = S->theta + i * Q;
        for (size_t k = 0; k < Q; ++k)
            th[k] = syn_theta(p, ((double)k + 0.5) * ds, t);
        S->phi[i] = th[0];
        for (size_t j = 0; j + 1 < Q; ++j) {
            S->kappa[i * (Q - 1) + j] = (th[j + 1] - th[j]) / ds;
            S->m[i * (Q - 1) + j] = syn_m(p, (double)(j + 1) * ds, t);
        }
        double *x = S->x + i * (Q + 1), *y = S->y + i * (Q + 1);
        x[0] = S->x0[i];
        y[0] = S->y0[i];
        for (size_t k = 0; k < Q; ++k) {
            x[k + 1] = x[k] + ds * cos(th[k]);
            y[k + 1] = y[k] + ds * sin(th[k]);
        }
    }
}

/* Samples of p over `periods` periods T1 with `per` samples per period; returns n. */
static size_t samples_periods(arch_samples *S, const syn *p, double periods, double per)
{
    size_t n = (size_t)(periods * per);
    samples_make(S, p, n, p->T1 / per);
    return n;
}

/* Push every sample; return the index of the first push whose state is not CONTINUE (n if none),
 * with that state and info. */
static size_t track(const arch_samples *S, const arch_beat_opts *o, arch_beat_state *state,
                    arch_beat_info *info)
{
    arch_beat_tracker tr;
    CHECK_INT_EQ(arch_beat_tracker_init(&tr, o, NULL), ARCH_OK);
    *state = ARCH_BEAT_CONTINUE;
    for (size_t i = 0; i < S->n; ++i) {
        CHECK_INT_EQ(arch_beat_tracker_push(&tr, S, i, NULL), ARCH_OK);
        *state = arch_beat_tracker_state(&tr, info);
        if (*state != ARCH_BEAT_CONTINUE) {
            arch_beat_tracker_fini(&tr);
            return i;
        }
    }
    arch_beat_tracker_fini(&tr);
    return S->n;
}

/* Independent tip amplitude: body-frame lateral tip coordinate on a fine grid over one period. */
static double tip_amplitude(const syn *p)
{
    double lo = INFINITY, hi = -INFINITY, ds = 1.0 / (double)Q;
    for (int q = 0; q < 20000; ++q) {
        double t = p->T1 * q / 20000.0, th1 = syn_theta(p, 0.5 * ds, t), y = 0.0;
        for (size_t k = 0; k < Q; ++k)
            y += ds * sin(syn_theta(p, ((double)k + 0.5) * ds, t) - th1);
        lo = y < lo ? y : lo;
        hi = y > hi ? y : hi;
    }
    return 0.5 * (hi - lo);
}

static void test_travelling_wave(void)
{
    syn p = travel(0.6, 1.3, 2.385, 0.0731, 0.0173);
    arch_samples S;
    size_t n = samples_periods(&S, &p, 12.0, 200.0);

    arch_beat_opts o;
    arch_beat_opts_init(&o);
    arch_beat_state st;
    arch_beat_info info;
    size_t at = track(&S, &o, &st, &info);
    CHECK_INT_EQ(st, ARCH_BEAT_PERIODIC);
    CHECK_INT_EQ(info.beats, 3); /* the first window of 3 beats is already periodic */
    CHECK_REL(info.period, p.T1, 1e-6);
    CHECK(info.residual < 1e-3);
    CHECK(info.period_change < 1e-6);
    CHECK(info.amplitude_change < 1e-4);
    CHECK(at < n && S.t[at] >= 3.0 * p.T1 && S.t[at] <= 5.0 * p.T1);

    arch_metrics m;
    arch_metrics_init(&m);
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_T_END, &m, NULL), ARCH_OK);
    CHECK_INT_EQ(m.beating, 1);
    CHECK_REL(m.period, p.T1, 1e-3);
    CHECK_REL(m.frequency, 1.0 / p.T1, 1e-3);
    CHECK_REL(m.wavenumber, 1.3, 1e-3);
    CHECK_REL(m.vsl_per_beat, p.v * p.T1, 1e-3);
    CHECK_REL(m.vap_per_beat, p.v * p.T1, 1e-3);
    CHECK_REL(m.yaw, p.A, 1e-3);
    CHECK_REL(m.lateral_amplitude, p.b, 1e-3);
    CHECK_REL(m.amplitude, tip_amplitude(&p), 1e-3);
    CHECK(m.periodicity_residual < 1e-3);
    CHECK(m.period_change < 1e-6);
    CHECK_INT_EQ(m.beats_averaged, 3);
    CHECK(m.beats_simulated >= 10 && m.beats_simulated <= 12);
    CHECK_NEAR(m.t_end - m.t_begin, 3.0 * p.T1, 1e-6);
    CHECK_INT_EQ(m.stop_reason, ARCH_STOP_T_END);
    /* mean |kappa| of kappa_j = 2A sin(k ds/2)/ds cos(k s_j - w t) is (2/pi) of its amplitude. */
    double ds = 1.0 / (double)Q, kbar = 2.0 / PI * 2.0 * p.A * sin(0.5 * p.k * ds) / ds;
    CHECK_INT_EQ(m.n_curvature, Q + 1);
    CHECK_REL(m.mean_abs_curvature[1], kbar, 1e-3);
    CHECK_REL(m.mean_abs_curvature[20], kbar, 1e-3);
    CHECK_REL(m.mean_abs_curvature[Q - 1], kbar, 1e-3);
    CHECK_NEAR(m.mean_abs_curvature[0], m.mean_abs_curvature[1], 0.0); /* D10 */
    CHECK_NEAR(m.mean_abs_curvature[Q], 0.0, 0.0);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_ACTIVATED); /* progressive, yaw 0.6 rad */
    /* Beat by beat: every complete beat, the first with nothing to compare; a periodic wave
     * repeats its period, shape and amplitude, turns by nothing and moves v T along x a beat; the
     * window's residual is the largest of its beats' (the same comparisons). */
    const arch_beat_series *pb = &m.per_beat;
    CHECK_INT_EQ(pb->n, m.beats_simulated);
    CHECK(isnan(pb->residual[0]) && isnan(pb->period_change[0]) && isnan(pb->amplitude_change[0]));
    double wmax = 0.0;
    for (size_t b = 0; b < pb->n; ++b) {
        CHECK_REL(pb->period[b], p.T1, 1e-6);
        CHECK_NEAR(pb->rotation[b], 0.0, 1e-6);
        CHECK_REL(pb->dx[b], p.v * p.T1, 1e-6); /* the drift, along x */
        CHECK_NEAR(pb->dy[b], 0.0, 1e-9 * p.v * p.T1);
        if (b > 0) {
            CHECK(pb->residual[b] < 1e-3 && pb->period_change[b] < 1e-6);
            CHECK(pb->amplitude_change[b] < 1e-4);
        }
        if (b + 2 >= pb->n) /* the averaged window (3 beats): its two comparisons */
            wmax = fmax(wmax, pb->residual[b]);
    }
    CHECK_NEAR(pb->t[pb->n - 1] + pb->period[pb->n - 1], m.t_end, 1e-12);
    CHECK(wmax == m.periodicity_residual);

    /* The phase can be read from m as well: the same period. */
    o.phase_signal = ARCH_PHASE_M;
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK_REL(m.period, p.T1, 1e-3);
    CHECK_INT_EQ(m.stop_reason, ARCH_STOP_PERIODIC);
    arch_metrics_fini(&m);
    samples_free(&S);
}

/* Classification on waves whose features sit clearly on one side of each threshold
 * (docs/metrics.md section 4). */
static void test_classes(void)
{
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    arch_metrics m;
    arch_metrics_init(&m);
    arch_samples S;

    /* little yaw, 2.2 waves per L (the low branch's range): penetrative */
    syn pen = travel(0.04, 2.2, 1.93, 0.031, 0.002);
    samples_make(&S, &pen, (size_t)(6.0 * 150), pen.T1 / 150.0);
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK(m.yaw < 0.05 && m.wavenumber > 2.1 && m.vsl_per_beat > 0.05);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_PENETRATIVE);
    /* A continuation that places the run on the upper branch overrides the provisional rule. */
    o.branch = ARCH_BRANCH_UPPER;
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_ACTIVATED);
    o.branch = ARCH_BRANCH_UNKNOWN;
    samples_free(&S);

    /* the same low yaw with one wave per L (the upper branch's): activated; the lower branch
     * given by a continuation overrides it */
    syn one = travel(0.04, 1.0, 1.93, 0.031, 0.002);
    samples_make(&S, &one, (size_t)(6.0 * 150), one.T1 / 150.0);
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK_REL(m.wavenumber, 1.0, 1e-3);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_ACTIVATED);
    o.branch = ARCH_BRANCH_LOWER;
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_PENETRATIVE);
    o.branch = ARCH_BRANCH_UNKNOWN;
    samples_free(&S);

    /* large sway, hardly any progress: meets the three hyperactivation criteria (read at every
     * sample: this wave beats at 1 / (3.1 tau_d) = 32 Hz, faster than half of 60 frames/s) */
    o.frame_rate = 0.0;
    syn hyp = travel(0.9, 0.7, 3.1, 0.0005, 0.05);
    samples_make(&S, &hyp, (size_t)(6.0 * 150), hyp.T1 / 150.0);
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK_REL(m.vsl_per_beat, 0.0005 * 3.1, 1e-3);
    CHECK_INT_EQ(m.beating, 1);
    CHECK(m.casa.vcl_um_s >= 150.0 && m.casa.lin <= 0.5 && m.casa.alh_um >= 7.0);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_HYPERACTIVATED);
    CHECK_REL(m.wavenumber, 0.7, 1e-3);
    /* every criterion is needed: an ALH threshold above the measured one leaves it activated */
    o.class_hyper_alh = m.casa.alh_um * 1.01;
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_ACTIVATED);
    arch_beat_opts_init(&o);
    o.frame_rate = 0.0;
    o.class_hyper_vcl = m.casa.vcl_um_s * 1.01;
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_ACTIVATED);
    arch_beat_opts_init(&o);
    o.frame_rate = 0.0;
    o.class_hyper_lin = m.casa.lin * 0.99;
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_ACTIVATED);
    arch_beat_opts_init(&o);

    /* The same record reported as no_beat is never beating, and immotile. */
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_NO_BEAT, &m, NULL), ARCH_OK);
    CHECK_INT_EQ(m.beating, 0);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_NONE);
    CHECK_INT_EQ(m.casa.motility, ARCH_MOTILITY_IMMOTILE);
    samples_free(&S);
    arch_metrics_fini(&m);
}

static void test_decay_is_no_beat(void)
{
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    arch_beat_state st;
    arch_beat_info info;
    arch_metrics m;
    arch_metrics_init(&m);

    /* A wave decaying by e^{-1/2} per beat: never periodic, stagnant once its amplitude is ~1e-5.
     */
    syn p = travel(0.7, 1.1, 1.0, 0.0, 0.02);
    p.kind = SYN_DECAY;
    p.tau = 2.0;
    double dt = 0.01;
    size_t n = 8000;
    arch_samples S;
    samples_make(&S, &p, n, dt);
    size_t at = track(&S, &o, &st, &info);
    CHECK_INT_EQ(st, ARCH_BEAT_NO_BEAT);
    CHECK(at < n);
    /* Each still check needs the change over Delta = 5 below 1e-4 rad; the wave's psi changes by
     * about 2 A k e^{-t/tau} ... so stillness cannot begin before t ~ 2 ln(1e4) and the stop
     * comes two windows later. */
    CHECK(at < n && S.t[at] > 2.0 * log(1e4) + 10.0 && S.t[at] < 50.0);
    CHECK(info.beats >= 5);
    CHECK_NEAR(info.t_still, 10.0, 0.02);
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_NO_BEAT, &m, NULL), ARCH_OK);
    CHECK_INT_EQ(m.beating, 0);
    CHECK_INT_EQ(m.beat_class, ARCH_CLASS_NONE);
    samples_free(&S);

    /* Relaxation without any oscillation: no crossing at all. */
    syn r = travel(0.5, 0.0, 1.0, 0.0, 0.0);
    r.kind = SYN_RELAX;
    r.tau = 1.5;
    samples_make(&S, &r, 6000, dt);
    at = track(&S, &o, &st, &info);
    CHECK_INT_EQ(st, ARCH_BEAT_NO_BEAT);
    CHECK_INT_EQ(info.beats, 0);
    CHECK(isnan(info.period));
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_NO_BEAT, &m, NULL), ARCH_OK);
    CHECK_INT_EQ(m.beats_simulated, 0);
    CHECK(isnan(m.period) && isnan(m.vsl_per_beat) && isnan(m.t_begin));
    /* no beat: |kappa| of the last sample, kappa = 3.4 s + A e^{-t/tau} -> 3.4 s_j at s_j = j/Q */
    CHECK_REL(m.mean_abs_curvature[20], 3.4 * 0.5, 1e-6);
    CHECK_NEAR(m.mean_abs_curvature[Q], 0.0, 0.0);

    /* The same record with a short window stops earlier; a huge tolerance still needs windows. */
    o.still_window = 1.0;
    size_t at2 = track(&S, &o, &st, &info);
    CHECK_INT_EQ(st, ARCH_BEAT_NO_BEAT);
    CHECK(at2 < at);
    arch_metrics_fini(&m);
    samples_free(&S);
}

static void test_period_change(void)
{
    /* 2.6 beats at T1, then T2: only a window of three T2 beats may be declared periodic. */
    syn p = travel(0.5, 1.2, 1.7, 0.05, 0.01);
    p.T2 = 2.385;
    p.t_switch = 2.6 * 1.7;
    double dt = 0.01;
    size_t n = (size_t)((p.t_switch + 10.0 * p.T2) / dt);
    arch_samples S;
    samples_make(&S, &p, n, dt);
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    o.max_beats = 0;
    arch_beat_state st;
    arch_beat_info info;
    size_t at = track(&S, &o, &st, &info);
    CHECK_INT_EQ(st, ARCH_BEAT_PERIODIC);
    CHECK(at < n && S.t[at] >= p.t_switch + 3.0 * p.T2);
    CHECK(at < n && S.t[at] <= p.t_switch + 5.0 * p.T2);
    CHECK(info.t_crossing - 3.0 * info.period >= p.t_switch); /* window all after the switch */
    CHECK_REL(info.period, p.T2, 1e-4);

    arch_metrics m;
    arch_metrics_init(&m);
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    CHECK_REL(m.period, p.T2, 1e-3);
    CHECK_REL(m.wavenumber, 1.2, 1e-3);
    CHECK(m.period_change < 1e-4);
    CHECK(m.t_begin >= p.t_switch);

    /* A record cut inside the mixed window: metrics see the change. */
    arch_samples cut = S;
    cut.n = (size_t)((p.t_switch + 1.5 * p.T2) / dt);
    CHECK_INT_EQ(arch_metrics_compute(&cut, &o, ARCH_STOP_T_END, &m, NULL), ARCH_OK);
    CHECK(m.period_change > 0.1);
    CHECK_INT_EQ(m.beating, 1); /* 3 beats present and recent; periodicity is another field */

    /* max_beats stops an unconverged run: a window of 3 is never passed with 2 beats allowed. */
    o.max_beats = 2;
    at = track(&S, &o, &st, &info);
    CHECK_INT_EQ(st, ARCH_BEAT_MAX_BEATS);
    CHECK_INT_EQ(info.beats, 2);
    arch_metrics_fini(&m);
    samples_free(&S);
}

/* A growing wave: the amplitude test refuses it, and the tracker and the metrics measure the
 * same residuals over the same final window. */
static void test_growing_wave(void)
{
    syn p = travel(0.4, 0.9, 1.37, 0.02, 0.01);
    p.g = 0.011;
    arch_samples S;
    size_t n = samples_periods(&S, &p, 12.0, 100.0);
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    arch_beat_state st;
    arch_beat_info info;
    size_t at = track(&S, &o, &st, &info);
    CHECK_INT_EQ(st, ARCH_BEAT_CONTINUE);
    CHECK_INT_EQ(at, n);
    /* RMS grows by g T / (1 + g t) per beat: 1.3e-2 .. 1.5e-2 here, above amplitude_tol. */
    CHECK(info.amplitude_change > 1.2e-2 && info.amplitude_change < 1.6e-2);
    CHECK(info.period_change < 1e-6);
    CHECK(info.residual > 1e-3 && info.residual < o.periodicity_tol);
    arch_metrics m;
    arch_metrics_init(&m);
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_T_END, &m, NULL), ARCH_OK);
    CHECK_NEAR(m.periodicity_residual, info.residual, 1e-12);
    CHECK_NEAR(m.period_change, info.period_change, 1e-12);
    CHECK_NEAR(m.t_end, info.t_crossing, 1e-12);
    /* A looser amplitude tolerance accepts it. */
    o.amplitude_tol = 2e-2;
    track(&S, &o, &st, &info);
    CHECK_INT_EQ(st, ARCH_BEAT_PERIODIC);
    arch_metrics_fini(&m);
    samples_free(&S);
}

/* A fast ripple makes extra zero crossings; the hysteresis option removes them. */
static void test_hysteresis(void)
{
    syn p = travel(0.6, 1.3, 2.385, 0.05, 0.01);
    p.ripple = 0.05;
    p.ripple_n = 40.0;
    arch_samples S;
    samples_periods(&S, &p, 8.0, 800.0);
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    arch_metrics m;
    arch_metrics_init(&m);
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_T_END, &m, NULL), ARCH_OK);
    CHECK(m.beats_simulated > 14); /* about 7 true beats */
    o.phase_hysteresis = 1.0;      /* the ripple in kappa(0.5) is about 0.41 */
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_T_END, &m, NULL), ARCH_OK);
    CHECK(m.beats_simulated >= 6 && m.beats_simulated <= 8);
    CHECK_REL(m.period, p.T1, 1e-3);
    arch_beat_state st;
    arch_beat_info info;
    track(&S, &o, &st, &info);
    CHECK_INT_EQ(st, ARCH_BEAT_PERIODIC);
    CHECK_REL(info.period, p.T1, 1e-4);
    arch_metrics_fini(&m);
    samples_free(&S);
}

/* ---- SVG and CSV ---------------------------------------------------------------------------- */

/* Every element closed in order, one root <svg>. Returns the number of elements, -1 if broken. */
static long xml_elements(const char *x, const char *name_counted, long *named)
{
    const char *stack[64];
    size_t len[64], depth = 0;
    long count = 0, roots = 0;
    *named = 0;
    for (const char *p = strchr(x, '<'); p; p = strchr(p, '<')) {
        const char *end = strchr(p, '>');
        if (!end)
            return -1;
        if (p[1] == '/') {
            size_t l = strcspn(p + 2, " >");
            if (depth == 0 || len[depth - 1] != l || strncmp(stack[depth - 1], p + 2, l) != 0)
                return -1;
            --depth;
        } else if (p[1] != '?' && p[1] != '!') {
            size_t l = strcspn(p + 1, " />");
            ++count;
            if (strlen(name_counted) == l && strncmp(p + 1, name_counted, l) == 0)
                ++*named;
            if (depth == 0)
                ++roots;
            if (end[-1] != '/') {
                if (depth == 64)
                    return -1;
                stack[depth] = p + 1;
                len[depth++] = l;
            }
        }
        p = end + 1;
    }
    return (depth == 0 && roots == 1) ? count : -1;
}

static void check_svg(const codec_buf *b, const char *counted, long want)
{
    long named = 0;
    CHECK(b->data && strncmp(b->data, "<svg ", 5) == 0);
    CHECK(b->len > 7 && strcmp(b->data + b->len - 7, "</svg>\n") == 0);
    CHECK(xml_elements(b->data, counted, &named) > 10);
    CHECK(strstr(b->data, "nan") == NULL && strstr(b->data, "inf") == NULL);
    CHECK(strstr(b->data, "<text") != NULL);
    if (want >= 0)
        CHECK_INT_EQ(named, want);
    else
        CHECK(named > 0);
}

static size_t count_lines(const char *s)
{
    size_t n = 0;
    for (; *s; ++s)
        n += *s == '\n';
    return n;
}

/* Every line has the same number of commas as the first. */
static int same_columns(const char *s, size_t *cols)
{
    size_t first = (size_t)-1, c = 0;
    for (; *s; ++s) {
        if (*s == ',')
            ++c;
        else if (*s == '\n') {
            if (first == (size_t)-1)
                first = c;
            else if (c != first)
                return 0;
            c = 0;
        }
    }
    *cols = first + 1;
    return 1;
}

static void test_pictures_and_tables(void)
{
    syn p = travel(0.6, 1.3, 2.385, 0.0731, 0.0173);
    double dt = p.T1 / 40.0;
    size_t n = 6 * 40;
    arch_samples S;
    samples_make(&S, &p, n, dt);
    arch_metrics m;
    arch_metrics_init(&m);
    CHECK_INT_EQ(arch_metrics_compute(&S, NULL, ARCH_STOP_PERIODIC, &m, NULL), ARCH_OK);
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);

    CHECK_INT_EQ(render_svg_waveform(&S, &m, &b, NULL), ARCH_OK);
    check_svg(&b, "polyline", 12);
    codec_buf_reset(&b);
    CHECK_INT_EQ(render_svg_track(&S, &m, &b, NULL), ARCH_OK);
    check_svg(&b, "polyline", 2);
    codec_buf_reset(&b);
    CHECK_INT_EQ(render_svg_limit_cycle(&S, &m, &b, NULL), ARCH_OK);
    check_svg(&b, "polyline", 9);
    codec_buf_reset(&b);
    CHECK_INT_EQ(render_svg_kymograph(&S, &m, &b, NULL), ARCH_OK);
    check_svg(&b, "rect", -1);
    CHECK(strstr(b.data, "#2166ac") != NULL && strstr(b.data, "#b2182b") != NULL); /* both signs */

    /* Without metrics (or without a beat) the pictures still draw the last shape. */
    codec_buf_reset(&b);
    CHECK_INT_EQ(render_svg_waveform(&S, NULL, &b, NULL), ARCH_OK);
    check_svg(&b, "polyline", 1);
    codec_buf_reset(&b);
    CHECK_INT_EQ(render_svg_kymograph(&S, NULL, &b, NULL), ARCH_OK);
    check_svg(&b, "rect", -1);

    size_t cols = 0;
    codec_buf_reset(&b);
    CHECK_INT_EQ(render_csv_waveform(&S, &b, NULL), ARCH_OK);
    const char *head = "t_tau_d,s_L,x_L,y_L,theta_rad,kappa_per_L,m_dimensionless\n";
    CHECK(strncmp(b.data, head, strlen(head)) == 0);
    CHECK_INT_EQ(count_lines(b.data), 1 + n * (Q + 1));
    CHECK(same_columns(b.data, &cols));
    CHECK_INT_EQ(cols, 7);

    /* The cursor gives the same table a chunk at a time (chunks of about 1 KiB, whole rows). */
    {
        codec_buf whole = b, part;
        codec_buf_init(&part, NULL, NULL);
        render_csv_cursor cur;
        CHECK_INT_EQ(render_csv_waveform_begin(&cur, &S, NULL), ARCH_OK);
        int more, calls = 0;
        while ((more = render_csv_waveform_next(&cur, &part, 1024)) > 0) {
            ++calls;
            CHECK(part.len > 0 && part.data[part.len - 1] == '\n');
        }
        CHECK_INT_EQ(more, 0);
        CHECK(calls > 10);
        CHECK_INT_EQ(part.len, whole.len);
        CHECK(part.data && memcmp(part.data, whole.data, whole.len) == 0);
        codec_buf_fini(&part);
    }

    codec_buf_reset(&b);
    CHECK_INT_EQ(render_csv_curvature(&m, &b, NULL), ARCH_OK);
    CHECK_INT_EQ(count_lines(b.data), Q + 2);
    CHECK(same_columns(b.data, &cols));
    CHECK_INT_EQ(cols, 2);

    codec_buf_reset(&b);
    CHECK_INT_EQ(render_csv_metrics(&m, &b, NULL), ARCH_OK);
    CHECK_INT_EQ(count_lines(b.data), 2);
    CHECK(same_columns(b.data, &cols));
    CHECK_INT_EQ(cols, 32); /* 17 beat metrics, 14 CASA numbers, the motility category */
    CHECK(strstr(b.data, "\n1,activated,periodic,") != NULL);
    CHECK(strstr(b.data, ",casa_vcl_per_beat_L,") != NULL);
    CHECK(strstr(b.data, ",rapid_progressive\n") != NULL); /* vap 0.0731 L/tau_d: 365 um/s */

    /* Appending keeps what was there. */
    size_t before = b.len;
    CHECK_INT_EQ(render_csv_metrics(&m, &b, NULL), ARCH_OK);
    CHECK_INT_EQ(b.len, 2 * before);

    /* Undefined values are empty cells. */
    arch_metrics none;
    arch_metrics_init(&none);
    codec_buf_reset(&b);
    CHECK_INT_EQ(render_csv_metrics(&none, &b, NULL), ARCH_OK);
    CHECK(strstr(b.data, "\n0,none,t_end,,,") != NULL);
    CHECK(strstr(b.data, ",,undetermined\n") != NULL);
    arch_metrics_fini(&none);

    codec_buf_fini(&b);
    codec_buf_fini(NULL);
    arch_metrics_fini(&m);
    samples_free(&S);
}

/* ---- errors, names -------------------------------------------------------------------------- */

static void test_errors(void)
{
    arch_beat_opts o;
    arch_error err;
    /* One spoiled field at a time; the error names it. */
    const char *fields[] = {"phase_signal",
                            "phase_s",
                            "phase_hysteresis",
                            "stable_beats",
                            "period_tol",
                            "periodicity_tol",
                            "amplitude_tol",
                            "still_window",
                            "still_psi_tol",
                            "still_m_tol",
                            "still_x0_tol",
                            "still_windows",
                            "sustain_periods",
                            "head_offset",
                            "length_um",
                            "tau_d",
                            "frame_rate",
                            "casa_cross_tol",
                            "class_hyper_vcl",
                            "class_hyper_lin",
                            "class_hyper_alh",
                            "class_rapid_vap",
                            "class_progressive_vap",
                            "class_progressive_vap",
                            "branch",
                            "class_penetrative_wavenumber",
                            "class_penetrative_yaw"};
    for (size_t f = 0; f < sizeof fields / sizeof fields[0]; ++f) {
        arch_beat_opts_init(&o);
        switch (f) {
        case 0:
            o.phase_signal = 7;
            break;
        case 1:
            o.phase_s = 1.25;
            break;
        case 2:
            o.phase_hysteresis = -0.1;
            break;
        case 3:
            o.stable_beats = ARCH_BEAT_MAX_WINDOW + 1;
            break;
        case 4:
            o.period_tol = 0.0;
            break;
        case 5:
            o.periodicity_tol = NAN;
            break;
        case 6:
            o.amplitude_tol = -1.0;
            break;
        case 7:
            o.still_window = 0.0;
            break;
        case 8:
            o.still_psi_tol = 0.0;
            break;
        case 9:
            o.still_m_tol = INFINITY;
            break;
        case 10:
            o.still_x0_tol = -2.0;
            break;
        case 11:
            o.still_windows = 0;
            break;
        case 12:
            o.sustain_periods = 0.0;
            break;
        case 13:
            o.head_offset = -0.01;
            break;
        case 14:
            o.length_um = 0.0;
            break;
        case 15:
            o.tau_d = NAN;
            break;
        case 16:
            o.frame_rate = -60.0;
            break;
        case 17:
            o.casa_cross_tol = INFINITY;
            break;
        case 18:
            o.class_hyper_vcl = 0.0;
            break;
        case 19:
            o.class_hyper_lin = NAN;
            break;
        case 20:
            o.class_hyper_alh = -7.0;
            break;
        case 21:
            o.class_rapid_vap = 0.0;
            break;
        case 22:
            o.class_progressive_vap = -5.0;
            break;
        case 23:
            o.class_progressive_vap = 30.0; /* above class_rapid_vap = 25 */
            break;
        case 24:
            o.branch = 3;
            break;
        case 25:
            o.class_penetrative_wavenumber = 0.0;
            break;
        default:
            o.class_penetrative_yaw = NAN;
            break;
        }
        CHECK_INT_EQ(arch_beat_opts_validate(&o, &err), ARCH_EINVAL);
        CHECK_STR_EQ(err.field, fields[f]);
        arch_beat_tracker tr;
        CHECK_INT_EQ(arch_beat_tracker_init(&tr, &o, NULL), ARCH_EINVAL);
    }
    arch_beat_opts_init(&o);
    CHECK_INT_EQ(arch_beat_opts_validate(&o, &err), ARCH_OK);
    CHECK_INT_EQ(arch_beat_opts_validate(NULL, &err), ARCH_EINVAL);
    CHECK_INT_EQ(arch_beat_tracker_init(NULL, &o, &err), ARCH_EINVAL);

    syn p = travel(0.6, 1.3, 2.385, 0.0731, 0.0173);
    arch_samples S;
    samples_make(&S, &p, 50, 0.05);
    arch_beat_tracker tr;
    CHECK_INT_EQ(arch_beat_tracker_init(&tr, NULL, &err), ARCH_OK);
    CHECK_INT_EQ(arch_beat_tracker_push(&tr, &S, 1, &err), ARCH_EINVAL); /* out of order */
    CHECK_INT_EQ(arch_beat_tracker_push(&tr, &S, 0, &err), ARCH_OK);
    CHECK_INT_EQ(arch_beat_tracker_push(&tr, &S, 0, &err), ARCH_EINVAL);  /* twice */
    CHECK_INT_EQ(arch_beat_tracker_push(&tr, &S, 50, &err), ARCH_EINVAL); /* beyond n */
    CHECK_INT_EQ(arch_beat_tracker_push(NULL, &S, 1, &err), ARCH_EINVAL);
    double keep = S.t[1];
    S.t[1] = S.t[0]; /* time not increasing */
    CHECK_INT_EQ(arch_beat_tracker_push(&tr, &S, 1, &err), ARCH_EINVAL);
    S.t[1] = keep;
    double kk = S.kappa[1 * (Q - 1) + 19];
    S.kappa[1 * (Q - 1) + 19] = NAN; /* the phase signal reads kappa at s = 0.5 (joint 21) */
    CHECK_INT_EQ(arch_beat_tracker_push(&tr, &S, 1, &err), ARCH_ENONFINITE);
    S.kappa[1 * (Q - 1) + 19] = kk;
    CHECK_INT_EQ(arch_beat_tracker_push(&tr, &S, 1, &err), ARCH_OK); /* state kept on error */
    CHECK_INT_EQ(arch_beat_tracker_state(&tr, NULL), ARCH_BEAT_CONTINUE);
    CHECK_INT_EQ(arch_beat_tracker_state(NULL, NULL), ARCH_BEAT_CONTINUE);
    arch_beat_tracker_fini(&tr);
    arch_beat_tracker_fini(NULL);

    arch_metrics m;
    arch_metrics_init(&m);
    arch_samples one = S;
    one.n = 1;
    CHECK_INT_EQ(arch_metrics_compute(&one, NULL, ARCH_STOP_T_END, &m, &err), ARCH_EINVAL);
    CHECK_INT_EQ(arch_metrics_compute(NULL, NULL, ARCH_STOP_T_END, &m, &err), ARCH_EINVAL);
    CHECK_INT_EQ(arch_metrics_compute(&S, NULL, ARCH_STOP_T_END, NULL, &err), ARCH_EINVAL);
    o.period_tol = -1.0;
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_T_END, &m, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "period_tol");
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    arch_samples empty;
    memset(&empty, 0, sizeof empty);
    CHECK_INT_EQ(render_svg_waveform(&empty, &m, &b, &err), ARCH_EINVAL);
    CHECK_INT_EQ(render_svg_track(NULL, &m, &b, &err), ARCH_EINVAL);
    CHECK_INT_EQ(render_svg_limit_cycle(&empty, &m, &b, &err), ARCH_EINVAL);
    CHECK_INT_EQ(render_svg_kymograph(&S, &m, NULL, &err), ARCH_EINVAL);
    CHECK_INT_EQ(render_csv_waveform(&empty, &b, &err), ARCH_EINVAL);
    CHECK_INT_EQ(render_csv_curvature(&m, &b, &err), ARCH_EINVAL); /* no profile yet */
    CHECK_INT_EQ(render_csv_metrics(NULL, &b, &err), ARCH_EINVAL);
    CHECK_INT_EQ(b.len, 0);
    codec_buf_fini(&b);
    arch_metrics_fini(&m);
    samples_free(&S);

    /* Names and the stop-reason mapping. */
    for (int r = 0; r < ARCH_STOP_COUNT; ++r) {
        arch_stop_reason back;
        CHECK_INT_EQ(arch_stop_reason_from_name(arch_stop_reason_name((arch_stop_reason)r), &back),
                     ARCH_OK);
        CHECK_INT_EQ(back, r);
    }
    for (int c = 0; c < ARCH_CLASS_COUNT; ++c) {
        arch_beat_class back;
        CHECK_INT_EQ(arch_beat_class_from_name(arch_beat_class_name((arch_beat_class)c), &back),
                     ARCH_OK);
        CHECK_INT_EQ(back, c);
    }
    arch_stop_reason sr;
    arch_beat_class bc;
    CHECK_INT_EQ(arch_stop_reason_from_name("finished", &sr), ARCH_EINVAL);
    CHECK_INT_EQ(arch_beat_class_from_name(NULL, &bc), ARCH_EINVAL);
    CHECK_STR_EQ(arch_stop_reason_name(ARCH_STOP_COUNT), "unknown");
    CHECK_STR_EQ(arch_beat_class_name(ARCH_CLASS_HYPERACTIVATED), "hyperactivated");
    CHECK_INT_EQ(arch_stop_reason_from(ARCH_OK, ARCH_BEAT_PERIODIC), ARCH_STOP_PERIODIC);
    CHECK_INT_EQ(arch_stop_reason_from(ARCH_OK, ARCH_BEAT_NO_BEAT), ARCH_STOP_NO_BEAT);
    CHECK_INT_EQ(arch_stop_reason_from(ARCH_OK, ARCH_BEAT_MAX_BEATS), ARCH_STOP_MAX_BEATS);
    CHECK_INT_EQ(arch_stop_reason_from(ARCH_OK, ARCH_BEAT_CONTINUE), ARCH_STOP_T_END);
    CHECK_INT_EQ(arch_stop_reason_from(ARCH_ECONTACT, ARCH_BEAT_CONTINUE), ARCH_STOP_SELF_CONTACT);
    CHECK_INT_EQ(arch_stop_reason_from(ARCH_EWALL, ARCH_BEAT_PERIODIC), ARCH_STOP_WALL_BUDGET);
    CHECK_INT_EQ(arch_stop_reason_from(ARCH_ECANCELED, ARCH_BEAT_CONTINUE), ARCH_STOP_CANCELED);
    CHECK_INT_EQ(arch_stop_reason_from(ARCH_ECVODE, ARCH_BEAT_CONTINUE),
                 ARCH_STOP_NUMERICAL_FAILURE);
    CHECK_INT_EQ(arch_stop_reason_from(ARCH_ESTEPS, ARCH_BEAT_CONTINUE),
                 ARCH_STOP_NUMERICAL_FAILURE);
}

/* The profile helper's D10 ends and interpolation. */
static void test_profile(void)
{
    const double v[3] = {2.5, -1.0, 4.0}; /* Q = 4: joints 2, 3, 4 at s = 1/4, 1/2, 3/4 */
    CHECK_NEAR(arch_an_profile(v, 4, 0.0), 2.5, 0.0);
    CHECK_NEAR(arch_an_profile(v, 4, 1.0), 2.5, 0.0);
    CHECK_NEAR(arch_an_profile(v, 4, 1.5), 0.75, 1e-15);
    CHECK_NEAR(arch_an_profile(v, 4, 2.0), -1.0, 0.0);
    CHECK_NEAR(arch_an_profile(v, 4, 3.5), 2.0, 1e-15);
    CHECK_NEAR(arch_an_profile(v, 4, 4.0), 0.0, 0.0);
    const double t[5] = {0.0, 0.5, 1.5, 2.0, 3.25};
    CHECK_INT_EQ(arch_an_interval(t, 5, -1.0), 0);
    CHECK_INT_EQ(arch_an_interval(t, 5, 0.5), 1);
    CHECK_INT_EQ(arch_an_interval(t, 5, 1.99), 2);
    CHECK_INT_EQ(arch_an_interval(t, 5, 3.25), 3);
    CHECK_INT_EQ(arch_an_interval(t, 5, 9.0), 3);
}

/* Metrics over the beats that end at a given beat: at the record's last beat they are the
 * record's own metrics; earlier, the window moves back beat by beat and sees the old period. */
static void test_metrics_at_beat(void)
{
    syn p = travel(0.5, 1.2, 1.7, 0.05, 0.01);
    p.T2 = 2.385;
    p.t_switch = 6.2 * 1.7;
    double dt = 0.01;
    size_t n = (size_t)((p.t_switch + 6.3 * p.T2) / dt);
    arch_samples S;
    samples_make(&S, &p, n, dt);
    arch_beat_opts o;
    arch_beat_opts_init(&o);
    arch_metrics all, at;
    arch_metrics_init(&all);
    arch_metrics_init(&at);
    CHECK_INT_EQ(arch_metrics_compute(&S, &o, ARCH_STOP_T_END, &all, NULL), ARCH_OK);
    const size_t found = all.beats_simulated;
    CHECK(found >= 10);
    CHECK_INT_EQ(arch_metrics_at_beat(&S, &o, found, ARCH_STOP_T_END, &at, NULL), ARCH_OK);
    CHECK_INT_EQ(at.beats_simulated, found);
    CHECK(at.period == all.period && at.vsl_per_beat == all.vsl_per_beat);
    CHECK(at.t_begin == all.t_begin && at.t_end == all.t_end);
    CHECK(at.wavenumber == all.wavenumber && at.amplitude == all.amplitude);
    int same = at.n_curvature == all.n_curvature;
    for (size_t j = 0; same && j < at.n_curvature; ++j)
        same = at.mean_abs_curvature[j] == all.mean_abs_curvature[j];
    CHECK(same);
    CHECK_REL(at.period, p.T2, 1e-3);

    /* Windows ending one beat apart are one period apart; an early one is all at T1. */
    arch_metrics prev;
    arch_metrics_init(&prev);
    CHECK_INT_EQ(arch_metrics_at_beat(&S, &o, found - 1, ARCH_STOP_T_END, &prev, NULL), ARCH_OK);
    CHECK_INT_EQ(prev.beats_simulated, found - 1);
    CHECK_REL(at.t_end - prev.t_end, p.T2, 1e-3);
    CHECK_REL(at.t_begin - prev.t_begin, p.T2, 1e-3);
    CHECK_INT_EQ(arch_metrics_at_beat(&S, &o, 4, ARCH_STOP_T_END, &prev, NULL), ARCH_OK);
    CHECK_INT_EQ(prev.beats_simulated, 4);
    CHECK_INT_EQ(prev.beats_averaged, 3);
    CHECK(prev.t_end < p.t_switch);
    CHECK_REL(prev.period, p.T1, 1e-3);
    CHECK_INT_EQ(arch_metrics_at_beat(&S, &o, 2, ARCH_STOP_T_END, &prev, NULL), ARCH_OK);
    CHECK_INT_EQ(prev.beats_averaged, 2);

    /* beats.csv: a row per complete beat, the last one the record's own metrics. */
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    CHECK_INT_EQ(render_csv_beats(&S, &o, &b, NULL), ARCH_OK);
    size_t lines = 0;
    const char *last = NULL;
    for (const char *c = b.data; c && *c; ++c)
        if (*c == '\n') {
            ++lines;
            if (c[1])
                last = c + 1;
        }
    CHECK_INT_EQ(lines, found + 1);
    unsigned long beat_no = 0;
    double t_end_b = 0, bp = 0, per = 0;
    unsigned long nb = 0;
    CHECK(last && sscanf(last, "%lu,%lf,%lf,%lu,%lf", &beat_no, &t_end_b, &bp, &nb, &per) == 5);
    CHECK_INT_EQ(beat_no, found);
    CHECK_INT_EQ(nb, 3);
    CHECK_REL(per, all.period, 1e-9);
    CHECK_REL(t_end_b, all.t_end, 1e-9);
    CHECK_REL(bp, p.T2, 1e-3);
    codec_buf_fini(&b);

    /* Beats the record does not have, and beat 0, name the field. */
    arch_error e;
    arch_error_clear(&e);
    CHECK_INT_EQ(arch_metrics_at_beat(&S, &o, found + 1, ARCH_STOP_T_END, &prev, &e), ARCH_EINVAL);
    CHECK_STR_EQ(e.field, "beats");
    CHECK(isnan(prev.period));
    arch_error_clear(&e);
    CHECK_INT_EQ(arch_metrics_at_beat(&S, &o, 0, ARCH_STOP_T_END, &prev, &e), ARCH_EINVAL);
    CHECK_STR_EQ(e.field, "beats");
    arch_metrics_fini(&prev);
    arch_metrics_fini(&at);
    arch_metrics_fini(&all);
    samples_free(&S);
}

/* ---- progression of rotating and irregular tracks (track.c, docs/metrics.md 3.2) ---------- */

typedef enum { TR_STRAIGHT, TR_CIRCLE, TR_STAR } track_kind;

/* A head track with a beat of period T: samples every T/50 over N beats; crossings at b T.
 *   straight: X0 = (v t, b sin(2 pi t/T)), phi = 0.2 sin(2 pi t/T);
 *   circle:   the cell turns at omega = Omega / T about a centre R from the start, with the same
 *             sway and head wobble in its own frame;
 *   star:     each beat a chord of length ell along the current direction, which turns over the
 *             beat by Omega_b = 0.8 pi + 0.2 sin(2.3 b + 0.4) (an irregular pentagram). */
static void track_make(arch_samples *S, track_kind kind, size_t N, double T, double *c)
{
    const size_t per = 50, n = N * per + 1;
    memset(S, 0, sizeof *S);
    S->n = n;
    S->t = calloc(n, sizeof(double));
    S->x0 = calloc(n, sizeof(double));
    S->y0 = calloc(n, sizeof(double));
    S->phi = calloc(n, sizeof(double));
    const double v = 0.0625, sway = 0.0125, R = 0.375, Omega = 0.7, ell = 0.1875;
    double px = 0.0, py = 0.0, alpha = 0.0; /* star: start of the current chord, its direction */
    for (size_t i = 0; i < n; ++i) {
        const double t = (double)i * T / (double)per, w = sin(2.0 * PI * t / T);
        S->t[i] = t;
        if (kind == TR_STRAIGHT) {
            S->x0[i] = v * t;
            S->y0[i] = sway * w;
            S->phi[i] = 0.2 * w;
        } else if (kind == TR_CIRCLE) {
            const double a = Omega * t / T, r = R - sway * w;
            S->x0[i] = r * sin(a);
            S->y0[i] = R - r * cos(a);
            S->phi[i] = a + 0.2 * w;
        } else {
            const size_t b = i / per, j = i % per;
            if (j == 0 && i > 0) { /* a beat ended: the chord is complete, the turn done */
                px += ell * cos(alpha);
                py += ell * sin(alpha);
                alpha += 0.8 * PI + 0.2 * sin(2.3 * (double)(b - 1) + 0.4);
            }
            const double f = (double)j / (double)per;
            const double turn = 0.8 * PI + 0.2 * sin(2.3 * (double)b + 0.4);
            S->x0[i] = px + f * ell * cos(alpha);
            S->y0[i] = py + f * ell * sin(alpha);
            S->phi[i] = alpha + f * turn;
        }
    }
    for (size_t b = 0; b <= N; ++b)
        c[b] = (double)b * T;
}

/* The straight-line velocity the metrics report, over the last 3 beats (docs/metrics.md 3). */
static double chord_of_last3(const arch_samples *S, const double *c, size_t N)
{
    const size_t a = (N - 3) * 50, b = N * 50;
    return hypot(S->x0[b] - S->x0[a], S->y0[b] - S->y0[a]) / 3.0;
}

/* Expected: a straight beat keeps its vsl per beat (progress = chord = v T, straightness 1, no
 * rotation, curvature 0, all N beats); a circle over 30 beats of 0.7 rad reads its radius back
 * (curvature 1/R exactly, the chord being 2 R sin(Omega/2)) and progress below 1 % of its chord
 * over whole turns, where the last 3 beats' chord is 83 % of it; an irregular star reads a
 * straightness below 0.1 where the last 3 beats' chord is over 10 % of its chord and over 50
 * times its progress (measured: 0.1 % against 17 %). */
static void test_progression(void)
{
    const size_t N = 30;
    double c[41];
    arch_samples S;
    arch_progression p;
    arch_error e;

    track_make(&S, TR_STRAIGHT, N, 2.5, c);
    CHECK_INT_EQ(arch_an_progression(&S, c, N, &p, &e), ARCH_OK);
    CHECK_INT_EQ(p.beats, N);
    CHECK_NEAR(p.progress_per_beat, 0.0625 * 2.5, 1e-12);
    CHECK_NEAR(p.chord_per_beat, 0.0625 * 2.5, 1e-12);
    CHECK_NEAR(p.straightness, 1.0, 1e-12);
    CHECK_NEAR(p.rotation_per_beat, 0.0, 1e-12);
    CHECK_NEAR(p.track_curvature, 0.0, 1e-12);
    CHECK_NEAR(p.progress_per_beat, chord_of_last3(&S, c, N), 1e-12); /* unchanged */
    samples_free(&S);

    track_make(&S, TR_CIRCLE, N, 2.5, c);
    CHECK_INT_EQ(arch_an_progression(&S, c, N, &p, &e), ARCH_OK);
    const double naive = chord_of_last3(&S, c, N);
    fprintf(stderr, "circle: %zu beats, %.3f turns, progress %.3g, chord %.4f, last-3 chord %.4f, "
            "curvature %.6f\n", p.beats, p.turns, p.progress_per_beat, p.chord_per_beat, naive,
            p.track_curvature);
    CHECK_NEAR(p.rotation_per_beat, 0.7, 1e-12);
    CHECK_NEAR(p.track_curvature, 1.0 / 0.375, 1e-9);
    CHECK(p.progress_per_beat < 0.01 * p.chord_per_beat);
    CHECK(naive > 0.8 * p.chord_per_beat);
    CHECK(fabs(p.turns - floor(p.turns + 0.5)) < 0.01 && p.turns >= 1.0);
    samples_free(&S);

    track_make(&S, TR_STAR, 40, 2.5, c);
    CHECK_INT_EQ(arch_an_progression(&S, c, 40, &p, &e), ARCH_OK);
    const double naive_star = chord_of_last3(&S, c, 40);
    fprintf(stderr, "star: %zu beats, %.3f turns, straightness %.3g, chord %.4f, last-3 chord "
            "%.4f\n", p.beats, p.turns, p.straightness, p.chord_per_beat, naive_star);
    CHECK(p.straightness < 0.1);
    CHECK(naive_star > 0.1 * p.chord_per_beat && naive_star > 50.0 * p.progress_per_beat);
    CHECK_NEAR(p.chord_per_beat, 0.1875, 1e-12);

    /* no beats: NaN, ARCH_OK; missing samples: EINVAL */
    CHECK_INT_EQ(arch_an_progression(&S, c, 0, &p, &e), ARCH_OK);
    CHECK(isnan(p.progress_per_beat) && p.beats == 0);
    arch_samples bare = S;
    bare.phi = NULL;
    CHECK_INT_EQ(arch_an_progression(&bare, c, 40, &p, &e), ARCH_EINVAL);
    CHECK_INT_EQ(arch_an_progression(&S, c, 40, NULL, &e), ARCH_EINVAL);
    samples_free(&S);
}

int main(void)
{
    test_profile();
    test_travelling_wave();
    test_classes();
    test_decay_is_no_beat();
    test_period_change();
    test_metrics_at_beat();
    test_growing_wave();
    test_hysteresis();
    test_pictures_and_tables();
    test_errors();
    test_progression();
    return check_exit();
}
