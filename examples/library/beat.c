/*
 * beat.c — a program that uses the installed engine library (docs/library.md).
 *
 * It integrates the scene of examples/quick.json (the Fig. 1 parameters on a coarse
 * discretisation: Q = 20 segments, a 24-point head, t_end = 2 switching times; well under a
 * second) and prints what the run did, one "name value" pair per line. Built two ways by
 * tests/install/test_install.sh:
 *
 *   cc beat.c $(pkg-config --cflags --libs archsim-engine) -o beat
 *   cmake -S examples/library -B build-beat -DCMAKE_PREFIX_PATH=PREFIX && cmake --build build-beat
 *
 * Exit status 0 when the run ended without an error, 1 otherwise.
 */
#include <stdio.h>

#include <archsim/arch.h>

int main(void)
{
    arch_scene sc;
    arch_scene_init(&sc); /* every field at its default: the paper's Fig. 1 scene */
    sc.numerics.accuracy = ARCH_ACCURACY_CUSTOM; /* Q and the head set by hand below */
    sc.numerics.Q = 20;
    sc.numerics.head_nf = 2;
    sc.numerics.head_nq = 4;
    sc.run.t_end = 2.0;

    arch_error err;
    arch_error_clear(&err);
    if (arch_scene_validate(&sc, &err) != ARCH_OK) {
        fprintf(stderr, "beat: invalid scene: %s: %s\n", err.field, err.message);
        arch_scene_fini(&sc);
        return 1;
    }

    arch_result res;
    arch_result_init(&res);
    arch_status st = arch_run(&sc, NULL, &res);

    printf("engine_version %s\n", arch_version());
    printf("model_version %d\n", arch_model_version());
    printf("status %s\n", arch_status_name(st));
    printf("stop_reason %s\n", arch_stop_reason_name((arch_stop_reason)res.stop_reason));
    printf("t_final %.17g\n", res.t_final);
    printf("samples %zu\n", res.samples.n);
    printf("steps %ld\n", res.cost.steps);
    if (res.samples.n > 0)
        printf("x0_final %.17g\n", res.samples.x0[res.samples.n - 1]);
    if (st != ARCH_OK)
        fprintf(stderr, "beat: %s: %s\n", arch_strerror(st), res.error.message);

    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return st == ARCH_OK ? 0 : 1;
}
