/*
 * bench_rhs.c — one right-hand side against its flop bound (issue 11). For the Fig. 1 scene at
 * an accuracy preset it prints:
 *   1. the flops of one RHS: the kernel evaluations of the assembly (segment integrals of the
 *      flagellum on itself and at the head's collocation points, the head's stokeslets at the
 *      midpoints; +, -, *, /, sqrt and log counted as one flop each, as written in kernels.c and
 *      head.c) and the dense algebra (LU of the reduced system, the head's Schur complement
 *      products, the solve);
 *   2. the GFLOP/s that OpenBLAS's dgetrf reaches here at the reduced system's size n (timed
 *      on a well-conditioned matrix of that size), and the bound = flops / that rate;
 *   3. the measured RHS time (state from the scene's parabola, perturbed per repetition so no
 *      factorisation is reused), its split, and the ratio measured / bound.
 * Figures, never assertions: the machine is noisy. For load-independent before/after ratios run
 * it under callgrind, which counts the instructions of arch_model_rhs only:
 *   valgrind --tool=callgrind --toggle-collect=arch_model_rhs bench_rhs default 50
 * (then Ir / 50 = instructions per RHS; the GFLOP/s and times printed under valgrind are
 * meaningless; lu_reps = 1 keeps that part short). Usage:
 *   bench_rhs [fast|default|accurate] [reps=300] [lu_reps=400]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arch_int.h"
#include "bench_model.h"

void openblas_set_num_threads(int);

/* Flops per kernel evaluation, counted from the source of each loop body. */
enum { FLOPS_SEG_PLANE = 57, FLOPS_SEG_3D = 75, FLOPS_STOKESLET = 27 };

int main(int argc, char **argv)
{
    openblas_set_num_threads(1);
    const char *preset = argc > 1 ? argv[1] : "default";
    const int reps = argc > 2 ? atoi(argv[2]) : 300;
    const int pi = strcmp(preset, "fast") == 0       ? ARCH_ACCURACY_FAST
                   : strcmp(preset, "accurate") == 0 ? ARCH_ACCURACY_ACCURATE
                                                     : ARCH_ACCURACY_DEFAULT;
    arch_scene sc;
    arch_scene_init(&sc);
    arch_accuracy_apply(&sc, pi);
    arch_cost cost = {0};
    arch_model mo;
    if (bench_model_init(&mo, &sc, &cost))
        return 1;
    const size_t Q = mo.Q, n = mo.n, nh = mo.nh, nu = mo.head.nu_f, nq = mo.head.nq;
    double *z0 = malloc(mo.nz * sizeof(double)), *z = malloc(mo.nz * sizeof(double));
    double *f = malloc(mo.nz * sizeof(double));
    arch_model_initial_state(&mo, &sc, z0, NULL);

    /* 1. flops */
    const double fq = (double)Q, fn = (double)n, fh = (double)nh;
    const double f_kernel = fq * fq * FLOPS_SEG_PLANE + fq * (double)nu * FLOPS_SEG_3D +
                            fq * (double)nq * FLOPS_STOKESLET;
    const double f_lu = 2.0 * fn * fn * fn / 3.0;
    const double f_head = 2.0 * fh * fh * 2.0 * fq       /* W = S_hh^-1 D_hf (LU applied) */
                          + 2.0 * 2.0 * fq * fh * 2.0 * fq /* S_fh W */
                          + 2.0 * 2.0 * fq * fh * 3.0      /* S_fh GK */
                          + 2.0 * 3.0 * fh * 2.0 * fq;     /* crow W */
    const double f_solve = 2.0 * fn * fn;
    const double f_total = f_kernel + f_lu + f_head + f_solve;

    /* 2. dgetrf's rate at n */
    double *M = malloc(n * n * sizeof(double)), *Mc = malloc(n * n * sizeof(double));
    int *piv = malloc(n * sizeof(int));
    srand(11);
    for (size_t i = 0; i < n * n; ++i)
        M[i] = (double)rand() / RAND_MAX - 0.5;
    for (size_t i = 0; i < n; ++i)
        M[i + i * n] += (double)n;
    const int lreps = argc > 3 ? atoi(argv[3]) : 400;
    double tc = arch_wall_clock();
    for (int r = 0; r < lreps; ++r) {
        memcpy(Mc, M, n * n * sizeof(double));
        Mc[r % n] += 1e-12;
    }
    tc = arch_wall_clock() - tc;
    double tl = arch_wall_clock();
    for (int r = 0; r < lreps; ++r) {
        memcpy(Mc, M, n * n * sizeof(double));
        Mc[r % n] += 1e-12;
        arch_lu_factor(Mc, n, n, piv, NULL);
    }
    tl = (arch_wall_clock() - tl - tc) / lreps;
    const double rate = f_lu / tl;
    const double bound = f_total / rate;

    /* 3. the RHS */
    cost = (arch_cost){0};
    const double t0 = arch_wall_clock();
    for (int r = 0; r < reps; ++r) {
        for (size_t i = 0; i < mo.nz; ++i)
            z[i] = z0[i] + 1e-9 * (double)(r + 1);
        arch_model_rhs(&mo, z, f);
    }
    const double t_rhs = (arch_wall_clock() - t0) / reps;
    printf("bench_rhs: Fig. 1 scene, preset %s: Q = %zu, head %zu/%zu points (%zu unknown blocks),"
           " reduced system n = %zu\n", preset, Q, mo.head.nf, nq, nu, n);
    printf("flops per RHS: kernels %.3g (flagellum %zu x %d, head collocation %zu x %d, head "
           "stokeslets %zu x %d), LU %.3g, head products %.3g, solve %.3g; total %.3g\n",
           f_kernel, Q * Q, FLOPS_SEG_PLANE, Q * nu, FLOPS_SEG_3D, Q * nq, FLOPS_STOKESLET, f_lu,
           f_head, f_solve, f_total);
    printf("OpenBLAS dgetrf at n = %zu: %.3f ms = %.2f GFLOP/s; bound for one RHS = %.3f ms\n", n,
           1e3 * tl, 1e-9 * rate, 1e3 * bound);
    printf("one RHS: %.3f ms (assembly %.3f ms, LU + solve %.3f ms); ratio to the bound %.2f\n",
           1e3 * t_rhs, 1e3 * cost.wall_assembly / reps, 1e3 * cost.wall_solve / reps,
           t_rhs / bound);
    free(M);
    free(Mc);
    free(piv);
    free(z0);
    free(z);
    free(f);
    arch_model_fini(&mo);
    arch_scene_fini(&sc);
    return 0;
}
