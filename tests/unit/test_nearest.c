/*
 * test_nearest.c — NEAREST resistance problems against exact Stokes results: the unit sphere
 * (model.md 6.2 table, exact 6 pi and 8 pi) and the ARCH ellipsoid head (model.md 6.3, exact
 * ellipsoid integrals and the NEAREST 96/600 rows), with the error printed and its convergence
 * under refinement checked; the assembly's in-plane form arch_nearest_plane equal bit for bit
 * to arch_nearest_operator with two rows at beat-plane points, with and without the mirror.
 */
#include <stdlib.h>

#include "arch_int.h"
#include "check.h"

static void resistance(size_t nf, size_t nq, const double ax[3], double eps, double F[3], double M[3])
{
    arch_head_geom g;
    const double c[3] = {0, 0, 0};
    arch_error err;
    arch_error_clear(&err);
    CHECK_INT_EQ(arch_head_geom_build(&g, nf, nq, ax, c), ARCH_OK);
    CHECK_INT_EQ(arch_nearest_resistance(&g, eps, F, M, &err), ARCH_OK);
    arch_head_geom_fini(&g);
}

static void plane_equals_operator(int mirror)
{
    arch_head_geom g;
    const double ax[3] = {0.04, 0.032, 0.02}, c[3] = {-0.04, 0.0, 0.0};
    CHECK_INT_EQ(arch_head_geom_build(&g, 2, 6, ax, c), ARCH_OK);
    if (mirror)
        CHECK_INT_EQ(arch_head_geom_mirror(&g, NULL), ARCH_OK);
    CHECK_INT_EQ(arch_head_geom_plane(&g), ARCH_OK);
    enum { N = 17 };
    double x[N], y[N], xyz[3 * N], acc[5 * N];
    for (size_t a = 0; a < N; ++a) {
        x[a] = xyz[3 * a] = 0.013 * (double)a - 0.02;
        y[a] = xyz[3 * a + 1] = 0.05 * sin(0.9 * (double)a);
        xyz[3 * a + 2] = 0.0;
    }
    const size_t cols = 3 * g.nu_f;
    double *A = malloc(2 * N * cols * sizeof(double)), *B = malloc(2 * N * cols * sizeof(double));
    arch_nearest_operator(&g, 0.01, xyz, N, 2, A, 2 * N);
    arch_nearest_plane(&g, 0.01, x, y, N, B, 2 * N, acc);
    size_t differ = 0;
    for (size_t i = 0; i < 2 * N * cols; ++i)
        differ += A[i] != B[i];
    CHECK_INT_EQ((long)differ, 0);
    fprintf(stderr, "arch_nearest_plane (mirror %d): %zu of %zu entries differ from the operator\n",
            mirror, differ, 2 * N * cols);
    free(A);
    free(B);
    arch_head_geom_fini(&g);
}

int main(void)
{
    plane_equals_operator(0);
    plane_equals_operator(1);
    /* Unit sphere, eps = 0.01: model.md 6.2 (first two rows; the larger ones are slow). */
    {
        const double one[3] = {1, 1, 1};
        const size_t nfs[2] = {3, 6}, nqs[2] = {12, 24};
        const double wantF[2] = {1.01475, 1.00791}, wantM[2] = {1.03001, 1.01821};
        for (int r = 0; r < 2; ++r) {
            double F[3], M[3];
            resistance(nfs[r], nqs[r], one, 0.01, F, M);
            for (int i = 0; i < 3; ++i) {
                CHECK_NEAR(F[i] / (6.0 * ARCH_PI), wantF[r], 6e-6);
                CHECK_NEAR(M[i] / (8.0 * ARCH_PI), wantM[r], 6e-6);
            }
            fprintf(stderr, "sphere %zu/%zu: F/6pi = %.6f, M/8pi = %.6f (errors %+.3f%%, %+.3f%%)\n",
                    6 * nfs[r] * nfs[r], 6 * nqs[r] * nqs[r], F[0] / (6 * ARCH_PI),
                    M[0] / (8 * ARCH_PI), 100 * (F[0] / (6 * ARCH_PI) - 1), 100 * (M[0] / (8 * ARCH_PI) - 1));
        }
    }
    /* ARCH head: exact resistance (model.md 6.3). */
    const double ax[3] = {0.04, 0.032, 0.02};
    double Rt[3], Rr[3];
    arch_ellipsoid_resistance(ax, Rt, Rr);
    {
        const double wt[3] = {0.541540, 0.566085, 0.619621};
        const double wr[3] = {6.189317e-4, 7.871122e-4, 8.750107e-4};
        const double one[3] = {1, 1, 1};
        double St[3], Sr[3];
        arch_ellipsoid_resistance(one, St, Sr);
        for (int i = 0; i < 3; ++i) {
            CHECK_REL(Rt[i], wt[i], 2e-6);
            CHECK_REL(Rr[i], wr[i], 2e-6);
            CHECK_REL(St[i], 6.0 * ARCH_PI, 1e-8);
            CHECK_REL(Sr[i], 8.0 * ARCH_PI, 1e-8);
        }
    }
    /* NEAREST rows of model.md 6.3 at 96/600 points. */
    {
        struct { double eps; double F[3], M[3]; } rows[4] = {
            {0.25 / 45, {0.57513, 0.59985, 0.65228}, {7.2465e-4, 9.1273e-4, 1.0064e-3}},
            {0.01, {0.61147, 0.63646, 0.68951}, {8.4812e-4, 1.0622e-3, 1.1467e-3}},
            {0.005, {0.57100, 0.59568, 0.64809}, {7.1133e-4, 8.9665e-4, 9.9068e-4}},
            {0.002, {0.55075, 0.57535, 0.62814}, {6.4840e-4, 8.2031e-4, 9.1247e-4}},
        };
        for (int r = 0; r < 4; ++r) {
            double F[3], M[3];
            resistance(4, 10, ax, rows[r].eps, F, M);
            for (int i = 0; i < 3; ++i) {
                CHECK_REL(F[i], rows[r].F[i], 1e-5);
                CHECK_REL(M[i], rows[r].M[i], 1e-4);
            }
            fprintf(stderr, "head 96/600 eps=%.5f: F = (%.5f %.5f %.5f) err vs exact %+.2f%%;"
                            " M = (%.4e %.4e %.4e) err %+.2f%%\n",
                    rows[r].eps, F[0], F[1], F[2], 100 * (F[0] / Rt[0] - 1), M[0], M[1], M[2],
                    100 * (M[0] / Rr[0] - 1));
        }
        /* Convergence in eps at fixed points: error decreases monotonically 0.01 -> 0.005 -> 0.002. */
        double e1[3];
        const double epss[3] = {0.01, 0.005, 0.002};
        for (int r = 0; r < 3; ++r) {
            double F[3], M[3];
            resistance(4, 10, ax, epss[r], F, M);
            e1[r] = fabs(F[0] / Rt[0] - 1);
        }
        CHECK(e1[1] < e1[0] && e1[2] < e1[1]);
    }
    /* Refinement at eps = 0.25/45: 384/3456 row of model.md 6.3. */
    {
        double F[3], M[3];
        resistance(8, 24, ax, 0.25 / 45, F, M);
        const double wF[3] = {0.57609, 0.60087, 0.65404}, wM[3] = {7.2916e-4, 9.1829e-4, 1.0092e-3};
        for (int i = 0; i < 3; ++i) {
            CHECK_REL(F[i], wF[i], 1e-5);
            CHECK_REL(M[i], wM[i], 1e-4);
        }
        fprintf(stderr, "head 384/3456 eps=0.25/45: F = (%.5f %.5f %.5f), M = (%.4e %.4e %.4e)\n",
                F[0], F[1], F[2], M[0], M[1], M[2]);
    }
    return check_exit();
}
