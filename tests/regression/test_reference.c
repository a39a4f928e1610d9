/*
 * test_reference.c — a stored reference run: the ARCH swimmer at Q = 20 with head sets 24/216,
 * Fig. 1 parameters, t in [0, 4], computed at RelTol 1e-11 (AbsTol 1e-13) by this engine at
 * model version 1. It is a change detector (this engine against its own earlier, tighter run),
 * not an independent oracle: it catches an unintended change of the numbers, it cannot show they
 * are right. The independent checks are the analytic and published ones (model.md §3, §6:
 * test_kernels, test_nearest, test_effects' ellipsoid, test_relax, test_statics). The test re-runs it at RelTol 1e-10 and requires every state component at
 * t = 4 to agree to 2e-7 (the 1e-10 and 1e-11 runs differ by <= 3e-8; 1e-9 and 1e-11 by
 * <= 2e-7, so the tolerance tracks the integration error, not round-off).
 *
 * If a deliberate change of the model moves these numbers, bump ARCH_MODEL_VERSION (cached
 * results become stale, docs/cache.md) and regenerate the table with the scene below. Version 2
 * (CVODE's first step scaled by output_dt, not t_end) changes results only within the integration
 * tolerance: this run still agrees with the table to the 2e-7 below, so the table stands.
 * Version 4 (CASA kinematics and the new beat class in the metrics) changes no state: the table
 * stands. Version 5 (the repulsion by quadrature, params.rep_distance = quadrature) changes only
 * runs in which something comes within the cut-off 4 eps; this run never does: the table stands.
 * Version 7 (numerics.m_scale: m's error weight absolute, 1e-10 here, instead of 1e-10 |m| +
 * 1e-12) changes its largest deviation from the table from 3.2e-8 to 3.4e-8: the table stands.
 */
#include "arch_int.h"
#include "check.h"

static const double ref_x0 = -0.4324384740, ref_y0 = 0.0916543833;
static const double ref_theta[20] = {
    -1.3958134905, -1.1512033021, -0.8646193190, -0.5683968306, -0.2921190437,
    -0.0501820543, 0.1602334234,  0.3361177000,  0.4240434542,  0.3901443788,
    0.2921550309,  0.1985813766,  0.1577848683,  0.1857962332,  0.2278184770,
    0.2465363884,  0.3977897834,  0.0422911060,  0.0749535204,  0.0991930456};
static const double ref_m[19] = {
    -0.9499247351, -0.9449204266, -0.9272544112, -0.8821155891, -0.7775573199,
    -0.5384011989, 0.0353283676,  0.8982815296,  1.0000000000,  1.0000000000,
    1.0000000000,  1.0000000000,  1.0000000000,  1.0000000000,  0.7059937630,
    0.3430288611,  0.9321466294,  -0.8728152264, 1.0000000000};

int main(void)
{
    CHECK_INT_EQ(ARCH_MODEL_VERSION, 7);
    arch_scene sc;
    arch_scene_init(&sc);
    sc.numerics.Q = 20;
    sc.numerics.head_nf = 2;
    sc.numerics.head_nq = 6;
    sc.numerics.rtol = 1e-10;
    sc.numerics.atol = 1e-12;
    sc.run.t_end = 4.0;
    sc.run.output_dt = 1.0;
    arch_result r;
    arch_result_init(&r);
    CHECK_INT_EQ(arch_run(&sc, NULL, &r), ARCH_OK);
    const arch_samples *s = &r.samples;
    CHECK_INT_EQ(s->n, 5);
    if (s->n == 5) {
        const size_t i = 4;
        double worst = fmax(fabs(s->x0[i] - ref_x0), fabs(s->y0[i] - ref_y0));
        CHECK_NEAR(s->t[i], 4.0, 1e-12);
        CHECK_NEAR(s->x0[i], ref_x0, 2e-7);
        CHECK_NEAR(s->y0[i], ref_y0, 2e-7);
        for (size_t k = 0; k < 20; ++k) {
            CHECK_NEAR(s->theta[i * 20 + k], ref_theta[k], 2e-7);
            worst = fmax(worst, fabs(s->theta[i * 20 + k] - ref_theta[k]));
        }
        for (size_t k = 0; k < 19; ++k) {
            CHECK_NEAR(s->m[i * 19 + k], ref_m[k], 2e-7);
            worst = fmax(worst, fabs(s->m[i * 19 + k] - ref_m[k]));
        }
        fprintf(stderr, "reference run: max deviation %.2e over 41 state components (%ld steps)\n",
                worst, r.cost.steps);
    }
    arch_result_fini(&r);
    arch_scene_fini(&sc);
    return check_exit();
}
