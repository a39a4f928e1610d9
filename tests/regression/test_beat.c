/*
 * test_beat.c — the paper's Fig. 1 scene, (S, rho, M, kappa_c) = (18, 36.4, 900, 1.5) with the
 * default discretisation, must develop a sustained travelling-wave beat. The run uses the
 * default t_end (300) and stop rules, so it ends where the beat becomes periodic (t ~ 120, beat
 * 9); samples every 0.05. Physical criteria, not stored numbers, over the last three beats
 * before that stop (between the last four upward crossings after t = 40):
 *   - upward zero crossings of kappa(s = 0.5, t) give at least three full periods after the
 *     transient (t > 40), consecutive periods agree to 5 %, and the period is of order 10-20
 *     (model.md 4.2: accept 5..30);
 *   - the curvature oscillation does not decay: its range over the last beat is at least 80 % of
 *     that over the first of the three;
 *   - the wave travels from base to tip: the phase of the beat-frequency Fourier mode of
 *     kappa(s, t) decreases along s (kappa ~ cos(w t - phi(s)), phi increasing distally) by more
 *     than a quarter wave between s = 0.2 and s = 0.8;
 *   - the cell swims: the joint moves by more than 0.01 flagellum lengths per beat;
 *   - the run stopped by itself because the beat became periodic, and the engine's period
 *     agrees with the one measured here to 1 %.
 */
#include <stdlib.h>

#include "arch_int.h"
#include "check.h"

static double kap(const arch_samples *s, size_t i, size_t j) /* joint j (1-based) */
{
    return s->kappa[i * (s->Q - 1) + j - 2];
}

int main(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    sc.run.output_dt = 0.05; /* t_end and the stop rules at their defaults */
    arch_result res;
    arch_result_init(&res);
    CHECK_INT_EQ(arch_run(&sc, NULL, &res), ARCH_OK);
    const arch_samples *s = &res.samples;
    const size_t Q = s->Q, jmid = Q / 2 + 1;
    double cross[64];
    size_t nc = 0;
    for (size_t i = 1; i < s->n && nc < 64; ++i) {
        const double a = kap(s, i - 1, jmid), b = kap(s, i, jmid);
        if (s->t[i] > 40.0 && a < 0.0 && b >= 0.0)
            cross[nc++] = s->t[i - 1] + (s->t[i] - s->t[i - 1]) * (-a) / (b - a);
    }
    fprintf(stderr, "Fig. 1 scene: %zu upward crossings of kappa(0.5) after t = 40:", nc);
    for (size_t c = 0; c < nc; ++c)
        fprintf(stderr, " %.3f", cross[c]);
    fprintf(stderr, "\n");
    CHECK(nc >= 4);
    if (nc >= 4) {
        const double T1 = cross[nc - 3] - cross[nc - 4], T2 = cross[nc - 2] - cross[nc - 3],
                     T3 = cross[nc - 1] - cross[nc - 2];
        fprintf(stderr, "periods %.3f %.3f %.3f\n", T1, T2, T3);
        CHECK(fabs(T2 - T1) < 0.05 * T3 && fabs(T3 - T2) < 0.05 * T3);
        CHECK(T3 > 5.0 && T3 < 30.0);
        /* amplitude over the first and last of the three beats */
        double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (size_t i = 0; i < s->n; ++i) {
            for (int b = 0; b < 2; ++b) {
                const double t0 = b == 0 ? cross[nc - 4] : cross[nc - 2];
                const double t1 = b == 0 ? cross[nc - 3] : cross[nc - 1];
                if (s->t[i] >= t0 && s->t[i] <= t1) {
                    lo[b] = fmin(lo[b], kap(s, i, jmid));
                    hi[b] = fmax(hi[b], kap(s, i, jmid));
                }
            }
        }
        fprintf(stderr, "kappa(0.5) range: first beat %.3f, last beat %.3f\n", hi[0] - lo[0], hi[1] - lo[1]);
        CHECK(hi[1] - lo[1] > 0.8 * (hi[0] - lo[0]));
        CHECK(hi[1] - lo[1] > 2.0 * sc.params.kappa_c);
        /* phase of the first Fourier mode over the last two beats, along s */
        const double t0 = cross[nc - 3], t1 = cross[nc - 1], w = 2.0 * ARCH_PI * 2.0 / (t1 - t0);
        double phase[2];
        const size_t js[2] = {(size_t)lround(0.2 * Q) + 1, (size_t)lround(0.8 * Q) + 1};
        double prev = 0.0, unwrapped = 0.0;
        for (size_t j = js[0]; j <= js[1]; ++j) {
            double re = 0.0, im = 0.0;
            for (size_t i = 1; i < s->n; ++i) {
                if (s->t[i] < t0 || s->t[i] > t1)
                    continue;
                const double dt = s->t[i] - s->t[i - 1];
                re += kap(s, i, j) * cos(w * s->t[i]) * dt;
                im += kap(s, i, j) * sin(w * s->t[i]) * dt;
            }
            const double ph = atan2(im, re); /* kappa ~ cos(w t - ph) */
            if (j == js[0]) {
                unwrapped = ph;
            } else {
                double d = ph - prev;
                while (d > ARCH_PI) d -= 2 * ARCH_PI;
                while (d < -ARCH_PI) d += 2 * ARCH_PI;
                unwrapped += d;
            }
            prev = ph;
        }
        phase[1] = unwrapped;
        double re0 = 0.0, im0 = 0.0;
        for (size_t i = 1; i < s->n; ++i) {
            if (s->t[i] < t0 || s->t[i] > t1)
                continue;
            const double dt = s->t[i] - s->t[i - 1];
            re0 += kap(s, i, js[0]) * cos(w * s->t[i]) * dt;
            im0 += kap(s, i, js[0]) * sin(w * s->t[i]) * dt;
        }
        phase[0] = atan2(im0, re0);
        const double lag = phase[1] - phase[0];
        fprintf(stderr, "phase lag of kappa between s = 0.2 and 0.8: %.3f rad (%.2f waves)\n", lag,
                lag / (2 * ARCH_PI));
        CHECK(lag > 0.5 * ARCH_PI);
        /* progress per beat */
        size_t i0 = 0, i1 = 0;
        for (size_t i = 0; i < s->n; ++i) {
            if (s->t[i] <= cross[nc - 4])
                i0 = i;
            if (s->t[i] <= cross[nc - 1])
                i1 = i;
        }
        const double dx = s->x0[i1] - s->x0[i0], dy = s->y0[i1] - s->y0[i0];
        const double v = sqrt(dx * dx + dy * dy) / 3.0;
        fprintf(stderr, "joint displacement per beat %.4f L; cost %.1f s, %ld steps, %ld RHS, %ld Jacobians\n",
                v, res.cost.wall, res.cost.steps, res.cost.rhs_evals, res.cost.jac_evals);
        CHECK(v > 0.01);
        CHECK_STR_EQ(arch_stop_reason_name((arch_stop_reason)res.stop_reason), "periodic");
        CHECK_REL(res.metrics.period, (T1 + T2 + T3) / 3.0, 1e-2);
        fprintf(stderr, "engine metrics: period %.4f, vsl/beat %.4f, class %s, stopped at t = %.2f\n",
                res.metrics.period, res.metrics.vsl_per_beat,
                arch_beat_class_name((arch_beat_class)res.metrics.beat_class), res.t_final);
    }
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return check_exit();
}
