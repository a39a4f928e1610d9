/*
 * kernels.c — regularised stokeslet and its analytic integral over a straight segment.
 *
 * The point kernel is the Cortez (2005) regularised stokeslet with viscosity 1 (model.md 3.1);
 * the segment kernel integrates it exactly over a straight segment carrying a uniform force per
 * unit length (model.md 3.2, after Smith 2018). Both write 3x3 row-major tensors such that the
 * velocity is u_i = sum_j T_ij F_j.
 */
#include <math.h>

#include "arch_int.h"

#define ARCH_INV_8PI 0.039788735772973833942 /* 1/(8 pi) */

void arch_stokeslet(const double r[3], double eps, double S[9])
{
    const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    const double e2 = eps * eps;
    const double d = r2 + e2;
    const double inv = ARCH_INV_8PI / (d * sqrt(d));
    const double diag = (r2 + 2.0 * e2) * inv;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            S[3 * i + j] = r[i] * r[j] * inv + (i == j ? diag : 0.0);
}

void arch_segment_integral(const double xc[3], double theta, double h, double eps,
                           const double x[3], double D[9])
{
    const double c = cos(theta), s = sin(theta);
    const double dx = x[0] - xc[0], dy = x[1] - xc[1], dz = x[2] - xc[2];
    /* Local coordinates in the frame (t, n, b) = ((c,s,0), (-s,c,0), e3). */
    const double x1 = c * dx + s * dy;
    const double x2 = -s * dx + c * dy;
    const double x3 = dz;
    const double e2 = eps * eps;
    const double rho2 = x2 * x2 + x3 * x3 + e2;
    const double rm = sqrt((x1 - h) * (x1 - h) + rho2);
    const double rp = sqrt((x1 + h) * (x1 + h) + rho2);
    const double T = (x1 + h) / rp - (x1 - h) / rm;
    /* Two algebraically equal forms of the logarithm, each free of cancellation on its side. */
    const double L = x1 >= 0.0 ? log((x1 + h + rp) / (x1 - h + rm)) : log((h - x1 + rm) / (-h - x1 + rp));
    const double dinv = 1.0 / rm - 1.0 / rp;

    double I[9];
    I[0] = T * (e2 / rho2 - 1.0) + 2.0 * L;  /* tt */
    I[4] = T * (e2 + x2 * x2) / rho2 + L;    /* nn */
    I[8] = T * (e2 + x3 * x3) / rho2 + L;    /* bb */
    I[1] = I[3] = x2 * dinv;                 /* tn */
    I[2] = I[6] = x3 * dinv;                 /* tb */
    I[5] = I[7] = T * x2 * x3 / rho2;        /* nb */

    /* D = R I R^T / (8 pi) with R = [t n b] as columns. */
    const double R[9] = {c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0};
    double RI[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            RI[3 * i + j] = R[3 * i + 0] * I[0 + j] + R[3 * i + 1] * I[3 + j] + R[3 * i + 2] * I[6 + j];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            D[3 * i + j] = ARCH_INV_8PI * (RI[3 * i + 0] * R[3 * j + 0] + RI[3 * i + 1] * R[3 * j + 1] +
                                           RI[3 * i + 2] * R[3 * j + 2]);
}
