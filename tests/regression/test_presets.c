/*
 * test_presets.c (label slow) — the accuracy presets still meet their error targets
 * (docs/accuracy.md): on the Fig. 1 scene, run to its periodic stop at the `fast` and `default`
 * presets and at a finer check discretisation (Q = 80, head 6:16, rtol 1e-5 — within ~0.15 % of
 * the study's reference in frequency and vsl), and require the relative errors of frequency and
 * vsl_per_beat against the check run to be <= 5 % (fast) and <= 1 % (default). The error bound,
 * never the time. `accurate` (<= 0.1 %) needs a reference finer than itself and is not checked.
 */
#include "arch_int.h"
#include "check.h"

void openblas_set_num_threads(int);

static void run_preset(int preset, arch_result *r)
{
    arch_scene sc;
    arch_scene_init(&sc);
    if (preset >= 0) {
        arch_accuracy_apply(&sc, preset);
    } else {
        sc.numerics.accuracy = ARCH_ACCURACY_CUSTOM;
        sc.numerics.Q = 80;
        sc.numerics.head_nf = 6;
        sc.numerics.head_nq = 16;
        sc.numerics.rtol = 1e-5;
        sc.numerics.atol = 1e-7;
    }
    arch_result_init(r);
    CHECK_INT_EQ(arch_run(&sc, NULL, r), ARCH_OK);
    CHECK_STR_EQ(arch_stop_reason_name((arch_stop_reason)r->stop_reason), "periodic");
    arch_scene_fini(&sc);
}

int main(void)
{
    openblas_set_num_threads(1);
    arch_result ref, fast, def;
    run_preset(-1, &ref);
    run_preset(ARCH_ACCURACY_FAST, &fast);
    run_preset(ARCH_ACCURACY_DEFAULT, &def);
    const struct { const char *name; const arch_result *r; double target; } rows[2] = {
        {"fast", &fast, 0.05}, {"default", &def, 0.01}};
    for (int i = 0; i < 2; ++i) {
        const double ef = fabs(rows[i].r->metrics.frequency / ref.metrics.frequency - 1.0);
        const double ev = fabs(rows[i].r->metrics.vsl_per_beat / ref.metrics.vsl_per_beat - 1.0);
        fprintf(stderr, "%s: frequency error %.3f %%, vsl error %.3f %% (target %.0f %%); %ld RHS\n",
                rows[i].name, 100 * ef, 100 * ev, 100 * rows[i].target, rows[i].r->cost.rhs_evals);
        CHECK(ef <= rows[i].target);
        CHECK(ev <= rows[i].target);
    }
    fprintf(stderr, "check run: period %.5f, vsl %.5f, %ld RHS, %.1f s\n", ref.metrics.period,
            ref.metrics.vsl_per_beat, ref.cost.rhs_evals, ref.cost.wall);
    arch_result_fini(&ref);
    arch_result_fini(&fast);
    arch_result_fini(&def);
    return check_exit();
}
