/*
 * bench_tolerance.c — what the active moments' tolerance (numerics.m_scale) costs and buys, on
 * ten scenes of the paper's grid (docs/accuracy.md, "The active moments' tolerance").
 *
 * For each scene and each m_scale given it runs the engine twice at Q and rtol (atol = rtol/100):
 *   1. to a fixed t_end with no stop rule, and compares the frequency and vsl_per_beat over the
 *      three beats ending at a fixed beat (arch_metrics_at_beat) with a reference run at the same
 *      Q and rtol 1e-6, atol 1e-8, m_scale 0: the time-integration error, which is what the
 *      error weights control (the spatial error is the same for every row);
 *   2. with the scene's stop rules (periodic stop, t_end 300): the stop reason, its time, the
 *      RHS evaluations and the RHS per period — whether the beat-to-beat jitter stays under the
 *      periodic stop's tolerances.
 * It prints one row per scene and m_scale and a summary per m_scale (mean and largest error,
 * RHS relative to the first m_scale given, periodic stops). Counts, not times: the figures do not
 * depend on the machine's load. Usage:
 *   bench_tolerance [Q=60] [rtol=1e-3] [m_scale ...=0 1]
 * The references cost most (about 10 s each at Q = 40, 30 s at Q = 60, on a quiet core).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "arch.h"

void openblas_set_num_threads(int);

typedef struct {
    double S, rho, M, kappa_c, t_end;
    int beat;
} scene_def;

/* The Fig. 1 scene and nine points of the grid that beat periodically at the default preset
 * (docs/phase-diagram.md); t_end leaves about a beat after the window's last beat. */
static const scene_def scenes[] = {
    {18, 36.4, 900, 1.5, 130, 9},  {18, 36.4, 500, 1.5, 138, 7},  {18, 36.4, 900, 2, 114, 7},
    {18, 36.4, 1300, 3.5, 186, 7}, {18, 36.4, 1500, 2, 90, 7},    {18, 36.4, 1100, 5.5, 250, 7},
    {18, 36.4, 1700, 1.5, 82, 7},  {14, 27.3, 900, 4, 200, 6},    {16, 18.2, 700, 2, 200, 6},
    {12, 36.4, 500, 3, 200, 6},
};
enum { N_SCENES = sizeof scenes / sizeof scenes[0], MAX_SCALES = 8 };

static void setup(arch_scene *sc, const scene_def *d, size_t Q, double rtol, double m_scale)
{
    arch_scene_init(sc);
    sc->params.S = d->S;
    sc->params.rho = d->rho;
    sc->params.M = d->M;
    sc->params.kappa_c = d->kappa_c;
    sc->numerics.accuracy = ARCH_ACCURACY_CUSTOM;
    sc->numerics.Q = Q;
    sc->numerics.rtol = rtol;
    sc->numerics.atol = rtol / 100.0;
    sc->numerics.m_scale = m_scale;
}

/* Frequency and vsl over the window ending at d->beat of a run to d->t_end; 0 or -1. */
static int window(const scene_def *d, size_t Q, double rtol, double m_scale, double *f,
                  double *v, long *rhs)
{
    arch_scene sc;
    arch_result r;
    arch_metrics w;
    setup(&sc, d, Q, rtol, m_scale);
    sc.run.stop_when_periodic = 0;
    sc.run.max_beats = 0;
    sc.run.t_end = d->t_end;
    arch_result_init(&r);
    arch_metrics_init(&w);
    int ok = arch_run(&sc, NULL, &r) == ARCH_OK;
    arch_beat_opts bo;
    arch_scene_beat_opts(&sc, &bo);
    ok = ok && arch_metrics_at_beat(&r.samples, &bo, d->beat, ARCH_STOP_T_END, &w, NULL) == ARCH_OK;
    *f = ok ? w.frequency : NAN;
    *v = ok ? w.vsl_per_beat : NAN;
    *rhs = r.cost.rhs_evals;
    arch_metrics_fini(&w);
    arch_result_fini(&r);
    arch_scene_fini(&sc);
    return ok ? 0 : -1;
}

typedef struct {
    double ef, ev, t_final, per_period;
    long rhs_window, rhs_stop;
    int periodic, ok;
    const char *stop;
} row;

int main(int argc, char **argv)
{
    openblas_set_num_threads(1);
    const size_t Q = argc > 1 ? (size_t)atoi(argv[1]) : 60;
    const double rtol = argc > 2 ? atof(argv[2]) : 1e-3;
    double ms[MAX_SCALES] = {0.0, 1.0};
    int nms = 2;
    if (argc > 3) {
        nms = 0;
        for (int a = 3; a < argc && nms < MAX_SCALES; ++a)
            ms[nms++] = atof(argv[a]);
    }
    static row rows[N_SCENES][MAX_SCALES];
    printf("bench_tolerance: Q %zu, rtol %g, atol %g; reference rtol 1e-6, atol 1e-8, m_scale 0\n",
           Q, rtol, rtol / 100.0);
    printf("%-22s %7s %9s %9s %8s | %-12s %7s %7s %6s\n", "scene (S rho M kc)", "m_scale",
           "freq err%", "vsl err%", "RHS", "stop", "t", "RHS", "/period");
    for (int i = 0; i < N_SCENES; ++i) {
        const scene_def *d = &scenes[i];
        double fr, vr;
        long rr;
        if (window(d, Q, 1e-6, 0.0, &fr, &vr, &rr) != 0) {
            printf("%g %g %g %g: the reference failed\n", d->S, d->rho, d->M, d->kappa_c);
            continue;
        }
        for (int k = 0; k < nms; ++k) {
            row *o = &rows[i][k];
            double f, v;
            o->ok = window(d, Q, rtol, ms[k], &f, &v, &o->rhs_window) == 0;
            o->ef = 100.0 * (f / fr - 1.0);
            o->ev = 100.0 * (v / vr - 1.0);
            arch_scene sc;
            arch_result r;
            setup(&sc, d, Q, rtol, ms[k]);
            arch_result_init(&r);
            arch_run(&sc, NULL, &r);
            o->stop = arch_stop_reason_name((arch_stop_reason)r.stop_reason);
            o->periodic = r.stop_reason == ARCH_STOP_PERIODIC;
            o->t_final = r.t_final;
            o->rhs_stop = r.cost.rhs_evals;
            o->per_period = r.metrics.period > 0.0
                                ? (double)r.cost.rhs_evals / (r.t_final / r.metrics.period)
                                : NAN;
            arch_result_fini(&r);
            arch_scene_fini(&sc);
            printf("%4g %4g %5g %4g%5s %7g %+9.3f %+9.3f %8ld | %-12s %7.1f %7ld %6.0f\n", d->S,
                   d->rho, d->M, d->kappa_c, "", ms[k], o->ef, o->ev, o->rhs_window, o->stop,
                   o->t_final, o->rhs_stop, o->per_period);
            fflush(stdout);
        }
    }
    printf("\n%7s %10s %9s %10s %9s %12s %12s %9s\n", "m_scale", "mean|freq|", "max|freq|",
           "mean|vsl|", "max|vsl|", "RHS (window)", "RHS (stops)", "periodic");
    for (int k = 0; k < nms; ++k) {
        double sf = 0, mf = 0, sv = 0, mv = 0, rw = 0, rw0 = 0, rs = 0, rs0 = 0;
        int n = 0, np = 0;
        for (int i = 0; i < N_SCENES; ++i) {
            const row *o = &rows[i][k], *o0 = &rows[i][0];
            if (!o->ok || !o0->ok)
                continue;
            ++n;
            sf += fabs(o->ef);
            mf = fmax(mf, fabs(o->ef));
            sv += fabs(o->ev);
            mv = fmax(mv, fabs(o->ev));
            rw += (double)o->rhs_window;
            rw0 += (double)o0->rhs_window;
            rs += (double)o->rhs_stop;
            rs0 += (double)o0->rhs_stop;
            np += o->periodic;
        }
        if (n == 0)
            continue;
        printf("%7g %9.3f%% %8.3f%% %9.3f%% %8.3f%% %11.2fx %11.2fx %6d/%d\n", ms[k], sf / n, mf,
               sv / n, mv, rw / rw0, rs / rs0, np, n);
    }
    return 0;
}
