/*
 * track.c — progression of a rotating or irregular track (docs/metrics.md section 3.2).
 *
 * DESIGN. The straight-line velocity between the ends of a few beats measures progress only when
 * the swimming direction does not turn: on a circle or a star (loops turning about a point) it
 * measures a chord of the figure, which can exceed the progress of a straight beat. What is
 * invariant is the rotation of the cell: the head angle phi is a continuous (unwrapped) state, and
 * at two upward crossings of the phase signal the cell is at the same phase of its beat, so
 *     Omega_b = phi(c_{b+1}) - phi(c_b)
 * is the rotation of the swimming direction over beat b, and d_b = X0(c_{b+1}) - X0(c_b) its
 * displacement (the joint, as vsl_per_beat). For a limit cycle in the body frame the track is a
 * circle through the X0(c_b): chord |d| per beat turning by Omega, radius R = |d| / (2 sin(|Omega|/2)).
 * Progress is the net displacement over a window of whole beats that spans whole turns:
 *   - when the window's beats rotate by less than pi in all, the track has not turned enough to
 *     tell a curve from a line: progress is the displacement over all N beats, per beat (a straight
 *     beat reads exactly its vsl_per_beat);
 *   - otherwise the window is the last n beats whose rotation is closest to a positive multiple
 *     of 2 pi per beat of window, the residual angle r_n over n (the leftover chord of a circle
 *     is about R r_n, per beat R r_n / n); ties go to the longer window. A circle over full turns
 *     then reads the small leftover, a star the random walk of its irregular turns.
 * Pure: reads the samples, writes *out, allocates nothing.
 */
#include <math.h>

#include "analysis_int.h"

#define TWO_PI 6.28318530717958647692
#define PI 3.14159265358979323846

/* v at tq, linear between the stored samples. */
static double at(const arch_samples *s, const double *v, double tq)
{
    const size_t a = arch_an_interval(s->t, s->n, tq);
    const double w = (tq - s->t[a]) / (s->t[a + 1] - s->t[a]);
    return (1.0 - w) * v[a] + w * v[a + 1];
}

/* Distance of |x| to the nearest positive multiple of 2 pi (|x| >= pi). */
static double off_turn(double x)
{
    const double a = fabs(x), k = fmax(1.0, floor(a / TWO_PI + 0.5));
    return fabs(a - k * TWO_PI);
}

void arch_an_progression_init(arch_progression *p)
{
    p->beats = 0;
    p->rotation_per_beat = p->chord_per_beat = p->track_curvature = NAN;
    p->progress_per_beat = p->straightness = p->turns = NAN;
}

arch_status arch_an_progression(const arch_samples *s, const double *c, size_t N,
                                arch_progression *out, arch_error *err)
{
    if (!out)
        return arch_error_set(err, ARCH_EINVAL, "", "progression output is NULL");
    arch_an_progression_init(out);
    if (!s || !c || s->n < 2 || !s->t || !s->x0 || !s->y0 || !s->phi)
        return arch_error_set(err, ARCH_EINVAL, "", "progression needs samples with t, X0 and phi");
    if (N == 0)
        return ARCH_OK;
    double chord = 0.0;
    for (size_t b = 0; b < N; ++b)
        chord += hypot(at(s, s->x0, c[b + 1]) - at(s, s->x0, c[b]),
                       at(s, s->y0, c[b + 1]) - at(s, s->y0, c[b]));
    chord /= (double)N;
    const double phiN = at(s, s->phi, c[N]);
    const double omega = (phiN - at(s, s->phi, c[0])) / (double)N;
    size_t n = N;
    if (fabs(omega) * (double)N >= PI) {
        double best = INFINITY;
        for (size_t k = 1; k <= N; ++k) {
            const double rot = phiN - at(s, s->phi, c[N - k]);
            if (fabs(rot) < PI)
                continue;
            const double score = off_turn(rot) / (double)k;
            if (score <= best * (1.0 + 1e-12)) { /* ties: the longer window */
                best = score;
                n = k;
            }
        }
    }
    const double dx = at(s, s->x0, c[N]) - at(s, s->x0, c[N - n]);
    const double dy = at(s, s->y0, c[N]) - at(s, s->y0, c[N - n]);
    out->beats = n;
    out->rotation_per_beat = omega;
    out->chord_per_beat = chord;
    out->track_curvature = chord > 0.0 ? 2.0 * sin(0.5 * fmin(fabs(omega), PI)) / chord : NAN;
    out->progress_per_beat = hypot(dx, dy) / (double)n;
    out->straightness = chord > 0.0 ? out->progress_per_beat / chord : NAN;
    out->turns = (phiN - at(s, s->phi, c[N - n])) / TWO_PI;
    return ARCH_OK;
}
