/*
 * analysis.c — archsimd's use of the engine's analysis (arch.h, "Analysis"): the metrics object
 * stored with each result, and the SVG plots served from a stored result.
 *
 * DESIGN
 *   Metrics are computed once, on the worker, when a run ends (srv_metrics_object) and stored
 *   as JSON in the results row, so GET /v1/results/{key} is a plain read. Plots are drawn on
 *   request from the stored samples: the stored row is reassembled into the result JSON that
 *   codec_result_from_json reads (srv_result_decode, which the studies' analysis uses too),
 *   arch_result_analyse recomputes the metrics with the scene's stop rules (as `archsim plot`
 *   does), and src/render draws the SVG into memory. Everything here is reentrant and
 *   runs on whichever thread calls it (a worker, or an HTTP thread for plots).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "arch.h"
#include "codec.h"
#include "render.h"
#include "srv.h"

const char *srv_plot_names(void)
{
    return render_plot_names();
}

/* A real or null (jansson refuses non-finite reals). */
static json_t *real_or_null(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

json_t *srv_metrics_object(const arch_result *res)
{
    /* The engine computed the metrics of the run with the scene's stop rules; the codec writes
     * them exactly as in the result JSON. */
    if (!res->metrics.mean_abs_curvature)
        return NULL;
    return codec_metrics_to_json(&res->metrics);
}

/* Stored text as JSON, or NULL. */
static json_t *load(const char *text, size_t len)
{
    return text ? json_loadb(text, len, JSON_DECODE_ANY, NULL) : NULL;
}

arch_status srv_result_decode(const store_result *row, arch_scene *sc, arch_result *res)
{
    if (!row->waveform)
        return ARCH_EINVAL;
    json_t *root = json_object();
    json_t *scene = load(row->scene, row->scene ? strlen(row->scene) : 0);
    json_t *samples = load((const char *)row->waveform, row->waveform_len);
    if (!root || !scene || !samples) {
        int oom = !root;
        json_decref(scene);
        json_decref(samples);
        json_decref(root);
        return oom ? ARCH_ENOMEM : ARCH_EINVAL;
    }
    json_object_set_new(root, "model_version", json_integer(row->model_version));
    json_object_set_new(root, "scene", scene);
    json_object_set_new(root, "status", json_string(row->status ? row->status : "ok"));
    json_object_set_new(root, "t_final", real_or_null(row->t_final));
    json_object_set_new(root, "samples", samples);
    json_t *extra = load(row->extra, row->extra ? strlen(row->extra) : 0);
    if (json_is_object(extra))
        json_object_update_missing(root, extra);
    json_decref(extra);
    json_t *cost = load(row->cost, row->cost ? strlen(row->cost) : 0);
    json_object_set_new(root, "cost", cost ? cost : json_object());
    json_t *error = load(row->error, row->error ? strlen(row->error) : 0);
    json_object_set_new(root, "error", error ? error : json_null());
    json_t *metrics = load(row->metrics, row->metrics ? strlen(row->metrics) : 0);
    if (json_is_object(metrics))
        json_object_set(root, "metrics", metrics);
    json_decref(metrics);
    arch_error err;
    arch_error_clear(&err);
    arch_status rc = codec_result_from_json(root, sc, res, &err);
    json_decref(root);
    return rc;
}

srv_plot_status srv_plot_render(const store_result *row, const char *name, char **svg,
                                size_t *svg_len)
{
    *svg = NULL;
    *svg_len = 0;
    const render_plot *plot = render_plot_find(name);
    if (!plot)
        return SRV_PLOT_UNKNOWN;
    if (!row->waveform)
        return SRV_PLOT_NO_DATA;

    srv_plot_status out = SRV_PLOT_FAILED;
    arch_scene sc;
    arch_result res;
    arch_error err;
    arch_error_clear(&err);
    if (srv_result_decode(row, &sc, &res) != ARCH_OK)
        return SRV_PLOT_FAILED;
    codec_buf buf;
    codec_buf_init(&buf, NULL, NULL);
    if (arch_result_analyse(&sc, &res, &err) != ARCH_OK) {
        out = SRV_PLOT_NO_DATA;
    } else if (plot->draw(&res.samples, &res.metrics, &buf, &err) == ARCH_OK) {
        *svg_len = buf.len;
        *svg = codec_buf_take(&buf); /* hand the text over */
        out = *svg ? SRV_PLOT_OK : SRV_PLOT_FAILED;
    } else {
        out = err.code == ARCH_EINVAL ? SRV_PLOT_NO_DATA : SRV_PLOT_FAILED;
    }
    codec_buf_fini(&buf);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return out;
}
