/*
 * test_study_num.c — the numerical helpers of `archsim study accuracy` (src/cli/study_num.c)
 * against known answers: linear interpolation (interior, nodes, clamped ends), the relative L2
 * difference of two profiles (a scaled profile gives the scale exactly; s against s^2 gives
 * sqrt(1/6) to the trapezoid error of the grid), the body-frame shape of a sampled run between
 * samples, the shape difference onto a finer grid (exact for shapes linear in s), and the order
 * fit (an exact power law gives its exponent and constant to rounding; noise-free points off the
 * law are skipped; fewer than two usable points or equal h are refused).
 */
#include <math.h>
#include <stdlib.h>

#include "check.h"
#include "study_num.h"

static void test_interp(void)
{
    const double x[] = {0.0, 0.25, 0.75, 1.0}, y[] = {1.5, 2.385, -0.7, 4.0};
    CHECK_NEAR(study_interp(x, y, 4, 0.25), 2.385, 1e-15);
    CHECK_NEAR(study_interp(x, y, 4, 0.5), 0.5 * (2.385 - 0.7), 1e-15);
    CHECK_NEAR(study_interp(x, y, 4, 0.8), -0.7 + 0.2 * 4.7, 1e-14);
    CHECK_NEAR(study_interp(x, y, 4, -3.0), 1.5, 0.0);
    CHECK_NEAR(study_interp(x, y, 4, 7.0), 4.0, 0.0);
    CHECK_NEAR(study_interp(x, y, 1, 0.3), 1.5, 0.0);
    CHECK(isnan(study_interp(x, y, 0, 0.3)));
}

static void test_l2(void)
{
    enum { N = 41, NR = 161 };
    double s[N], f[N], sr[NR], fr[NR];
    for (size_t i = 0; i < N; ++i) {
        s[i] = (double)i / (N - 1);
        f[i] = 1.0237 * (2.0 + sin(3.0 * s[i]));
    }
    for (size_t i = 0; i < NR; ++i) {
        sr[i] = (double)i / (NR - 1);
        fr[i] = 2.0 + sin(3.0 * sr[i]);
    }
    /* f = 1.0237 fr up to the interpolation of sin between the coarse nodes. */
    CHECK_NEAR(study_l2_rel(s, f, N, sr, fr, NR), 0.0237, 2e-4);
    for (size_t i = 0; i < NR; ++i)
        fr[i] = 1.0237 * (2.0 + sin(3.0 * sr[i]));
    /* Same grid: exact. */
    CHECK_NEAR(study_l2_rel(sr, fr, NR, sr, fr, NR), 0.0, 1e-15);
    /* f(s) = s on the coarse grid (exact under interpolation) against fr = s^2:
     * int (s - s^2)^2 = 1/30, int s^4 = 1/5, ratio 1/6; trapezoid error O(1/NR^2). */
    for (size_t i = 0; i < N; ++i)
        f[i] = s[i];
    for (size_t i = 0; i < NR; ++i)
        fr[i] = sr[i] * sr[i];
    CHECK_NEAR(study_l2_rel(s, f, N, sr, fr, NR), sqrt(1.0 / 6.0), 1e-4);
    for (size_t i = 0; i < NR; ++i)
        fr[i] = 0.0;
    CHECK(isnan(study_l2_rel(s, f, N, sr, fr, NR)));
    CHECK(isnan(study_l2_rel(s, f, N, sr, fr, 1)));
}

static void test_shape(void)
{
    enum { Q = 4, NS = 3 };
    double t[NS] = {0.0, 0.1, 0.2}, theta[NS * Q];
    /* theta_k(t) = phi(t) + c(t) k: the shape psi_k = c(t) k, c linear in t. */
    for (size_t i = 0; i < NS; ++i)
        for (size_t k = 0; k < Q; ++k)
            theta[i * Q + k] = 0.3 + 5.0 * t[i] + (1.2 - 2.0 * t[i]) * (double)k;
    arch_samples s = {0};
    s.n = NS;
    s.Q = Q;
    s.t = t;
    s.theta = theta;
    double psi[Q];
    CHECK_INT_EQ(study_shape_at(&s, 0.137, psi), 0);
    for (size_t k = 0; k < Q; ++k)
        CHECK_NEAR(psi[k], (1.2 - 2.0 * 0.137) * (double)k, 1e-14);
    CHECK_INT_EQ(study_shape_at(&s, 0.2, psi), 0);
    CHECK_NEAR(psi[3], 3.0 * (1.2 - 0.4), 1e-14);
    CHECK_INT_EQ(study_shape_at(&s, 0.25, psi), -1);
    CHECK_INT_EQ(study_shape_at(&s, -0.01, psi), -1);

    /* psi(s) = 2.385 s at Q = 4 midpoints against 2.385 s + 0.01 at Q = 8 midpoints: inside the
     * coarse midpoints interpolation is exact (0.01); beyond them the coarse end values are held,
     * so the worst is at s = 15/16, held at 2.385 (7/8): 2.385/16 + 0.01. */
    double pa[4], pb[8];
    for (size_t k = 0; k < 4; ++k)
        pa[k] = 2.385 * ((double)k + 0.5) / 4.0;
    for (size_t k = 0; k < 8; ++k)
        pb[k] = 2.385 * ((double)k + 0.5) / 8.0 + 0.01;
    CHECK_NEAR(study_shape_diff(pa, 4, pb, 8), 2.385 / 16.0 + 0.01, 1e-14);
    CHECK_NEAR(study_shape_diff(pb, 8, pb, 8), 0.0, 0.0);
}

static void test_order(void)
{
    const double h[] = {1.0 / 20, 1.0 / 40, 1.0 / 60, 1.0 / 80};
    double e[4], p, logC;
    for (size_t i = 0; i < 4; ++i)
        e[i] = 0.731 * pow(h[i], 2.385);
    CHECK_INT_EQ(study_order_fit(h, e, 4, &p, &logC), 4);
    CHECK_NEAR(p, 2.385, 1e-12);
    CHECK_NEAR(exp(logC), 0.731, 1e-11);
    /* A zero error (a rung equal to its reference) and a NaN are skipped. */
    e[1] = 0.0;
    e[3] = NAN;
    CHECK_INT_EQ(study_order_fit(h, e, 4, &p, &logC), 2);
    CHECK_NEAR(p, 2.385, 1e-12);
    /* Least squares over noisy points: errors e_i = h_i (1 +/- 0.1) alternately give the slope of
     * the fitted line through log(1.1 h1), log(0.9 h2), log(1.1 h3), computed independently. */
    const double hh[] = {0.1, 0.01, 0.001};
    double ee[] = {0.11, 0.009, 0.0011};
    double x[3], y[3], mx = 0, my = 0, sxy = 0, sxx = 0;
    for (size_t i = 0; i < 3; ++i) {
        x[i] = log(hh[i]);
        y[i] = log(ee[i]);
        mx += x[i] / 3;
        my += y[i] / 3;
    }
    for (size_t i = 0; i < 3; ++i) {
        sxy += (x[i] - mx) * (y[i] - my);
        sxx += (x[i] - mx) * (x[i] - mx);
    }
    CHECK_INT_EQ(study_order_fit(hh, ee, 3, &p, &logC), 3);
    CHECK_NEAR(p, sxy / sxx, 1e-12);
    /* Refusals. */
    CHECK_INT_EQ(study_order_fit(h, e, 1, &p, &logC), -1);
    CHECK(isnan(p));
    const double same[] = {0.05, 0.05};
    const double two[] = {0.1, 0.2};
    CHECK_INT_EQ(study_order_fit(same, two, 2, &p, &logC), -1);
}

int main(void)
{
    test_interp();
    test_l2();
    test_shape();
    test_order();
    return check_exit();
}
