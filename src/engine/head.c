/*
 * head.c — the ellipsoidal head: cube-sphere point sets, the NEAREST nearest-neighbour map and
 * the NEAREST single-layer operator (model.md 2.2, 3.3).
 *
 * DESIGN. Points are stored interleaved (x, y, z per point) in the head's body frame. The
 * quadrature set is never an unknown: each quadrature point carries the force strength g_n of
 * its nearest force point n, so the operator from strengths to velocities at any set of field
 * points is sum over quadrature points of a point stokeslet, accumulated into the column block of
 * that point's force point. Matrices are column-major (LAPACK order).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arch_int.h"

/* Unit cube-sphere: on each of the 6 faces the n x n cell centres, projected radially. The face
 * order and orientation follow the NEAREST reference code so that nearest-neighbour ties (which
 * go to the lowest index) are broken identically. */
void arch_cube_sphere(size_t n, double *pts)
{
    size_t p = 0;
    for (size_t face = 0; face < 6; ++face) {
        for (size_t j = 0; j < n; ++j) {
            for (size_t i = 0; i < n; ++i) {
                const double si = -1.0 + (2.0 * (double)i + 1.0) / (double)n;
                const double sj = -1.0 + (2.0 * (double)j + 1.0) / (double)n;
                double v[3];
                switch (face) {
                case 0: v[0] = 1.0; v[1] = si; v[2] = sj; break;
                case 1: v[0] = -si; v[1] = 1.0; v[2] = sj; break;
                case 2: v[0] = si; v[1] = sj; v[2] = 1.0; break;
                case 3: v[0] = si; v[1] = -sj; v[2] = -1.0; break;
                case 4: v[0] = si; v[1] = -1.0; v[2] = sj; break;
                default: v[0] = -1.0; v[1] = -si; v[2] = sj; break;
                }
                const double r = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                pts[3 * p + 0] = v[0] / r;
                pts[3 * p + 1] = v[1] / r;
                pts[3 * p + 2] = v[2] / r;
                ++p;
            }
        }
    }
}

void arch_head_geom_fini(arch_head_geom *g)
{
    if (!g)
        return;
    free(g->xf);
    free(g->yq);
    free(g->nu);
    free(g->count);
    free(g->lever);
    free(g->col);
    free(g->zsign);
    free(g->xu);
    free(g->px);
    free(g->py);
    free(g->pz);
    free(g->psz);
    free(g->pofs);
    memset(g, 0, sizeof *g);
}

/* Exact resistance of an ellipsoid with semi-axes a (mu = 1), from the ellipsoid integrals
 * chi0 = int dl/Delta, alpha_i = int dl/((a_i^2 + l) Delta) (model.md 6.3), computed by the
 * substitution l = (u/(1-u))^2, which makes both integrands smooth on [0, 1], and composite
 * Simpson. */
void arch_ellipsoid_resistance(const double a[3], double Rt[3], double Rr[3])
{
    const size_t n = 20000; /* even; the integrands are smooth after the substitution */
    double chi0 = 0.0, al[3] = {0, 0, 0};
    for (size_t k = 0; k <= n; ++k) {
        const double u = (double)k / (double)n;
        double w = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
        if (k == n) {
            chi0 += w * 2.0; /* limit of dl/Delta at u = 1; the alpha integrands vanish there */
            continue;
        }
        const double v = u / (1.0 - u), l = v * v, dl = 2.0 * u / ((1.0 - u) * (1.0 - u) * (1.0 - u));
        const double D = sqrt((a[0] * a[0] + l) * (a[1] * a[1] + l) * (a[2] * a[2] + l));
        chi0 += w * dl / D;
        for (int i = 0; i < 3; ++i)
            al[i] += w * dl / ((a[i] * a[i] + l) * D);
    }
    chi0 *= 1.0 / (3.0 * (double)n);
    for (int i = 0; i < 3; ++i)
        al[i] *= 1.0 / (3.0 * (double)n);
    for (int i = 0; i < 3; ++i) {
        const int j = (i + 1) % 3, k = (i + 2) % 3;
        Rt[i] = 16.0 * ARCH_PI / (chi0 + a[i] * a[i] * al[i]);
        Rr[i] = 16.0 * ARCH_PI * (a[j] * a[j] + a[k] * a[k]) /
                (3.0 * (a[j] * a[j] * al[j] + a[k] * a[k] * al[k]));
    }
}

/* Surface area of the ellipsoid with semi-axes a, by the midpoint rule in (polar, azimuth) on
 * a grid fine enough for 1e-8 relative accuracy at the aspect ratios of a sperm head. */
static double ellipsoid_area(const double a[3])
{
    const size_t nt = 400, np = 800;
    double area = 0.0;
    for (size_t i = 0; i < nt; ++i) {
        const double t = ARCH_PI * ((double)i + 0.5) / (double)nt;
        const double st = sin(t), ct = cos(t);
        for (size_t j = 0; j < np; ++j) {
            const double p = 2.0 * ARCH_PI * ((double)j + 0.5) / (double)np;
            const double sp = sin(p), cp = cos(p);
            /* |r_t x r_p| for r = (a0 st cp, a1 st sp, a2 ct) */
            const double nx = a[1] * a[2] * st * st * cp;
            const double ny = a[0] * a[2] * st * st * sp;
            const double nz = a[0] * a[1] * st * ct;
            area += sqrt(nx * nx + ny * ny + nz * nz);
        }
    }
    return area * (ARCH_PI / (double)nt) * (2.0 * ARCH_PI / (double)np);
}

arch_status arch_head_geom_build(arch_head_geom *g, size_t nf_face, size_t nq_face,
                                 const double axes[3], const double centre[3])
{
    arch_status rc = ARCH_ENOMEM;
    memset(g, 0, sizeof *g);
    g->nf = 6 * nf_face * nf_face;
    g->nq = 6 * nq_face * nq_face;
    g->xf = malloc(3 * g->nf * sizeof(double));
    g->yq = malloc(3 * g->nq * sizeof(double));
    g->nu = malloc(g->nq * sizeof(size_t));
    g->count = calloc(g->nf, sizeof(double));
    g->lever = calloc(2 * g->nf, sizeof(double));
    g->col = malloc(g->nf * sizeof(size_t));
    g->zsign = malloc(g->nf * sizeof(double));
    g->xu = malloc(3 * g->nf * sizeof(double));
    if (!g->xf || !g->yq || !g->nu || !g->count || !g->lever || !g->col || !g->zsign || !g->xu)
        goto fail;

    arch_cube_sphere(nf_face, g->xf);
    arch_cube_sphere(nq_face, g->yq);
    for (size_t p = 0; p < g->nf; ++p)
        for (int c = 0; c < 3; ++c)
            g->xf[3 * p + c] = axes[c] * g->xf[3 * p + c] + centre[c];
    for (size_t q = 0; q < g->nq; ++q)
        for (int c = 0; c < 3; ++c)
            g->yq[3 * q + c] = axes[c] * g->yq[3 * q + c] + centre[c];

    /* Nearest force point of each quadrature point; ties go to the lowest index. */
    for (size_t q = 0; q < g->nq; ++q) {
        size_t best = 0;
        double bd = INFINITY;
        for (size_t n = 0; n < g->nf; ++n) {
            const double dx = g->yq[3 * q] - g->xf[3 * n];
            const double dy = g->yq[3 * q + 1] - g->xf[3 * n + 1];
            const double dz = g->yq[3 * q + 2] - g->xf[3 * n + 2];
            const double d2 = dx * dx + dy * dy + dz * dz;
            if (d2 < bd) {
                bd = d2;
                best = n;
            }
        }
        g->nu[q] = best;
        g->count[best] += 1.0;
        g->lever[2 * best] += g->yq[3 * q];
        g->lever[2 * best + 1] += g->yq[3 * q + 1];
    }
    g->area = ellipsoid_area(axes);
    g->mirrored = 0;
    g->nu_f = g->nf;
    for (size_t n = 0; n < g->nf; ++n) {
        g->col[n] = n;
        g->zsign[n] = 1.0;
    }
    memcpy(g->xu, g->xf, 3 * g->nf * sizeof(double));
    return ARCH_OK;
fail:
    arch_head_geom_fini(g);
    return rc;
}

/* Index of the mirror image of point p in pts (n points), or n if none. */
static size_t find_image(const double *pts, size_t n, size_t p)
{
    const double *a = pts + 3 * p;
    for (size_t k = 0; k < n; ++k) {
        const double *b = pts + 3 * k;
        if (fabs(b[0] - a[0]) <= 1e-14 && fabs(b[1] - a[1]) <= 1e-14 && fabs(b[2] + a[2]) <= 1e-14 &&
            k != p)
            return k;
    }
    return n;
}

arch_status arch_head_geom_mirror(arch_head_geom *g, arch_error *err)
{
    size_t *img = malloc(g->nf * sizeof(size_t));
    arch_status rc = ARCH_OK;
    if (!img)
        return ARCH_ENOMEM;
    size_t nu = 0;
    for (size_t n = 0; n < g->nf && rc == ARCH_OK; ++n) {
        img[n] = find_image(g->xf, g->nf, n);
        if (g->xf[3 * n + 2] == 0.0 || img[n] == g->nf)
            rc = ARCH_EINVAL;
    }
    for (size_t n = 0; n < g->nf && rc == ARCH_OK; ++n) {
        if (g->xf[3 * n + 2] > 0.0) {
            g->col[n] = nu;
            g->zsign[n] = 1.0;
            memcpy(g->xu + 3 * nu, g->xf + 3 * n, 3 * sizeof(double));
            ++nu;
        }
    }
    for (size_t n = 0; n < g->nf && rc == ARCH_OK; ++n) {
        if (g->xf[3 * n + 2] < 0.0) {
            g->col[n] = g->col[img[n]];
            g->zsign[n] = -1.0;
        }
    }
    /* The nearest-neighbour map must commute with the reflection. */
    for (size_t q = 0; q < g->nq && rc == ARCH_OK; ++q) {
        const size_t qi = find_image(g->yq, g->nq, q);
        if (qi == g->nq || g->nu[qi] != img[g->nu[q]])
            rc = ARCH_EINVAL;
    }
    free(img);
    if (rc != ARCH_OK) {
        if (err) {
            err->code = rc;
            snprintf(err->field, sizeof err->field, "numerics.head_symmetry");
            snprintf(err->message, sizeof err->message,
                     "numerics.head_symmetry: the head point sets are not mirror-symmetric about the "
                     "beat plane (use even head_nf and head_nq, or switch the reduction off)");
        }
        /* back to the full set */
        for (size_t n = 0; n < g->nf; ++n) {
            g->col[n] = n;
            g->zsign[n] = 1.0;
        }
        memcpy(g->xu, g->xf, 3 * g->nf * sizeof(double));
        g->nu_f = g->nf;
        g->mirrored = 0;
        return rc;
    }
    g->nu_f = nu;
    g->mirrored = 1;
    return ARCH_OK;
}

void arch_nearest_operator(const arch_head_geom *g, double eps, const double *xcol, size_t ncol,
                           int rows_per_point, double *A, size_t lda)
{
    /* A(rows_per_point*a + i, 3 col(n) + j) += S_ij(x_a - Y_q) zsign_j(n) for nu(q) = n. */
    for (size_t jc = 0; jc < 3 * g->nu_f; ++jc)
        memset(A + jc * lda, 0, (size_t)rows_per_point * ncol * sizeof(double));
    for (size_t q = 0; q < g->nq; ++q) {
        const size_t n = g->col[g->nu[q]];
        const double sz = g->zsign[g->nu[q]];
        const double *Y = g->yq + 3 * q;
        for (size_t a = 0; a < ncol; ++a) {
            const double r[3] = {xcol[3 * a] - Y[0], xcol[3 * a + 1] - Y[1], xcol[3 * a + 2] - Y[2]};
            double S[9];
            arch_stokeslet(r, eps, S);
            for (int i = 0; i < rows_per_point; ++i) {
                double *Ai = A + (size_t)rows_per_point * a + (size_t)i + 3 * n * lda;
                Ai[0] += S[3 * i];
                Ai[lda] += S[3 * i + 1];
                Ai[2 * lda] += sz * S[3 * i + 2];
            }
        }
    }
}

arch_status arch_head_geom_plane(arch_head_geom *g)
{
    const size_t nq = g->nq, nb = g->nu_f;
    free(g->px), free(g->py), free(g->pz), free(g->psz), free(g->pofs);
    g->px = malloc(nq * sizeof(double));
    g->py = malloc(nq * sizeof(double));
    g->pz = malloc(nq * sizeof(double));
    g->psz = malloc(nq * sizeof(double));
    g->pofs = calloc(nb + 1, sizeof(size_t));
    if (!g->px || !g->py || !g->pz || !g->psz || !g->pofs)
        return ARCH_ENOMEM;
    for (size_t q = 0; q < nq; ++q)
        g->pofs[g->col[g->nu[q]] + 1]++;
    for (size_t b = 0; b < nb; ++b)
        g->pofs[b + 1] += g->pofs[b];
    for (size_t b = 0, k = 0; b < nb; ++b) {
        for (size_t q = 0; q < nq; ++q) {
            if (g->col[g->nu[q]] != b)
                continue;
            g->px[k] = g->yq[3 * q];
            g->py[k] = g->yq[3 * q + 1];
            g->pz[k] = 0.0 - g->yq[3 * q + 2];
            g->psz[k] = g->zsign[g->nu[q]];
            ++k;
        }
    }
    return ARCH_OK;
}

/* The sums run over each block's points in increasing q, as in arch_nearest_operator, with the
 * same operations (r_z = 0 - Y_z, S_i2 = r_i r_z inv, then times zsign), so the entries are
 * identical; the inner loop runs over the field points, which the vectoriser can take. */
ARCH_VECTOR_CLONES
void arch_nearest_plane(const arch_head_geom *g, double eps, const double *restrict x,
                        const double *restrict y, size_t n, double *A, size_t lda, double *acc)
{
    const double e2 = eps * eps, k8 = 0.039788735772973833942; /* 1/(8 pi) */
    double *restrict a00 = acc, *restrict a01 = acc + n, *restrict a02 = acc + 2 * n;
    double *restrict a11 = acc + 3 * n, *restrict a12 = acc + 4 * n;
    for (size_t b = 0; b < g->nu_f; ++b) {
        memset(acc, 0, 5 * n * sizeof(double));
        for (size_t k = g->pofs[b]; k < g->pofs[b + 1]; ++k) {
            const double Yx = g->px[k], Yy = g->py[k], rz = g->pz[k], sz = g->psz[k];
            const double rzz = rz * rz;
            for (size_t a = 0; a < n; ++a) {
                const double dx = x[a] - Yx, dy = y[a] - Yy;
                const double r2 = dx * dx + dy * dy + rzz, d = r2 + e2;
                const double inv = k8 / (d * sqrt(d));
                const double diag = (r2 + 2.0 * e2) * inv;
                a00[a] += dx * dx * inv + diag;
                a01[a] += dx * dy * inv;
                a02[a] += sz * (dx * rz * inv);
                a11[a] += dy * dy * inv + diag;
                a12[a] += sz * (dy * rz * inv);
            }
        }
        double *c0 = A + 3 * b * lda, *c1 = c0 + lda, *c2 = c1 + lda;
        for (size_t a = 0; a < n; ++a) {
            c0[2 * a] = a00[a];
            c0[2 * a + 1] = a01[a];
            c1[2 * a] = a01[a];
            c1[2 * a + 1] = a11[a];
            c2[2 * a] = a02[a];
            c2[2 * a + 1] = a12[a];
        }
    }
}

arch_status arch_nearest_resistance(const arch_head_geom *g, double eps, double F[3],
                                    double Mrot[3], arch_error *err)
{
    const size_t n = 3 * g->nf;
    arch_status rc = ARCH_ENOMEM;
    if (g->mirrored)
        return ARCH_EINVAL; /* rotations about e1, e2 are not mirror-symmetric */
    double *A = malloc(n * n * sizeof(double));
    double *B = malloc(n * 6 * sizeof(double));
    int *ipiv = malloc(n * sizeof(int));
    if (!A || !B || !ipiv)
        goto done;
    arch_nearest_operator(g, eps, g->xf, g->nf, 3, A, n);
    /* Columns 0..2: unit translation e_i; 3..5: unit rotation about e_i (velocity e_i x x). */
    for (size_t a = 0; a < g->nf; ++a) {
        const double *x = g->xf + 3 * a;
        for (int i = 0; i < 3; ++i) {
            double *bt = B + (size_t)i * n, *br = B + (size_t)(3 + i) * n;
            double e[3] = {0, 0, 0};
            e[i] = 1.0;
            for (int c = 0; c < 3; ++c)
                bt[3 * a + (size_t)c] = e[c];
            br[3 * a + 0] = e[1] * x[2] - e[2] * x[1];
            br[3 * a + 1] = e[2] * x[0] - e[0] * x[2];
            br[3 * a + 2] = e[0] * x[1] - e[1] * x[0];
        }
    }
    rc = arch_lu_solve(A, n, B, 6, ipiv, err);
    if (rc != ARCH_OK)
        goto done;
    for (int i = 0; i < 3; ++i) {
        const double *gt = B + (size_t)i * n, *gr = B + (size_t)(3 + i) * n;
        double f = 0.0, m = 0.0;
        for (size_t a = 0; a < g->nf; ++a)
            f += g->count[a] * gt[3 * a + (size_t)i];
        for (size_t q = 0; q < g->nq; ++q) {
            const double *Y = g->yq + 3 * q, *gq = gr + 3 * g->nu[q];
            const double cr[3] = {Y[1] * gq[2] - Y[2] * gq[1], Y[2] * gq[0] - Y[0] * gq[2],
                                  Y[0] * gq[1] - Y[1] * gq[0]};
            m += cr[i];
        }
        F[i] = f;
        Mrot[i] = m;
    }
    rc = ARCH_OK;
done:
    free(A);
    free(B);
    free(ipiv);
    return rc;
}
