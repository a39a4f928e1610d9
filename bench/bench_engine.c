/*
 * bench_engine.c — what one ARCH run costs (issue 2). For the Fig. 1 scene at Q = 40 (head
 * 96/600) it prints:
 *   1. the cost of one RHS, split into assembly (kernels, head Schur complement) and solve,
 *      averaged over many evaluations at a state from a developed beat;
 *   2. the structured Jacobian's cost relative to one RHS;
 *   3. CVODE statistics and wall seconds per simulated time unit for t in [0, T], with the
 *      structured Jacobian and with CVODE's finite-difference Jacobian, and their ratio.
 * Figures, never assertions: the machine is noisy. Usage: bench_engine [T=20] [reps=200]
 */
#include <stdio.h>
#include <stdlib.h>

#include "arch_int.h"
#include "bench_model.h"

void openblas_set_num_threads(int);

static void run_stats(const char *label, arch_scene *sc, double *per_unit)
{
    arch_result res;
    arch_result_init(&res);
    arch_status rc = arch_run(sc, NULL, &res);
    const arch_cost *c = &res.cost;
    printf("%-22s %-6s t=%-6.1f wall %7.2f s  (%6.3f s per time unit)  steps %6ld  RHS %6ld  Jac %5ld"
           "  LU %6ld  solves %7ld  err-test fails %5ld  conv fails %4ld\n",
           label, arch_status_name(rc), res.t_final, c->wall, c->wall / res.t_final, c->steps,
           c->rhs_evals, c->jac_evals, c->factorizations, c->lin_solves, c->err_test_fails,
           c->nonlin_conv_fails);
    printf("%-22s assembly %.2f s, solve %.2f s, Jacobian (excl. solves) %.3f s, set-up %.3f s\n", "",
           c->wall_assembly, c->wall_solve, c->wall_jacobian, c->wall_setup);
    *per_unit = c->wall / res.t_final;
    arch_result_fini(&res);
}

int main(int argc, char **argv)
{
    openblas_set_num_threads(1);
    const double T = argc > 1 ? atof(argv[1]) : 20.0;
    const int reps = argc > 2 ? atoi(argv[2]) : 200;
    arch_scene sc;
    arch_scene_init(&sc);
    printf("ARCH engine bench: Fig. 1 scene, Q = %zu, head %zu/%zu points, eps %.3g/%.3g\n",
           sc.numerics.Q, 6 * sc.numerics.head_nf * sc.numerics.head_nf,
           6 * sc.numerics.head_nq * sc.numerics.head_nq, sc.numerics.eps_flag, sc.numerics.eps_head);

    /* A developed state: integrate to t = 10 and take the final state. */
    arch_scene warm;
    arch_scene_copy(&warm, &sc);
    warm.run.t_end = 10.0;
    warm.run.output_dt = 10.0;
    arch_result wr;
    arch_result_init(&wr);
    if (arch_run(&warm, NULL, &wr) != ARCH_OK) {
        fprintf(stderr, "warm-up run failed: %s\n", wr.error.message);
        return 1;
    }
    arch_cost cost = {0};
    arch_model mo;
    if (bench_model_init(&mo, &sc, &cost))
        return 1;
    arch_error err;
    arch_error_clear(&err);
    double *z = malloc(mo.nz * sizeof(double)), *f = malloc(mo.nz * sizeof(double));
    double *J = malloc(mo.nz * mo.nz * sizeof(double));
    const double t0 = arch_wall_clock();
    for (int r = 0; r < reps; ++r) {
        for (size_t i = 0; i < mo.nz; ++i)
            z[i] = wr.z_final[i] + 1e-9 * (double)(r + 1); /* defeat the factorisation cache */
        arch_model_rhs(&mo, z, f);
    }
    const double t_rhs = (arch_wall_clock() - t0) / reps;
    printf("one RHS: %.3f ms  (assembly %.3f ms, LU + solve %.3f ms); reduced system n = %zu, head block %zu\n",
           1e3 * t_rhs, 1e3 * cost.wall_assembly / reps, 1e3 * cost.wall_solve / reps, mo.n, mo.nh);
    /* The same RHS without the head's mirror reduction, for the ratio. */
    {
        arch_scene full;
        arch_scene_copy(&full, &sc);
        full.numerics.head_symmetry = 0;
        arch_cost c2 = {0};
        arch_model m2;
        if (arch_model_init(&m2, &full, &c2, &err) == ARCH_OK) {
            const double ta = arch_wall_clock();
            for (int r = 0; r < reps; ++r) {
                for (size_t i = 0; i < m2.nz; ++i)
                    z[i] = wr.z_final[i] + 1e-9 * (double)(r + 1);
                arch_model_rhs(&m2, z, f);
            }
            const double t_full = (arch_wall_clock() - ta) / reps;
            printf("one RHS without the head mirror reduction (head block %zu): %.3f ms; ratio %.2f\n",
                   m2.nh, 1e3 * t_full, t_full / t_rhs);
            arch_model_fini(&m2);
        }
        arch_scene_fini(&full);
    }
    const double t1 = arch_wall_clock();
    for (int r = 0; r < reps; ++r)
        arch_model_jac(&mo, z, J, mo.nz); /* factorisation cached: Jacobian work only */
    const double t_jac = (arch_wall_clock() - t1) / reps;
    printf("one structured Jacobian at a factorised state: %.3f ms = %.2f RHS (%zu back-substitutions);"
           " a finite-difference Jacobian costs %zu RHS\n",
           1e3 * t_jac, t_jac / t_rhs, mo.Q + mo.P, mo.nz);

    double pu_s = 0.0, pu_fd = 0.0;
    sc.run.t_end = T;
    sc.run.output_dt = 0.1;
    run_stats("structured Jacobian", &sc, &pu_s);
    sc.numerics.jacobian = ARCH_JACOBIAN_FD;
    sc.run.t_end = T < 5.0 ? T : 5.0;
    run_stats("finite-difference Jac.", &sc, &pu_fd);
    printf("ratio (FD / structured) wall seconds per simulated time unit: %.2f\n", pu_fd / pu_s);
    free(z);
    free(f);
    free(J);
    arch_model_fini(&mo);
    arch_result_fini(&wr);
    arch_scene_fini(&warm);
    arch_scene_fini(&sc);
    return 0;
}
