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
#include "render.h"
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
    if (arch_status_named(row->status) != ARCH_OK) {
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
        return arch_error_set(err, ARCH_EINVAL, "initial.parent",
                              "the best match is a continuation run; its neighbours would need "
                              "their own parents, so it is not refined");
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

void fit_visited_fini(fit_visited *vs)
{
    if (!vs)
        return;
    free(vs->v);
    memset(vs, 0, sizeof *vs);
}

static int visited_add(fit_visited *vs, const fit_candidate *c)
{
    if (vs->n == vs->cap) {
        size_t cap = vs->cap ? 2 * vs->cap : 64;
        fit_candidate *v = realloc(vs->v, cap * sizeof *v);
        if (!v)
            return -1;
        vs->v = v;
        vs->cap = cap;
    }
    vs->v[vs->n++] = *c;
    return 0;
}

void fit_round_fini(fit_round *rd)
{
    if (!rd)
        return;
    for (size_t i = 0; i < FIT_ROUND_MAX; ++i)
        free(rd->scenes[i]);
    memset(rd, 0, sizeof *rd);
}

/* A store failure as the fit reports it. */
static arch_status store_fail(arch_error *err, const store_error *se)
{
    return arch_error_set(err, se->code == STORE_ENOMEM ? ARCH_ENOMEM : ARCH_EINTERNAL, NULL,
                          "database: %s", se->message);
}

arch_status fit_round_plan(store *st, const fit_ranking *r, fit_visited *vs, double step_M,
                           double step_kappa, size_t budget, fit_round *rd, arch_error *err)
{
    memset(rd, 0, sizeof *rd);
    if (r->n == 0) {
        snprintf(rd->stopped, sizeof rd->stopped, "no candidate to refine around");
        return ARCH_OK;
    }
    /* the step sizes see the ranking and every point visited so far */
    fit_visited all = {0};
    for (size_t i = 0; i < r->n; ++i)
        if (visited_add(&all, &r->c[i]) != 0)
            goto nomem;
    for (size_t i = 0; i < vs->n; ++i)
        if (visited_add(&all, &vs->v[i]) != 0)
            goto nomem;
    fit_point pts[8];
    size_t np = 0;
    fit_plan_neighbours(all.v, all.n, 0, step_M, step_kappa, pts, &np, &rd->dM, &rd->dk);
    fit_visited_fini(&all);
    store_result best;
    store_error se;
    if (store_result_get(st, r->c[0].key, 0, &best, &se) != STORE_OK)
        return store_fail(err, &se);
    arch_status rc = ARCH_OK;
    for (size_t i = 0; rc == ARCH_OK && i < np && rd->n < budget; ++i) {
        arch_error e;
        arch_error_clear(&e);
        arch_status as = fit_refine_scene(best.scene, pts[i], &rd->scenes[rd->n], rd->keys[rd->n],
                                          rd->lineages[rd->n], &e);
        if (as == ARCH_ENOMEM) {
            rc = ARCH_ENOMEM;
            break;
        }
        if (as != ARCH_OK) {
            if (strcmp(e.field, "initial.parent") == 0) {
                snprintf(rd->stopped, sizeof rd->stopped, "%.390s", e.message);
                break;
            }
            rd->out_of_range++; /* that side of the grid ends at the field's range */
            continue;
        }
        fit_candidate mark = r->c[0];
        mark.M = pts[i].M;
        mark.kappa_c = pts[i].kappa_c;
        if (visited_add(vs, &mark) != 0) {
            rc = ARCH_ENOMEM;
            break;
        }
        store_result have;
        store_status gs = store_result_get(st, rd->keys[rd->n], 0, &have, &se);
        int stored_ok = gs == STORE_OK && arch_status_named(have.status) == ARCH_OK;
        if (gs == STORE_OK)
            store_result_fini(&have);
        else if (gs != STORE_ENOTFOUND)
            rc = store_fail(err, &se);
        if (stored_ok) { /* under another family's rows, or stored but not a candidate */
            rd->cached++;
            free(rd->scenes[rd->n]);
            rd->scenes[rd->n] = NULL;
            continue;
        }
        rd->pts[rd->n] = pts[i];
        rd->n++;
    }
    store_result_fini(&best);
    return rc;
nomem:
    fit_visited_fini(&all);
    return ARCH_ENOMEM;
}

arch_status fit_round_collect(store *st, const fit_round *rd, const fit_profile *exp,
                              const fit_opts *o, fit_ranking *r, size_t *n_missing)
{
    size_t missing = 0;
    arch_status rc = ARCH_OK;
    for (size_t i = 0; rc == ARCH_OK && i < rd->n; ++i) {
        store_result row;
        store_error se;
        if (store_result_get(st, rd->keys[i], 0, &row, &se) != STORE_OK) {
            missing++;
            continue;
        }
        rc = fit_ranking_add_row(r, &row, exp, o);
        size_t at = fit_ranking_find(r, rd->keys[i]);
        if (at < r->n)
            r->c[at].refined = 1;
        store_result_fini(&row);
    }
    fit_candidates_sort(r->c, r->n, o->rank);
    if (n_missing)
        *n_missing = missing;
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

arch_status fit_draw(store *st, const fit_ranking *r, const fit_profile *exp,
                     const fit_shapes *sh, const char *name, codec_buf *out, arch_error *err)
{
    int profile = strcmp(name, "profile.svg") == 0;
    if ((!profile && strcmp(name, "waveforms.svg") != 0) || r->n == 0)
        return arch_error_set(err, ARCH_EINVAL, NULL, "%s",
                              r->n ? "no such picture" : "no candidate to draw");
    const fit_candidate *c = &r->c[0];
    store_result row;
    store_error se;
    if (store_result_get(st, c->key, 1, &row, &se) != STORE_OK)
        return store_fail(err, &se);
    arch_scene sc;
    arch_result res;
    arch_status rc = store_result_decode(&row, &sc, &res, err);
    store_result_fini(&row);
    if (rc != ARCH_OK)
        return rc;
    size_t n = res.metrics.n_curvature;
    double *sL = malloc((n ? n : 1) * sizeof *sL);
    for (size_t j = 0; sL && j < n; ++j)
        sL[j] = (double)j / (double)(n - 1);
    char label[200];
    snprintf(label, sizeof label, "simulation S %g, rho %g, M %g, kappa_c %g, l %.1f um, R %.3f",
             c->S, c->rho, c->M, c->kappa_c, c->score.l_um, c->score.rbar);
    if (!sL) {
        rc = ARCH_ENOMEM;
    } else if (profile) {
        render_fit_profiles fp = {.s_um = exp->s_um, .kappa_per_um = exp->kappa_per_um,
                                  .n = exp->n, .sim_s_L = sL,
                                  .sim_kappa_per_L = res.metrics.mean_abs_curvature, .n_sim = n,
                                  .l_um = c->score.l_um, .label = label};
        rc = render_svg_fit_profile(&fp, out, err);
    } else {
        render_fit_waveforms fw = {.sim = &res.samples, .sim_metrics = &res.metrics,
                                   .l_um = c->score.l_um, .n_frames = sh ? sh->n_frames : 0,
                                   .start = sh ? sh->start : NULL, .x_um = sh ? sh->x_um : NULL,
                                   .y_um = sh ? sh->y_um : NULL};
        rc = render_svg_fit_waveforms(&fw, out, err);
    }
    free(sL);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    return rc;
}
