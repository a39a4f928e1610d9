/*
 * fits.c — archsimd's fits of a tracked cell (contract: openapi.yaml, "fits"; the method and
 * the CLI twin `archsim fit`: docs/fit.md; the maths: src/fit).
 *
 *   POST /v1/fits                    a tracked cell → a fit: the cache searched at once, the
 *                                    first refinement round queued as ordinary jobs
 *   GET  /v1/fits                    the fits this daemon holds (newest last)
 *   GET  /v1/fits/{id}               state, progress, the ranking (and each refinement job)
 *   GET  /v1/fits/{id}/ranking.csv, /profile.svg, /waveforms.svg    the CLI's outputs
 *
 * DESIGN
 *   A fit is a small campaign: a search of the cache, then rounds of refinement runs around
 *   the best match, each round waiting for its runs before the next is planned. Its runs are
 *   ordinary jobs (store_job_submit: a cache hit, a shared active job or a new one), so the
 *   workers, the queue bound, cancel and the cache behave for them as for any job. The fit
 *   itself is kept in the daemon's memory, not in the database (a restart forgets the fit, not
 *   its runs: the same POST after a restart finds them in the cache and queues nothing new);
 *   at most SRV_FITS_MAX are kept, the oldest finished one dropped first. A fit advances when
 *   it is read (POST and every GET): when all of its round's jobs have ended the round is
 *   collected (fit_round_collect) and the next one planned and submitted. A round whose jobs
 *   do not fit into the queue keeps the rest and submits them at a later GET.
 *
 * Locks. fits.mu guards the list and every fit in it; it is taken after a store connection is
 * borrowed (never the other way round, so a thread holding fits.mu never waits for a
 * connection another thread holds while waiting for fits.mu), and is held while the fit reads
 * the database through that connection. It is never held while taking srv_pool.mu: job
 * notifications are sent after it is released.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "fit_search.h"
#include "srv.h"

#define SRV_FITS_MAX 64
#define FIT_REFINE_MAX 64
#define FIT_ROUNDS_MAX 10
#define FIT_TOP_MAX 1000

typedef struct {
    int64_t id;
    int complete;
    int64_t created, finished;
    fit_profile exp;
    fit_shapes sh;
    fit_opts o;
    fit_curvature_opts co;
    size_t refine, rounds_max, top;
    double step_M, step_kappa;
    fit_ranking r;
    fit_visited vs;
    fit_round rd;               /* the round in progress (rd.n == 0: none) */
    int64_t jobs[FIT_ROUND_MAX]; /* its jobs, 0 = not submitted yet (queue full) or cached */
    int submitted[FIT_ROUND_MAX];
    size_t runs, rounds, cached, failed;
    double dM[FIT_ROUNDS_MAX], dk[FIT_ROUNDS_MAX];
    size_t round_runs[FIT_ROUNDS_MAX];
    char note[400];
} srv_fit;

struct srv_fits {
    pthread_mutex_t mu;
    srv_fit *f[SRV_FITS_MAX]; /* ascending id */
    size_t n;
    int64_t next_id;
};

int srv_fits_create(srv_fits **out)
{
    srv_fits *fs = calloc(1, sizeof *fs);
    if (!fs || pthread_mutex_init(&fs->mu, NULL) != 0) {
        free(fs);
        return -1;
    }
    fs->next_id = 1;
    *out = fs;
    return 0;
}

static void fit_free(srv_fit *f)
{
    if (!f)
        return;
    fit_profile_fini(&f->exp);
    fit_shapes_fini(&f->sh);
    fit_ranking_fini(&f->r);
    fit_visited_fini(&f->vs);
    fit_round_fini(&f->rd);
    free(f);
}

void srv_fits_destroy(srv_fits *fs)
{
    if (!fs)
        return;
    for (size_t i = 0; i < fs->n; ++i)
        fit_free(fs->f[i]);
    pthread_mutex_destroy(&fs->mu);
    free(fs);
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
static int fit_from_json(json_t *root, srv_fit *f, srv_reply *reply)
{
    static const char *const known[] = {"profile_csv", "shapes_csv", "refine",     "rounds",
                                        "top",         "l_min_um",   "l_max_um",   "rank",
                                        "window_um",   "ds_um",      "min_cover",  "step_M",
                                        "step_kappa_c", "include_no_beat", NULL};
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
    f->r.include_no_beat = inb && json_is_true(inb);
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

/* ---------------------------------------------------------------------------------------------
 * Advancing a fit (fits.mu held, st borrowed). Returns the number of new jobs queued.
 * ------------------------------------------------------------------------------------------- */
static size_t submit_pending(srv_fit *f, store *st, const srv_config *cfg)
{
    size_t fresh = 0;
    for (size_t i = 0; i < f->rd.n; ++i) {
        if (f->submitted[i])
            continue;
        store_submit_outcome oc;
        store_job job;
        memset(&job, 0, sizeof job);
        store_error err;
        store_status rc = store_job_submit(st, f->rd.keys[i], f->rd.scenes[i], f->rd.lineages[i],
                                           cfg->queue_max, &oc, &job, &err);
        if (rc == STORE_EFULL || rc == STORE_EBUSY)
            break; /* tried again at the next read */
        f->submitted[i] = 1;
        if (rc != STORE_OK) {
            f->failed++;
            continue;
        }
        if (oc == STORE_SUBMIT_CACHED)
            continue;
        f->jobs[i] = job.id;
        fresh += oc == STORE_SUBMIT_CREATED;
        store_job_fini(&job);
    }
    return fresh;
}

/* 1 when every run of the round has been submitted and ended. */
static int round_done(srv_fit *f, store *st)
{
    for (size_t i = 0; i < f->rd.n; ++i) {
        if (!f->submitted[i])
            return 0;
        if (!f->jobs[i])
            continue;
        store_job job;
        store_error err;
        if (store_job_get(st, f->jobs[i], &job, &err) != STORE_OK)
            continue; /* gone: counted as ended */
        int end = store_job_state_is_terminal(job.state);
        store_job_fini(&job);
        if (!end)
            return 0;
    }
    return 1;
}

static size_t fit_advance(srv_fit *f, store *st, const srv_config *cfg)
{
    size_t fresh = 0;
    while (!f->complete) {
        if (f->rd.n > 0) {
            fresh += submit_pending(f, st, cfg);
            if (!round_done(f, st))
                return fresh;
            size_t missing = 0;
            fit_round_collect(st, &f->rd, &f->exp, &f->o, &f->r, &missing);
            f->failed += missing;
            f->runs += f->rd.n;
            f->round_runs[f->rounds] = f->rd.n;
            f->rounds++;
            fit_round_fini(&f->rd);
            memset(f->jobs, 0, sizeof f->jobs);
            memset(f->submitted, 0, sizeof f->submitted);
        }
        if (f->r.n == 0 || f->rounds >= f->rounds_max || f->runs >= f->refine || f->note[0]) {
            f->complete = 1;
            f->finished = store_now_ms();
            break;
        }
        arch_error err;
        arch_error_clear(&err);
        if (fit_round_plan(st, &f->r, &f->vs, f->step_M, f->step_kappa, f->refine - f->runs,
                           &f->rd, &err) != ARCH_OK) {
            snprintf(f->note, sizeof f->note, "planning refinement: %.370s", err.message);
            fit_round_fini(&f->rd);
            continue;
        }
        f->dM[f->rounds] = f->rd.dM;
        f->dk[f->rounds] = f->rd.dk;
        f->cached += f->rd.cached;
        if (f->rd.stopped[0])
            snprintf(f->note, sizeof f->note, "%s", f->rd.stopped);
        if (f->rd.n == 0) { /* nothing new around the best: done */
            fit_round_fini(&f->rd);
            f->complete = 1;
            f->finished = store_now_ms();
        }
    }
    return fresh;
}

/* ---------------------------------------------------------------------------------------------
 * Replies (fits.mu held).
 * ------------------------------------------------------------------------------------------- */
static json_t *fit_json(const srv_fit *f, store *st)
{
    json_t *o = fit_ranking_to_json(&f->r, &f->exp, &f->o, f->top);
    json_t *rounds = json_array(), *jobs = json_array();
    for (size_t i = 0; rounds && i < f->rounds; ++i)
        json_array_append_new(rounds, json_pack("{s:I,s:f,s:f,s:I}", "round", (json_int_t)(i + 1),
                                                "step_M", f->dM[i], "step_kappa_c", f->dk[i],
                                                "runs", (json_int_t)f->round_runs[i]));
    for (size_t i = 0; jobs && i < f->rd.n; ++i) {
        const char *state = f->submitted[i] ? "COMPLETE" : "WAITING";
        store_job job;
        store_error err;
        int have = f->jobs[i] && store_job_get(st, f->jobs[i], &job, &err) == STORE_OK;
        if (have)
            state = store_job_state_name(job.state);
        json_array_append_new(jobs, json_pack("{s:s,s:f,s:f,s:o,s:s}", "key", f->rd.keys[i], "M",
                                              f->rd.pts[i].M, "kappa_c", f->rd.pts[i].kappa_c,
                                              "job", f->jobs[i] ? json_integer(f->jobs[i])
                                                                : json_null(),
                                              "state", state));
        if (have)
            store_job_fini(&job);
    }
    char self[64];
    snprintf(self, sizeof self, "/v1/fits/%lld", (long long)f->id);
    json_t *head = json_pack(
        "{s:I,s:s,s:o,s:o,s:{s:I,s:I,s:I,s:I},s:{s:I,s:I,s:I,s:I,s:o,s:o,s:s?},s:{s:s,s:s,s:s,s:s}}",
        "id", (json_int_t)f->id, "state", f->complete ? "COMPLETE" : "RUNNING", "created",
        srv_time_json(f->created), "finished", srv_time_json(f->finished), "progress", "round",
        (json_int_t)(f->rounds + (f->rd.n > 0)), "rounds_max", (json_int_t)f->rounds_max, "runs",
        (json_int_t)f->runs, "budget", (json_int_t)f->refine, "refinement", "budget",
        (json_int_t)f->refine, "runs", (json_int_t)f->runs, "failed", (json_int_t)f->failed,
        "cached", (json_int_t)f->cached, "rounds", rounds ? rounds : json_null(), "jobs",
        jobs ? jobs : json_null(), "stopped", f->note[0] ? f->note : NULL, "links", "self", self,
        "ranking_csv", "ranking.csv", "profile_svg", "profile.svg", "waveforms_svg",
        "waveforms.svg");
    if (!o || !head) {
        json_decref(o);
        json_decref(head);
        return NULL;
    }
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

/* The fit's files: ranking.csv, profile.svg, waveforms.svg (of the best match so far). 0, 1
 * after filling reply with an answer of its own, or -1 (could not draw). */
static int fit_file(const srv_fit *f, store *st, const char *name, codec_buf *b, srv_reply *reply)
{
    if (strcmp(name, "ranking.csv") == 0)
        return fit_ranking_csv(&f->r, f->top, b) == ARCH_OK ? 0 : -1;
    if (f->r.n == 0) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "name", "the fit has no candidate to draw");
        return 1;
    }
    arch_error err;
    arch_error_clear(&err);
    arch_status as = fit_draw(st, &f->r, &f->exp, &f->sh, name, b, &err);
    if (as == ARCH_EINVAL && err.field[0]) {
        srv_reply_stored_error(reply, f->r.c[0].key, &err);
        return 1;
    }
    return as == ARCH_OK ? 0 : -1;
}

/* ---------------------------------------------------------------------------------------------
 * Endpoints.
 * ------------------------------------------------------------------------------------------- */
static srv_fit *find(srv_fits *fs, int64_t id)
{
    for (size_t i = 0; i < fs->n; ++i)
        if (fs->f[i]->id == id)
            return fs->f[i];
    return NULL;
}

static void notify(srv_ctx *ctx, size_t fresh)
{
    for (size_t i = 0; i < fresh; ++i)
        srv_pool_notify(ctx->pool);
}

static void fit_submit(const srv_request *req, srv_reply *reply)
{
    srv_ctx *ctx = req->ctx;
    json_t *root = srv_campaign_body(req, "fit", reply);
    if (!root)
        return;
    srv_fit *f = calloc(1, sizeof *f);
    if (!f) {
        json_decref(root);
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    int rc = fit_from_json(root, f, reply);
    json_decref(root);
    if (rc != 0) {
        fit_free(f);
        return;
    }
    store *st = srv_dbpool_borrow(ctx->db);
    store_error serr;
    if (fit_search_store(st, &f->exp, &f->o, &f->r, &serr) != STORE_OK) {
        srv_dbpool_return(ctx->db, st);
        srv_reply_store_error(reply, &serr);
        fit_free(f);
        return;
    }
    srv_fits *fs = ctx->fits;
    pthread_mutex_lock(&fs->mu);
    if (fs->n == SRV_FITS_MAX) { /* drop the oldest finished fit */
        size_t k = 0;
        while (k < fs->n && !fs->f[k]->complete)
            ++k;
        if (k == fs->n) {
            pthread_mutex_unlock(&fs->mu);
            srv_dbpool_return(ctx->db, st);
            fit_free(f);
            srv_reply_error(reply, SRV_E_UNAVAILABLE, NULL,
                            "%d fits are running; wait for one to complete", SRV_FITS_MAX);
            reply->retry_after = 5;
            return;
        }
        fit_free(fs->f[k]);
        memmove(fs->f + k, fs->f + k + 1, (fs->n - k - 1) * sizeof *fs->f);
        fs->n--;
    }
    f->id = fs->next_id++;
    f->created = store_now_ms();
    fs->f[fs->n++] = f;
    size_t fresh = fit_advance(f, st, ctx->cfg);
    srv_reply_obj(reply, 202, fit_json(f, st));
    pthread_mutex_unlock(&fs->mu);
    srv_dbpool_return(ctx->db, st);
    notify(ctx, fresh);
}

static void fit_list(const srv_request *req, srv_reply *reply)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    srv_fits *fs = req->ctx->fits;
    json_t *arr = json_array();
    pthread_mutex_lock(&fs->mu);
    for (size_t i = 0; arr && i < fs->n; ++i) {
        const srv_fit *f = fs->f[i];
        json_t *e = json_pack("{s:I,s:s,s:o,s:I,s:I}", "id", (json_int_t)f->id, "state",
                              f->complete ? "COMPLETE" : "RUNNING", "created",
                              srv_time_json(f->created), "candidates", (json_int_t)f->r.n,
                              "runs", (json_int_t)f->runs);
        if (!e || json_array_append_new(arr, e) != 0) {
            json_decref(arr);
            arr = NULL;
        }
    }
    pthread_mutex_unlock(&fs->mu);
    srv_reply_obj(reply, 200, arr ? json_pack("{s:o}", "fits", arr) : NULL);
}

void srv_api_fits(const srv_request *req, srv_reply *reply)
{
    if (!srv_method_ok(req, SRV_M_GET | SRV_M_POST, reply))
        return;
    if (req->method[0] == 'P')
        fit_submit(req, reply);
    else
        fit_list(req, reply);
}

void srv_api_fit(const srv_request *req, srv_reply *reply, const char *rest)
{
    static const char *const files[] = {"ranking.csv", "profile.svg", "waveforms.svg", NULL};
    size_t id_len = strcspn(rest, "/");
    const char *tail = rest + id_len, *file = NULL;
    if (tail[0] == '/')
        for (const char *const *n = files; *n; ++n)
            if (strcmp(tail + 1, *n) == 0)
                file = *n;
    if (tail[0] && !file) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "path", "no such resource");
        return;
    }
    int64_t id;
    if (!srv_parse_id(rest, id_len, &id)) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "id", "fit id must be a positive integer");
        return;
    }
    if (!srv_method_ok(req, SRV_M_GET, reply))
        return;
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    srv_ctx *ctx = req->ctx;
    store *st = srv_dbpool_borrow(ctx->db);
    srv_fits *fs = ctx->fits;
    pthread_mutex_lock(&fs->mu);
    srv_fit *f = find(fs, id);
    size_t fresh = 0;
    if (!f) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "id",
                        "no fit %lld (fits live in the daemon's memory: a restart forgets them)",
                        (long long)id);
    } else if (!file) {
        fresh = fit_advance(f, st, ctx->cfg);
        srv_reply_obj(reply, 200, fit_json(f, st));
    } else {
        codec_buf b;
        codec_buf_init(&b, NULL, NULL);
        int fr = fit_file(f, st, file, &b, reply);
        if (fr == 0) {
            size_t n = b.len;
            char *text = codec_buf_take(&b);
            if (text) {
                reply->status = 200;
                reply->body = text;
                reply->len = n;
                reply->content_type = file[strlen(file) - 1] == 'v' ? "text/csv; charset=utf-8"
                                                                    : "image/svg+xml";
            } else {
                srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
            }
        } else if (fr < 0) {
            srv_reply_error(reply, SRV_E_INTERNAL, NULL, "could not draw %s", file);
        }
        codec_buf_fini(&b);
    }
    pthread_mutex_unlock(&fs->mu);
    srv_dbpool_return(ctx->db, st);
    notify(ctx, fresh);
}
