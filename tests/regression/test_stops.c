/*
 * test_stops.c — every stop reason of a run (arch_stop_reason, docs/metrics.md §2) provoked on
 * purpose through arch_run on cheap scenes, with the metrics each one implies.
 *
 * The cheap swimmer is the Fig. 1 scene (S, rho, M, kappa_c) = (18, 36.4, 900, 1.5) on a coarse
 * grid: Q = 20, head 24 force / 216 quadrature points (head_nf = 2, head_nq = 6), integrated at
 * rtol 2e-4 (atol 2e-6). At the default stop rules (3 beats, 1 % period, 0.05 rad shape, 1 %
 * amplitude) it becomes periodic at t ≈ 113 after 9 beats (residual 0.027 rad) in ≈ 0.5 s of
 * CPU, so no stop-rule tolerance had to be loosened. The tighter rtol is needed because at the
 * default rtol 1e-3 this coarse swimmer's beat-to-beat jitter sits at the 0.05 rad shape
 * tolerance: at model version 7 it ends at t_end = 200 with a residual of 0.080 (0.037 with
 * numerics.m_scale = 0, the version-6 error weights); docs/accuracy.md.
 *
 *   periodic          the cheap swimmer as it is;
 *   max_beats         run.max_beats = 2 with run.periodicity_tol = 1e-9 (no two beats repeat to
 *                     that): the run ends after exactly 2 beats;
 *   no_beat           effects.active = constant: m frozen at +1 bends the flagellum to its static
 *                     equilibrium (model.md 6.6), which the windowed stagnation rule finds
 *                     (≈ t = 53). That equilibrium is a spiral whose turns touch; the point-sampled
 *                     repulsion (params.rep_distance = midpoint) holds them apart, the converged
 *                     quadrature does not (the run ends in self_contact at t ≈ 19, and at M = 500
 *                     and 700 too; at M = 300 and 100 it is not still by t = 200), so this case
 *                     uses the midpoint repulsion: it tests the stop rule, not the repulsion;
 *   t_end             t_end = 3.7, before any beat;
 *   wall_budget       run.wall_budget = 0.05 s on a run of t_end = 500, read from the caller's
 *                     clock (arch_callbacks.clock): a fake clock that advances 0.01 s per read
 *                     ends the run at the same step every time, and cost.wall is read from it;
 *   numerical_failure numerics.max_err_test_fails = 1 makes CVODE give up (CV_ERR_FAILURE) in the
 *                     first switching transient;
 *   canceled          a progress callback that asks to stop at its fourth call;
 *   self_contact      a constructed crossing, not a physical run: the user initial shape
 *                     (run.initial = user) runs straight from the joint for s < 0.3, turns
 *                     three quarters of a circle of radius 0.08 and runs straight on, so its
 *                     last leg crosses the first (segments 5 and 16 at Q = 20). The contact
 *                     check after the first accepted step must end the run, naming those
 *                     segments, and record it (diagnostics.contact_*: first time, one entry,
 *                     one step). The same shape with run.stop_on_contact = false runs to its
 *                     t_end (the check, not the integration, ends the run) and records the
 *                     contact at the same first step; a run that never touches records none;
 * and the status of every one of them (ARCH_OK for the first four).
 */
#include <stdlib.h>

#include "arch.h"
#include "check.h"

static void cheap_scene(arch_scene *sc)
{
    arch_scene_init(sc);
    sc->numerics.Q = 20;
    sc->numerics.head_nf = 2;
    sc->numerics.head_nq = 6;
    sc->numerics.rtol = 2e-4;
    sc->numerics.atol = 2e-6;
    sc->run.t_end = 200.0;
}

/* Straight for s < 0.3 along +x, then 3/4 of a circle of radius 0.08 (counter-clockwise), then
 * straight on heading -y: the last leg crosses the first at 0.08 behind the start of the turn. */
static void crossing_shape(arch_scene *sc)
{
    const size_t Q = sc->numerics.Q;
    const double pi = 3.14159265358979323846;
    const double s0 = 0.3, r = 0.08, arc = 1.5 * pi * r, ds = 1.0 / (double)Q;
    sc->run.initial = ARCH_INITIAL_USER;
    sc->initial.n_theta = Q;
    sc->initial.theta = malloc(Q * sizeof(double));
    for (size_t k = 0; k < Q; ++k) {
        const double s = ((double)k + 0.5) * ds;
        sc->initial.theta[k] = s < s0 ? 0.0 : (s < s0 + arc ? (s - s0) / r : 1.5 * pi);
    }
}

/* arch_clock_fn: 0.01 s per read. */
static double fake_clock(void *user)
{
    double *now = user;
    return *now += 0.01;
}

static int cancel_on_fourth(void *user, const arch_progress *p)
{
    int *calls = user;
    (void)p;
    return ++*calls >= 4;
}

/* Run sc (taken: fini'd here) and check the status and the stop reason; res is left filled. */
static void run_expect(arch_scene *sc, const arch_callbacks *cb, arch_result *res,
                       arch_status status, const char *stop)
{
    arch_result_init(res);
    arch_status rc = arch_run(sc, cb, res);
    CHECK_INT_EQ(rc, status);
    CHECK_INT_EQ(res->status, status);
    CHECK_STR_EQ(arch_stop_reason_name((arch_stop_reason)res->stop_reason), stop);
    CHECK_INT_EQ(res->metrics.stop_reason, res->stop_reason);
    CHECK(res->samples.n >= 1);
    fprintf(stderr, "%-17s status %-11s t = %-8.4g beats %zu class %s residual %.3g wall %.2f s\n",
            stop, arch_status_name(res->status), res->t_final, res->metrics.beats_simulated,
            arch_beat_class_name((arch_beat_class)res->metrics.beat_class),
            res->metrics.periodicity_residual, res->cost.wall);
    arch_scene_fini(sc);
}

int main(void)
{
    arch_scene sc;
    arch_result res;

    /* periodic: a limit cycle found by the tracker, with the metrics of a sustained beat. */
    cheap_scene(&sc);
    double tol = sc.run.periodicity_tol;
    run_expect(&sc, NULL, &res, ARCH_OK, "periodic");
    CHECK_INT_EQ(res.metrics.beating, 1);
    CHECK(res.metrics.beat_class != ARCH_CLASS_NONE);
    CHECK(res.metrics.beats_simulated >= 3);
    CHECK(res.metrics.periodicity_residual < tol);
    CHECK(res.metrics.period > 5.0 && res.metrics.period < 20.0);
    CHECK(res.t_final < 200.0);
    arch_result_fini(&res);

    /* max_beats: two beats, never periodic to 1e-9 rad. */
    cheap_scene(&sc);
    sc.run.max_beats = 2;
    sc.run.periodicity_tol = 1e-9;
    run_expect(&sc, NULL, &res, ARCH_OK, "max_beats");
    CHECK_INT_EQ(res.metrics.beats_simulated, 2);
    CHECK(res.t_final < 200.0);
    arch_result_fini(&res);

    /* no_beat: the frozen active moment bends the flagellum to rest. */
    cheap_scene(&sc);
    sc.effects.active = ARCH_ACTIVE_CONSTANT;
    sc.params.rep_distance = ARCH_REP_DIST_MIDPOINT;
    run_expect(&sc, NULL, &res, ARCH_OK, "no_beat");
    CHECK_INT_EQ(res.metrics.beating, 0);
    CHECK_INT_EQ(res.metrics.beat_class, ARCH_CLASS_NONE);
    CHECK(res.t_final >= 3.0 * sc.run.still_window);
    CHECK(res.t_final < 200.0);
    arch_result_fini(&res);

    /* t_end: before the first beat. */
    cheap_scene(&sc);
    sc.run.t_end = 3.7;
    run_expect(&sc, NULL, &res, ARCH_OK, "t_end");
    CHECK_NEAR(res.t_final, 3.7, 1e-12);
    CHECK_INT_EQ(res.metrics.beats_simulated, 0);
    CHECK_INT_EQ(res.metrics.beating, 0);
    arch_result_fini(&res);

    /* wall_budget, on the caller's (fake) clock: deterministic. */
    double fake_now = 0.0;
    const arch_callbacks fake = {.user = &fake_now, .clock = fake_clock};
    cheap_scene(&sc);
    sc.run.t_end = 500.0;
    sc.run.wall_budget = 0.05;
    run_expect(&sc, &fake, &res, ARCH_EWALL, "wall_budget");
    CHECK(res.t_final < 500.0);
    CHECK(fake_now > 0.05 && fake_now < 0.1);         /* a handful of reads: ~ one per step */
    /* cost.wall is the run on that clock plus the set-up on the engine's own */
    CHECK(res.cost.wall - res.cost.wall_setup >= 0.05 && res.cost.wall - res.cost.wall_setup < 0.1);
    CHECK(res.cost.steps >= 3 && res.cost.steps <= 8);
    fprintf(stderr, "wall_budget on the fake clock: %ld steps, clock at %.2f s\n", res.cost.steps,
            fake_now);
    arch_result_fini(&res);

    /* numerical_failure: CVODE's error test may fail only once per step. */
    cheap_scene(&sc);
    sc.numerics.max_err_test_fails = 1;
    run_expect(&sc, NULL, &res, ARCH_ECVODE, "numerical_failure");
    CHECK(strstr(res.error.message, "CV_ERR_FAILURE") != NULL);
    arch_result_fini(&res);

    /* canceled through the progress callback. */
    int calls = 0;
    arch_callbacks cb = {.progress = cancel_on_fourth, .user = &calls, .progress_interval = 0.0};
    cheap_scene(&sc);
    run_expect(&sc, &cb, &res, ARCH_ECANCELED, "canceled");
    CHECK_INT_EQ(calls, 4);
    arch_result_fini(&res);

    /* self_contact: a shape that crosses itself from the start. */
    cheap_scene(&sc);
    crossing_shape(&sc);
    sc.run.t_end = 1.0;
    sc.run.output_dt = 0.01; /* as below: the same first step */
    run_expect(&sc, NULL, &res, ARCH_ECONTACT, "self_contact");
    CHECK(res.t_final > 0.0 && res.t_final < 0.01);
    CHECK_STR_EQ(res.error.message, "flagellum segments 5 and 16 cross (s = 0.225 and 0.775)");
    const double t_contact = res.t_final;
    CHECK(res.diag.contact_t_first == t_contact); /* the contact that ended it, recorded */
    CHECK_INT_EQ(res.diag.contact_episodes, 1);
    CHECK_INT_EQ(res.diag.contact_steps, 1);
    arch_result_fini(&res);
    cheap_scene(&sc);
    crossing_shape(&sc);
    sc.run.t_end = 0.05;
    sc.run.output_dt = 0.01;
    sc.run.stop_on_contact = 0;
    run_expect(&sc, NULL, &res, ARCH_OK, "t_end");
    /* the crossings it ran through are in its diagnostics: first at the same step, and on */
    fprintf(stderr, "past contact: first at t = %.6g, %ld entries, %ld of %ld steps in contact\n",
            res.diag.contact_t_first, res.diag.contact_episodes, res.diag.contact_steps,
            res.cost.steps);
    CHECK(res.diag.contact_t_first == t_contact);
    CHECK(res.diag.contact_episodes >= 1 && res.diag.contact_steps >= res.diag.contact_episodes);
    CHECK(res.diag.contact_steps <= res.cost.steps);
    arch_result_fini(&res);
    /* a run that never touches itself: nothing recorded */
    cheap_scene(&sc);
    sc.run.t_end = 0.05;
    sc.run.output_dt = 0.01;
    run_expect(&sc, NULL, &res, ARCH_OK, "t_end");
    CHECK(isnan(res.diag.contact_t_first));
    CHECK_INT_EQ(res.diag.contact_episodes, 0);
    CHECK_INT_EQ(res.diag.contact_steps, 0);
    arch_result_fini(&res);

    return check_exit();
}
