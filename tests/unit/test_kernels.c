/*
 * test_kernels.c — regularised stokeslet and analytic segment integrals against the reference
 * matrices of model.md 3.1/3.2, the closed form at a segment's own midpoint, and composite
 * Gauss-Legendre quadrature of the point kernel; the assembly's column forms
 * (arch_segment_plane_sub, arch_segment_cols) against arch_segment_integral to 1e-13 of the
 * largest entry at field points near, on and far from the segment, on both sides of it.
 */
#include "arch_int.h"
#include "check.h"

static void check_matrix(const double *got, const double *want, double tol, const char *what)
{
    for (int i = 0; i < 9; ++i) {
        if (!(fabs(got[i] - want[i]) <= tol * fabs(want[i])))
            fprintf(stderr, "  %s entry %d\n", what, i);
        CHECK_REL(got[i], want[i], tol);
    }
}

/* Composite 4-point Gauss-Legendre over [-h, h] in `panels` panels. */
static void segment_by_quadrature(const double xc[3], double theta, double h, double eps,
                                  const double x[3], size_t panels, double D[9])
{
    static const double gx[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                                 0.8611363115940526};
    static const double gw[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                 0.3478548451374538};
    const double t[3] = {cos(theta), sin(theta), 0.0};
    for (int i = 0; i < 9; ++i)
        D[i] = 0.0;
    const double w = 2.0 * h / (double)panels;
    for (size_t p = 0; p < panels; ++p) {
        const double a = -h + w * (double)p;
        for (int g = 0; g < 4; ++g) {
            const double sq = a + 0.5 * w * (gx[g] + 1.0);
            const double r[3] = {x[0] - xc[0] - sq * t[0], x[1] - xc[1] - sq * t[1], x[2] - xc[2]};
            double S[9];
            arch_stokeslet(r, eps, S);
            for (int i = 0; i < 9; ++i)
                D[i] += 0.5 * w * gw[g] * S[i];
        }
    }
}

int main(void)
{
    /* model.md 3.1: stokeslet at r = (0.03, 0.02, 0.01), eps = 0.01. */
    {
        const double r[3] = {0.03, 0.02, 0.01};
        const double want[9] = {1.7122345668, 0.41093629604, 0.20546814802,
                                0.41093629604, 1.3697876535, 0.13697876535,
                                0.20546814802, 0.13697876535, 1.1643195054};
        double S[9];
        arch_stokeslet(r, 0.01, S);
        check_matrix(S, want, 1e-10, "stokeslet");
    }
    const double h = 0.0125, eps = 0.01, origin[3] = {0, 0, 0};
    /* model.md 3.2: closed form at the segment's own midpoint. */
    {
        double D[9];
        arch_segment_integral(origin, 0.0, h, eps, origin, D);
        CHECK_REL(D[0], 0.1667296063, 1e-9);
        CHECK_REL(D[4], 0.1455043686, 1e-9);
        CHECK_REL(D[8], 0.1455043686, 1e-9);
        CHECK_NEAR(D[1], 0.0, 1e-16);
        CHECK_NEAR(D[2], 0.0, 1e-16);
        CHECK_NEAR(D[5], 0.0, 1e-16);
        /* Closed form for any h, eps: D_tt = 2 L0/(8 pi), D_nn = (2h/r + L0)/(8 pi). */
        const double h2 = 0.0173, e2 = 0.0041, rr = sqrt(h2 * h2 + e2 * e2);
        const double L0 = log((h2 + rr) / (rr - h2));
        arch_segment_integral(origin, 1.234, h2, e2, origin, D);
        const double c = cos(1.234), s = sin(1.234);
        const double Dtt = 2.0 * L0 / (8.0 * ARCH_PI), Dnn = (2.0 * h2 / rr + L0) / (8.0 * ARCH_PI);
        /* rotate back into the local frame: t.D.t and n.D.n */
        double tDt = c * (D[0] * c + D[1] * s) + s * (D[3] * c + D[4] * s);
        double nDn = -s * (-D[0] * s + D[1] * c) + c * (-D[3] * s + D[4] * c);
        CHECK_REL(tDt, Dtt, 1e-12);
        CHECK_REL(nDn, Dnn, 1e-12);
        CHECK_REL(D[8], Dnn, 1e-12);
    }
    /* model.md 3.2: non-coincident test matrices. */
    {
        const double x[3] = {0.03, 0.02, 0.01};
        const double want0[9] = {4.2591720419e-02, 1.0211623290e-02, 5.1058116451e-03,
                                 1.0211623290e-02, 3.5474669033e-02, 3.7810156862e-03,
                                 5.1058116451e-03, 3.7810156862e-03, 2.9803145503e-02};
        const double want7[9] = {4.4047066149e-02, 1.0226757158e-02, 5.5399863539e-03,
                                 1.0226757158e-02, 3.5161017574e-02, 3.5928386256e-03,
                                 5.5399863539e-03, 3.5928386256e-03, 3.0477465987e-02};
        double D[9];
        arch_segment_integral(origin, 0.0, h, eps, x, D);
        check_matrix(D, want0, 2e-10, "segment along e1");
        arch_segment_integral(origin, 0.7, h, eps, x, D);
        check_matrix(D, want7, 2e-10, "segment at 0.7 rad");
    }
    /* Against quadrature: segments at 0.3 and 1.7 rad, field points in and off the plane,
     * including the segment's own midpoint and points on the segment's line on both sides. */
    {
        const double angles[2] = {0.3, 1.7};
        const double pts[6][3] = {{0.0, 0.0, 0.0},     {0.031, -0.017, 0.0}, {0.011, 0.004, 0.013},
                                  {-0.2, 0.35, -0.05}, {0.0, 0.0, 0.0},      {0.0, 0.0, 0.0}};
        const double xc[3] = {0.2, -0.1, 0.0};
        double worst = 0.0;
        for (int a = 0; a < 2; ++a) {
            for (int p = 0; p < 6; ++p) {
                double x[3] = {xc[0] + pts[p][0], xc[1] + pts[p][1], xc[2] + pts[p][2]};
                if (p >= 4) { /* collinear, beyond each end */
                    const double sgn = p == 4 ? 1.0 : -1.0;
                    x[0] = xc[0] + sgn * 3.0 * h * cos(angles[a]);
                    x[1] = xc[1] + sgn * 3.0 * h * sin(angles[a]);
                }
                double D[9], Dq[9];
                arch_segment_integral(xc, angles[a], h, eps, x, D);
                segment_by_quadrature(xc, angles[a], h, eps, x, 500, Dq);
                for (int i = 0; i < 9; ++i) {
                    CHECK_NEAR(D[i], Dq[i], 1e-14);
                    if (fabs(D[i] - Dq[i]) > worst)
                        worst = fabs(D[i] - Dq[i]);
                }
            }
        }
        fprintf(stderr, "segment integral vs 2000-point Gauss-Legendre: max abs diff %.2e\n", worst);
    }
    /* Collinear far field at small eps: both logarithm forms agree with quadrature. */
    {
        const double x[3] = {-0.3, 0.0, 0.0}, xr[3] = {0.3, 0.0, 0.0};
        double D[9], Dq[9];
        arch_segment_integral(origin, 0.0, h, 1e-3, x, D);
        segment_by_quadrature(origin, 0.0, h, 1e-3, x, 200, Dq);
        CHECK_REL(D[0], Dq[0], 1e-12);
        arch_segment_integral(origin, 0.0, h, 1e-3, xr, D);
        segment_by_quadrature(origin, 0.0, h, 1e-3, xr, 200, Dq);
        CHECK_REL(D[0], Dq[0], 1e-12);
    }
    /* The assembly's column forms equal the full tensor (to rounding) at many field points. */
    {
        const double xc[3] = {0.31, -0.12, 0.0}, hh = 0.0083, ee = 0.01;
        double worst = 0.0;
        for (int a = 0; a < 7; ++a) {
            const double th = -3.0 + 0.97 * a, c = cos(th), s = sin(th);
            double px[24], py[24], pxyz[72], colx[48] = {0}, coly[48] = {0}, cx3[72], cy3[72];
            for (int k = 0; k < 24; ++k) {
                const double r = k < 4 ? 0.0 : 0.002 * k * k, phi = 0.7 * k;
                px[k] = xc[0] + r * cos(phi) + (k == 1 ? 2.0 * hh * c : 0.0) - (k == 2 ? 3.0 * hh * c : 0.0);
                py[k] = xc[1] + r * sin(phi) + (k == 1 ? 2.0 * hh * s : 0.0) - (k == 2 ? 3.0 * hh * s : 0.0);
                pxyz[3 * k] = px[k];
                pxyz[3 * k + 1] = py[k];
                pxyz[3 * k + 2] = k % 3 == 0 ? 0.0 : 0.01 * (k - 12);
            }
            arch_segment_plane_sub(xc[0], xc[1], c, s, hh, ee, px, py, 24, colx, coly);
            arch_segment_cols(xc[0], xc[1], c, s, hh, ee, pxyz, 24, cx3, cy3);
            for (int k = 0; k < 24; ++k) {
                double D[9], D3[9];
                const double x[3] = {px[k], py[k], 0.0};
                arch_segment_integral(xc, th, hh, ee, x, D);
                arch_segment_integral(xc, th, hh, ee, pxyz + 3 * k, D3);
                const double scale = fabs(D[0]) + fabs(D[4]), scale3 = fabs(D3[0]) + fabs(D3[4]);
                const double got[4] = {-colx[2 * k], -colx[2 * k + 1], -coly[2 * k], -coly[2 * k + 1]};
                const double want[4] = {D[0], D[3], D[1], D[4]};
                for (int i = 0; i < 4; ++i) {
                    CHECK_NEAR(got[i], want[i], 1e-13 * scale);
                    worst = fmax(worst, fabs(got[i] - want[i]) / scale);
                }
                for (int i = 0; i < 3; ++i) {
                    CHECK_NEAR(cx3[3 * k + i], D3[3 * i], 1e-13 * scale3);
                    CHECK_NEAR(cy3[3 * k + i], D3[3 * i + 1], 1e-13 * scale3);
                    worst = fmax(worst, fabs(cx3[3 * k + i] - D3[3 * i]) / scale3);
                    worst = fmax(worst, fabs(cy3[3 * k + i] - D3[3 * i + 1]) / scale3);
                }
            }
        }
        fprintf(stderr, "column forms vs arch_segment_integral: max diff %.2e of the entries\n", worst);
    }
    return check_exit();
}
