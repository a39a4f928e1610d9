/*
 * campaign.c — what archsimd's campaign endpoints share (sweeps.c, fits.c; studies.c and
 * chains.c): a campaign is a set of member jobs with a state, progress and cancel
 * (docs/architecture.md, "Layers"), so its routes (/v1/KIND/{id}, {id}:cancel, {id}/FILE), its
 * list page, a member run's JSON, the stopping of the running members a cancel flagged and the hook
 * that moves chains and fits on after a job ended are written once here.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <string.h>

#include "codec.h"
#include "srv.h"

json_t *srv_campaign_run_json(const store_study_run *r)
{
    char result[96];
    snprintf(result, sizeof result, "/v1/results/%s", r->key);
    return json_pack("{s:s,s:s,s:o,s:s,s:o,s:o,s:o}", "label", r->label ? r->label : "", "key",
                     r->key, "job_id", r->job_id ? json_integer(r->job_id) : json_null(), "state",
                     store_job_state_name(r->state), "error_code",
                     r->error_code ? json_string(r->error_code) : json_null(), "result_status",
                     r->result_status ? json_string(r->result_status) : json_null(), "result",
                     r->result_status ? json_string(result) : json_null());
}

unsigned srv_campaign_stop_running(srv_ctx *ctx, const store_study_run *runs, size_t n)
{
    unsigned status = 200;
    for (size_t i = 0; i < n; ++i)
        if (runs[i].state == STORE_JOB_RUNNING && runs[i].cancel_requested) {
            srv_pool_cancel(ctx->pool, runs[i].job_id);
            status = 202; /* the workers stop them within a second */
        }
    return status;
}

void srv_campaign_list(const srv_request *req, srv_reply *reply, const char *name,
                       srv_campaign_list_fn list)
{
    static const char *const allowed[] = {"limit", "cursor", NULL};
    srv_query q;
    size_t limit;
    int64_t cursor;
    if (srv_query_parse(req, allowed, &q, reply) != 0 ||
        srv_query_id_page(&q, &limit, &cursor, reply) != 0)
        return;
    json_t *arr = json_array();
    if (!arr) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    store *st = srv_dbpool_borrow(req->ctx->db);
    size_t n = 0;
    store_error err;
    store_status rc = list(st, cursor, limit, arr, &n, &err);
    srv_dbpool_return(req->ctx->db, st);
    if (rc != STORE_OK) {
        json_decref(arr);
        srv_reply_store_error(reply, &err);
        return;
    }
    srv_reply_id_page(reply, name, arr, n, limit);
}

json_t *srv_campaign_body(const srv_request *req, const char *what, srv_reply *reply)
{
    if (srv_submit_check(req, what, reply) != 0)
        return NULL;
    arch_error aerr;
    arch_error_clear(&aerr);
    json_t *root = codec_json_parse(req->body, req->body_len, &aerr);
    if (!root) {
        if (aerr.code == ARCH_ENOMEM)
            srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory reading the body");
        else
            srv_reply_error(reply, SRV_E_BAD_REQUEST, "body", "%s", aerr.message);
    }
    return root;
}

void srv_campaign_collection(const srv_request *req, srv_reply *reply,
                             void (*submit)(const srv_request *req, srv_reply *reply),
                             const char *name, srv_campaign_list_fn list)
{
    if (!srv_method_ok(req, SRV_M_GET | SRV_M_POST, reply))
        return;
    if (req->method[0] == 'P')
        submit(req, reply);
    else
        srv_campaign_list(req, reply, name, list);
}

int srv_campaign_route(const srv_request *req, const char *rest, const char *what,
                       const char *const *files, srv_campaign_target *t, srv_reply *reply)
{
    size_t id_len = strcspn(rest, ":/");
    const char *tail = rest + id_len;
    memset(t, 0, sizeof *t);
    t->cancel = strcmp(tail, ":cancel") == 0;
    if (tail[0] == '/')
        for (const char *const *f = files; f && *f; ++f)
            if (strcmp(tail + 1, *f) == 0)
                t->file = *f;
    if (tail[0] && !t->cancel && !t->file) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "path", "no such resource");
        return -1;
    }
    if (!srv_parse_id(rest, id_len, &t->id)) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "id", "%s id must be a positive integer", what);
        return -1;
    }
    return srv_method_ok(req, t->cancel ? SRV_M_POST : SRV_M_GET, reply) ? 0 : -1;
}

void srv_campaign_cancel(const srv_request *req, srv_reply *reply, store_campaign_kind kind,
                         int64_t id, json_t *(*summary)(const store_campaign *c))
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_campaign c;
    store_error err;
    store_status rc = store_campaign_cancel(st, kind, id, &c, &err);
    srv_dbpool_return(req->ctx->db, st);
    if (rc != STORE_OK) {
        srv_reply_lookup_error(reply, rc, &err, store_campaign_kind_name(kind), id);
        return;
    }
    unsigned status = srv_campaign_stop_running(req->ctx, c.runs, c.n_runs);
    srv_reply_obj(reply, status, summary(&c));
    store_campaign_fini(&c);
}

void srv_campaigns_job_ended(void *user, srv_pool *pool, store *st)
{
    srv_chains_job_ended(user, pool, st);
    srv_fits_job_ended(user, pool, st);
}
