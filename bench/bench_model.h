/*
 * bench_model.h — a model for the engine benches, with the reason printed if it cannot be built.
 * Include after arch_int.h (whose model part is outside its include guard).
 */
#ifndef BENCH_MODEL_H
#define BENCH_MODEL_H

#include <stdio.h>

static inline int bench_model_init(arch_model *mo, const arch_scene *sc, arch_cost *cost)
{
    arch_error err;
    arch_error_clear(&err);
    if (arch_model_init(mo, sc, cost, &err) != ARCH_OK) {
        fprintf(stderr, "model: %s\n", err.message);
        return 1;
    }
    return 0;
}

#endif
