/*
 * codec.h — the only module that knows the JSON shape of a scene and of a result.
 *
 * It decodes scene JSON into an arch_scene (every default filled, every value validated, unknown
 * keys rejected, errors naming the JSON path of the field and its allowed range), encodes the
 * scene as used and the result as JSON, and produces the canonical scene text and the cache key
 * (SHA-256 via nettle) that the store and the server use.
 *
 * Thread-safety: every function is reentrant; call json_object_seed() once before threads start
 * (codec_global_init() does it). Ownership: returned json_t are new references the caller decrefs;
 * returned char * are malloc'ed and freed by the caller with free().
 */
#ifndef CODEC_H
#define CODEC_H

#include <jansson.h>
#include <stddef.h>

#include "arch.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Call once at program start, before threads (seeds jansson's hash). */
void codec_global_init(void);

/* Decode a scene from a JSON value. sc is initialised here (caller does not call
 * arch_scene_init first) and must be arch_scene_fini'd by the caller on success; on failure it
 * is left finalised. Returns ARCH_OK or ARCH_EINVAL with err->field = JSON path ("params.S",
 * "run.initial.theta[3]") and err->message naming the allowed range or the expected type. */
arch_status codec_scene_from_json(const json_t *root, arch_scene *sc, arch_error *err);

/* Same from text (len bytes, need not be NUL-terminated). Malformed JSON, duplicate keys and
 * invalid UTF-8 are ARCH_EINVAL with field "" (or the path reached) and the parser's message. */
arch_status codec_scene_from_text(const char *text, size_t len, arch_scene *sc, arch_error *err);

/* The full scene as used: every field present, defaults filled. New reference or NULL (ENOMEM). */
json_t *codec_scene_to_json(const arch_scene *sc);

/* Canonical scene text: codec_scene_to_json with keys sorted, compact, numbers in shortest
 * round-trip form (so 1.5, 1.50 and 15e-1 give the same text). malloc'ed, NUL-terminated. */
char *codec_scene_canonical(const arch_scene *sc);

/* Cache key: lower-case hex SHA-256 (64 chars + NUL into out[65]) of
 *   "archsim-key/1\n" model_version "\n" lineage "\n" canonical_text
 * lineage is "parabola" (the default initial shape), "user:<sha256 of the initial arrays>" or
 * "result:<parent key>" for continuation. Returns ARCH_OK or ARCH_ENOMEM. */
arch_status codec_cache_key(const arch_scene *sc, const char *lineage, char out[65]);

/* Result as JSON: {"scene": ..., "status": ..., "error": ..., "cost": {...}, "samples": {...}}.
 * samples holds t, x0, y0, phi, theta, m, kappa, x, y as arrays (per-sample arrays of arrays). */
json_t *codec_result_to_json(const arch_scene *sc, const arch_result *res);

/* Error object {"code": name, "message": ..., "field": ...} for APIs and the CLI. */
json_t *codec_error_to_json(const arch_error *err);

#ifdef __cplusplus
}
#endif
#endif /* CODEC_H */
