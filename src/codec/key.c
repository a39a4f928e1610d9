/*
 * key.c — canonical scene text and the cache key (docs/cache.md).
 *
 * DESIGN. The canonical text is written from the decoded arch_scene, never from the input text,
 * so spelling (1.5, 1.50, 15e-1), key order, white space and omitted defaults cannot change it:
 * two scenes have the same text exactly when the engine sees the same scene.
 */
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec_int.h"

#define KEY_PREFIX "archsim-key/1\n"

char *codec_scene_canonical(const arch_scene *sc)
{
    json_t *v = codec_scene_to_json(sc);
    if (!v)
        return NULL;
    char *text = codec_dumps(v, 0, 1);
    json_decref(v);
    return text;
}

static void to_hex(const uint8_t *digest, char out[65])
{
    static const char hex[] = "0123456789abcdef";
    for (size_t i = 0; i < SHA256_DIGEST_SIZE; ++i) {
        out[2 * i] = hex[digest[i] >> 4];
        out[2 * i + 1] = hex[digest[i] & 15];
    }
    out[64] = '\0';
}

void codec_sha256_hex(const char *a, const char *b, char out[65])
{
    struct sha256_ctx ctx;
    uint8_t digest[SHA256_DIGEST_SIZE];
    sha256_init(&ctx);
    sha256_update(&ctx, strlen(a), (const uint8_t *)a);
    if (b)
        sha256_update(&ctx, strlen(b), (const uint8_t *)b);
    sha256_digest(&ctx, SHA256_DIGEST_SIZE, digest);
    to_hex(digest, out);
}

static int lineage_valid(const char *lineage)
{
    if (strcmp(lineage, "parabola") == 0)
        return 1;
    if (strncmp(lineage, "user:", 5) == 0)
        return arch_key_form_valid(lineage + 5);
    if (strncmp(lineage, "result:", 7) == 0)
        return arch_key_form_valid(lineage + 7);
    return 0;
}

/* "result:<parent key>" for a continuation (initial.parent set), "user:<sha256 of the
 * canonical "initial" object>" or "parabola"; out holds 7 + 64 + 1. */
arch_status codec_scene_lineage(const arch_scene *sc, char out[72])
{
    if (sc->run.initial != ARCH_INITIAL_USER) {
        snprintf(out, 72, "parabola");
        return ARCH_OK;
    }
    if (sc->initial.parent[0]) {
        if (!arch_key_form_valid(sc->initial.parent))
            return ARCH_EINVAL;
        snprintf(out, 72, "result:%s", sc->initial.parent);
        return ARCH_OK;
    }
    json_t *v = codec_scene_to_json(sc);
    char *text = v ? codec_dumps(json_object_get(v, "initial"), 0, 1) : NULL;
    json_decref(v);
    if (!text)
        return ARCH_ENOMEM;
    char hex[65];
    codec_sha256_hex(text, NULL, hex);
    free(text);
    snprintf(out, 72, "user:%s", hex);
    return ARCH_OK;
}

arch_status codec_cache_key(const arch_scene *sc, const char *lineage, char out[65])
{
    char derived[72];
    out[0] = '\0';
    if (!sc)
        return ARCH_EINVAL;
    if (!lineage) {
        arch_status rc = codec_scene_lineage(sc, derived);
        if (rc != ARCH_OK)
            return rc;
        lineage = derived;
    } else if (!lineage_valid(lineage)) {
        return ARCH_EINVAL;
    }
    char *canonical = codec_scene_canonical(sc);
    if (!canonical)
        return ARCH_ENOMEM;
    arch_status rc = codec_cache_key_text(arch_model_version(), lineage, canonical, out);
    free(canonical);
    return rc;
}

arch_status codec_cache_key_text(int model_version, const char *lineage, const char *canonical,
                                 char out[65])
{
    out[0] = '\0';
    if (!lineage || !canonical || !lineage_valid(lineage))
        return ARCH_EINVAL;
    char head[128];
    snprintf(head, sizeof head, KEY_PREFIX "%d\n%s\n", model_version, lineage);
    codec_sha256_hex(head, canonical, out);
    return ARCH_OK;
}
