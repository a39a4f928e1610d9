/*
 * bench_codec.c — how long the result JSON takes for a large run: 10^4 samples at Q = 40
 * (about 2·10^6 numbers), streamed (codec_result_write), as a tree (codec_result_to_json),
 * decoded (codec_result_from_json), against jansson's own json_dumps of the same tree as the
 * yardstick. Prints figures and ratios; the machine is shared, so compare ratios of one run.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "codec.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int count_bytes(void *user, const char *data, size_t len)
{
    (void)data;
    *(size_t *)user += len;
    return 0;
}

/* Full-precision values, as a simulation produces them. */
static double *filled(size_t n, double seed)
{
    double *a = malloc(n * sizeof *a);
    for (size_t i = 0; a && i < n; ++i)
        a[i] = sin(seed + 0.731 * (double)i) * (1.0 + (double)(i % 97) / 7.0);
    return a;
}

int main(int argc, char **argv)
{
    size_t n = argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 10000;
    codec_global_init();
    arch_scene sc, sc2;
    arch_scene_init(&sc);
    const size_t Q = sc.numerics.Q;
    arch_result res, back;
    arch_result_init(&res);
    arch_samples *s = &res.samples;
    s->n = s->cap = n;
    s->Q = Q;
    s->n_m = arch_scene_n_m(&sc);
    s->t = filled(n, 0.0);
    s->x0 = filled(n, 1.0);
    s->y0 = filled(n, 2.0);
    s->phi = filled(n, 3.0);
    s->theta = filled(n * Q, 4.0);
    s->m = filled(n * (Q - 1), 5.0);
    s->kappa = filled(n * (Q - 1), 6.0);
    s->x = filled(n * (Q + 1), 7.0);
    s->y = filled(n * (Q + 1), 8.0);

    size_t bytes = 0;
    double t0 = now();
    arch_status rc = codec_result_write(&sc, &res, count_bytes, &bytes);
    double t1 = now();
    json_t *tree = codec_result_to_json(&sc, &res);
    double t2 = now();
    char *text = json_dumps(tree, JSON_COMPACT);
    double t3 = now();
    arch_error err;
    arch_status rc2 = codec_result_from_json(tree, &sc2, &back, &err);
    double t4 = now();
    if (rc != ARCH_OK || !tree || !text || rc2 != ARCH_OK) {
        fprintf(stderr, "bench_codec: encoding failed\n");
        return 1;
    }
    double numbers = (double)n * (double)(4 + Q + 2 * (Q - 1) + 2 * (Q + 1));
    printf("result JSON, %zu samples x Q = %zu (%.2g numbers)\n", n, Q, numbers);
    printf("  codec_result_write (stream)   %7.1f MB  %6.3f s  %5.0f ns/number\n", (double)bytes / 1e6,
           t1 - t0, 1e9 * (t1 - t0) / numbers);
    printf("  codec_result_to_json (tree)             %6.3f s\n", t2 - t1);
    printf("  jansson json_dumps of the tree %6.1f MB  %6.3f s  (stream/dumps = %.2f)\n",
           (double)strlen(text) / 1e6, t3 - t2, (t1 - t0) / (t3 - t2));
    printf("  codec_result_from_json                  %6.3f s\n", t4 - t3);
    free(text);
    json_decref(tree);
    arch_result_fini(&back);
    arch_scene_fini(&sc2);
    arch_result_fini(&res);
    return 0;
}
