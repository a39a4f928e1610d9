/*
 * test_effects.c — the switchable physics of effects.* (issue 6):
 *   - local (resistive-force) against nonlocal (regularised-stokeslet segments) hydrodynamics
 *     for a straight slender filament (Q = 400) translating along and across itself and
 *     rotating about its centre, at eps = 0.02 ... 0.0025: each component's RFT/nonlocal - 1
 *     equals its value measured when this test was written to 1e-3 (a 0.1 % change of either
 *     drag fails; the computation is deterministic, so the margin only covers round-off across
 *     compilers). What the measured values show: the translation drags agree to about 2 %, and
 *     that difference grows slightly as eps falls (+0.8 % -> +2.3 % along, +0.5 % -> +2.2 %
 *     across: at eps = 0.0025 the segment length equals eps, so this is not a convergence
 *     statement); the rotation differs by 34 % -> 19 %, falling like 1/ln(1/eps) (checked:
 *     error x ln(1/eps) < 1.5 and decreasing);
 *   - the local head's exact ellipsoid resistance against the NEAREST head (96 force, 600
 *     quadrature points) at eps = 0.01, 0.005, 0.002: the largest relative difference equals its
 *     measured value (31.0 %, 13.2 %, 4.3 %) to 1e-3 and decreases;
 *   - repulsion auto equals on bit for bit on a run that starts in contact, and equals off bit
 *     for bit, with no pair evaluated, on a run that never comes close;
 *   - arch_asymmetric with equal thresholds equals arch bit for bit;
 *   - uniform stiffness and no end piece are selectable and validated;
 *   - clamped holds the head exactly still while the flagellum beats; clamped needs a head;
 *   - a local run is force- and moment-free and never evaluates the head hydrodynamics (its cost
 *     against nonlocal is measured by bench/, docs/effects.md, not asserted here).
 */
#include <stdlib.h>

#include "arch_int.h"
#include "check.h"

/* Straight filament on [0, 1] along e1 with Q segments: nonlocal resistance from D f = U. */
static void nonlocal_straight(size_t Q, double eps, double *Fpar, double *Fperp, double *Trot)
{
    const size_t n = 2 * Q;
    const double ds = 1.0 / (double)Q;
    double *A = calloc(n * n, sizeof(double)), *B = calloc(n * 3, sizeof(double));
    int *piv = malloc(n * sizeof(int));
    for (size_t l = 0; l < Q; ++l) {
        const double xc[3] = {((double)l + 0.5) * ds, 0, 0};
        for (size_t k = 0; k < Q; ++k) {
            const double x[3] = {((double)k + 0.5) * ds, 0, 0};
            double D[9];
            arch_segment_integral(xc, 0.0, 0.5 * ds, eps, x, D);
            A[2 * k + 2 * l * n] = D[0];
            A[2 * k + (2 * l + 1) * n] = D[1];
            A[2 * k + 1 + 2 * l * n] = D[3];
            A[2 * k + 1 + (2 * l + 1) * n] = D[4];
        }
    }
    for (size_t k = 0; k < Q; ++k) {
        B[2 * k] = 1.0;                                     /* translation along e1 */
        B[n + 2 * k + 1] = 1.0;                             /* across */
        B[2 * n + 2 * k + 1] = ((double)k + 0.5) * ds - 0.5; /* rotation about the centre */
    }
    arch_error err;
    arch_error_clear(&err);
    CHECK_INT_EQ(arch_lu_solve(A, n, B, 3, piv, &err), ARCH_OK);
    *Fpar = *Fperp = *Trot = 0.0;
    for (size_t k = 0; k < Q; ++k) {
        *Fpar += ds * B[2 * k];
        *Fperp += ds * B[n + 2 * k + 1];
        *Trot += ds * B[2 * n + 2 * k + 1] * (((double)k + 0.5) * ds - 0.5);
    }
    free(A);
    free(B);
    free(piv);
}

static void local_vs_nonlocal(void)
{
    const double eps[4] = {0.02, 0.01, 0.005, 0.0025};
    /* RFT/nonlocal - 1 (parallel, normal, rotation), measured when the test was written */
    static const double measured[4][3] = {{+0.008474, +0.004631, -0.337625},
                                          {+0.017750, +0.016418, -0.266658},
                                          {+0.021838, +0.020703, -0.221313},
                                          {+0.023024, +0.021627, -0.190840}};
    const double margin = 1e-3;
    double prev = INFINITY;
    for (int i = 0; i < 4; ++i) {
        double Fp, Fn, T;
        nonlocal_straight(400, eps[i], &Fp, &Fn, &T);
        const double L = log(2.0 * 0.5 / eps[i]);
        const double xp = 2.0 * ARCH_PI / (L - 0.5), xn = 4.0 * ARCH_PI / (L + 0.5);
        const double d[3] = {xp / Fp - 1, xn / Fn - 1, xn / 12.0 / T - 1};
        fprintf(stderr, "eps %.4f: RFT/nonlocal - 1: parallel %+.6f, normal %+.6f, rotation %+.6f;"
                        " rotation x ln(1/eps) = %.3f\n",
                eps[i], d[0], d[1], d[2], fabs(d[2]) * log(1.0 / eps[i]));
        for (int c = 0; c < 3; ++c)
            CHECK_NEAR(d[c], measured[i][c], margin);
        CHECK(fabs(d[2]) * log(1.0 / eps[i]) < 1.5); /* rotation: O(1/ln(1/eps)) */
        CHECK(fabs(d[2]) < prev);                   /* and shrinking */
        prev = fabs(d[2]);
    }
}

static void head_resistance(void)
{
    const double ax[3] = {0.04, 0.032, 0.02}, c[3] = {0, 0, 0};
    double Rt[3], Rr[3];
    arch_ellipsoid_resistance(ax, Rt, Rr);
    CHECK_REL(Rt[0], 0.541540, 2e-6);
    CHECK_REL(Rr[2], 8.750107e-4, 2e-6);
    const double epss[3] = {0.01, 0.005, 0.002};
    const double measured[3] = {0.310449, 0.132195, 0.042814}; /* when the test was written */
    double prev = INFINITY;
    for (int i = 0; i < 3; ++i) {
        arch_head_geom g;
        double F[3], M[3];
        arch_error err;
        arch_error_clear(&err);
        CHECK_INT_EQ(arch_head_geom_build(&g, 4, 10, ax, c), ARCH_OK);
        CHECK_INT_EQ(arch_nearest_resistance(&g, epss[i], F, M, &err), ARCH_OK);
        const double e = fmax(fabs(F[0] / Rt[0] - 1), fmax(fabs(F[1] / Rt[1] - 1), fabs(M[2] / Rr[2] - 1)));
        fprintf(stderr, "head: NEAREST 96/600 vs exact at eps %.3f: max relative difference %.6f\n",
                epss[i], e);
        CHECK_NEAR(e, measured[i], 1e-3);
        CHECK(e < prev);
        prev = e;
        arch_head_geom_fini(&g);
    }
    CHECK(prev < 0.05);
}

static void quick(arch_scene *sc)
{
    arch_scene_init(sc);
    sc->numerics.Q = 20;
    sc->numerics.head_nf = 2;
    sc->numerics.head_nq = 6;
    sc->run.stop_when_periodic = 0;
}

/* Bitwise equality of two sample records. */
static int same_samples(const arch_samples *a, const arch_samples *b)
{
    if (a->n != b->n || a->Q != b->Q)
        return 0;
    const size_t Q = a->Q;
    return memcmp(a->theta, b->theta, a->n * Q * sizeof(double)) == 0 &&
           memcmp(a->m, b->m, a->n * (Q - 1) * sizeof(double)) == 0 &&
           memcmp(a->x0, b->x0, a->n * sizeof(double)) == 0 &&
           memcmp(a->y0, b->y0, a->n * sizeof(double)) == 0;
}

static void run_ok(const arch_scene *sc, arch_result *r)
{
    arch_result_init(r);
    const arch_status rc = arch_run(sc, NULL, r);
    CHECK_INT_EQ(rc, ARCH_OK);
    if (rc != ARCH_OK)
        fprintf(stderr, "  run failed: %s\n", r->error.message);
}

static void repulsion_modes(void)
{
    /* Start in contact: a hairpin, straight arm, semicircle of radius 0.016 (gap 0.032 < 4 eps),
     * straight arm back; passive, so it opens under its own elasticity and the repulsion. */
    arch_scene sc;
    quick(&sc);
    sc.numerics.Q = 40;
    sc.effects.head = ARCH_HEAD_NONE;
    sc.effects.active = ARCH_ACTIVE_PASSIVE;
    sc.run.initial = ARCH_INITIAL_USER;
    sc.run.t_end = 2e-3;
    sc.run.output_dt = 5e-4;
    sc.initial.n_theta = 40;
    sc.initial.theta = malloc(40 * sizeof(double));
    const double r = 0.016, arc = ARCH_PI * r, ds = 1.0 / 40.0;
    for (size_t k = 0; k < 40; ++k) {
        const double s = ((double)k + 0.5) * ds, s0 = 0.5 * (1.0 - arc);
        sc.initial.theta[k] = s < s0 ? 0.0 : (s < s0 + arc ? (s - s0) / r : ARCH_PI);
    }
    arch_result on, au, off;
    sc.effects.repulsion = ARCH_REPULSION_ON;
    run_ok(&sc, &on);
    sc.effects.repulsion = ARCH_REPULSION_AUTO;
    run_ok(&sc, &au);
    sc.effects.repulsion = ARCH_REPULSION_OFF;
    sc.run.stop_on_contact = 0;
    run_ok(&sc, &off);
    CHECK(same_samples(&on.samples, &au.samples));
    CHECK(!same_samples(&on.samples, &off.samples)); /* the repulsion did act */
    CHECK(au.diag.repulsion_pairs > 0 && au.diag.repulsion_pairs < on.diag.repulsion_pairs);
    fprintf(stderr, "hairpin: pairs evaluated on %ld, auto %ld; min distance %.4f (cut-off %.3f)\n",
            on.diag.repulsion_pairs, au.diag.repulsion_pairs, on.diag.min_dist_flag, 4 * 0.01);
    arch_result_fini(&on);
    arch_result_fini(&au);
    arch_result_fini(&off);
    arch_scene_fini(&sc);

    /* Never close: the Fig. 1 swimmer's first time units. */
    quick(&sc);
    sc.run.t_end = 2.0;
    sc.effects.repulsion = ARCH_REPULSION_AUTO;
    run_ok(&sc, &au);
    sc.effects.repulsion = ARCH_REPULSION_OFF;
    run_ok(&sc, &off);
    CHECK(same_samples(&au.samples, &off.samples));
    CHECK_INT_EQ(au.diag.repulsion_pairs, 0);
    CHECK_INT_EQ(off.diag.repulsion_pairs, 0);
    arch_result_fini(&au);
    arch_result_fini(&off);
    arch_scene_fini(&sc);
}

static void asymmetric_equal(void)
{
    arch_scene sc;
    quick(&sc);
    sc.run.t_end = 12.0; /* past the first switches of negative moments */
    arch_result a, b;
    run_ok(&sc, &a);
    sc.effects.active = ARCH_ACTIVE_ARCH_ASYMMETRIC;
    sc.params.kappa_c_neg = sc.params.kappa_c;
    run_ok(&sc, &b);
    CHECK(same_samples(&a.samples, &b.samples));
    arch_result_fini(&b);
    sc.params.kappa_c_neg = 0.8; /* and a different threshold does change the run */
    run_ok(&sc, &b);
    CHECK(!same_samples(&a.samples, &b.samples));
    arch_result_fini(&a);
    arch_result_fini(&b);
    arch_scene_fini(&sc);
}

static void stiffness_endpiece(void)
{
    arch_scene sc;
    arch_error err;
    quick(&sc);
    sc.run.t_end = 1.0;
    sc.effects.stiffness = ARCH_STIFFNESS_UNIFORM;
    sc.effects.end_piece = 0;
    sc.numerics.Q = 30; /* no end piece: Q need not be a multiple of 20 */
    CHECK_INT_EQ(arch_scene_validate(&sc, &err), ARCH_OK);
    CHECK_INT_EQ(arch_scene_n_m(&sc), 30); /* m at joints 2..Q+1: the moment reaches s = 1 */
    CHECK_NEAR(arch_stiffness_at(&sc, 0.0), 1.0, 0.0);
    arch_result r;
    run_ok(&sc, &r);
    arch_result_fini(&r);
    sc.effects.end_piece = 1;
    CHECK_INT_EQ(arch_scene_validate(&sc, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "numerics.Q");
    sc.effects.stiffness = ARCH_STIFFNESS_TAPERED;
    sc.numerics.Q = 40;
    CHECK_NEAR(arch_stiffness_at(&sc, 0.0), sc.params.rho, 1e-12);
    CHECK_NEAR(arch_stiffness_at(&sc, sc.params.d), 1.0, 1e-12);
    arch_scene_fini(&sc);
}

static void clamped(void)
{
    arch_scene sc;
    arch_error err;
    quick(&sc);
    sc.effects.anchor = ARCH_ANCHOR_CLAMPED;
    sc.run.t_end = 40.0;
    sc.run.output_dt = 0.1;
    arch_result r;
    run_ok(&sc, &r);
    const arch_samples *s = &r.samples;
    double dev = 0.0;
    size_t crossings = 0;
    for (size_t i = 1; i < s->n; ++i) {
        dev = fmax(dev, fabs(s->x0[i] - s->x0[0]) + fabs(s->y0[i] - s->y0[0]) + fabs(s->phi[i] - s->phi[0]));
        const double a = s->kappa[(i - 1) * 19 + 9], b = s->kappa[i * 19 + 9];
        crossings += (a < 0.0) != (b < 0.0);
    }
    fprintf(stderr, "clamped: head displacement %.1e over the run; kappa(0.5) changed sign %zu times\n",
            dev, crossings);
    CHECK_NEAR(dev, 0.0, 0.0);
    CHECK(crossings >= 4); /* a tethered beat */
    CHECK(isnan(r.diag.max_force_imbalance));
    CHECK(isnan(r.diag.accepted_force_imbalance) && isnan(r.diag.accepted_moment_imbalance));
    arch_result_fini(&r);
    sc.effects.head = ARCH_HEAD_NONE;
    CHECK_INT_EQ(arch_scene_validate(&sc, &err), ARCH_EINVAL);
    CHECK_STR_EQ(err.field, "effects.anchor");
    arch_scene_fini(&sc);
}

/* The local model swims (a free run completes, balanced) and spends nothing on the head
 * hydrodynamics (its timer is never started). */
static void local_run(void)
{
    arch_scene sc;
    quick(&sc);
    sc.effects.hydrodynamics = ARCH_HYDRO_LOCAL;
    sc.run.t_end = 5.0;
    arch_result r;
    run_ok(&sc, &r);
    CHECK(r.diag.max_force_imbalance < 1e-10);
    CHECK(r.diag.max_moment_imbalance < 1e-10);
    CHECK(r.diag.accepted_force_imbalance <= r.diag.max_force_imbalance);
    CHECK(r.diag.accepted_moment_imbalance <= r.diag.max_moment_imbalance);
    CHECK(r.cost.wall_head_hydro == 0.0);
    fprintf(stderr, "local run: %ld steps, balance F %.1e M %.1e\n", r.cost.steps,
            r.diag.max_force_imbalance, r.diag.max_moment_imbalance);
    arch_result_fini(&r);
    arch_scene_fini(&sc);
}

int main(void)
{
    local_vs_nonlocal();
    head_resistance();
    repulsion_modes();
    asymmetric_equal();
    stiffness_endpiece();
    clamped();
    local_run();
    return check_exit();
}
