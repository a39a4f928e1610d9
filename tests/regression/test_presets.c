/*
 * test_presets.c (label regression) — the accuracy presets `fast` and `default` still meet their
 * error targets (docs/accuracy.md "Presets"). The scene is the Fig. 1 scene (the engine's default
 * scene, examples/progressive.json), run at each preset to its periodic stop; its frequency and
 * vsl_per_beat are compared with a stored reference run (below), and the relative errors must be
 * at most the preset's target less the reference's own error bound. The error bound, never the
 * time. `accurate` is checked by test_presets_accurate (label slow).
 *
 * A preset is cheap (fast ~2 s, default ~10 s on one core); the reference is not (an hour), so it
 * is stored, not re-run: the numbers come from the result files named in docs/accuracy.md and were
 * obtained with the same scene at the numerics stated there.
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
        arch_scene_init(&sc);
        arch_accuracy_apply(&sc, rows[i].preset);
        arch_result_init(&r);
        CHECK_INT_EQ(arch_run(&sc, NULL, &r), ARCH_OK);
        CHECK_STR_EQ(arch_stop_reason_name((arch_stop_reason)r.stop_reason), "periodic");
        const double ef = fabs(r.metrics.frequency / PRESET_REF_FREQUENCY - 1.0);
        const double ev = fabs(r.metrics.vsl_per_beat / PRESET_REF_VSL - 1.0);
        const double allowed = rows[i].target - PRESET_REF_ERROR;
        fprintf(stderr,
                "%s: frequency %.7g (error %.3f %%), vsl %.7g (error %.3f %%); allowed %.2f %% "
                "(target %.2f %% less the reference's %.2f %%); %ld steps, %ld RHS\n",
                rows[i].name, r.metrics.frequency, 100 * ef,
                r.metrics.vsl_per_beat, 100 * ev, 100 * allowed, 100 * rows[i].target,
                100 * PRESET_REF_ERROR, r.cost.steps, r.cost.rhs_evals);
        CHECK(ef <= allowed);
        CHECK(ev <= allowed);
        arch_result_fini(&r);
        arch_scene_fini(&sc);
    }
    return check_exit();
}
