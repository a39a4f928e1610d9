/*
 * fits.c — archsimd's fits of a tracked cell (contract: openapi.yaml, "fits"; the method and
 * the CLI twin `archsim fit`: docs/fit.md; the maths: src/fit).
 *
 *   POST /v1/fits                    a tracked cell → a fit: the cache searched at once, the
 *                                    first refinement round queued as ordinary jobs
 *   GET  /v1/fits?limit=&cursor=     page of fits
 *   GET  /v1/fits/{id}               state, progress, the ranking, each refinement run
 *   POST /v1/fits/{id}:cancel        cancel the fit and its queued or running runs
 *   GET  /v1/fits/{id}/ranking.csv, /profile.svg, /waveforms.svg    the CLI's outputs
 *
 * DESIGN
 *   A fit is a planned campaign (store.h, STORE_CAMPAIGN_FIT): a campaigns row holding the
 *   request (spec: the table and every option, defaults filled in) and the fit's plan (the
 *   ranking, the points visited, the rounds so far: plan_to_json), and one campaign_runs row per
 *   refinement run, each an ordinary job (a cache hit, a shared active job or a new one). Its
 *   runs are not known in advance — each round is planned around the best match after the
 *   round before — so the daemon drives it: fit_drive() reads the fit, and when none of its
 *   runs is queued or running collects the last round (fit_round_collect), plans the next
 *   (fit_round_plan) and writes plan and runs in one store_campaign_advance transaction, or
 *   finalises the fit COMPLETE. The drive runs at the POST, after every job a worker ends
 *   (fits_job_ended, on the worker's own connection, as chains advance) and at start-up,
 *   never on a read: a fit nobody polls finishes, and a restart or kill -9 resumes it where the
 *   last transaction left it (its queued jobs are in the queue, its running ones requeued, its
 *   ranking in the plan). Two threads driving one fit plan the same round; the store accepts the
 *   first write (the revision) and the other stops. A round whose new jobs do not fit under
 *   --queue-max is not written; the next job's end tries again.
 *
 * Limits: at most FIT_OPEN_MAX fits open at once (409 beyond: the drive after each job scans
 * the open fits); stored fits are unlimited and paged like the other campaigns.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "fit_search.h"
#include "srv.h"

#define FIT_OPEN_MAX 64 /* open fits (docs/service.md "Fits") */
#define FIT_REFINE_MAX 64
#define FIT_ROUNDS_MAX 10
#define FIT_TOP_MAX 1000
#define FIT_KEY_PREFIX "archsim-fit/1\n"

/* The request, decoded: the tracked cell and the options. */
typedef struct {
    fit_profile exp;
    fit_shapes sh;
    fit_opts o;
    fit_curvature_opts co;
    size_t refine, rounds_max, top;
    double step_M, step_kappa;
    int include_no_beat;
} fit_spec;

static void spec_fini(fit_spec *f)
{
    fit_profile_fini(&f->exp);
    fit_shapes_fini(&f->sh);
}

/* ---------------------------------------------------------------------------------------------
 * The request: {"profile_csv" | "shapes_csv": text, options...}.
 * ------------------------------------------------------------------------------------------- */
static int bad(srv_reply *reply, const char *field, const char *msg)
{
    srv_reply_error(reply, SRV_E_BAD_REQUEST, field, "%s", msg);
    return -1;
}

static int get_real(json_t *root, const char *name, double lo, double hi, double *out,
                    srv_reply *reply)
{
    json_t *v = json_object_get(root, name);
    if (!v)
        return 0;
    if (!json_is_number(v) || !(json_number_value(v) >= lo && json_number_value(v) <= hi)) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, name, "%s must be a number in [%g, %g]", name,
                        lo, hi);
        return -1;
    }
    *out = json_number_value(v);
    return 0;
}

static int get_size(json_t *root, const char *name, size_t lo, size_t hi, size_t *out,
                    srv_reply *reply)
{
    json_t *v = json_object_get(root, name);
    if (!v)
        return 0;
    if (!json_is_integer(v) || json_integer_value(v) < (json_int_t)lo ||
        json_integer_value(v) > (json_int_t)hi) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, name, "%s must be an integer in [%zu, %zu]",
                        name, lo, hi);
        return -1;
    }
    *out = (size_t)json_integer_value(v);
    return 0;
}

/* Decode the request into f (zeroed, defaults set here). 0, or -1 after filling reply. */
static int spec_from_json(json_t *root, fit_spec *f, srv_reply *reply)
{
    static const char *const known[] = {"profile_csv", "shapes_csv", "refine",     "rounds",
                                        "top",         "l_min_um",   "l_max_um",   "rank",
                                        "window_um",   "ds_um",      "min_cover",  "step_M",
                                        "step_kappa_c", "include_no_beat", NULL};
    memset(f, 0, sizeof *f);
    if (!json_is_object(root))
        return bad(reply, "body", "the fit must be a JSON object");
    const char *k;
    json_t *v;
    json_object_foreach(root, k, v) {
        int ok = 0;
        for (const char *const *n = known; *n && !ok; ++n)
            ok = strcmp(k, *n) == 0;
        if (!ok) {
            char clean[64];
            srv_sanitize(clean, sizeof clean, k, strlen(k));
            srv_reply_error(reply, SRV_E_BAD_REQUEST, clean, "unknown member %s (known: "
                            "profile_csv, shapes_csv, refine, rounds, top, l_min_um, l_max_um, "
                            "rank, window_um, ds_um, min_cover, step_M, step_kappa_c, "
                            "include_no_beat)", clean);
            return -1;
        }
    }
    fit_opts_default(&f->o);
    fit_curvature_opts_default(&f->co);
    f->refine = 8;
    f->rounds_max = 3;
    f->top = 20;
    f->step_M = 100.0;
    f->step_kappa = 0.25;
    if (get_size(root, "refine", 0, FIT_REFINE_MAX, &f->refine, reply) ||
        get_size(root, "rounds", 1, FIT_ROUNDS_MAX, &f->rounds_max, reply) ||
        get_size(root, "top", 0, FIT_TOP_MAX, &f->top, reply) ||
        get_real(root, "l_min_um", 1e-3, 1e4, &f->o.l_min_um, reply) ||
        get_real(root, "l_max_um", 1e-3, 1e4, &f->o.l_max_um, reply) ||
        get_real(root, "window_um", 1e-3, 1000, &f->co.window_um, reply) ||
        get_real(root, "ds_um", 1e-3, 100, &f->co.ds_um, reply) ||
        get_real(root, "min_cover", 1e-3, 1, &f->co.min_cover, reply) ||
        get_real(root, "step_M", 1e-9, 1e9, &f->step_M, reply) ||
        get_real(root, "step_kappa_c", 1e-9, 1e9, &f->step_kappa, reply))
        return -1;
    json_t *inb = json_object_get(root, "include_no_beat");
    if (inb && !json_is_boolean(inb))
        return bad(reply, "include_no_beat", "include_no_beat must be true or false");
    f->include_no_beat = inb && json_is_true(inb);
    json_t *rank = json_object_get(root, "rank");
    if (rank && (!json_is_string(rank) || fit_rank_parse(json_string_value(rank), &f->o.rank)))
        return bad(reply, "rank", "rank must be \"ssd\" or \"rbar\"");
    arch_error err;
    arch_error_clear(&err);
    if (fit_opts_validate(&f->o, &err) != ARCH_OK)
        return bad(reply, err.field, err.message);
    json_t *prof = json_object_get(root, "profile_csv"), *shp = json_object_get(root, "shapes_csv");
    if (!prof == !shp)
        return bad(reply, "profile_csv", "give exactly one of profile_csv (" FIT_PROFILE_HEADER
                   ") and shapes_csv (" FIT_SHAPES_HEADER "), each the CSV text");
    const char *field = prof ? "profile_csv" : "shapes_csv";
    json_t *t = prof ? prof : shp;
    if (!json_is_string(t))
        return bad(reply, field, "the table must be a string holding the CSV text");
    arch_status as;
    if (prof) {
        as = fit_profile_parse_csv(json_string_value(t), json_string_length(t), &f->exp, &err);
    } else {
        as = fit_shapes_parse_csv(json_string_value(t), json_string_length(t), &f->sh, &err);
        if (as == ARCH_OK) {
            as = fit_shapes_profile(&f->sh, &f->co, &f->exp, &err);
            if (as == ARCH_EINVAL && strcmp(err.field, "frame") != 0)
                field = err.field; /* window_um, ds_um, min_cover */
        }
    }
    if (as == ARCH_ENOMEM) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory reading the table");
        return -1;
    }
    if (as != ARCH_OK) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, field, "%s: %s%s%s", field, err.message,
                        err.field[0] && !strstr(err.message, err.field) ? " (column " : "",
                        err.field[0] && !strstr(err.message, err.field) ? err.field : "");
        return -1;
    }
    return 0;
}

/* The stored spec: the table as given and every option with its value (defaults filled in), so
 * the stored text alone says what the fit is. NULL: out of memory. */
static char *spec_text(json_t *root, const fit_spec *f)
{
    int shapes = json_object_get(root, "shapes_csv") != NULL;
    json_t *o = json_pack("{s:O,s:I,s:I,s:I,s:f,s:f,s:s,s:f,s:f,s:f,s:f,s:f,s:b}",
                          shapes ? "shapes_csv" : "profile_csv",
                          json_object_get(root, shapes ? "shapes_csv" : "profile_csv"), "refine",
                          (json_int_t)f->refine, "rounds", (json_int_t)f->rounds_max, "top",
                          (json_int_t)f->top, "l_min_um", f->o.l_min_um, "l_max_um",
                          f->o.l_max_um, "rank", fit_rank_name(f->o.rank), "window_um",
                          f->co.window_um, "ds_um", f->co.ds_um, "min_cover", f->co.min_cover,
                          "step_M", f->step_M, "step_kappa_c", f->step_kappa, "include_no_beat",
                          f->include_no_beat);
    char *text = o ? json_dumps(o, JSON_COMPACT | JSON_SORT_KEYS) : NULL;
    json_decref(o);
    return text;
}

/* A stored spec back into f. 0, or -1 (it does not decode: the message on stderr). */
static int spec_from_stored(const char *text, int64_t id, fit_spec *f)
{
    json_t *root = json_loads(text ? text : "", 0, NULL);
    srv_reply r;
    memset(&r, 0, sizeof r);
    int rc = root ? spec_from_json(root, f, &r) : -1;
    if (rc != 0) {
        fprintf(stderr, "archsimd: fit %lld: its stored spec does not decode: %.200s\n",
                (long long)id, r.body ? r.body : "not JSON");
        spec_fini(f);
    }
    free(r.body);
    json_decref(root);
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * The plan: what the fit knows between rounds, stored with it.
 * ------------------------------------------------------------------------------------------- */
typedef struct {
    fit_ranking r;
    fit_visited vs;
    size_t collected;          /* runs collected into r (the first run of an open round) */
    size_t runs, cached, failed;
    size_t n_rounds;           /* rounds planned */
    double dM[FIT_ROUNDS_MAX], dk[FIT_ROUNDS_MAX];
    size_t round_runs[FIT_ROUNDS_MAX];
    size_t n_pts;              /* per campaign run: its point and round */
    fit_point pts[FIT_REFINE_MAX];
    size_t pt_round[FIT_REFINE_MAX];
    char note[400];
} fit_plan;

static void plan_fini(fit_plan *p)
{
    fit_ranking_fini(&p->r);
    fit_visited_fini(&p->vs);
}

static json_t *cand_json(const fit_candidate *c)
{
    return json_pack("[s,f,f,f,f,f,f,f,I,b,s]", c->key, c->S, c->rho, c->M, c->kappa_c,
                     c->score.l_um, c->score.ssd, c->score.rbar, (json_int_t)c->score.n_used,
                     c->refined, c->family);
}

static int cand_from_json(const json_t *a, fit_candidate *c)
{
    memset(c, 0, sizeof *c);
    const char *key = json_string_value(json_array_get(a, 0));
    const char *fam = json_string_value(json_array_get(a, 10));
    if (!json_is_array(a) || json_array_size(a) != 11 || !key || !fam || strlen(key) != 64 ||
        strlen(fam) != 64)
        return -1;
    memcpy(c->key, key, 65);
    memcpy(c->family, fam, 65);
    double *d[] = {&c->S, &c->rho, &c->M, &c->kappa_c, &c->score.l_um, &c->score.ssd,
                   &c->score.rbar};
    for (size_t i = 0; i < 7; ++i) {
        const json_t *v = json_array_get(a, i + 1);
        if (!json_is_number(v))
            return -1;
        *d[i] = json_number_value(v);
    }
    c->score.n_used = (size_t)json_integer_value(json_array_get(a, 8));
    c->refined = json_is_true(json_array_get(a, 9));
    return 0;
}

static json_t *cands_json(const fit_candidate *c, size_t n)
{
    json_t *arr = json_array();
    for (size_t i = 0; arr && i < n; ++i)
        if (json_array_append_new(arr, cand_json(&c[i])) != 0) {
            json_decref(arr);
            return NULL;
        }
    return arr;
}

static char *plan_to_text(const fit_plan *p)
{
    const fit_ranking *r = &p->r;
    json_t *rounds = json_array(), *pts = json_array();
    for (size_t i = 0; rounds && i < p->n_rounds; ++i)
        json_array_append_new(rounds, json_pack("[f,f,I]", p->dM[i], p->dk[i],
                                                (json_int_t)p->round_runs[i]));
    for (size_t i = 0; pts && i < p->n_pts; ++i)
        json_array_append_new(pts, json_pack("[f,f,I]", p->pts[i].M, p->pts[i].kappa_c,
                                             (json_int_t)p->pt_round[i]));
    json_t *o = json_pack("{s:[I,I,I,I,I,I],s:o,s:o,s:I,s:I,s:I,s:I,s:o,s:o,s:s?}", "searched",
                          (json_int_t)r->rows, (json_int_t)r->skipped_model,
                          (json_int_t)r->skipped_status, (json_int_t)r->skipped_beat,
                          (json_int_t)r->skipped_fit, (json_int_t)r->bad_rows, "candidates",
                          cands_json(r->c, r->n), "visited", cands_json(p->vs.v, p->vs.n),
                          "collected", (json_int_t)p->collected, "runs", (json_int_t)p->runs,
                          "cached", (json_int_t)p->cached, "failed", (json_int_t)p->failed,
                          "rounds", rounds, "points", pts, "stopped",
                          p->note[0] ? p->note : NULL);
    char *text = o ? json_dumps(o, JSON_COMPACT) : NULL; /* reals with 17 digits: exact */
    json_decref(o);
    return text;
}

static size_t jsize(const json_t *o, const char *name)
{
    return (size_t)json_integer_value(json_object_get(o, name));
}

static int cands_from_json(const json_t *arr, fit_candidate **out, size_t *n, size_t *cap)
{
    size_t m = json_array_size(arr);
    *out = m ? malloc(m * sizeof **out) : NULL;
    if (m && !*out)
        return -1;
    *n = *cap = m;
    for (size_t i = 0; i < m; ++i)
        if (cand_from_json(json_array_get(arr, i), &(*out)[i]) != 0)
            return -1;
    return 0;
}

/* The stored plan into p (zeroed here). 0, or -1 (p is plan_fini-able). */
static int plan_from_text(const char *text, const fit_spec *f, fit_plan *p)
{
    memset(p, 0, sizeof *p);
    fit_ranking_init(&p->r);
    p->r.include_no_beat = f->include_no_beat;
    json_t *o = json_loads(text ? text : "", 0, NULL);
    const json_t *sr = json_object_get(o, "searched"), *rounds = json_object_get(o, "rounds"),
                 *pts = json_object_get(o, "points");
    int rc = o && json_array_size(sr) == 6 && json_array_size(rounds) <= FIT_ROUNDS_MAX &&
                     json_array_size(pts) <= FIT_REFINE_MAX
                 ? 0
                 : -1;
    if (rc == 0) {
        size_t *cnt[] = {&p->r.rows, &p->r.skipped_model, &p->r.skipped_status,
                         &p->r.skipped_beat, &p->r.skipped_fit, &p->r.bad_rows};
        for (size_t i = 0; i < 6; ++i)
            *cnt[i] = (size_t)json_integer_value(json_array_get(sr, i));
        rc = cands_from_json(json_object_get(o, "candidates"), &p->r.c, &p->r.n, &p->r.cap);
    }
    if (rc == 0)
        rc = cands_from_json(json_object_get(o, "visited"), &p->vs.v, &p->vs.n, &p->vs.cap);
    if (rc == 0) {
        p->collected = jsize(o, "collected");
        p->runs = jsize(o, "runs");
        p->cached = jsize(o, "cached");
        p->failed = jsize(o, "failed");
        p->n_rounds = json_array_size(rounds);
        for (size_t i = 0; i < p->n_rounds; ++i) {
            const json_t *e = json_array_get(rounds, i);
            p->dM[i] = json_number_value(json_array_get(e, 0));
            p->dk[i] = json_number_value(json_array_get(e, 1));
            p->round_runs[i] = (size_t)json_integer_value(json_array_get(e, 2));
        }
        p->n_pts = json_array_size(pts);
        for (size_t i = 0; i < p->n_pts; ++i) {
            const json_t *e = json_array_get(pts, i);
            p->pts[i].M = json_number_value(json_array_get(e, 0));
            p->pts[i].kappa_c = json_number_value(json_array_get(e, 1));
            p->pt_round[i] = (size_t)json_integer_value(json_array_get(e, 2));
        }
        const char *note = json_string_value(json_object_get(o, "stopped"));
        snprintf(p->note, sizeof p->note, "%s", note ? note : "");
        fit_candidates_sort(p->r.c, p->r.n, f->o.rank); /* the objective (stored order kept) */
    }
    json_decref(o);
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * Driving a fit (any thread, its own store connection).
 * ------------------------------------------------------------------------------------------- */
/* Collect the round of runs [collected, n_runs) (none active) into the ranking. */
static void collect_round(store *st, const store_campaign *c, const fit_spec *f, fit_plan *p)
{
    fit_round rd;
    memset(&rd, 0, sizeof rd);
    for (size_t i = p->collected; i < c->n_runs && rd.n < FIT_ROUND_MAX; ++i)
        memcpy(rd.keys[rd.n++], c->runs[i].key, 65);
    size_t missing = 0;
    fit_round_collect(st, &rd, &f->exp, &f->o, &p->r, &missing);
    p->failed += missing;
    p->runs += c->n_runs - p->collected;
    p->collected = c->n_runs;
}

/* Plan the next round into rd (zeroed) and p, or decide the fit is done (*done). */
static void plan_round(store *st, const srv_config *cfg, const fit_spec *f, fit_plan *p,
                       fit_round *rd, int *done)
{
    memset(rd, 0, sizeof *rd);
    *done = p->r.n == 0 || p->n_rounds >= f->rounds_max || p->runs >= f->refine || p->note[0];
    if (*done)
        return;
    size_t budget = f->refine - p->runs;
    if (cfg->queue_max > 0 && budget > cfg->queue_max)
        budget = cfg->queue_max; /* a round must fit into the queue on its own */
    arch_error err;
    arch_error_clear(&err);
    if (fit_round_plan(st, &p->r, &p->vs, f->step_M, f->step_kappa, budget, rd, &err) !=
        ARCH_OK) {
        snprintf(p->note, sizeof p->note, "planning refinement: %.370s", err.message);
        fit_round_fini(rd);
        *done = 1;
        return;
    }
    p->cached += rd->cached;
    if (rd->stopped[0])
        snprintf(p->note, sizeof p->note, "%s", rd->stopped);
    if (rd->n == 0 || p->n_pts + rd->n > FIT_REFINE_MAX) {
        fit_round_fini(rd);
        *done = 1;
        return;
    }
    p->dM[p->n_rounds] = rd->dM;
    p->dk[p->n_rounds] = rd->dk;
    p->round_runs[p->n_rounds] = rd->n;
    p->n_rounds++;
    for (size_t i = 0; i < rd->n; ++i) {
        p->pts[p->n_pts] = rd->pts[i];
        p->pt_round[p->n_pts++] = p->n_rounds;
    }
}

/* One step of fit id: nothing while a run is active; else collect, plan, write. Returns 1 when
 * it wrote (call again: the round may be answered from the cache at once), else 0. */
static int drive_once(store *st, const srv_config *cfg, srv_pool *pool, int64_t id)
{
    store_campaign c;
    store_error serr;
    if (store_campaign_get_plan(st, STORE_CAMPAIGN_FIT, id, &c, &serr) != STORE_OK)
        return 0;
    int ready = !c.finalised && !c.cancel_requested && c.n_queued == 0 && c.n_running == 0;
    fit_spec f;
    fit_plan p;
    memset(&p, 0, sizeof p);
    int wrote = 0, spec_ok = 0;
    if (ready)
        spec_ok = spec_from_stored(c.spec, id, &f) == 0;
    if (ready && !spec_ok) { /* cannot go on: end it, saying why in the log */
        store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, c.revision, c.plan ? c.plan : "{}",
                               NULL, 0, STORE_JOB_SYSTEM_ERROR, 0, NULL, &serr);
        store_campaign_fini(&c);
        return 0;
    }
    if (ready && plan_from_text(c.plan, &f, &p) != 0) {
        fprintf(stderr, "archsimd: fit %lld: its stored plan does not decode\n", (long long)id);
        store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, c.revision, c.plan ? c.plan : "{}",
                               NULL, 0, STORE_JOB_SYSTEM_ERROR, 0, NULL, &serr);
        ready = 0;
    }
    if (ready) {
        if (p.collected < c.n_runs)
            collect_round(st, &c, &f, &p);
        fit_round rd;
        int done = 0;
        plan_round(st, cfg, &f, &p, &rd, &done);
        store_study_run_in in[FIT_ROUND_MAX];
        char labels[FIT_ROUND_MAX][96];
        for (size_t i = 0; !done && i < rd.n; ++i) {
            snprintf(labels[i], sizeof labels[i], "round=%zu M=%.10g kappa_c=%.10g", p.n_rounds,
                     rd.pts[i].M, rd.pts[i].kappa_c);
            in[i] = (store_study_run_in){rd.keys[i], rd.scenes[i], rd.lineages[i], labels[i]};
        }
        char *text = plan_to_text(&p);
        size_t fresh = 0;
        store_status rc = text ? store_campaign_advance(st, STORE_CAMPAIGN_FIT, id, c.revision,
                                                        text, in, done ? 0 : rd.n,
                                                        done ? (int)STORE_JOB_COMPLETE : -1,
                                                        cfg->queue_max, &fresh, &serr)
                               : STORE_ENOMEM;
        free(text);
        fit_round_fini(&rd);
        /* ECONFLICT: advanced or canceled elsewhere; EFULL: the next job's end retries */
        wrote = rc == STORE_OK && !done;
        for (size_t i = 0; rc == STORE_OK && pool && i < fresh; ++i)
            srv_pool_notify(pool);
    }
    if (spec_ok)
        spec_fini(&f);
    plan_fini(&p);
    store_campaign_fini(&c);
    return wrote;
}

static void fit_drive(store *st, const srv_config *cfg, srv_pool *pool, int64_t id)
{
    /* each pass writes one round; a round answered wholly from the cache is collected at once */
    for (size_t pass = 0; pass <= FIT_ROUNDS_MAX && drive_once(st, cfg, pool, id); ++pass) {
    }
}

static void fits_job_ended(void *user, srv_pool *pool, store *st)
{
    const srv_config *cfg = user;
    int64_t ids[FIT_OPEN_MAX];
    size_t n = 0;
    store_error err;
    if (store_campaign_open_ids(st, STORE_CAMPAIGN_FIT, 1, ids, FIT_OPEN_MAX, &n, &err) !=
        STORE_OK)
        return;
    for (size_t i = 0; i < n; ++i)
        fit_drive(st, cfg, pool, ids[i]);
}

/* ---------------------------------------------------------------------------------------------
 * Replies.
 * ------------------------------------------------------------------------------------------- */
/* The summary of a fit (lists; the head of the detail). */
static json_t *fit_summary(const store_campaign *c)
{
    char self[64], cancel[80], csv[96], prof[96], wave[96];
    snprintf(self, sizeof self, "/v1/fits/%lld", (long long)c->id);
    snprintf(cancel, sizeof cancel, "%s:cancel", self);
    snprintf(csv, sizeof csv, "%s/ranking.csv", self);
    snprintf(prof, sizeof prof, "%s/profile.svg", self);
    snprintf(wave, sizeof wave, "%s/waveforms.svg", self);
    return json_pack("{s:I,s:s,s:s,s:b,s:o,s:o,s:{s:I,s:I,s:I,s:I,s:I,s:I},"
                     "s:{s:s,s:s,s:s,s:s,s:s}}",
                     "id", (json_int_t)c->id, "key", c->key, "state",
                     store_job_state_name(c->state), "cancel_requested", c->cancel_requested,
                     "created", srv_time_json(c->created), "finished",
                     srv_time_json(c->finished), "progress", "runs_submitted",
                     (json_int_t)c->n_runs, "done", (json_int_t)c->n_complete, "failed",
                     (json_int_t)c->n_failed, "queued", (json_int_t)c->n_queued, "running",
                     (json_int_t)c->n_running, "cached", (json_int_t)c->n_cached, "links",
                     "self", self, "cancel", cancel, "ranking_csv", csv, "profile_svg", prof,
                     "waveforms_svg", wave);
}

/* The whole fit: the summary, its progress in rounds, the refinement and its runs, the
 * ranking. NULL: out of memory. */
static json_t *fit_json(const store_campaign *c, const fit_spec *f, const fit_plan *p)
{
    json_t *head = fit_summary(c);
    json_t *o = fit_ranking_to_json(&p->r, &f->exp, &f->o, f->top);
    json_t *rounds = json_array(), *jobs = json_array();
    for (size_t i = 0; rounds && i < p->n_rounds; ++i)
        json_array_append_new(rounds, json_pack("{s:I,s:f,s:f,s:I}", "round", (json_int_t)(i + 1),
                                                "step_M", p->dM[i], "step_kappa_c", p->dk[i],
                                                "runs", (json_int_t)p->round_runs[i]));
    for (size_t i = 0; jobs && i < c->n_runs; ++i) {
        json_t *e = srv_campaign_run_json(&c->runs[i]);
        if (e && i < p->n_pts) {
            json_object_set_new(e, "round", json_integer((json_int_t)p->pt_round[i]));
            json_object_set_new(e, "M", json_real(p->pts[i].M));
            json_object_set_new(e, "kappa_c", json_real(p->pts[i].kappa_c));
        }
        json_array_append_new(jobs, e);
    }
    json_t *ref = json_pack("{s:I,s:I,s:I,s:I,s:o,s:o,s:s?}", "budget", (json_int_t)f->refine,
                            "runs", (json_int_t)p->runs, "failed", (json_int_t)p->failed,
                            "cached", (json_int_t)p->cached, "rounds",
                            rounds ? rounds : json_null(), "jobs", jobs ? jobs : json_null(),
                            "stopped", p->note[0] ? p->note : NULL);
    json_t *prog = json_object_get(head, "progress");
    if (!head || !o || !ref || !prog) {
        json_decref(head);
        json_decref(o);
        json_decref(ref);
        return NULL;
    }
    json_object_set_new(prog, "round", json_integer((json_int_t)p->n_rounds));
    json_object_set_new(prog, "rounds_max", json_integer((json_int_t)f->rounds_max));
    json_object_set_new(prog, "runs", json_integer((json_int_t)p->runs));
    json_object_set_new(prog, "budget", json_integer((json_int_t)f->refine));
    json_object_set_new(head, "refinement", ref);
    json_object_update(head, o);
    json_decref(o);
    if (f->sh.n_frames)
        json_object_set_new(head, "curvature",
                            json_pack("{s:s,s:f,s:f,s:f,s:I}", "method", "tangent-angle line",
                                      "window_um", f->co.window_um, "ds_um", f->co.ds_um,
                                      "min_cover", f->co.min_cover, "frames",
                                      (json_int_t)f->sh.n_frames));
    return head;
}

/* Fit id with its spec and plan decoded. 0, or -1 after filling reply. */
static int fit_fetch(store *st, int64_t id, store_campaign *c, fit_spec *f, fit_plan *p,
                     srv_reply *reply)
{
    store_error err;
    memset(p, 0, sizeof *p);
    memset(f, 0, sizeof *f);
    store_status rc = store_campaign_get_plan(st, STORE_CAMPAIGN_FIT, id, c, &err);
    if (rc != STORE_OK) {
        srv_reply_lookup_error(reply, rc, &err, "fit", id);
        return -1;
    }
    if (spec_from_stored(c->spec, id, f) != 0 || plan_from_text(c->plan, f, p) != 0) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "fit %lld: its stored record does not "
                        "decode", (long long)id);
        spec_fini(f);
        plan_fini(p);
        store_campaign_fini(c);
        return -1;
    }
    return 0;
}

static void fetch_fini(store_campaign *c, fit_spec *f, fit_plan *p)
{
    spec_fini(f);
    plan_fini(p);
    store_campaign_fini(c);
}

/* The fit's files: ranking.csv, profile.svg, waveforms.svg (of the best match so far). */
static void fit_file(store *st, const fit_spec *f, const fit_plan *p, const char *name,
                     srv_reply *reply)
{
    codec_buf b;
    codec_buf_init(&b, NULL, NULL);
    arch_status as;
    arch_error err;
    arch_error_clear(&err);
    if (strcmp(name, "ranking.csv") == 0) {
        as = fit_ranking_csv(&p->r, f->top, &b);
    } else if (p->r.n == 0) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "name", "the fit has no candidate to draw");
        codec_buf_fini(&b);
        return;
    } else {
        as = fit_draw(st, &p->r, &f->exp, &f->sh, name, &b, &err);
        if (as == ARCH_EINVAL && err.field[0]) {
            srv_reply_stored_error(reply, p->r.c[0].key, &err);
            codec_buf_fini(&b);
            return;
        }
    }
    size_t n = b.len;
    char *text = as == ARCH_OK ? codec_buf_take(&b) : NULL;
    if (text) {
        reply->status = 200;
        reply->body = text;
        reply->len = n;
        reply->content_type = name[strlen(name) - 1] == 'v' ? "text/csv; charset=utf-8"
                                                            : "image/svg+xml";
    } else {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "could not make %s", name);
    }
    codec_buf_fini(&b);
}

/* ---------------------------------------------------------------------------------------------
 * Endpoints.
 * ------------------------------------------------------------------------------------------- */
/* A key of its own for every POST (a fit is a search of the cache as it is now; its runs are
 * deduplicated jobs, so a repeated fit costs no repeated run). */
static void fit_key(const char *spec, char key[65])
{
    static atomic_ullong seq;
    char head[128];
    snprintf(head, sizeof head, FIT_KEY_PREFIX "%d\n%lld.%llu\n", arch_model_version(),
             (long long)store_now_ms(), (unsigned long long)atomic_fetch_add(&seq, 1));
    codec_sha256_hex(head, spec, key);
}

static void fit_submit(const srv_request *req, srv_reply *reply)
{
    srv_ctx *ctx = req->ctx;
    json_t *root = srv_campaign_body(req, "fit", reply);
    if (!root)
        return;
    fit_spec f;
    fit_plan p;
    memset(&p, 0, sizeof p);
    fit_ranking_init(&p.r);
    store_campaign c;
    memset(&c, 0, sizeof c);
    char *spec = NULL, *plan = NULL;
    store *st = NULL;
    if (spec_from_json(root, &f, reply) != 0)
        goto done;
    if (!(spec = spec_text(root, &f))) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        goto done;
    }
    st = srv_dbpool_borrow(ctx->db);
    store_error serr;
    int64_t open[FIT_OPEN_MAX];
    size_t n_open = 0;
    if (store_campaign_open_ids(st, STORE_CAMPAIGN_FIT, 0, open, FIT_OPEN_MAX, &n_open, &serr) !=
        STORE_OK) {
        srv_reply_store_error(reply, &serr);
        goto done;
    }
    if (n_open >= FIT_OPEN_MAX) {
        srv_reply_error(reply, SRV_E_CONFLICT, NULL,
                        "%d fits are open, the limit; wait for one to end or cancel one "
                        "(POST /v1/fits/{id}:cancel)", FIT_OPEN_MAX);
        goto done;
    }
    p.r.include_no_beat = f.include_no_beat;
    if (fit_search_store(st, &f.exp, &f.o, &p.r, &serr) != STORE_OK) {
        srv_reply_store_error(reply, &serr);
        goto done;
    }
    char key[65];
    fit_key(spec, key);
    if (!(plan = plan_to_text(&p))) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        goto done;
    }
    if (store_campaign_create(st, STORE_CAMPAIGN_FIT, key, spec, plan, &c, &serr) != STORE_OK) {
        srv_reply_store_error(reply, &serr);
        goto done;
    }
    int64_t id = c.id;
    store_campaign_fini(&c);
    fit_drive(st, ctx->cfg, ctx->pool, id); /* the first round, and any the cache answers */
    plan_fini(&p);
    spec_fini(&f);
    if (fit_fetch(st, id, &c, &f, &p, reply) == 0) {
        srv_reply_obj(reply, c.state == STORE_JOB_COMPLETE ? 200 : 202, fit_json(&c, &f, &p));
        fetch_fini(&c, &f, &p);
    }
    memset(&f, 0, sizeof f);
    memset(&p, 0, sizeof p);
done:
    if (st)
        srv_dbpool_return(ctx->db, st);
    json_decref(root);
    free(spec);
    free(plan);
    spec_fini(&f);
    plan_fini(&p);
}

static void fit_get(const srv_request *req, srv_reply *reply, int64_t id, const char *file)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_campaign c;
    fit_spec f;
    fit_plan p;
    if (fit_fetch(st, id, &c, &f, &p, reply) == 0) {
        if (file)
            fit_file(st, &f, &p, file, reply);
        else
            srv_reply_obj(reply, 200, fit_json(&c, &f, &p));
        fetch_fini(&c, &f, &p);
    }
    srv_dbpool_return(req->ctx->db, st);
}

static int append_fit(void *user, const store_campaign *c)
{
    return json_array_append_new(user, fit_summary(c)) != 0;
}

static store_status list_fits(store *st, int64_t after, size_t limit, json_t *arr, size_t *n,
                              store_error *err)
{
    return store_campaign_list(st, STORE_CAMPAIGN_FIT, after, limit, append_fit, arr, n, err);
}

static void fit_cancel(const srv_request *req, srv_reply *reply, int64_t id)
{
    srv_campaign_cancel(req, reply, STORE_CAMPAIGN_FIT, id, fit_summary);
}

/* ---------------------------------------------------------------------------------------------
 * The kind (routed by kinds.c).
 * ------------------------------------------------------------------------------------------- */
static const char *const fit_files[] = {"ranking.csv", "profile.svg", "waveforms.svg", NULL};

const srv_campaign_kind srv_kind_fits = {
    .name = "fits",
    .what = "fit",
    .files = fit_files,
    .submit = fit_submit,
    .list = list_fits,
    .get = fit_get,
    .cancel = fit_cancel,
    .job_ended = fits_job_ended,
};
