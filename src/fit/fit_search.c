/*
 * fit_search.c — the tracked profile against every stored result, refinement scenes, and the
 * ranking's JSON and CSV (fit_search.h).
 *
 * DESIGN. Rows are read a page at a time without their waveform (the profile is in the metrics
 * column), each decoded strictly through the codec like any stored row that is served, so a
 * damaged row is counted and left out instead of being half-read. A candidate's family is the
 * hash of its canonical scene with params.M, params.kappa_c and the units cleared: rows of one
 * family differ only in the two parameters the refinement moves, so the grid spacing it bisects
 * is read from rows that are comparable.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fit_search.h"
#include "store_codec.h"

#define PAGE_ROWS 256 /* rows per store_result_list page (no waveforms: small) */

void fit_ranking_init(fit_ranking *r)
{
    memset(r, 0, sizeof *r);
}

void fit_ranking_fini(fit_ranking *r)
{
    if (!r)
        return;
    free(r->c);
    memset(r, 0, sizeof *r);
}

size_t fit_ranking_find(const fit_ranking *r, const char *key)
{
    for (size_t i = 0; i < r->n; ++i)
        if (strcmp(r->c[i].key, key) == 0)
            return i;
    return r->n;
}

/* The family hash of sc (modified: M, kappa_c and units cleared). */
static arch_status family_of(arch_scene *sc, char out[65])
{
    sc->params.M = 0.0;
    sc->params.kappa_c = 0.0;
    memset(&sc->units, 0, sizeof sc->units);
    char *text = codec_scene_canonical(sc);
    if (!text)
        return ARCH_ENOMEM;
    codec_sha256_hex("archsim-fit-family/1\n", text, out);
    free(text);
    return ARCH_OK;
}

arch_status fit_ranking_add_row(fit_ranking *r, const store_result *row, const fit_profile *exp,
                                const fit_opts *o)
{
    r->rows++;
    if (row->model_version != ARCH_MODEL_VERSION) {
        r->skipped_model++;
        return ARCH_OK;
    }
    if (!row->status || strcmp(row->status, "ok") != 0) {
        r->skipped_status++;
        return ARCH_OK;
    }
    arch_scene sc;
    arch_result res;
    arch_error err;
    arch_error_clear(&err);
    store_result light = *row; /* the profile is in the metrics: never decode the samples */
    light.waveform = NULL;
    light.waveform_len = 0;
    arch_status rc = store_result_decode(&light, &sc, &res, &err);
    if (rc == ARCH_ENOMEM)
        return rc;
    if (rc != ARCH_OK) {
        r->bad_rows++;
        return ARCH_OK;
    }
    const arch_metrics *m = &res.metrics;
    fit_candidate cand;
    memset(&cand, 0, sizeof cand);
    int ok = 1;
    if (!m->beating && !r->include_no_beat) {
        r->skipped_beat++;
        ok = 0;
    }
    size_t n = m->mean_abs_curvature ? m->n_curvature : 0;
    double *s = ok && n >= 2 ? malloc(n * sizeof *s) : NULL;
    if (ok && n >= 2 && !s)
        rc = ARCH_ENOMEM;
    for (size_t j = 0; s && j < n; ++j) {
        s[j] = (double)j / (double)(n - 1);
        ok = ok && isfinite(m->mean_abs_curvature[j]);
    }
    if (rc == ARCH_OK && ok && (!s || fit_score_best(s, m->mean_abs_curvature, n, exp, o,
                                                     &cand.score) != 0)) {
        r->skipped_fit++;
        ok = 0;
    }
    free(s);
    if (rc == ARCH_OK && ok) {
        memcpy(cand.key, row->key, sizeof cand.key);
        cand.S = sc.params.S;
        cand.rho = sc.params.rho;
        cand.M = sc.params.M;
        cand.kappa_c = sc.params.kappa_c;
        rc = family_of(&sc, cand.family);
    }
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    if (rc != ARCH_OK || !ok)
        return rc;
    size_t at = fit_ranking_find(r, cand.key);
    if (at == r->n) {
        if (r->n == r->cap) {
            size_t cap = r->cap ? 2 * r->cap : 64;
            fit_candidate *c = realloc(r->c, cap * sizeof *c);
            if (!c)
                return ARCH_ENOMEM;
            r->c = c;
            r->cap = cap;
        }
        r->n++;
    } else {
        cand.refined = r->c[at].refined;
    }
    r->c[at] = cand;
    return ARCH_OK;
}

typedef struct {
    fit_ranking *r;
    const fit_profile *exp;
    const fit_opts *o;
    arch_status rc;
    char last[65];
} search_ctx;

static int search_one(void *user, const store_result *row)
{
    search_ctx *c = user;
    memcpy(c->last, row->key, sizeof c->last);
    c->rc = fit_ranking_add_row(c->r, row, c->exp, c->o);
    return c->rc != ARCH_OK;
}

store_status fit_search_store(store *st, const fit_profile *exp, const fit_opts *o,
                              fit_ranking *r, store_error *err)
{
    search_ctx ctx = {.r = r, .exp = exp, .o = o, .rc = ARCH_OK};
    char cursor[65] = "";
    store_result_query q = {.limit = PAGE_ROWS};
    for (;;) {
        size_t n = 0;
        q.after_key = cursor;
        store_status sr = store_result_list(st, &q, search_one, &ctx, &n, err);
        if (sr != STORE_OK)
            return sr;
        if (ctx.rc != ARCH_OK) {
            if (err) {
                err->code = STORE_ENOMEM;
                err->sqlite_rc = 0;
                snprintf(err->message, sizeof err->message, "out of memory");
            }
            return STORE_ENOMEM;
        }
        if (n < q.limit)
            break;
        memcpy(cursor, ctx.last, sizeof cursor);
    }
    fit_candidates_sort(r->c, r->n, o->rank);
    return STORE_OK;
}

arch_status fit_refine_scene(const char *scene_text, fit_point p, char **canonical, char key[65],
                             char lineage[72], arch_error *err)
{
    arch_scene sc;
    *canonical = NULL;
    arch_status rc = codec_scene_from_text(scene_text, strlen(scene_text), &sc, err);
    if (rc != ARCH_OK)
        return rc;
    if (sc.initial.parent[0]) {
        arch_scene_fini(&sc);
        if (err) {
            arch_error_clear(err);
            err->code = ARCH_EINVAL;
            snprintf(err->field, sizeof err->field, "initial.parent");
            snprintf(err->message, sizeof err->message,
                     "the best match is a continuation run; its neighbours would need their own "
                     "parents, so it is not refined");
        }
        return ARCH_EINVAL;
    }
    sc.params.M = p.M;
    sc.params.kappa_c = p.kappa_c;
    rc = arch_scene_validate(&sc, err);
    if (rc == ARCH_OK)
        rc = codec_scene_lineage(&sc, lineage);
    if (rc == ARCH_OK)
        rc = codec_cache_key(&sc, NULL, key);
    if (rc == ARCH_OK) {
        *canonical = codec_scene_canonical(&sc);
        if (!*canonical)
            rc = ARCH_ENOMEM;
    }
    arch_scene_fini(&sc);
    return rc;
}

json_t *fit_ranking_to_json(const fit_ranking *r, const fit_profile *exp, const fit_opts *o,
                            size_t top)
{
    size_t n = top && top < r->n ? top : r->n;
    json_t *arr = json_array();
    for (size_t i = 0; arr && i < n; ++i) {
        const fit_candidate *c = &r->c[i];
        json_t *e = json_pack("{s:I,s:s,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:I,s:b}", "rank",
                              (json_int_t)(i + 1), "key", c->key, "S", c->S, "rho", c->rho, "M",
                              c->M, "kappa_c", c->kappa_c, "l_um", c->score.l_um, "ssd",
                              c->score.ssd, "rbar", c->score.rbar, "n_used",
                              (json_int_t)c->score.n_used, "refined", c->refined);
        if (!e || json_array_append_new(arr, e) != 0) {
            json_decref(arr);
            return NULL;
        }
    }
    if (!arr)
        return NULL;
    return json_pack("{s:s,s:[f,f],s:{s:I,s:f,s:f},s:{s:I,s:I,s:I,s:I,s:I,s:I,s:I,s:b},s:o}",
                     "rank", fit_rank_name(o->rank), "l_range_um", o->l_min_um, o->l_max_um,
                     "tracked", "n", (json_int_t)exp->n, "s_min_um", exp->s_um[0], "s_max_um",
                     exp->s_um[exp->n - 1], "searched", "rows", (json_int_t)r->rows,
                     "candidates", (json_int_t)r->n, "skipped_model",
                     (json_int_t)r->skipped_model, "skipped_status",
                     (json_int_t)r->skipped_status, "skipped_no_beat",
                     (json_int_t)r->skipped_beat, "skipped_no_fit", (json_int_t)r->skipped_fit,
                     "bad_rows", (json_int_t)r->bad_rows, "include_no_beat", r->include_no_beat,
                     "candidates", arr);
}

arch_status fit_ranking_csv(const fit_ranking *r, size_t top, codec_buf *out)
{
    size_t n = top && top < r->n ? top : r->n;
    codec_buf_puts(out, FIT_RANKING_CSV_HEADER);
    for (size_t i = 0; i < n; ++i) {
        const fit_candidate *c = &r->c[i];
        codec_buf_printf(out, "%zu,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%zu,%d,%s\n", i + 1,
                         c->S, c->rho, c->M, c->kappa_c, c->score.l_um, c->score.ssd,
                         c->score.rbar, c->score.n_used, c->refined, c->key);
    }
    return codec_buf_status(out);
}
