/*
 * test_presets.c (label regression) — the accuracy presets `fast` and `default` still meet their
 * error targets (docs/accuracy.md "Presets"). The scene is the Fig. 1 scene (the engine's default
 * scene, examples/progressive.json) from its parabola; each preset runs through beat
 * PRESET_REF_BEAT and its frequency and vsl_per_beat over the window ending at that beat
 * (arch_metrics_at_beat) are compared with the stored reference run's over the same beats, so that
 * stopping at a different beat does not enter the error (docs/metrics.md §6). The relative errors
 * must be at most the preset's target less the reference's own error bound. The error bound,
 * never the time. `accurate` would need a reference finer than itself (docs/accuracy.md).
 *
 * A preset is cheap (fast ~2 s, default ~8 s on one core); the reference is not (an hour), so it
 * is stored, not re-run: preset_reference.h.
 */
#include "arch_int.h"
#include "check.h"
#include "preset_reference.h"

void openblas_set_num_threads(int);

int main(void)
{
    openblas_set_num_threads(1);
    const struct { const char *name; int preset; double target; } rows[2] = {
        {"fast", ARCH_ACCURACY_FAST, PRESET_TARGET_FAST},
        {"default", ARCH_ACCURACY_DEFAULT, PRESET_TARGET_DEFAULT}};
    for (int i = 0; i < 2; ++i) {
        arch_scene sc;
        arch_result r;
        arch_metrics w;
        arch_scene_init(&sc);
        CHECK_INT_EQ(arch_accuracy_apply(&sc, rows[i].preset), ARCH_OK);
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
        const double allowed = rows[i].target - PRESET_REF_ERROR;
        fprintf(stderr,
                "%s: beats %d-%d: frequency %.7g (error %.3f %%), vsl %.7g (error %.3f %%); allowed "
                "%.2f %% (target %.2f %% less the reference's %.2f %%); %ld steps, %ld RHS\n",
                rows[i].name, PRESET_REF_BEAT - 2, PRESET_REF_BEAT, w.frequency, 100 * ef,
                w.vsl_per_beat, 100 * ev, 100 * allowed, 100 * rows[i].target,
                100 * PRESET_REF_ERROR, r.cost.steps, r.cost.rhs_evals);
        CHECK(ef <= allowed);
        CHECK(ev <= allowed);
        arch_metrics_fini(&w);
        arch_result_fini(&r);
        arch_scene_fini(&sc);
    }
    return check_exit();
}
