/*
 * test_relax.c — the elastohydrodynamic solve against the passive filament relaxation of
 * model.md 6.4 (no head, uniform stiffness, M = 0, S = 1, eps = 0.01, parabola a = 0.5) at
 * Q = 20, 40, 80. The reference values are an independent oracle: a tight-tolerance Octave
 * ode15s run of the group's own reference code ([EIF] rates_rsm_fecrs.m), not of this engine.
 * Expected outcome at RelTol 1e-8: the initial end-to-end distance to 5e-7, the end-to-end
 * distance at t = 0.01 and 0.02, theta_Q - theta_1 and the joint (x1, y1) at t = 0.01 to 5e-5,
 * and the filament force- and moment-free to 1e-10 at every RHS. (The straight passive swimmer
 * at rest is checked in test_statics.)
 */
#include <stdlib.h>

#include "arch_int.h"
#include "check.h"

static void relax_scene(arch_scene *sc, size_t Q)
{
    arch_scene_init(sc);
    sc->params.S = 1.0;
    sc->params.M = 0.0;
    sc->effects.head = ARCH_HEAD_NONE;
    sc->effects.stiffness = ARCH_STIFFNESS_UNIFORM;
    sc->effects.active = ARCH_ACTIVE_PASSIVE;
    sc->numerics.Q = Q;
    sc->numerics.rtol = 1e-8;
    sc->numerics.atol = 1e-10;
    sc->run.parabola_a = 0.5;
    sc->run.t_end = 0.02;
    sc->run.output_dt = 0.01;
}

static double end_to_end(const arch_samples *s, size_t i)
{
    const size_t Q = s->Q;
    const double dx = s->x[i * (Q + 1) + Q] - s->x[i * (Q + 1)];
    const double dy = s->y[i * (Q + 1) + Q] - s->y[i * (Q + 1)];
    return sqrt(dx * dx + dy * dy);
}

int main(void)
{
    const struct { size_t Q; double e0, e1, e2, dth, x1, y1; } ref[3] = {
        {20, 0.871497, 0.991099, 0.999465, 0.35464, -0.495419, 0.124455},
        {40, 0.871302, 0.990343, 0.999372, 0.37074, -0.495139, 0.126417},
        {80, 0.871253, 0.989789, 0.999300, 0.38208, -0.494873, 0.127948},
    };
    for (int r = 0; r < 3; ++r) {
        arch_scene sc;
        relax_scene(&sc, ref[r].Q);
        arch_result res;
        arch_result_init(&res);
        arch_status rc = arch_run(&sc, NULL, &res);
        CHECK_INT_EQ(rc, ARCH_OK);
        if (rc != ARCH_OK)
            fprintf(stderr, "run failed: %s\n", res.error.message);
        const arch_samples *s = &res.samples;
        CHECK_INT_EQ(s->n, 3);
        if (s->n == 3) {
            const size_t Q = s->Q;
            CHECK_NEAR(end_to_end(s, 0), ref[r].e0, 5e-7);
            CHECK_NEAR(end_to_end(s, 1), ref[r].e1, 5e-5);
            CHECK_NEAR(end_to_end(s, 2), ref[r].e2, 5e-5);
            CHECK_NEAR(s->theta[Q + Q - 1] - s->theta[Q], ref[r].dth, 5e-5);
            CHECK_NEAR(s->x0[1], ref[r].x1, 5e-5);
            CHECK_NEAR(s->y0[1], ref[r].y1, 5e-5);
            fprintf(stderr,
                    "Q=%zu: end-to-end %.6f (%.6f) ref %.6f (%.6f); dtheta %.5f ref %.5f; X0 "
                    "(%.6f, %.6f) ref (%.6f, %.6f); %ld steps, %ld RHS, %ld Jacobians, %.3f s\n",
                    Q, end_to_end(s, 1), end_to_end(s, 2), ref[r].e1, ref[r].e2,
                    s->theta[Q + Q - 1] - s->theta[Q], ref[r].dth, s->x0[1], s->y0[1], ref[r].x1,
                    ref[r].y1, res.cost.steps, res.cost.rhs_evals, res.cost.jac_evals, res.cost.wall);
            /* Force- and moment-free to round-off at every RHS (no head: filament only). */
            CHECK(res.diag.max_force_imbalance < 1e-10);
            CHECK(res.diag.max_moment_imbalance < 1e-10);
        }
        arch_result_fini(&res);
        arch_scene_fini(&sc);
    }
    return check_exit();
}
