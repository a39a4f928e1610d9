/*
 * studies.c — archsimd's accuracy-study endpoints (contract: openapi.yaml, "studies"; the
 * method: docs/accuracy.md; the study library: src/study/study.h).
 *
 *   POST /v1/studies                        a spec → a study, its runs submitted as jobs
 *   GET  /v1/studies?limit=&cursor=         page of studies
 *   GET  /v1/studies/{id}                   state, progress, and the table once done
 *   POST /v1/studies/{id}:cancel            cancel its queued and running runs
 *   GET  /v1/studies/{id}/accuracy.csv      the CLI's three files, once done
 *   GET  /v1/studies/{id}/orders.csv
 *   GET  /v1/studies/{id}/work_precision.svg
 *
 * DESIGN
 *   A study is planned by the library exactly as `archsim study accuracy` plans it, and each of
 *   its runs becomes an ordinary job through store_study_submit, keyed by the run's cache key
 *   (the wall budget taken out): a run already in the cache needs no job, a run another client
 *   is computing is shared, so nothing is computed twice. The study's state is derived by the
 *   store from its runs' jobs. The analysis runs once, on the first GET that finds every run
 *   ended: the results are read back from the cache, analysed by the library and the outputs
 *   stored with the final state (store_study_finalise, which refuses if the study changed
 *   meanwhile). It runs on the HTTP thread that asked, like the plots: it reads stored results
 *   and never simulates.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "srv.h"
#include "store_codec.h"
#include "study.h"

/* ---------------------------------------------------------------------------------------------
 * Encoding.
 * ------------------------------------------------------------------------------------------- */
/* A study as JSON: the summary; with detail also each run, the spec and the table. */
static json_t *study_json(const store_study *sd, int detail)
{
    char self[64], link[3][96], cancel[80];
    static const char *const files[3] = {"accuracy.csv", "orders.csv", "work_precision.svg"};
    snprintf(self, sizeof self, "/v1/studies/%lld", (long long)sd->id);
    snprintf(cancel, sizeof cancel, "/v1/studies/%lld:cancel", (long long)sd->id);
    for (int i = 0; i < 3; ++i)
        snprintf(link[i], sizeof link[i], "%s/%s", self, files[i]);
    json_t *progress = json_pack("{s:I,s:I}", "runs_total", (json_int_t)sd->n_runs, "runs_done",
                                 (json_int_t)sd->n_done);
    json_t *o = json_pack(
        "{s:I,s:s,s:s,s:b,s:o,s:o,s:o,s:{s:s,s:s,s:s,s:s,s:s}}", "id", (json_int_t)sd->id, "key",
        sd->key, "state", store_job_state_name(sd->state), "cancel_requested",
        sd->cancel_requested, "created", srv_time_json(sd->created), "finished",
        srv_time_json(sd->finished), "progress", progress, "links", "self", self, "cancel", cancel,
        "accuracy_csv", link[0], "orders_csv", link[1], "work_precision_svg", link[2]);
    if (!o || !detail)
        return o;
    json_t *runs = json_array();
    for (size_t i = 0; runs && i < sd->n_runs; ++i)
        if (json_array_append_new(runs, srv_campaign_run_json(&sd->runs[i])) != 0) {
            json_decref(runs);
            runs = NULL;
        }
    if (!runs) {
        json_decref(o);
        return NULL;
    }
    json_object_set_new(json_object_get(o, "progress"), "runs", runs);
    json_object_set_new(o, "spec", srv_stored_json(sd->spec));
    json_object_set_new(o, "table", srv_stored_json(sd->report));
    return o;
}

/* ---------------------------------------------------------------------------------------------
 * Submit.
 * ------------------------------------------------------------------------------------------- */
/* A 400 for a plan the library refused, naming the spec member. */
static void reply_fault(srv_reply *reply, const study_fault *f)
{
    switch (f->kind) {
    case STUDY_FAULT_SCENE:
        srv_reply_error(reply, SRV_E_BAD_REQUEST, f->path, "%s: run %s: %s", f->path, f->label,
                        f->err.message);
        break;
    case STUDY_FAULT_KEY:
        srv_reply_error(reply, SRV_E_BAD_REQUEST, f->path,
                        "%s: run %s: its cache key could not be made", f->path, f->label);
        break;
    case STUDY_FAULT_TOO_MANY:
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "ladders", "the study plans more than %d runs",
                        STUDY_MAX_RUNS);
        break;
    default:
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory planning the study");
        break;
    }
}

/* The runs of plan as the store takes them: texts[] own the canonical scenes, lineages[] hold
 * the lineage each key was made from (docs/cache.md). */
static int runs_in(const study *plan, store_study_run_in *in, char **texts, char (*lineages)[72])
{
    for (size_t i = 0; i < plan->n_runs; ++i) {
        const study_run *r = &plan->runs[i];
        texts[i] = codec_scene_canonical(&r->sc);
        if (!texts[i] || codec_scene_lineage(&r->sc, lineages[i]) != ARCH_OK)
            return -1;
        in[i].key = r->key;
        in[i].scene = texts[i];
        in[i].lineage = lineages[i];
        in[i].label = r->label;
    }
    return 0;
}

static void study_submit(const srv_request *req, srv_reply *reply)
{
    srv_ctx *ctx = req->ctx;
    json_t *root = srv_campaign_body(req, "study", reply);
    if (!root)
        return;
    arch_error aerr;
    arch_error_clear(&aerr);
    study_spec sp;
    study *plan = NULL;
    store_study_run_in *in = NULL;
    char **texts = NULL;
    char (*lineages)[72] = NULL;
    char *canonical = NULL;
    char key[65];
    arch_status ac = study_spec_from_json(root, &sp, &aerr);
    json_decref(root);
    if (ac != ARCH_OK) {
        if (ac == ARCH_ENOMEM)
            srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory decoding the study");
        else
            srv_reply_error(reply, SRV_E_BAD_REQUEST, aerr.field[0] ? aerr.field : "body", "%s",
                            aerr.message);
        return;
    }
    study_fault fault;
    if (study_create(&sp, &plan, &fault) != ARCH_OK) {
        reply_fault(reply, &fault);
        goto done;
    }
    for (size_t i = 0; i < plan->n_runs; ++i) {
        char prefix[64]; /* the run's scene, named by its label */
        snprintf(prefix, sizeof prefix, "runs[%s].", plan->runs[i].label);
        if (srv_scene_check_limits(&plan->runs[i].sc, ctx->cfg, prefix, reply) != 0)
            goto done;
    }
    canonical = study_spec_canonical(&sp);
    in = calloc(plan->n_runs ? plan->n_runs : 1, sizeof *in);
    texts = calloc(plan->n_runs ? plan->n_runs : 1, sizeof *texts);
    lineages = calloc(plan->n_runs ? plan->n_runs : 1, sizeof *lineages);
    if (!canonical || !in || !texts || !lineages || study_spec_key(&sp, key) != ARCH_OK ||
        runs_in(plan, in, texts, lineages) != 0) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory encoding the study");
        goto done;
    }
    store *st = srv_dbpool_borrow(ctx->db);
    store_study sd;
    store_study_outcome outcome = STORE_STUDY_CREATED;
    size_t n_new = 0;
    store_error err;
    store_status rc = store_study_submit(st, key, canonical, in, plan->n_runs, ctx->cfg->queue_max,
                                         &outcome, &sd, &n_new, &err);
    srv_dbpool_return(ctx->db, st);
    if (rc == STORE_EFULL) {
        srv_reply_error(reply, SRV_E_QUEUE_FULL, NULL,
                        "the job queue has no room for the study's new runs (%zu queued at most)",
                        ctx->cfg->queue_max);
        reply->retry_after = 5;
        goto done;
    }
    if (rc != STORE_OK) {
        srv_reply_store_error(reply, &err);
        goto done;
    }
    for (size_t i = 0; i < n_new; ++i)
        srv_pool_notify(ctx->pool);
    int existing = outcome == STORE_STUDY_EXISTING;
    int complete = sd.state == STORE_JOB_COMPLETE;
    json_t *o = study_json(&sd, 0);
    if (o) {
        json_object_set_new(o, "cached", json_boolean(existing && complete));
        json_object_set_new(o, "deduplicated", json_boolean(existing && !complete));
    }
    srv_reply_obj(reply, existing && complete ? 200 : 202, o);
    store_study_fini(&sd);
done:
    for (size_t i = 0; texts && plan && i < plan->n_runs; ++i)
        free(texts[i]);
    free(texts);
    free(lineages);
    free(in);
    free(canonical);
    study_destroy(plan);
    study_spec_fini(&sp);
}

/* ---------------------------------------------------------------------------------------------
 * The analysis of a study whose runs have all ended.
 * ------------------------------------------------------------------------------------------- */
/* Give run r of the plan the outcome of stored run sr. */
static void load_outcome(store *st, study_run *r, const store_study_run *sr)
{
    snprintf(r->key, sizeof r->key, "%s", sr->key); /* the key it was submitted under */
    int has_result = sr->result_status &&
                     (sr->state == STORE_JOB_COMPLETE || sr->state == STORE_JOB_NUMERICAL_ERROR);
    if (!has_result) {
        const char *why = sr->state == STORE_JOB_CANCELED ? "canceled"
                          : sr->error_code               ? sr->error_code
                                                         : "no result";
        study_run_set_missing(r, why);
        return;
    }
    store_result row;
    store_error err;
    if (store_result_get(st, sr->key, 1, &row, &err) != STORE_OK) {
        study_run_set_missing(r, "unreadable");
        return;
    }
    arch_scene sc;
    arch_result res;
    if (store_result_decode(&row, &sc, &res, NULL) == ARCH_OK) {
        study_run_take_result(r, &res);
        arch_result_fini(&res);
        arch_scene_fini(&sc);
    } else {
        study_run_set_missing(r, "unreadable");
    }
    store_result_fini(&row);
}

/* Analyse *sd (every run ended, not finalised) and store the outputs. Returns 0, or -1 when the
 * study could not be analysed (reply filled). A study that changed meanwhile is no error: the
 * caller reads it again either way. */
static int study_finalise(const srv_request *req, store *st, const store_study *sd,
                          srv_reply *reply)
{
    study_spec sp;
    study *plan = NULL;
    arch_error aerr;
    arch_error_clear(&aerr);
    char *report = NULL, *acc = NULL, *orders = NULL, *svg = NULL;
    int out = -1;
    json_t *spec = sd->spec ? json_loads(sd->spec, 0, NULL) : NULL;
    arch_status ac = spec ? study_spec_from_json(spec, &sp, &aerr) : ARCH_EINVAL;
    json_decref(spec);
    if (ac != ARCH_OK) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "study %lld: its stored spec does not decode",
                        (long long)sd->id);
        return -1;
    }
    if (study_create(&sp, &plan, NULL) != ARCH_OK || plan->n_runs != sd->n_runs) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL,
                        "study %lld: its stored spec no longer plans its runs", (long long)sd->id);
        goto done;
    }
    for (size_t i = 0; i < plan->n_runs; ++i)
        load_outcome(st, &plan->runs[i], &sd->runs[i]);
    study_analyse(plan);
    json_t *rj = study_report_json(plan);
    report = rj ? codec_dumps(rj, 0, 0) : NULL;
    json_decref(rj);
    acc = study_accuracy_csv(plan);
    orders = study_orders_csv(plan);
    svg = study_svg(plan);
    if (!report || !acc || !orders || !svg) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory analysing the study");
        goto done;
    }
    store_error err;
    store_status rc = store_study_finalise(st, sd->id, sd->state, report, acc, orders, svg, &err);
    if (rc != STORE_OK && rc != STORE_ECONFLICT) {
        srv_reply_store_error(reply, &err);
        goto done;
    }
    out = 0;
done:
    free(report);
    free(acc);
    free(orders);
    free(svg);
    study_destroy(plan);
    study_spec_fini(&sp);
    return out;
}

/* The study id with its outputs, analysed first if every run has ended. Returns 0 with *sd
 * filled (caller finis), or -1 with reply filled. */
static int study_fetch(const srv_request *req, int64_t id, store_study *sd, srv_reply *reply)
{
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_error err;
    int out = -1;
    store_status rc = store_study_get(st, id, 1, sd, &err);
    if (rc == STORE_OK && !sd->finalised && store_job_state_is_terminal(sd->state)) {
        if (study_finalise(req, st, sd, reply) != 0) {
            store_study_fini(sd);
            goto done;
        }
        store_study_fini(sd);
        rc = store_study_get(st, id, 1, sd, &err);
    }
    if (rc != STORE_OK)
        srv_reply_lookup_error(reply, rc, &err, "study", id);
    else
        out = 0;
done:
    srv_dbpool_return(req->ctx->db, st);
    return out;
}

static void study_get(const srv_request *req, srv_reply *reply, int64_t id)
{
    srv_query q;
    store_study sd;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0 || study_fetch(req, id, &sd, reply) != 0)
        return;
    srv_reply_obj(reply, 200, study_json(&sd, 1));
    store_study_fini(&sd);
}

static void study_file(const srv_request *req, srv_reply *reply, int64_t id, const char *name)
{
    srv_query q;
    store_study sd;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0 || study_fetch(req, id, &sd, reply) != 0)
        return;
    const char *text = strcmp(name, "accuracy.csv") == 0 ? sd.accuracy_csv
                       : strcmp(name, "orders.csv") == 0 ? sd.orders_csv
                                                         : sd.work_precision_svg;
    if (!sd.finalised || !text) {
        srv_reply_error(reply, SRV_E_CONFLICT, "id",
                        "study %lld is %s (%zu of %zu runs ended); %s is made when every run has "
                        "ended",
                        (long long)id, store_job_state_name(sd.state), sd.n_done, sd.n_runs, name);
        store_study_fini(&sd);
        return;
    }
    size_t n = strlen(text);
    char *body = malloc(n + 1);
    if (!body) {
        store_study_fini(&sd);
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    memcpy(body, text, n + 1);
    reply->status = 200;
    reply->body = body;
    reply->len = n;
    reply->content_type =
        name[strlen(name) - 1] == 'g' ? "image/svg+xml" : "text/csv; charset=utf-8";
    store_study_fini(&sd);
}

static void study_cancel(const srv_request *req, srv_reply *reply, int64_t id)
{
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    store *st = srv_dbpool_borrow(req->ctx->db);
    store_study sd;
    store_error err;
    store_status rc = store_study_cancel(st, id, &sd, &err);
    srv_dbpool_return(req->ctx->db, st);
    if (rc != STORE_OK) {
        srv_reply_lookup_error(reply, rc, &err, "study", id);
        return;
    }
    unsigned status = srv_campaign_stop_running(req->ctx, sd.runs, sd.n_runs);
    srv_reply_obj(reply, status, study_json(&sd, 1));
    store_study_fini(&sd);
}

static int append_study(void *user, const store_study *sd)
{
    return json_array_append_new(user, study_json(sd, 0)) != 0;
}

static store_status list_studies(store *st, int64_t after, size_t limit, json_t *arr, size_t *n,
                                 store_error *err)
{
    return store_study_list(st, after, limit, append_study, arr, n, err);
}

/* ---------------------------------------------------------------------------------------------
 * The kind (routed by kinds.c).
 * ------------------------------------------------------------------------------------------- */
static const char *const study_files[] = {"accuracy.csv", "orders.csv", "work_precision.svg",
                                          NULL};

/* GET /v1/studies/{id} and {id}/FILE. */
static void study_read(const srv_request *req, srv_reply *reply, int64_t id, const char *file)
{
    if (file)
        study_file(req, reply, id, file);
    else
        study_get(req, reply, id);
}

const srv_campaign_kind srv_kind_studies = {
    .name = "studies",
    .what = "study",
    .files = study_files,
    .submit = study_submit,
    .list = list_studies,
    .get = study_read,
    .cancel = study_cancel,
    .job_ended = NULL,
};
