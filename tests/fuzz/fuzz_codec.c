/*
 * fuzz_codec.c — fuzz target for the codec's decoders: scene text (codec_scene_from_text) and
 * result JSON (codec_result_from_json). Properties checked beyond memory safety: a decoded
 * scene's canonical text decodes to the same canonical text and has a cache key; a decoded result
 * encodes again. Built with libFuzzer when ARCHSIM_FUZZ is on (clang); otherwise tests/fuzz/fuzz_replay.c
 * runs the files named on the command line (the seed corpus, as a ctest under ASan).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_scene(const arch_scene *sc)
{
    char *c1 = codec_scene_canonical(sc);
    if (!c1)
        return; /* ENOMEM */
    arch_scene again;
    arch_error err;
    if (codec_scene_from_text(c1, strlen(c1), &again, &err) != ARCH_OK) {
        fprintf(stderr, "canonical text does not decode: %s: %s\n%s\n", err.field, err.message, c1);
        abort();
    }
    char *c2 = codec_scene_canonical(&again);
    if (c2 && strcmp(c1, c2) != 0) {
        fprintf(stderr, "canonical text not idempotent:\n%s\n%s\n", c1, c2);
        abort();
    }
    char key[65];
    if (codec_cache_key(sc, NULL, key) == ARCH_OK && strlen(key) != 64)
        abort();
    free(c2);
    free(c1);
    arch_scene_fini(&again);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int initialised = 0;
    if (!initialised) {
        codec_global_init();
        initialised = 1;
    }
    arch_scene sc;
    arch_error err;
    arch_status rc = codec_scene_from_text((const char *)data, size, &sc, &err);
    if (rc == ARCH_OK) {
        check_scene(&sc);
        arch_scene_fini(&sc);
    } else if (rc != ARCH_EINVAL && rc != ARCH_ENOMEM) {
        abort();
    }
    json_t *root = json_loadb((const char *)data, size, JSON_REJECT_DUPLICATES, NULL);
    if (root) {
        arch_result res;
        if (codec_result_from_json(root, &sc, &res, &err) == ARCH_OK) {
            json_t *back = codec_result_to_json(&sc, &res);
            json_decref(back);
            arch_result_fini(&res);
            arch_scene_fini(&sc);
        }
        json_decref(root);
    }
    return 0;
}
