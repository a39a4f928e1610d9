/*
 * api.c — archsimd's /v1 endpoints (contract: openapi.yaml at the top of the repository).
 *
 * parse → validate → enqueue / look up → encode. Every handler answers through an srv_reply;
 * bad input is always a 4xx naming the field (a JSON path for scene fields, the parameter or
 * header name otherwise), never a 500. A 500 means the database failed.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <microhttpd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>

#include "arch.h"
#include "codec.h"
#include "srv.h"
#include "store_codec.h"

#ifndef ARCHSIM_BUILD
#define ARCHSIM_BUILD "unknown"
#endif

/* ---------------------------------------------------------------------------------------------
 * Small helpers.
 * ------------------------------------------------------------------------------------------- */
static json_t *str_or_null(const char *s)
{
    return s ? json_string(s) : json_null();
}

static int key_valid(const char *s, size_t len)
{
    if (len != 64)
        return 0;
    for (size_t i = 0; i < 64; ++i) {
        char c = s[i];
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f')))
            return 0;
    }
    return 1;
}

static json_t *job_to_json(const store_job *j)
{
    char self[64], result[96];
    snprintf(self, sizeof self, "/v1/jobs/%lld", (long long)j->id);
    snprintf(result, sizeof result, "/v1/results/%s", j->key);
    int has_result = j->state == STORE_JOB_COMPLETE || j->state == STORE_JOB_NUMERICAL_ERROR;
    json_t *err = j->error_code ? json_pack("{s:s,s:o,s:o}", "code", j->error_code, "message",
                                            str_or_null(j->error_message), "field",
                                            str_or_null(j->error_field))
                                : json_null();
    json_t *links = json_pack("{s:s}", "self", self);
    if (links && has_result)
        json_object_set_new(links, "result", json_string(result));
    return json_pack("{s:I,s:s,s:s,s:o,s:b,s:i,s:o,s:o,s:o,s:o,s:o}", "id", (json_int_t)j->id,
                     "key", j->key, "state", store_job_state_name(j->state), "progress",
                     srv_stored_json(j->progress), "cancel_requested", j->cancel_requested, "attempts",
                     j->attempts, "created", srv_time_json(j->created), "started",
                     srv_time_json(j->started), "finished", srv_time_json(j->finished), "error", err,
                     "links", links);
}

/* ---------------------------------------------------------------------------------------------
 * Endpoints.
 * ------------------------------------------------------------------------------------------- */

static void api_health(const srv_request *req, srv_reply *reply)
{
    srv_ctx *ctx = req->ctx;
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(ctx->db);
    size_t queued = 0;
    store_error err;
    store_status rc = store_queue_length(st, &queued, &err);
    srv_dbpool_return(ctx->db, st);
    if (rc != STORE_OK) {
        srv_reply_error(reply, SRV_E_UNAVAILABLE, NULL, "database unavailable: %s", err.message);
        return;
    }
    int stopping = atomic_load(&ctx->stopping);
    srv_reply_obj(reply, stopping ? 503 : 200,
              json_pack("{s:s,s:I,s:I,s:I,s:I}", "status", stopping ? "stopping" : "ok", "workers",
                        (json_int_t)srv_pool_size(ctx->pool), "busy",
                        (json_int_t)srv_pool_busy(ctx->pool), "queue_length", (json_int_t)queued,
                        "queue_max", (json_int_t)ctx->cfg->queue_max));
}

static void api_version(const srv_request *req, srv_reply *reply)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    srv_reply_obj(reply, 200,
              json_pack("{s:s,s:i,s:s,s:i,s:s}", "version", arch_version(), "model_version",
                        arch_model_version(), "build", ARCHSIM_BUILD, "schema_version",
                        STORE_SCHEMA_VERSION, "api", "v1"));
}

/* The scene's field table (codec_fields_json): what the dashboard's form is made from. */
static void api_fields(const srv_request *req, srv_reply *reply)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    json_t *o = codec_fields_json();
    if (!o) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    srv_reply_obj(reply, 200, o);
}

static void api_metrics(const srv_request *req, srv_reply *reply)
{
    srv_ctx *ctx = req->ctx;
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(ctx->db);
    store_stats stats;
    store_error err;
    store_status rc = store_get_stats(st, &stats, &err);
    srv_dbpool_return(ctx->db, st);
    if (rc != STORE_OK) {
        srv_reply_store_error(reply, &err);
        return;
    }
    char *text = srv_metrics_render(ctx->metrics, &stats, srv_pool_size(ctx->pool),
                                    srv_pool_busy(ctx->pool));
    if (!text) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    reply->status = 200;
    reply->body = text;
    reply->len = strlen(text);
    reply->content_type = "text/plain; version=0.0.4; charset=utf-8";
}

static void api_submit(const srv_request *req, srv_reply *reply)
{
    srv_ctx *ctx = req->ctx;
    if (srv_submit_check(req, "scene", reply) != 0)
        return;
    arch_scene sc;
    arch_error aerr;
    arch_error_clear(&aerr);
    arch_status ac = codec_scene_from_text(req->body, req->body_len, &sc, &aerr);
    if (ac != ARCH_OK) {
        if (ac == ARCH_ENOMEM)
            srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory decoding the scene");
        else
            srv_reply_error(reply, SRV_E_BAD_REQUEST, aerr.field[0] ? aerr.field : "body", "%s",
                            aerr.message[0] ? aerr.message : "invalid scene");
        return;
    }
    if (srv_scene_check_limits(&sc, ctx->cfg, "", reply) != 0) {
        arch_scene_fini(&sc);
        return;
    }
    char key[65], lineage[72]; /* the lineage column: what the key was made from (docs/cache.md) */
    char *canonical = codec_scene_canonical(&sc);
    ac = canonical ? codec_cache_key(&sc, NULL, key) : ARCH_ENOMEM;
    if (ac == ARCH_OK)
        ac = codec_scene_lineage(&sc, lineage);
    arch_scene_fini(&sc);
    if (ac != ARCH_OK) {
        free(canonical);
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "could not make the cache key");
        return;
    }
    store *st = srv_dbpool_borrow(ctx->db);
    store_submit_outcome outcome = STORE_SUBMIT_CREATED;
    store_job job;
    memset(&job, 0, sizeof job);
    store_error err;
    store_status rc =
        store_job_submit(st, key, canonical, lineage, ctx->cfg->queue_max, &outcome, &job, &err);
    srv_dbpool_return(ctx->db, st);
    free(canonical);
    if (rc == STORE_EFULL) {
        srv_reply_error(reply, SRV_E_QUEUE_FULL, NULL, "the job queue is full (%zu queued)",
                        ctx->cfg->queue_max);
        reply->retry_after = 5;
        return;
    }
    if (rc != STORE_OK) {
        srv_reply_store_error(reply, &err);
        return;
    }
    srv_metrics_submit(ctx->metrics, outcome);
    char result[96];
    snprintf(result, sizeof result, "/v1/results/%s", key);
    if (outcome == STORE_SUBMIT_CACHED) {
        srv_reply_obj(reply, 200,
                  json_pack("{s:n,s:s,s:s,s:b,s:b,s:{s:s}}", "id", "key", key, "state", "COMPLETE",
                            "cached", 1, "deduplicated", 0, "links", "result", result));
        return;
    }
    if (outcome == STORE_SUBMIT_CREATED)
        srv_pool_notify(ctx->pool);
    char self[64];
    snprintf(self, sizeof self, "/v1/jobs/%lld", (long long)job.id);
    srv_reply_obj(reply, 202,
              json_pack("{s:I,s:s,s:s,s:b,s:b,s:{s:s,s:s}}", "id", (json_int_t)job.id, "key", key,
                        "state", store_job_state_name(job.state), "cached", 0, "deduplicated",
                        outcome == STORE_SUBMIT_DUPLICATE, "links", "self", self, "result",
                        result));
    store_job_fini(&job);
}

static void api_job_get(const srv_request *req, srv_reply *reply, int64_t id)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_job job;
    store_error err;
    store_status rc = store_job_get(st, id, &job, &err);
    srv_dbpool_return(req->ctx->db, st);
    if (rc != STORE_OK) {
        srv_reply_lookup_error(reply, rc, &err, "job", id);
        return;
    }
    srv_reply_obj(reply, 200, job_to_json(&job));
    store_job_fini(&job);
}

static int append_job(void *user, const store_job *job)
{
    json_t *arr = user;
    return json_array_append_new(arr, job_to_json(job)) != 0;
}

static void api_job_list(const srv_request *req, srv_reply *reply)
{
    static const char *const allowed[] = {"state", "limit", "cursor", NULL};
    srv_query q;
    if (srv_query_parse(req, allowed, &q, reply) != 0)
        return;
    int state = -1;
    const char *sv = srv_query_get(&q, "state");
    if (sv) {
        store_job_state s;
        if (store_job_state_parse(sv, &s) != 0) {
            srv_reply_error(reply, SRV_E_BAD_REQUEST, "state",
                            "state must be one of QUEUED, RUNNING, COMPLETE, NUMERICAL_ERROR, "
                            "SYSTEM_ERROR, CANCELED");
            return;
        }
        state = (int)s;
    }
    size_t limit;
    int64_t cursor;
    if (srv_query_id_page(&q, &limit, &cursor, reply) != 0)
        return;
    json_t *arr = json_array();
    if (!arr) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    store *st = srv_dbpool_borrow(req->ctx->db);
    size_t n = 0;
    store_error err;
    store_status rc = store_job_list(st, state, cursor, limit, append_job, arr, &n, &err);
    srv_dbpool_return(req->ctx->db, st);
    if (rc != STORE_OK) {
        json_decref(arr);
        srv_reply_store_error(reply, &err);
        return;
    }
    srv_reply_id_page(reply, "jobs", arr, n, limit);
}

static void api_job_cancel(const srv_request *req, srv_reply *reply, int64_t id)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_job job;
    store_error err;
    store_status rc = store_job_cancel(st, id, &job, &err);
    srv_dbpool_return(req->ctx->db, st);
    if (rc != STORE_OK) {
        srv_reply_lookup_error(reply, rc, &err, "job", id);
        return;
    }
    unsigned status = 200;
    if (job.state == STORE_JOB_RUNNING) {
        srv_pool_cancel(req->ctx->pool, id);
        status = 202; /* the worker stops it within a second */
    }
    srv_reply_obj(reply, status, job_to_json(&job));
    store_job_fini(&job);
}

static json_t *result_summary(const store_result *r)
{
    char self[96], wave[112];
    snprintf(self, sizeof self, "/v1/results/%s", r->key);
    snprintf(wave, sizeof wave, "/v1/results/%s/waveform", r->key);
    return json_pack("{s:s,s:s,s:i,s:s,s:{s:f,s:f,s:f,s:f},s:o,s:{s:s,s:s}}", "key", r->key,
                     "status", r->status ? r->status : "unknown", "model_version", r->model_version,
                     "lineage", r->lineage ? r->lineage : "", "params", "S", r->S, "rho", r->rho,
                     "M", r->M, "kappa_c", r->kappa_c, "created", srv_time_json(r->created), "links",
                     "self", self, "waveform", wave);
}

/* Look a result up; fills reply on failure. Returns 0 if *res was filled, -1 if reply holds an
 * error, 1 if reply is a 304 (the client's copy is current; *res released). A result with
 * status "ok" never changes (store.h), so it gets a strong ETag: the key plus a suffix naming
 * the representation (suffix "" for the result itself, "csv", "svg-waveform", ...). */
static int fetch_result(const srv_request *req, const char *key, int with_waveform,
                        const char *suffix, store_result *res, srv_reply *reply)
{
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_error err;
    store_status rc = store_result_get(st, key, with_waveform, res, &err);
    srv_dbpool_return(req->ctx->db, st);
    if (rc == STORE_ENOTFOUND) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "key", "no result with key %s", key);
        return -1;
    }
    if (rc != STORE_OK) {
        srv_reply_store_error(reply, &err);
        return -1;
    }
    if (arch_status_named(res->status) != ARCH_OK)
        return 0; /* may still be replaced by a successful run: no ETag */
    snprintf(reply->etag_buf, sizeof reply->etag_buf, "\"%s%s%s\"", key, suffix[0] ? "-" : "",
             suffix);
    const char *inm =
        MHD_lookup_connection_value(req->conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_IF_NONE_MATCH);
    if (inm && (strstr(inm, reply->etag_buf) || strcmp(inm, "*") == 0)) {
        store_result_fini(res);
        reply->status = 304;
        reply->content_type = NULL;
        return 1;
    }
    return 0;
}

/* A waveform reply over the large-reply budget is refused before its blob is read: the 503
 * comes at once, not after the multi-megabyte read. 0 to go on, -1 with reply filled. */
static int large_refused(const srv_request *req, const char *key, srv_reply *reply)
{
    if (MHD_lookup_connection_value(req->conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_IF_NONE_MATCH))
        return 0; /* may be a 304, which needs no budget */
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_error err;
    size_t bytes = 0;
    store_status rc = store_result_waveform_bytes(st, key, &bytes, &err);
    srv_dbpool_return(req->ctx->db, st);
    return rc == STORE_OK ? srv_large_full(req->ctx, bytes, reply) : 0;
}

/* The result without its samples: the stored row decoded through the codec and encoded again
 * (codec_result_summary_json) with the summary's members (key, lineage, links, ...); nothing
 * stored is copied into the reply as text. */
static void api_result_get(const srv_request *req, srv_reply *reply, const char *key)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store_result r;
    if (fetch_result(req, key, 0, "", &r, reply) != 0)
        return;
    arch_scene sc;
    arch_result res;
    arch_error err;
    arch_error_clear(&err);
    if (store_result_decode(&r, &sc, &res, &err) != ARCH_OK) {
        srv_reply_stored_error(reply, key, &err);
        store_result_fini(&r);
        return;
    }
    json_t *o = codec_result_summary_json(&sc, &res);
    json_t *summary = result_summary(&r);
    if (o && summary && json_object_update(o, summary) == 0)
        json_object_set_new(o, "waveform_format", str_or_null(r.waveform_format));
    else {
        json_decref(o);
        o = NULL;
    }
    json_decref(summary);
    arch_result_fini(&res);
    arch_scene_fini(&sc);
    store_result_fini(&r);
    srv_reply_obj(reply, 200, o);
}

static void api_waveform(const srv_request *req, srv_reply *reply, const char *key)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    const char *accept =
        MHD_lookup_connection_value(req->conn, MHD_HEADER_KIND, MHD_HTTP_HEADER_ACCEPT);
    int csv = accept && strstr(accept, "text/csv") != NULL;
    if (accept && !csv && !strstr(accept, "application/json") && !strstr(accept, "*/*") &&
        !strstr(accept, "application/*")) {
        srv_reply_error(reply, SRV_E_NOT_ACCEPTABLE, "Accept",
                        "the waveform is available as application/json or text/csv");
        return;
    }
    store_result r;
    if (large_refused(req, key, reply) != 0 ||
        fetch_result(req, key, 1, csv ? "csv" : "json", &r, reply) != 0)
        return;
    if (!r.waveform) {
        store_result_fini(&r);
        srv_reply_error(reply, SRV_E_NOT_FOUND, "key", "result %s has no samples", key);
        return;
    }
    if (srv_large_acquire(req->ctx, &r, reply) != 0) {
        store_result_fini(&r);
        return;
    }
    srv_reply_waveform(req->ctx, &r, csv, reply); /* takes r and the token */
}

static void api_plot(const srv_request *req, srv_reply *reply, const char *key, const char *name,
                     size_t name_len)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    int ok = name_len > 0 && name_len <= 32;
    for (size_t i = 0; ok && i < name_len; ++i) {
        char c = name[i];
        ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    }
    if (!ok) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "name",
                        "plot name must be 1..32 characters of [a-z0-9_-]");
        return;
    }
    char nm[40];
    memcpy(nm, name, name_len);
    nm[name_len] = '\0';
    char suffix[48];
    snprintf(suffix, sizeof suffix, "svg-%s", nm);
    store_result r;
    if (large_refused(req, key, reply) != 0 || fetch_result(req, key, 1, suffix, &r, reply) != 0)
        return;
    if (srv_large_acquire(req->ctx, &r, reply) != 0) {
        store_result_fini(&r);
        return;
    }
    char *svg = NULL;
    size_t svg_len = 0;
    srv_plot_status ps = srv_plot_render(&r, nm, &svg, &svg_len);
    srv_large_release(req->ctx, &r);
    store_result_fini(&r);
    switch (ps) {
    case SRV_PLOT_OK:
        reply->status = 200;
        reply->body = svg;
        reply->len = svg_len;
        reply->content_type = "image/svg+xml";
        return;
    case SRV_PLOT_UNKNOWN:
        srv_reply_error(reply, SRV_E_NOT_FOUND, "name", "no plot '%s'; plots are %s", nm,
                        srv_plot_names());
        return;
    case SRV_PLOT_NO_DATA:
        srv_reply_error(reply, SRV_E_NOT_FOUND, "name",
                        "result %s has no samples plot '%s' can use", key, nm);
        return;
    default:
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "plot '%s' could not be drawn", nm);
        return;
    }
}

static int append_result(void *user, const store_result *r)
{
    json_t *arr = user;
    return json_array_append_new(arr, result_summary(r)) != 0;
}

static void api_result_list(const srv_request *req, srv_reply *reply)
{
    static const char *const allowed[] = {"S", "rho", "M", "kappa_c", "limit", "cursor", NULL};
    srv_query q;
    if (srv_query_parse(req, allowed, &q, reply) != 0)
        return;
    store_result_query rq;
    memset(&rq, 0, sizeof rq);
    if (srv_query_real(&q, "S", &rq.has_S, &rq.S, reply) ||
        srv_query_real(&q, "rho", &rq.has_rho, &rq.rho, reply) ||
        srv_query_real(&q, "M", &rq.has_M, &rq.M, reply) ||
        srv_query_real(&q, "kappa_c", &rq.has_kappa_c, &rq.kappa_c, reply) ||
        srv_query_limit(&q, &rq.limit, reply))
        return;
    const char *cv = srv_query_get(&q, "cursor");
    if (cv && !key_valid(cv, strlen(cv))) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "cursor",
                        "cursor must be a next_cursor value from a previous page");
        return;
    }
    rq.after_key = cv ? cv : "";
    json_t *arr = json_array();
    if (!arr) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    store *st = srv_dbpool_borrow(req->ctx->db);
    size_t n = 0;
    store_error err;
    store_status rc = store_result_list(st, &rq, append_result, arr, &n, &err);
    srv_dbpool_return(req->ctx->db, st);
    if (rc != STORE_OK) {
        json_decref(arr);
        srv_reply_store_error(reply, &err);
        return;
    }
    json_t *next = json_null();
    if (n == rq.limit && n > 0) {
        json_decref(next);
        next = json_string(json_string_value(json_object_get(json_array_get(arr, n - 1), "key")));
    }
    srv_reply_obj(reply, 200, json_pack("{s:o,s:o}", "results", arr, "next_cursor", next));
}

/* ---------------------------------------------------------------------------------------------
 * Routing.
 * ------------------------------------------------------------------------------------------- */
static int has_prefix(const char *s, const char *p, const char **rest)
{
    size_t n = strlen(p);
    if (strncmp(s, p, n) != 0)
        return 0;
    *rest = s + n;
    return 1;
}

static void route_job(const srv_request *req, srv_reply *reply, const char *rest)
{
    const char *cancel = strstr(rest, ":cancel");
    int is_cancel = cancel && strcmp(cancel, ":cancel") == 0;
    size_t id_len = is_cancel ? (size_t)(cancel - rest) : strlen(rest);
    if (memchr(rest, '/', id_len)) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "path", "no such resource");
        return;
    }
    int64_t id;
    if (!srv_parse_id(rest, id_len, &id)) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "id", "job id must be a positive integer");
        return;
    }
    if (is_cancel) {
        if (srv_method_ok(req, SRV_M_POST, reply))
            api_job_cancel(req, reply, id);
    } else if (srv_method_ok(req, SRV_M_GET, reply)) {
        api_job_get(req, reply, id);
    }
}

static void route_result(const srv_request *req, srv_reply *reply, const char *rest)
{
    const char *slash = strchr(rest, '/');
    size_t key_len = slash ? (size_t)(slash - rest) : strlen(rest);
    const char *sub = slash ? slash + 1 : NULL;
    const char *name = NULL;
    int known = !sub || strcmp(sub, "waveform") == 0 ||
                (has_prefix(sub, "plots/", &name) && !strchr(name, '/'));
    if (!known) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "path", "no such resource");
        return;
    }
    if (!key_valid(rest, key_len)) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "key",
                        "result key must be 64 lower-case hexadecimal digits");
        return;
    }
    if (!srv_method_ok(req, SRV_M_GET, reply))
        return;
    char key[65];
    memcpy(key, rest, 64);
    key[64] = '\0';
    if (!sub) {
        api_result_get(req, reply, key);
    } else if (!name) {
        api_waveform(req, reply, key);
    } else {
        size_t nl = strlen(name);
        if (nl < 4 || strcmp(name + nl - 4, ".svg") != 0) {
            srv_reply_error(reply, SRV_E_NOT_FOUND, "name", "plots are served as NAME.svg");
            return;
        }
        api_plot(req, reply, key, name, nl - 4);
    }
}

void srv_api_dispatch(const srv_request *req, srv_reply *reply)
{
    const char *p = req->path;
    const char *rest;
    if (strcmp(p, "/v1/health") == 0) {
        if (srv_method_ok(req, SRV_M_GET, reply))
            api_health(req, reply);
    } else if (strcmp(p, "/v1/version") == 0) {
        if (srv_method_ok(req, SRV_M_GET, reply))
            api_version(req, reply);
    } else if (strcmp(p, "/v1/fields") == 0) {
        if (srv_method_ok(req, SRV_M_GET, reply))
            api_fields(req, reply);
    } else if (strcmp(p, "/metrics") == 0) {
        if (srv_method_ok(req, SRV_M_GET, reply))
            api_metrics(req, reply);
    } else if (strcmp(p, "/v1/jobs") == 0) {
        if (!srv_method_ok(req, SRV_M_GET | SRV_M_POST, reply))
            return;
        if (req->method[0] == 'P')
            api_submit(req, reply);
        else
            api_job_list(req, reply);
    } else if (has_prefix(p, "/v1/jobs/", &rest)) {
        route_job(req, reply, rest);
    } else if (strcmp(p, "/v1/results") == 0) {
        if (srv_method_ok(req, SRV_M_GET, reply))
            api_result_list(req, reply);
    } else if (has_prefix(p, "/v1/results/", &rest)) {
        route_result(req, reply, rest);
    } else if (srv_campaign_dispatch(req, reply)) {
        /* /v1/chains, /v1/sweeps, /v1/fits, /v1/studies and what lies below them (kinds.c) */
    } else if (srv_dashboard_path(p)) {
        srv_api_dashboard(req, reply);
    } else {
        char path[80];
        srv_sanitize(path, sizeof path, p, strlen(p));
        srv_reply_error(reply, SRV_E_NOT_FOUND, "path", "no such resource: %s", path);
    }
}
