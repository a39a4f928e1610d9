/*
 * kinds.c — the table of archsimd's campaign kinds, and what reaches a kind through it: the
 * routes /v1/NAME (POST submit, GET the list page), /v1/NAME/{id}, {id}:cancel and {id}/FILE,
 * and the hook that moves open campaigns on after a job ended.
 *
 * DESIGN
 *   A kind is one file that fills one srv_campaign_kind (srv.h): its name, its files, its
 *   submit, list, get and cancel handlers and, for a kind whose runs are made one after another,
 *   its job_ended. This is the only file that names the kinds, so the router (api.c), the pool's
 *   on_job_end and the start-up pass (main.c) call none of them by name, and a new kind is one
 *   new file plus its row below. The table's order is the order job_ended runs in (chains
 *   before fits, as before the table).
 */
#define _POSIX_C_SOURCE 200809L
#include <string.h>

#include "srv.h"

/* Each defined in its own file. */
extern const srv_campaign_kind srv_kind_chains, srv_kind_sweeps, srv_kind_fits, srv_kind_studies;

static const srv_campaign_kind *const kinds[] = {
    &srv_kind_chains,
    &srv_kind_sweeps,
    &srv_kind_fits,
    &srv_kind_studies,
};
#define N_KINDS (sizeof kinds / sizeof kinds[0])

/* GET /v1/NAME?limit=&cursor=. */
static void list_page(const srv_request *req, srv_reply *reply, const srv_campaign_kind *k)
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
    store_status rc = k->list(st, cursor, limit, arr, &n, &err);
    srv_dbpool_return(req->ctx->db, st);
    if (rc != STORE_OK) {
        json_decref(arr);
        srv_reply_store_error(reply, &err);
        return;
    }
    srv_reply_id_page(reply, k->name, arr, n, limit);
}

/* /v1/NAME: POST submits, GET lists (405 otherwise). */
static void collection(const srv_request *req, srv_reply *reply, const srv_campaign_kind *k)
{
    if (!srv_method_ok(req, SRV_M_GET | SRV_M_POST, reply))
        return;
    if (req->method[0] == 'P')
        k->submit(req, reply);
    else
        list_page(req, reply, k);
}

/* rest (what follows "/v1/NAME/") as {id}, {id}:cancel or {id}/FILE with FILE one of the kind's
 * files, the method checked (POST for cancel, else GET); 404 path, 400 id, 405. */
static void member(const srv_request *req, srv_reply *reply, const srv_campaign_kind *k,
                   const char *rest)
{
    size_t id_len = strcspn(rest, ":/");
    const char *tail = rest + id_len;
    int cancel = strcmp(tail, ":cancel") == 0;
    const char *file = NULL;
    if (tail[0] == '/')
        for (const char *const *f = k->files; f && *f; ++f)
            if (strcmp(tail + 1, *f) == 0)
                file = *f;
    if (tail[0] && !cancel && !file) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "path", "no such resource");
        return;
    }
    int64_t id;
    if (!srv_parse_id(rest, id_len, &id)) {
        srv_reply_error(reply, SRV_E_BAD_REQUEST, "id", "%s id must be a positive integer",
                        k->what);
        return;
    }
    if (!srv_method_ok(req, cancel ? SRV_M_POST : SRV_M_GET, reply))
        return;
    if (cancel)
        k->cancel(req, reply, id);
    else
        k->get(req, reply, id, file);
}

int srv_campaign_dispatch(const srv_request *req, srv_reply *reply)
{
    static const char v1[] = "/v1/";
    const char *p = req->path;
    if (strncmp(p, v1, sizeof v1 - 1) != 0)
        return 0;
    p += sizeof v1 - 1;
    for (size_t i = 0; i < N_KINDS; ++i) {
        const srv_campaign_kind *k = kinds[i];
        size_t n = strlen(k->name);
        if (strncmp(p, k->name, n) != 0)
            continue;
        if (p[n] == '\0') {
            collection(req, reply, k);
            return 1;
        }
        if (p[n] == '/') {
            member(req, reply, k, p + n + 1);
            return 1;
        }
    }
    return 0;
}

void srv_campaigns_job_ended(void *user, srv_pool *pool, store *st)
{
    for (size_t i = 0; i < N_KINDS; ++i)
        if (kinds[i]->job_ended)
            kinds[i]->job_ended(user, pool, st);
}
