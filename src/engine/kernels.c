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

/* The in-plane blocks of arch_segment_integral for one segment seen at many points, written for
 * the assembly's loops (model.md 3.2 with the frame's cos/sin given): the rotation is applied in
 * closed form to the entries needed and nothing that depends on the segment alone is
 * recomputed per field point. Field points in the beat plane (x3 = 0) need only the 2 x 2 block,
 * in which (e2 + x2^2) / rho2 = 1. The points go in chunks: a loop the vectoriser takes computes
 * everything up to the logarithm's argument, a scalar loop the logarithms (there is no vector
 * log without -ffast-math), and a second vector loop the entries. */
#define SEG_CHUNK 32

ARCH_VECTOR_CLONES
void arch_segment_plane_sub(double xc, double yc, double c, double s, double h, double eps,
                            const double *restrict x, const double *restrict y, size_t n,
                            double *restrict colx, double *restrict coly)
{
    const double e2 = eps * eps;
    const double cc = ARCH_INV_8PI * c * c, ss = ARCH_INV_8PI * s * s, cs = ARCH_INV_8PI * c * s;
    const double dcs = cc - ss, cs2 = 2.0 * cs;
    double T[SEG_CHUNK], L[SEG_CHUNK], R[SEG_CHUNK], X2[SEG_CHUNK], DI[SEG_CHUNK];
    for (size_t k0 = 0; k0 < n; k0 += SEG_CHUNK) {
        const size_t m = n - k0 < SEG_CHUNK ? n - k0 : SEG_CHUNK;
        const double *restrict xk = x + k0, *restrict yk = y + k0;
        for (size_t k = 0; k < m; ++k) {
            const double dx = xk[k] - xc, dy = yk[k] - yc;
            const double x1 = c * dx + s * dy, x2 = -s * dx + c * dy;
            const double rho2 = x2 * x2 + e2;
            const double am = x1 - h, ap = x1 + h;
            const double rm = sqrt(am * am + rho2), rp = sqrt(ap * ap + rho2);
            const int right = x1 >= 0.0;
            const double num = right ? ap + rp : rm - am, den = right ? am + rm : rp - ap;
            T[k] = ap / rp - am / rm;
            L[k] = num / den;
            R[k] = e2 / rho2;
            X2[k] = x2;
            DI[k] = 1.0 / rm - 1.0 / rp;
        }
        for (size_t k = 0; k < m; ++k)
            L[k] = log(L[k]);
        double *restrict cx = colx + 2 * k0, *restrict cy = coly + 2 * k0;
        for (size_t k = 0; k < m; ++k) {
            const double Itt = T[k] * (R[k] - 1.0) + 2.0 * L[k];
            const double Inn = T[k] + L[k];
            const double Itn = X2[k] * DI[k];
            const double D01 = cs * (Itt - Inn) + dcs * Itn;
            cx[2 * k] -= cc * Itt - cs2 * Itn + ss * Inn;
            cx[2 * k + 1] -= D01;
            cy[2 * k] -= D01;
            cy[2 * k + 1] -= ss * Itt + cs2 * Itn + cc * Inn;
        }
    }
}

ARCH_VECTOR_CLONES
void arch_segment_cols(double xc, double yc, double c, double s, double h, double eps,
                       const double *restrict xyz, size_t n, double *restrict colx,
                       double *restrict coly)
{
    const double e2 = eps * eps;
    const double cc = ARCH_INV_8PI * c * c, ss = ARCH_INV_8PI * s * s, cs = ARCH_INV_8PI * c * s;
    const double dcs = cc - ss, cs2 = 2.0 * cs, c8 = ARCH_INV_8PI * c, s8 = ARCH_INV_8PI * s;
    for (size_t k = 0; k < n; ++k) {
        const double dx = xyz[3 * k] - xc, dy = xyz[3 * k + 1] - yc, x3 = xyz[3 * k + 2];
        const double x1 = c * dx + s * dy, x2 = -s * dx + c * dy;
        const double rho2 = x2 * x2 + x3 * x3 + e2;
        const double am = x1 - h, ap = x1 + h;
        const double rm = sqrt(am * am + rho2), rp = sqrt(ap * ap + rho2);
        const double T = ap / rp - am / rm, Tr = T / rho2;
        const double L = x1 >= 0.0 ? log((ap + rp) / (am + rm)) : log((rm - am) / (rp - ap));
        const double dinv = 1.0 / rm - 1.0 / rp;
        const double Itt = T * (e2 / rho2 - 1.0) + 2.0 * L;
        const double Inn = Tr * (e2 + x2 * x2) + L;
        const double Itn = x2 * dinv, Itb = x3 * dinv, Inb = Tr * x2 * x3;
        const double D01 = cs * (Itt - Inn) + dcs * Itn;
        colx[3 * k] = cc * Itt - cs2 * Itn + ss * Inn;
        colx[3 * k + 1] = D01;
        colx[3 * k + 2] = c8 * Itb - s8 * Inb;
        coly[3 * k] = D01;
        coly[3 * k + 1] = ss * Itt + cs2 * Itn + cc * Inn;
        coly[3 * k + 2] = s8 * Itb + c8 * Inb;
    }
}
