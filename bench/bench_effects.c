/*
 * bench_effects.c — what each physical effect costs (issue 6). The Fig. 1 scene is run over
 * t in [0, T] with each effect switched in turn, and for each run the wall seconds per
 * simulated time unit and per beat are printed, with the split of cost.effects (elastic rows,
 * flagellum hydrodynamics, head hydrodynamics, repulsion, active law, linear solves, Jacobian,
 * integrator). Per beat uses the run's own period when it completed a beat, otherwise the
 * default run's. Because the machine is shared and noisy, each configuration's RHS is also timed
 * on its own (best of 5 repetitions of 50 evaluations at the run's final state): the counts of a
 * run are deterministic, so "RHS per time unit x one RHS" is the robust figure to compare.
 * Figures and ratios to the paper's configuration, never assertions.
 * Usage: bench_effects [T=40]
 *        bench_effects --rhs CONFIG N   (N RHS evaluations of configuration CONFIG at the initial
 *        state and nothing else: for bench/effects_instructions.sh, which counts instructions
 *        with callgrind, a figure the machine's load cannot move)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arch_int.h"

void openblas_set_num_threads(int);

typedef struct {
    const char *name;
    void (*apply)(arch_scene *);
} config;

static void c_paper(arch_scene *s) { (void)s; }
static void c_rep_off(arch_scene *s) { s->effects.repulsion = ARCH_REPULSION_OFF; }
static void c_rep_auto(arch_scene *s) { s->effects.repulsion = ARCH_REPULSION_AUTO; }
static void c_local(arch_scene *s) { s->effects.hydrodynamics = ARCH_HYDRO_LOCAL; }
static void c_nohead(arch_scene *s) { s->effects.head = ARCH_HEAD_NONE; }
static void c_nosym(arch_scene *s) { s->numerics.head_symmetry = 0; }
static void c_uniform(arch_scene *s) { s->effects.stiffness = ARCH_STIFFNESS_UNIFORM; }
static void c_noend(arch_scene *s) { s->effects.end_piece = 0; }
static void c_clamped(arch_scene *s) { s->effects.anchor = ARCH_ANCHOR_CLAMPED; }
static void c_asym(arch_scene *s)
{
    s->effects.active = ARCH_ACTIVE_ARCH_ASYMMETRIC;
    s->params.kappa_c_neg = s->params.kappa_c;
}
static void c_passive(arch_scene *s) { s->effects.active = ARCH_ACTIVE_PASSIVE; }

/* Best-of-5 mean wall seconds of one RHS at state z. */
static double time_rhs(const arch_scene *sc, const double *z)
{
    arch_cost cost = {0};
    arch_error err;
    arch_error_clear(&err);
    arch_model mo;
    if (arch_model_init(&mo, sc, &cost, &err) != ARCH_OK)
        return NAN;
    double *zz = malloc(mo.nz * sizeof(double)), *f = malloc(mo.nz * sizeof(double));
    double best = INFINITY;
    for (int rep = 0; rep < 5; ++rep) {
        const double t0 = arch_wall_clock();
        for (int i = 0; i < 50; ++i) {
            for (size_t k = 0; k < mo.nz; ++k)
                zz[k] = z[k] + 1e-10 * (double)(i + 1); /* defeat the factorisation cache */
            arch_model_rhs(&mo, zz, f);
        }
        best = fmin(best, (arch_wall_clock() - t0) / 50.0);
    }
    free(zz);
    free(f);
    arch_model_fini(&mo);
    return best;
}

/* --rhs CONFIG N: the model of configuration CONFIG, N RHS evaluations at its initial state. */
static int rhs_only(const config *cfg, size_t nc, int which, int n)
{
    if (which < 0 || (size_t)which >= nc)
        return 2;
    arch_scene sc;
    arch_scene_init(&sc);
    cfg[which].apply(&sc);
    arch_cost cost = {0};
    arch_error err;
    arch_error_clear(&err);
    arch_model mo;
    if (arch_model_init(&mo, &sc, &cost, &err) != ARCH_OK)
        return 1;
    double *z = malloc(mo.nz * sizeof(double)), *zz = malloc(mo.nz * sizeof(double));
    double *f = malloc(mo.nz * sizeof(double));
    arch_model_initial_state(&mo, &sc, z, &err);
    for (int i = 0; i < n; ++i) {
        for (size_t k = 0; k < mo.nz; ++k)
            zz[k] = z[k] + 1e-10 * (double)(i + 1);
        arch_model_rhs(&mo, zz, f);
    }
    printf("%s: %d RHS\n", cfg[which].name, n);
    free(z);
    free(zz);
    free(f);
    arch_model_fini(&mo);
    arch_scene_fini(&sc);
    return 0;
}

int main(int argc, char **argv)
{
    openblas_set_num_threads(1);
    const double T = argc > 1 && strcmp(argv[1], "--rhs") != 0 ? atof(argv[1]) : 40.0;
    const config cfg[] = {
        {"paper (nonlocal, head, repulsion on)", c_paper},
        {"repulsion off", c_rep_off},
        {"repulsion auto", c_rep_auto},
        {"hydrodynamics local (RFT)", c_local},
        {"head none", c_nohead},
        {"head mirror reduction off", c_nosym},
        {"stiffness uniform", c_uniform},
        {"end piece off", c_noend},
        {"anchor clamped", c_clamped},
        {"active arch_asymmetric (equal)", c_asym},
        {"active passive", c_passive},
    };
    const size_t nc = sizeof cfg / sizeof cfg[0];
    if (argc > 3 && strcmp(argv[1], "--rhs") == 0)
        return rhs_only(cfg, nc, atoi(argv[2]), atoi(argv[3]));
    double base_period = 0.0;
    printf("Fig. 1 scene, Q = 40, head 96/600, t in [0, %.0f]; wall seconds (cost.effects split)\n", T);
    printf("| configuration | one RHS (ms) | RHS per time unit | est. s per beat | est. ratio | "
           "measured s per beat | period | steps | elastic | flagellum hydro | head hydro | repulsion | "
           "active | solve | Jacobian | integrator |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    double base_est = 0.0;
    for (size_t i = 0; i < nc; ++i) {
        arch_scene sc;
        arch_scene_init(&sc);
        sc.run.t_end = T;
        sc.run.stop_when_periodic = 0;
        cfg[i].apply(&sc);
        arch_result r;
        arch_result_init(&r);
        arch_status rc = arch_run(&sc, NULL, &r);
        const arch_cost *c = &r.cost;
        const double unit = c->wall / r.t_final;
        const double period = isfinite(r.metrics.period) ? r.metrics.period : NAN;
        if (i == 0)
            base_period = isfinite(period) ? period : 12.0;
        const double beat = isfinite(period) ? period : base_period;
        const double per_beat = unit * beat;
        const double t_rhs = time_rhs(&sc, r.z_final);
        const double rhs_unit = (double)c->rhs_evals / r.t_final;
        const double est = rhs_unit * t_rhs * beat;
        if (i == 0)
            base_est = est;
        printf("| %s%s | %.3f | %.0f | %.2f | %.2f | %.2f | %s%.2f | %ld | %.2f | %.2f | %.2f | %.2f | "
               "%.3f | %.2f | %.3f | %.2f |\n",
               cfg[i].name, rc == ARCH_OK ? "" : " (failed)", 1e3 * t_rhs, rhs_unit, est,
               est / base_est, per_beat, isfinite(period) ? "" : "~", beat, c->steps,
               c->wall_elastic, c->wall_flagellum_hydro, c->wall_head_hydro, c->wall_repulsion,
               c->wall_active, c->wall_solve, c->wall_jacobian, c->wall_integrator);
        fflush(stdout);
        arch_result_fini(&r);
        arch_scene_fini(&sc);
    }
    return 0;
}
