/*
 * test_campaign.c — a sweep table row read from a stored result is the row of the same result
 * read from its file (campaign_row_from_store against campaign_row_from_json of the result
 * JSON), with or without the waveform; a stored row whose columns do not decode is
 * "unreadable" with the column named, never read leniently; and the codec's cut of a result into
 * columns reads back to the same result JSON (codec_result_to_row, codec_result_from_row).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"
#include "check.h"
#include "store_codec.h"
#include "tiny_run.h"

static int same(double a, double b)
{
    return a == b || (isnan(a) && isnan(b));
}

static void check_same_row(const campaign_row *a, const campaign_row *b)
{
    CHECK_STR_EQ(a->status, b->status);
    CHECK_STR_EQ(a->stop_reason, b->stop_reason);
    CHECK_STR_EQ(a->beat_class, b->beat_class);
    CHECK_STR_EQ(a->motility, b->motility);
    CHECK_STR_EQ(a->error, b->error);
    const double x[] = {a->period, a->frequency, a->vsl, a->vap, a->yaw, a->amplitude,
                        a->wavenumber, a->beats, a->vcl, a->casa_vap, a->casa_vsl, a->lin,
                        a->str, a->wob, a->alh, a->bcf, a->wall};
    const double y[] = {b->period, b->frequency, b->vsl, b->vap, b->yaw, b->amplitude,
                        b->wavenumber, b->beats, b->vcl, b->casa_vap, b->casa_vsl, b->lin,
                        b->str, b->wob, b->alh, b->bcf, b->wall};
    for (size_t k = 0; k < sizeof x / sizeof x[0]; ++k)
        if (!same(x[k], y[k])) {
            fprintf(stderr, "cell %zu: %.17g vs %.17g\n", k, x[k], y[k]);
            CHECK(0);
        }
}

/* A stored row with one column replaced: unreadable, the column named first in the error. */
static void check_unreadable(const store_result *good, const char *column, const char *text)
{
    store_result bad = *good;
    if (strcmp(column, "metrics") == 0)
        bad.metrics = (char *)text;
    else if (strcmp(column, "extra") == 0)
        bad.extra = (char *)text;
    else
        bad.cost = (char *)text;
    campaign_row row;
    CHECK_INT_EQ(campaign_row_from_store(&bad, &row), ARCH_EINVAL);
    CHECK_STR_EQ(row.status, "unreadable");
    if (strncmp(row.error, column, strlen(column)) != 0) {
        fprintf(stderr, "%s: error \"%s\"\n", column, row.error);
        CHECK(0);
    }
    CHECK(isnan(row.period));
}

int main(void)
{
    static const char scene_text[] =
        "{\"params\":{\"S\":14.5},\"numerics\":{\"Q\":20,\"head_nf\":2,\"head_nq\":4},"
        "\"run\":{\"t_end\":3,\"output_dt\":0.1}}";
    arch_scene sc;
    arch_result res;
    arch_error err;
    tiny_run(scene_text, &sc, &res);
    json_t *file = codec_result_to_json(&sc, &res);
    CHECK(file != NULL);

    /* The codec's columns read back to the same result. */
    codec_result_row cols;
    CHECK_INT_EQ(codec_result_to_row(&sc, &res, &cols), ARCH_OK);
    CHECK(cols.scene == NULL && cols.extra != NULL && cols.samples != NULL);
    cols.scene = codec_scene_canonical(&sc);
    arch_scene sc2;
    arch_result res2;
    CHECK_INT_EQ(codec_result_from_row(&cols, &sc2, &res2, &err), ARCH_OK);
    json_t *back = codec_result_to_json(&sc2, &res2);
    CHECK(json_equal(file, back));
    json_decref(back);
    arch_result_fini(&res2);
    arch_scene_fini(&sc2);
    codec_result_row_fini(&cols);

    /* The row from the store is the row from the file. */
    campaign_row from_file, from_store;
    campaign_row_init(&from_file);
    campaign_row_from_json(file, &from_file);
    CHECK_STR_EQ(from_file.status, "ok");
    CHECK(!isnan(from_file.wall));
    char key[65], *canonical = codec_scene_canonical(&sc);
    CHECK_INT_EQ(codec_cache_key(&sc, NULL, key), ARCH_OK);
    store_result row;
    CHECK_INT_EQ(store_result_build(key, canonical, "parabola", &sc, &res, &row), ARCH_OK);
    CHECK_INT_EQ(campaign_row_from_store(&row, &from_store), ARCH_OK);
    check_same_row(&from_file, &from_store);
    store_result light = row; /* read without its waveform, as the tables read it */
    light.waveform = NULL;
    light.waveform_len = 0;
    CHECK_INT_EQ(campaign_row_from_store(&light, &from_store), ARCH_OK);
    check_same_row(&from_file, &from_store);

    /* Columns that do not decode are not read leniently. */
    check_unreadable(&light, "metrics", "{\"period\": \"fast\"}");
    check_unreadable(&light, "metrics", "{\"period\": 1.5,");
    check_unreadable(&light, "extra", "{\"status\": \"ok\"}");
    check_unreadable(&light, "cost", "[]");

    store_result_fini(&row);
    free(canonical);
    json_decref(file);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return check_exit();
}
