/*
 * test_events.c — numerics.switch_events: CVODE's root finding locates the ARCH law's switches
 * and the driver restarts the BDF history there (docs/engine.md, "Switching events").
 * Expected: the Fig. 1 scene at Q = 20 (head 24/216) with switch_events on runs to t_end = 3
 * with status ok and at least one located switch; the restart after a switch must not hand
 * CVODE an output time behind the current time (which fails the run with CV_ILL_INPUT, "tstop
 * is behind current t").
 */
#include "arch_int.h"
#include "check.h"

int main(void)
{
    arch_scene sc;
    arch_scene_init(&sc);
    sc.numerics.Q = 20;
    sc.numerics.head_nf = 2;
    sc.numerics.head_nq = 6;
    sc.numerics.switch_events = 1;
    sc.run.t_end = 3.0;
    sc.run.output_dt = 0.1;
    sc.run.stop_when_periodic = 0;
    arch_result r;
    arch_result_init(&r);
    const arch_status rc = arch_run(&sc, NULL, &r);
    if (rc != ARCH_OK)
        fprintf(stderr, "run: %s\n", r.error.message);
    CHECK_INT_EQ(rc, ARCH_OK);
    CHECK_NEAR(r.t_final, 3.0, 1e-12);
    CHECK(r.cost.switch_events > 0);
    fprintf(stderr, "switch_events on, t in [0, 3]: %ld switches located, %ld steps, %ld RHS\n",
            r.cost.switch_events, r.cost.steps, r.cost.rhs_evals);
    arch_result_fini(&r);
    arch_scene_fini(&sc);
    return check_exit();
}
