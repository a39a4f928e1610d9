/*
 * tiny_run.h — run a scene given as JSON text (codec decode, arch_run) for the tests that need a
 * real result to store or read back; each check counts in the including test.
 */
#ifndef ARCHSIM_TESTS_TINY_RUN_H
#define ARCHSIM_TESTS_TINY_RUN_H

#include <string.h>

#include "check.h"
#include "codec.h"

/* Decode scene_text into *sc and run it into *res (both to be fini'd by the caller). */
static inline void tiny_run(const char *scene_text, arch_scene *sc, arch_result *res)
{
    arch_error err;
    CHECK_INT_EQ(codec_scene_from_text(scene_text, strlen(scene_text), sc, &err), ARCH_OK);
    arch_result_init(res);
    CHECK_INT_EQ(arch_run(sc, NULL, res), ARCH_OK);
}

#endif
