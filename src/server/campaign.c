/*
 * campaign.c — what the campaign kinds share (studies.c, chains.c, sweeps.c, fits.c): a
 * campaign is a set of member jobs with a state, progress and cancel, so a member run's JSON,
 * the body of a POST, the cancel of a kind the campaigns table holds and the stopping of the
 * running members a cancel flagged are written once here. The routes and the job-end hook that
 * reach the kinds are kinds.c's; this file names no kind.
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
