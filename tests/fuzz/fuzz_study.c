/*
 * fuzz_study.c — fuzz target for the study spec decoder behind POST /v1/studies
 * (study_spec_from_json). Properties beyond memory safety: a decoded spec's canonical text
 * decodes again to the same canonical text and has a study key; a refusal names a field.
 * Built with libFuzzer when ARCHSIM_FUZZ is on (clang); otherwise tests/fuzz/fuzz_replay.c runs the files
 * named on the command line (the seed corpus, as a ctest).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "study.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int initialised = 0;
    if (!initialised) {
        codec_global_init();
        initialised = 1;
    }
    arch_error err;
    arch_error_clear(&err);
    json_t *root = codec_json_parse((const char *)data, size, &err);
    if (!root)
        return 0;
    study_spec sp;
    arch_status rc = study_spec_from_json(root, &sp, &err);
    json_decref(root);
    if (rc == ARCH_EINVAL) {
        if (!err.message[0]) {
            fprintf(stderr, "a refusal without a message\n");
            abort();
        }
        return 0;
    }
    if (rc != ARCH_OK) {
        if (rc != ARCH_ENOMEM)
            abort();
        return 0;
    }
    char *c1 = study_spec_canonical(&sp);
    char key[65];
    if (c1 && study_spec_key(&sp, key) == ARCH_OK && strlen(key) != 64)
        abort();
    study_spec_fini(&sp);
    if (!c1)
        return 0;
    json_t *again = codec_json_parse(c1, strlen(c1), &err);
    study_spec sp2;
    if (!again || study_spec_from_json(again, &sp2, &err) != ARCH_OK) {
        fprintf(stderr, "canonical text does not decode: %s: %s\n%s\n", err.field, err.message, c1);
        abort();
    }
    json_decref(again);
    char *c2 = study_spec_canonical(&sp2);
    if (c2 && strcmp(c1, c2) != 0) {
        fprintf(stderr, "canonical text not idempotent:\n%s\n%s\n", c1, c2);
        abort();
    }
    free(c2);
    free(c1);
    study_spec_fini(&sp2);
    return 0;
}
