/*
 * store_codec.c — results rows to and from the codec's result (contract in store_codec.h).
 *
 * DESIGN. The row is the result JSON cut into columns by the codec (codec_result_to_row: status,
 * error, metrics, cost, t_final, z_final as final_state, samples as the waveform blob, and
 * whatever else the codec writes, stop_reason, diagnostics, future members, as one "extra"
 * object), plus what the store adds: the job's canonical scene text, its lineage, the model
 * version and the query columns. Reading goes back through codec_result_from_row, which parses
 * every column strictly, so that no stored text reaches a reply without having been decoded.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "codec.h"
#include "store_codec.h"

arch_status store_result_build(const char *key, const char *scene, const char *lineage,
                               const arch_scene *sc, const arch_result *res, store_result *row)
{
    memset(row, 0, sizeof *row);
    codec_result_row cr;
    if (codec_result_to_row(sc, res, &cr) != ARCH_OK)
        return ARCH_ENOMEM;
    /* The codec's columns (ownership moves), then what the store adds. */
    *row = (store_result){.status = cr.status, .error = cr.error, .metrics = cr.metrics,
                          .cost = cr.cost, .extra = cr.extra, .final_state = cr.final_state,
                          .waveform = (unsigned char *)cr.samples,
                          .waveform_len = cr.samples_len, .t_final = cr.t_final,
                          .model_version = arch_model_version(), .S = sc->params.S,
                          .rho = sc->params.rho, .M = sc->params.M,
                          .kappa_c = sc->params.kappa_c};
    snprintf(row->key, sizeof row->key, "%s", key);
    row->waveform_format = strdup(STORE_WAVEFORM_JSON);
    row->scene = strdup(scene);
    row->lineage = strdup(lineage);
    if (!row->waveform_format || !row->scene || !row->lineage) {
        store_result_fini(row);
        return ARCH_ENOMEM;
    }
    return ARCH_OK;
}

int store_created_valid(int64_t created)
{
    if (created == 0)
        return 1; /* not stored yet: store_result_put stamps it */
    struct timespec now;
    clock_gettime(CLOCK_REALTIME, &now);
    int64_t now_ms = (int64_t)now.tv_sec * 1000 + now.tv_nsec / 1000000;
    return created >= STORE_CREATED_MIN && created <= now_ms + STORE_CREATED_AHEAD;
}

arch_status store_result_decode(const store_result *row, arch_scene *sc, arch_result *res,
                                arch_error *err)
{
    if (row->waveform &&
        (!row->waveform_format || strcmp(row->waveform_format, STORE_WAVEFORM_JSON) != 0)) {
        arch_result_init(res);
        arch_scene_init(sc);
        arch_scene_fini(sc);
        return arch_error_set(err, ARCH_EINVAL, "waveform_format",
                              "waveform_format must be \"" STORE_WAVEFORM_JSON "\"");
    }
    if (!store_created_valid(row->created)) {
        arch_result_init(res);
        arch_scene_init(sc);
        arch_scene_fini(sc);
        return arch_error_set(err, ARCH_EINVAL, "created",
                              "created = %lld is not a time in milliseconds since the epoch "
                              "between 2020 and a day from now",
                              (long long)row->created);
    }
    codec_result_row cr = {.scene = row->scene,
                           .status = row->status,
                           .error = row->error,
                           .metrics = row->metrics,
                           .cost = row->cost,
                           .extra = row->extra,
                           .final_state = row->final_state,
                           .samples = (char *)row->waveform,
                           .samples_len = row->waveform_len,
                           .t_final = row->t_final};
    return codec_result_from_row(&cr, sc, res, err);
}

/* a == b for the query columns: the same double (both NaN counts as equal). */
static int same(double a, double b)
{
    return a == b || (isnan(a) && isnan(b));
}

arch_status store_result_check(const store_result *row, arch_error *err)
{
    arch_scene sc;
    arch_result res;
    if (!row->waveform)
        return arch_error_set(err, ARCH_EINVAL, "waveform", "waveform is missing");
    arch_status rc = store_result_decode(row, &sc, &res, err);
    if (rc != ARCH_OK)
        return rc;
    const struct {
        const char *name;
        double column, scene;
    } q[] = {{"params.S", row->S, sc.params.S},
             {"params.rho", row->rho, sc.params.rho},
             {"params.M", row->M, sc.params.M},
             {"params.kappa_c", row->kappa_c, sc.params.kappa_c}};
    for (size_t k = 0; k < sizeof q / sizeof q[0] && rc == ARCH_OK; ++k)
        if (!same(q[k].column, q[k].scene))
            rc = arch_error_set(err, ARCH_EINVAL, q[k].name,
                                "the query column differs from the scene's value");
    /* The key, re-derived from the row's own scene text, model version and lineage (whatever
     * the version: a row answers only the key it was made under), and for the current version
     * also from the decoded scene (the stored text is the canonical one, so that the key the
     * daemon derives for a submit of that scene is this one). */
    char key[65];
    if (rc == ARCH_OK && row->model_version < 1)
        rc = arch_error_set(err, ARCH_EINVAL, "model_version",
                            "model_version %d is not a model version (1, 2, ...)",
                            row->model_version);
    if (rc == ARCH_OK &&
        codec_cache_key_text(row->model_version, row->lineage, row->scene, key) != ARCH_OK)
        rc = arch_error_set(err, ARCH_EINVAL, "lineage",
                            "lineage is not parabola, user:<sha256> or result:<key>");
    if (rc == ARCH_OK && strcmp(key, row->key) != 0)
        rc = arch_error_set(err, ARCH_EINVAL, "key",
                            "the key is not the cache key of the row's scene, model version and "
                            "lineage");
    if (rc == ARCH_OK && row->model_version == arch_model_version()) {
        arch_status kr = codec_cache_key(&sc, row->lineage, key);
        if (kr == ARCH_ENOMEM)
            rc = kr;
        else if (kr != ARCH_OK || strcmp(key, row->key) != 0)
            rc = arch_error_set(err, ARCH_EINVAL, "scene",
                                "the scene text is not the canonical text of its scene");
    }
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return rc;
}

arch_status store_scene_lineage(const char *scene, char out[72])
{
    arch_scene sc;
    arch_error err;
    arch_status rc = codec_scene_from_text(scene, strlen(scene), &sc, &err);
    if (rc != ARCH_OK)
        return rc;
    rc = codec_scene_lineage(&sc, out);
    arch_scene_fini(&sc);
    return rc;
}

store_job_state store_job_state_of(arch_status st)
{
    switch (arch_status_kind_of(st)) {
    case ARCH_KIND_OK:
        return STORE_JOB_COMPLETE;
    case ARCH_KIND_NUMERICAL:
        return STORE_JOB_NUMERICAL_ERROR;
    case ARCH_KIND_CANCELED:
        return STORE_JOB_CANCELED;
    default:
        return STORE_JOB_SYSTEM_ERROR;
    }
}
