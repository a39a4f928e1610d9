/*
 * plots.c — the SVG plots archsimd serves from a stored result.
 *
 * DESIGN
 *   Metrics are computed once, by the engine when a run ends, and stored with the result (the
 *   codec writes them), so GET /v1/results/{key} needs no analysis. Plots are drawn on request
 *   from the stored samples: the row is decoded through the codec (store_result_decode),
 *   arch_result_analyse recomputes the metrics with the scene's stop rules (as `archsim plot`
 *   does), and src/render draws the SVG into memory. Reentrant; runs on whichever thread calls
 *   it.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "arch.h"
#include "codec.h"
#include "render.h"
#include "srv.h"
#include "store_codec.h"

const char *srv_plot_names(void)
{
    return render_plot_names();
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
    if (store_result_decode(row, &sc, &res, &err) != ARCH_OK)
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
