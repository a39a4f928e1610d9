/*
 * test_presets.c — the accuracy presets still meet their error targets (docs/accuracy.md
 * "Presets"). `test_presets fast default` (label regression, ~15 s) and `test_presets accurate`
 * (label slow, ~20 min). The scene is the Fig. 1 scene (the engine's default scene,
 * examples/progressive.json) from its parabola; each preset runs through beat PRESET_REF_BEAT,
 * and its frequency and vsl_per_beat over the window ending at that beat (arch_metrics_at_beat)
 * are compared with the stored converged values over the same beats, so that stopping at a
 * different beat does not enter the error (docs/metrics.md §6). Expected outcome: each
 * relative error is at most the preset's target less the stored values' own error bound, and
 * within the preset's drift band (the measured integration noise) of the error measured when the
 * values were stored — the target says the preset is good enough, the band catches a regression
 * well inside the target. The error bound, never the time. The converged values cost hours to
 * recompute, so they are stored: preset_reference.h. They are the engine's own self-convergence
 * values (a change detector), not an independent oracle.
 */
#include "arch_int.h"
#include "check.h"
#include "preset_reference.h"

void openblas_set_num_threads(int);

static void check_preset(const char *name)
{
    static const struct {
        const char *name;
        int preset;
        double target, measured_f, measured_v, drift;
    } presets[3] = {
        {"fast", ARCH_ACCURACY_FAST, PRESET_TARGET_FAST, PRESET_MEASURED_FAST_FREQUENCY,
         PRESET_MEASURED_FAST_VSL, PRESET_DRIFT_FAST},
        {"default", ARCH_ACCURACY_DEFAULT, PRESET_TARGET_DEFAULT, PRESET_MEASURED_DEFAULT_FREQUENCY,
         PRESET_MEASURED_DEFAULT_VSL, PRESET_DRIFT_DEFAULT},
        {"accurate", ARCH_ACCURACY_ACCURATE, PRESET_TARGET_ACCURATE,
         PRESET_MEASURED_ACCURATE_FREQUENCY, PRESET_MEASURED_ACCURATE_VSL, PRESET_DRIFT_ACCURATE}};
    int i = 0;
    while (i < 3 && strcmp(presets[i].name, name) != 0)
        ++i;
    CHECK(i < 3);
    if (i == 3) {
        fprintf(stderr, "unknown preset '%s'\n", name);
        return;
    }
    arch_scene sc;
    arch_result r;
    arch_metrics w;
    arch_scene_init(&sc);
    CHECK_INT_EQ(arch_accuracy_apply(&sc, presets[i].preset), ARCH_OK);
    /* Run past the reference's window whatever the stop rules would say. */
    sc.run.stop_when_periodic = 0;
    sc.run.max_beats = 0;
    sc.run.t_end = PRESET_REF_T_END;
    arch_result_init(&r);
    arch_metrics_init(&w);
    CHECK_INT_EQ(arch_run(&sc, NULL, &r), ARCH_OK);
    arch_beat_opts bo;
    arch_scene_beat_opts(&sc, &bo);
    CHECK_INT_EQ(arch_metrics_at_beat(&r.samples, &bo, PRESET_REF_BEAT, ARCH_STOP_T_END, &w, NULL),
                 ARCH_OK);
    const double ef = fabs(w.frequency / PRESET_REF_FREQUENCY - 1.0);
    const double ev = fabs(w.vsl_per_beat / PRESET_REF_VSL - 1.0);
    const double allowed = presets[i].target - PRESET_REF_ERROR;
    fprintf(stderr,
            "%s: Q %zu, head %zu:%zu, rtol %g: beats %d-%d: frequency %.9g (error %.3f %%), vsl "
            "%.9g (error %.3f %%); allowed %.2f %% (target %.2f %% less the reference's %.2f %%); "
            "%ld steps, %ld RHS, %.1f s\n",
            name, sc.numerics.Q, sc.numerics.head_nf, sc.numerics.head_nq, sc.numerics.rtol,
            PRESET_REF_BEAT - 2, PRESET_REF_BEAT, w.frequency, 100 * ef, w.vsl_per_beat, 100 * ev,
            100 * allowed, 100 * presets[i].target, 100 * PRESET_REF_ERROR, r.cost.steps,
            r.cost.rhs_evals, r.cost.wall);
    CHECK(ef <= allowed);
    CHECK(ev <= allowed);
    /* drift: within the band of the stored measured errors */
    CHECK_NEAR(ef, presets[i].measured_f, presets[i].drift);
    CHECK_NEAR(ev, presets[i].measured_v, presets[i].drift);
    if (!(fabs(ef - presets[i].measured_f) <= presets[i].drift) ||
        !(fabs(ev - presets[i].measured_v) <= presets[i].drift))
        fprintf(stderr,
                "%s: the errors left their drift band (stored %.3f %% / %.3f %%, band %.2f %%): a "
                "change altered the numerics. If on purpose (model version bump), re-measure and "
                "update preset_reference.h and docs/accuracy.md; if not, it is a regression.\n",
                name, 100 * presets[i].measured_f, 100 * presets[i].measured_v,
                100 * presets[i].drift);
    arch_metrics_fini(&w);
    arch_result_fini(&r);
    arch_scene_fini(&sc);
}

int main(int argc, char **argv)
{
    openblas_set_num_threads(1);
    CHECK(argc > 1);
    for (int a = 1; a < argc; ++a)
        check_preset(argv[a]);
    return check_exit();
}
