/*
 * continue.c — continuation: the scene of a run that starts from a stored run's final state
 * (model.md 0 D7; docs/cache.md, "Lineage and continuation").
 *
 * DESIGN. The parent is whatever the caller has: a result JSON (a file, `archsim run --from
 * RESULT.json`) or a stored row (the database: its canonical scene, status and final-state
 * array). Either becomes a codec_parent. The child's scene is built as JSON first — the parent's
 * scene without its initial shape, or a base the caller gives — so that the overrides are the
 * ordinary "path=value" ones of --set, and the engine's arch_scene_continue then copies the
 * state in and records the parent's key, which the cache key's lineage is derived from.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec_int.h"

void codec_parent_init(codec_parent *p)
{
    memset(p, 0, sizeof *p);
    arch_scene_init(&p->sc);
}

void codec_parent_fini(codec_parent *p)
{
    if (!p)
        return;
    arch_scene_fini(&p->sc);
    free(p->z);
    p->z = NULL;
    p->n = 0;
}

arch_status codec_parent_from_result(const json_t *root, codec_parent *p, arch_error *err)
{
    arch_result res;
    arch_scene_fini(&p->sc);
    arch_status rc = codec_result_from_json(root, &p->sc, &res, err);
    if (rc != ARCH_OK) {
        arch_scene_init(&p->sc);
        return rc;
    }
    snprintf(p->status, sizeof p->status, "%s", arch_status_name(res.status));
    free(p->z);
    p->z = res.z_final; /* taken over */
    p->n = res.z_final ? res.n_state : 0;
    res.z_final = NULL;
    res.n_state = 0;
    arch_result_fini(&res);
    rc = codec_cache_key(&p->sc, NULL, p->key);
    if (rc != ARCH_OK)
        return arch_error_set(err, rc, "scene", "the parent's cache key could not be made");
    return ARCH_OK;
}

arch_status codec_parent_from_stored(const char *key, const char *scene, const char *status,
                                     const char *final_state, codec_parent *p, arch_error *err)
{
    if (!key || strlen(key) != 64 || !scene || !status)
        return arch_error_set(err, ARCH_EINVAL, "from",
                              "from: the stored parent row is incomplete");
    arch_scene_fini(&p->sc);
    arch_status rc = codec_scene_from_text(scene, strlen(scene), &p->sc, err);
    if (rc != ARCH_OK) {
        arch_scene_init(&p->sc);
        return rc;
    }
    snprintf(p->key, sizeof p->key, "%s", key);
    snprintf(p->status, sizeof p->status, "%s", status);
    free(p->z);
    p->z = NULL;
    p->n = 0;
    if (!final_state)
        return ARCH_OK; /* codec_continue says what is missing */
    json_t *a = codec_json_parse(final_state, strlen(final_state), err);
    if (!a)
        return err && err->code == ARCH_ENOMEM ? ARCH_ENOMEM : ARCH_EINVAL;
    size_t n = json_is_array(a) ? json_array_size(a) : 0;
    if (n) {
        p->z = malloc(n * sizeof *p->z);
        rc = p->z ? codec_get_reals(a, "z_final", 0, p->z, n, err)
                  : arch_error_set(err, ARCH_ENOMEM, "z_final", "z_final: out of memory");
        p->n = rc == ARCH_OK ? n : 0;
    }
    json_decref(a);
    return rc;
}

arch_status codec_continue(const codec_parent *p, const json_t *base, const char *const *sets,
                           size_t n_sets, arch_scene *child, arch_error *err)
{
    arch_scene_init(child);
    if (arch_status_named(p->status) != ARCH_OK)
        return arch_error_set(err, ARCH_EINVAL, "from",
                              "from: the parent run %.16s... ended with %s; a continuation starts "
                              "only from a run that ended without a failure",
                              p->key, p->status);
    if (!p->z || p->n == 0)
        return arch_error_set(err, ARCH_EINVAL, "from",
                              "from: the parent run %.16s... has no final state", p->key);
    json_t *root = base ? json_deep_copy(base) : codec_scene_to_json(&p->sc);
    if (!root)
        return arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    /* The parent's own initial shape is not the child's: the state comes from p->z. */
    json_object_del(root, "initial");
    json_t *run = json_object_get(root, "run");
    if (json_is_object(run))
        json_object_del(run, "initial");
    arch_status rc = ARCH_OK;
    for (size_t i = 0; i < n_sets && rc == ARCH_OK; ++i)
        rc = codec_scene_override(root, sets[i], err);
    if (rc == ARCH_OK) {
        arch_scene_fini(child);
        rc = codec_scene_from_json(root, child, err);
        if (rc != ARCH_OK)
            arch_scene_init(child);
    }
    json_decref(root);
    if (rc == ARCH_OK)
        rc = arch_scene_continue(child, &p->sc, p->z, p->n, p->key, err);
    if (rc != ARCH_OK) {
        arch_scene_fini(child);
        arch_scene_init(child);
    }
    return rc;
}

arch_status codec_step_scene(const codec_parent *p, const json_t *base, const char *const *sets,
                             size_t n_sets, arch_scene *sc, arch_error *err)
{
    if (p)
        return codec_continue(p, base, sets, n_sets, sc, err);
    arch_scene_init(sc);
    if (!base)
        return arch_error_set(err, ARCH_EINVAL, "", "a first step needs a base scene");
    json_t *root = json_deep_copy(base);
    arch_status rc = root ? ARCH_OK : arch_error_set(err, ARCH_ENOMEM, "", "out of memory");
    for (size_t k = 0; k < n_sets && rc == ARCH_OK; ++k)
        rc = codec_scene_override(root, sets[k], err);
    if (rc == ARCH_OK) {
        arch_scene_fini(sc);
        rc = codec_scene_from_json(root, sc, err);
    }
    json_decref(root);
    return rc;
}
