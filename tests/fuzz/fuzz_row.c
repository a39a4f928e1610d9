/*
 * fuzz_row.c — fuzz target for what a merged or stored result row reaches: the merge row
 * validator (store_result_check, used by `archsim db merge`), the row decoder the server uses
 * before it answers (store_result_decode), and every renderer a decoded row is handed to
 * (the waveform, curvature, metrics and beats CSV tables, the streamed waveform table and the
 * four SVG pictures).
 *
 * Input: the row's text columns separated by the byte 0x1e, in the order
 *   key, scene, lineage, status, error, metrics, cost, extra, final_state, waveform
 * (an empty field is SQL NULL; missing trailing fields are NULL). The query columns S, rho, M,
 * kappa_c are copied from the decoded scene, so the check reaches the key comparison.
 *
 * Properties beyond memory safety (each a deliberate abort): a refusal names a field; the
 * validator and the decoder agree (a row the validator accepts decodes); a decoded row renders
 * without an internal error, and the streamed waveform table equals the whole one byte for byte.
 * Built with libFuzzer when ARCHSIM_FUZZ is on (clang); otherwise tests/fuzz/fuzz_replay.c runs the files
 * named on the command line (the seed corpus, as the ctest fuzz_row_corpus).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "render.h"
#include "store.h"
#include "store_codec.h"

#define ROW_FIELDS 10

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Split data at 0x1e into NUL-terminated copies; empty fields become NULL. */
static int split(const uint8_t *data, size_t size, char *field[ROW_FIELDS], size_t len[ROW_FIELDS])
{
    size_t start = 0, k = 0;
    for (size_t i = 0; i <= size && k < ROW_FIELDS; ++i) {
        if (i < size && data[i] != 0x1e)
            continue;
        len[k] = i - start;
        field[k] = NULL;
        if (len[k] > 0) {
            field[k] = malloc(len[k] + 1);
            if (!field[k])
                return -1;
            memcpy(field[k], data + start, len[k]);
            field[k][len[k]] = '\0';
        }
        ++k;
        start = i + 1;
    }
    return 0;
}

static void must_name_field(const char *what, const arch_error *err)
{
    if (!err->message[0] || !err->field[0]) {
        fprintf(stderr, "%s: a refusal without a field or message\n", what);
        abort();
    }
}

/* Every table and picture of a decoded result; none may end in anything but OK or EINVAL. */
static void render_all(const arch_result *res)
{
    codec_buf whole, part;
    arch_error err;
    codec_buf_init(&whole, NULL, NULL);
    codec_buf_init(&part, NULL, NULL);
    arch_error_clear(&err);
    arch_status rc = render_csv_waveform(&res->samples, &whole, &err);
    if (rc == ARCH_OK) {
        render_csv_cursor c;
        if (render_csv_waveform_begin(&c, &res->samples, &err) != ARCH_OK)
            abort();
        int more;
        while ((more = render_csv_waveform_next(&c, &part, 4096)) == 1)
            ;
        if (more == 0 && codec_buf_status(&whole) == ARCH_OK) {
            char *a = codec_buf_take(&whole), *b = codec_buf_take(&part);
            if (a && b && strcmp(a, b) != 0) {
                fprintf(stderr, "streamed waveform table differs from the whole table\n");
                abort();
            }
            free(a);
            free(b);
        }
    } else if (rc != ARCH_EINVAL && rc != ARCH_ENOMEM) {
        abort();
    }
    arch_status r[4 + RENDER_PLOT_COUNT];
    size_t n = 0;
    codec_buf_reset(&whole);
    r[n++] = render_csv_curvature(&res->metrics, &whole, &err);
    codec_buf_reset(&whole);
    r[n++] = render_csv_metrics(&res->metrics, &whole, &err);
    codec_buf_reset(&whole);
    r[n++] = render_csv_beats(&res->samples, NULL, &whole, &err);
    for (size_t p = 0; p < RENDER_PLOT_COUNT; ++p) {
        codec_buf_reset(&whole);
        r[n++] = render_plots[p].draw(&res->samples, &res->metrics, &whole, &err);
    }
    for (size_t i = 0; i < n; ++i)
        if (r[i] != ARCH_OK && r[i] != ARCH_EINVAL && r[i] != ARCH_ENOMEM) {
            fprintf(stderr, "renderer %zu ended %s\n", i, arch_status_name(r[i]));
            abort();
        }
    codec_buf_fini(&part);
    codec_buf_fini(&whole);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int initialised = 0;
    if (!initialised) {
        codec_global_init();
        initialised = 1;
    }
    char *f[ROW_FIELDS] = {0};
    size_t len[ROW_FIELDS] = {0};
    if (split(data, size, f, len) != 0)
        goto done;
    store_result row;
    memset(&row, 0, sizeof row);
    if (f[0] && len[0] < sizeof row.key)
        memcpy(row.key, f[0], len[0] + 1);
    row.scene = f[1];
    row.lineage = f[2] ? f[2] : "parabola";
    row.status = f[3];
    row.error = f[4];
    row.metrics = f[5];
    row.cost = f[6];
    row.extra = f[7];
    row.final_state = f[8];
    row.waveform = (unsigned char *)f[9];
    row.waveform_len = len[9];
    row.waveform_format = STORE_WAVEFORM_JSON;
    row.model_version = arch_model_version();
    row.S = row.rho = row.M = row.kappa_c = 0.0;
    if (!row.scene || !row.status)
        goto done; /* the store's NOT NULL columns: such a row cannot exist */

    arch_scene sc;
    arch_result res;
    arch_error err;
    arch_error_clear(&err);
    arch_status drc = store_result_decode(&row, &sc, &res, &err);
    if (drc == ARCH_EINVAL)
        must_name_field("decode", &err);
    else if (drc != ARCH_OK && drc != ARCH_ENOMEM)
        abort();
    if (drc == ARCH_OK) {
        row.S = sc.params.S;
        row.rho = sc.params.rho;
        row.M = sc.params.M;
        row.kappa_c = sc.params.kappa_c;
        render_all(&res);
        arch_result_fini(&res);
        arch_scene_fini(&sc);
    }
    arch_error_clear(&err);
    arch_status crc = store_result_check(&row, &err);
    if (crc == ARCH_EINVAL)
        must_name_field("check", &err);
    else if (crc == ARCH_OK && (drc != ARCH_OK || !row.waveform)) {
        fprintf(stderr, "the validator accepted a row that does not decode\n");
        abort();
    } else if (crc != ARCH_OK && crc != ARCH_ENOMEM) {
        abort();
    }
done:
    for (size_t k = 0; k < ROW_FIELDS; ++k)
        free(f[k]);
    return 0;
}
