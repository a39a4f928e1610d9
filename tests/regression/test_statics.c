/*
 * test_statics.c — the elastic rows and the swimmer's invariants:
 *   - model.md 6.6: m frozen at 1, S = 3, rho = 36.4, M = 10, Q = 20, integrated to rest: the
 *     joint curvatures equal M int_{s_j}^{ell} m ds / E(s_j) (exact for the discrete scheme);
 *   - a straight passive swimmer with its head stays exactly at rest;
 *   - mirror symmetry: reflecting the initial shape (theta -> -theta, y -> -y, m -> -m)
 *     reflects the whole trajectory of the ARCH swimmer;
 *   - the swimmer with its head is force- and moment-free to round-off at every RHS.
 */
#include <stdlib.h>

#include "arch_int.h"
#include "check.h"

static void static_check(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    sc.params.S = 3.0;
    sc.params.M = 10.0;
    sc.effects.active = ARCH_ACTIVE_CONSTANT;
    sc.numerics.Q = 20;
    sc.numerics.rtol = 1e-9;
    sc.numerics.atol = 1e-11;
    sc.run.t_end = 400.0;
    sc.run.output_dt = 50.0;
    arch_result res;
    arch_result_init(&res);
    CHECK_INT_EQ(arch_run(&sc, NULL, &res), ARCH_OK);
    const arch_samples *s = &res.samples;
    const size_t Q = 20, last = s->n - 1;
    const double want[6][2] = {{0.1, 0.30461}, {0.25, 0.40359}, {0.5, 0.80910},
                               {0.75, 1.90048}, {0.9, 0.5},     {0.95, 0.0}};
    for (int i = 0; i < 6; ++i) {
        const size_t j = (size_t)lround(want[i][0] * Q) + 1; /* joint index */
        const double k = s->kappa[last * (Q - 1) + j - 2];
        const double kprev = s->kappa[(last - 1) * (Q - 1) + j - 2];
        CHECK_NEAR(k, want[i][1], 5e-6);
        CHECK_NEAR(k, kprev, 1e-7); /* at rest */
        fprintf(stderr, "static: kappa(%.2f) = %.6f (reference %.5f)\n", want[i][0], k, want[i][1]);
    }
    /* The exact discrete value at every joint: M (ell - s_j) / E(s_j). */
    double worst = 0.0;
    for (size_t j = 2; j <= Q; ++j) {
        const double sj = (double)(j - 1) / (double)Q;
        const double exact = sj < 0.95 - 1e-12 ? 10.0 * (0.95 - sj) / arch_stiffness_at(&sc, sj) : 0.0;
        worst = fmax(worst, fabs(s->kappa[last * (Q - 1) + j - 2] - exact));
    }
    CHECK(worst < 5e-6);
    fprintf(stderr, "static: max |kappa - M(ell - s)/E(s)| = %.2e over all joints\n", worst);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
}

static void straight_at_rest(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    sc.effects.active = ARCH_ACTIVE_PASSIVE;
    sc.numerics.Q = 20;
    sc.run.initial = ARCH_INITIAL_USER;
    sc.initial.theta = calloc(20, sizeof(double));
    sc.initial.n_theta = 20;
    sc.initial.x0[0] = 0.137;
    sc.initial.x0[1] = -0.291;
    sc.run.t_end = 3.0;
    sc.run.output_dt = 1.0;
    arch_result res;
    arch_result_init(&res);
    CHECK_INT_EQ(arch_run(&sc, NULL, &res), ARCH_OK);
    const arch_samples *s = &res.samples;
    double dev = 0.0;
    for (size_t i = 0; i < s->n; ++i) {
        dev = fmax(dev, fabs(s->x0[i] - 0.137) + fabs(s->y0[i] + 0.291));
        for (size_t k = 0; k < 20; ++k)
            dev = fmax(dev, fabs(s->theta[i * 20 + k]));
    }
    CHECK_NEAR(dev, 0.0, 1e-14);
    CHECK_INT_EQ(s->n, 4);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
}

/* ARCH swimmer with small head sets, short run; original and mirrored initial shape. */
static void mirror(void)
{
    arch_scene a, b;
    arch_scene_init(&a);
    a.numerics.Q = 20;
    a.numerics.head_nf = 2;
    a.numerics.head_nq = 6;
    a.numerics.rtol = 1e-9;
    a.numerics.atol = 1e-11;
    a.run.t_end = 3.0;
    a.run.output_dt = 0.5;
    arch_result ra, rb;
    arch_result_init(&ra);
    arch_result_init(&rb);
    CHECK_INT_EQ(arch_run(&a, NULL, &ra), ARCH_OK);
    /* Mirror: the user shape -theta with X0 reflected, m0 = -1. */
    arch_scene_copy(&b, &a);
    b.run.initial = ARCH_INITIAL_USER;
    b.run.m0 = -1.0;
    b.initial.theta = malloc(20 * sizeof(double));
    b.initial.n_theta = 20;
    for (size_t k = 0; k < 20; ++k)
        b.initial.theta[k] = -ra.samples.theta[k];
    b.initial.x0[0] = ra.samples.x0[0];
    b.initial.x0[1] = -ra.samples.y0[0];
    CHECK_INT_EQ(arch_run(&b, NULL, &rb), ARCH_OK);
    CHECK_INT_EQ(ra.samples.n, rb.samples.n);
    double dev = 0.0, scale = 0.0;
    for (size_t i = 0; i < ra.samples.n && i < rb.samples.n; ++i) {
        dev = fmax(dev, fabs(ra.samples.x0[i] - rb.samples.x0[i]));
        dev = fmax(dev, fabs(ra.samples.y0[i] + rb.samples.y0[i]));
        for (size_t k = 0; k < 20; ++k) {
            dev = fmax(dev, fabs(ra.samples.theta[i * 20 + k] + rb.samples.theta[i * 20 + k]));
            scale = fmax(scale, fabs(ra.samples.theta[i * 20 + k]));
        }
        for (size_t k = 0; k < 19; ++k)
            dev = fmax(dev, fabs(ra.samples.m[i * 19 + k] + rb.samples.m[i * 19 + k]));
    }
    fprintf(stderr, "mirror: max deviation from the reflected trajectory %.2e (|theta| up to %.2f)\n",
            dev, scale);
    /* Trajectory-level symmetry holds to the integration error. It is checked at a tight
     * tolerance because the ARCH law is discontinuous: where kappa grazes kappa_c, round-off
     * differences decide whether a node switches (seen at RelTol 1e-7: an O(1) deviation after a
     * grazing switch at t ~ 1.2). The RHS-level check below is exact. */
    CHECK(dev < 1e-6);
    CHECK(scale > 0.5); /* the run did move */
    /* Force- and moment-free to round-off at every RHS, with the head. */
    fprintf(stderr, "balance: max |F| = %.2e, max |M| = %.2e over %ld RHS\n",
            ra.diag.max_force_imbalance, ra.diag.max_moment_imbalance, ra.cost.rhs_evals);
    CHECK(ra.diag.max_force_imbalance < 1e-11);
    CHECK(ra.diag.max_moment_imbalance < 1e-12);
    arch_result_fini(&ra);
    arch_result_fini(&rb);
    arch_scene_fini(&a);
    arch_scene_fini(&b);
}

/* F(Rz) = R F(z) for the reflection R: (x0, y0, theta, m) -> (x0, -y0, -theta, -m), at
 * random states of the full swimmer with its head. */
static void mirror_rhs(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    sc.numerics.Q = 40; /* fixed discretisation: the bound is round-off through its conditioning */
    sc.numerics.head_nf = 4;
    sc.numerics.head_nq = 10;
    arch_cost cost = {0};
    arch_error err;
    arch_error_clear(&err);
    arch_model mo;
    CHECK_INT_EQ(arch_model_init(&mo, &sc, &cost, &err), ARCH_OK);
    const size_t nz = mo.nz, Q = mo.Q;
    double *z = malloc(nz * sizeof(double)), *zr = malloc(nz * sizeof(double));
    double *f = malloc(nz * sizeof(double)), *fr = malloc(nz * sizeof(double));
    unsigned seed = 12345u;
    double worst = 0.0;
    for (int trial = 0; trial < 5; ++trial) {
        for (size_t i = 0; i < nz; ++i) {
            seed = seed * 1103515245u + 12345u;
            const double r = (double)(seed >> 8) / 16777216.0 - 0.5;
            z[i] = i < 2 ? r : (i < 2 + Q ? 0.3 * r + 0.8 * sin(7.0 * (double)i / (double)Q) : 2.0 * r);
        }
        for (size_t i = 0; i < nz; ++i)
            zr[i] = i == 0 ? z[0] : -z[i];
        CHECK_INT_EQ(arch_model_rhs(&mo, z, f), 0);
        CHECK_INT_EQ(arch_model_rhs(&mo, zr, fr), 0);
        for (size_t i = 0; i < nz; ++i) {
            const double want = i == 0 ? f[0] : -f[i];
            worst = fmax(worst, fabs(fr[i] - want) / (1.0 + fabs(want)));
        }
    }
    fprintf(stderr, "mirror RHS: max relative deviation %.2e\n", worst);
    CHECK(worst < 1e-11);
    free(z);
    free(zr);
    free(f);
    free(fr);
    arch_model_fini(&mo);
    arch_scene_fini(&sc);
}

/* The mirror reduction of the head (numerics.head_symmetry) changes the RHS only at round-off. */
static void symmetry_reduction(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    arch_cost c1 = {0}, c2 = {0};
    arch_error err;
    arch_error_clear(&err);
    arch_model full, half;
    sc.numerics.Q = 40; /* the discretisation of the paper's prototype (model.md 3.4) */
    sc.numerics.head_nf = 4;
    sc.numerics.head_nq = 10;
    sc.numerics.head_symmetry = 0;
    CHECK_INT_EQ(arch_model_init(&full, &sc, &c1, &err), ARCH_OK);
    sc.numerics.head_symmetry = 1;
    CHECK_INT_EQ(arch_model_init(&half, &sc, &c2, &err), ARCH_OK);
    CHECK_INT_EQ(half.nh * 2, full.nh);
    const size_t nz = full.nz, Q = full.Q;
    double *z = malloc(nz * sizeof(double)), *f1 = malloc(nz * sizeof(double)),
           *f2 = malloc(nz * sizeof(double));
    double worst = 0.0;
    for (int trial = 0; trial < 3; ++trial) {
        for (size_t i = 0; i < nz; ++i)
            z[i] = i < 2 ? 0.1 * trial : (i < 2 + Q ? 0.9 * sin(5.3 * (double)i / (double)Q + trial)
                                                   : cos(1.7 * (double)i + trial));
        CHECK_INT_EQ(arch_model_rhs(&full, z, f1), 0);
        CHECK_INT_EQ(arch_model_rhs(&half, z, f2), 0);
        for (size_t i = 0; i < nz; ++i)
            worst = fmax(worst, fabs(f1[i] - f2[i]) / (1.0 + fabs(f1[i])));
    }
    fprintf(stderr, "head mirror reduction: max relative RHS difference %.2e (unknowns %zu -> %zu)\n",
            worst, full.nh, half.nh);
    CHECK(worst < 1e-11);
    free(z);
    free(f1);
    free(f2);
    arch_model_fini(&full);
    arch_model_fini(&half);
    arch_scene_fini(&sc);
}

int main(void)
{
    symmetry_reduction();
    mirror_rhs();
    static_check();
    straight_at_rest();
    mirror();
    return check_exit();
}
