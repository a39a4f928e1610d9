/*
 * store_campaigns.c — campaigns of a kind (sweeps today: POST /v1/sweeps): a campaigns row per
 * (kind, key) and one campaign_runs row per member run, every run's job submitted with the
 * campaign in one transaction, the campaign's state and progress derived from its runs, cancel
 * that spares a job another open study, chain or campaign shares. Contracts and the state rules
 * in store.h; the member runs and the state rule are store_runs.c's, shared with studies.
 */
#define _POSIX_C_SOURCE 200809L
#include "store_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Per kind: its name and the statements that select by kind (the kind is a literal in each). */
static const struct {
    const char *name;
    int by_key, list;
} kinds[STORE_CAMPAIGN_KIND_COUNT] = {
    [STORE_CAMPAIGN_SWEEP] = {"sweep", S_SWEEP_BY_KEY, S_SWEEP_LIST},
};

const char *store_campaign_kind_name(store_campaign_kind kind)
{
    return (unsigned)kind < STORE_CAMPAIGN_KIND_COUNT ? kinds[kind].name : "?";
}

void store_campaign_fini(store_campaign *c)
{
    if (!c)
        return;
    store_runs_free(c->runs, c->n_runs);
    free(c->spec);
    memset(c, 0, sizeof *c);
}

typedef struct {
    store_campaign *c;
    char kind[16];
} campaign_read;

/* The campaign row (id, kind, key, spec, cancel_requested, created) into the zeroed record. */
static store_status read_campaign(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    campaign_read *cr = user;
    store_campaign *c = cr->c;
    int oom = 0;
    c->id = sqlite3_column_int64(s, 0);
    const unsigned char *kind = sqlite3_column_text(s, 1);
    snprintf(cr->kind, sizeof cr->kind, "%s", kind ? (const char *)kind : "");
    store_copy_key(c->key, sqlite3_column_text(s, 2));
    c->spec = store_col_dup(s, 3, &oom);
    c->cancel_requested = sqlite3_column_int(s, 4);
    c->created = sqlite3_column_int64(s, 5);
    return oom ? store_fail(err, STORE_ENOMEM, "out of memory reading a campaign") : STORE_OK;
}

/* Read campaign id of kind with its runs and derived state inside the caller's transaction or
 * read. A campaign of another kind is STORE_ENOTFOUND. On failure *c is fini'd. */
static store_status campaign_get_locked(store *st, int64_t id, store_campaign_kind kind,
                                        store_campaign *c, store_error *err)
{
    memset(c, 0, sizeof *c);
    sqlite3_stmt *s = store_stmt(st, S_CAMPAIGN_GET);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    campaign_read cr = {c, ""};
    char none[64];
    snprintf(none, sizeof none, "no such %s", kinds[kind].name);
    store_status code = store_row(s, read_campaign, &cr, NULL, none, "get campaign", err);
    if (code == STORE_OK && strcmp(cr.kind, kinds[kind].name) != 0)
        code = store_fail(err, STORE_ENOTFOUND, none);
    c->kind = kind;
    if (code == STORE_OK)
        code = store_runs_read_locked(st, S_CAMPAIGN_RUNS, c->id, &c->runs, &c->n_runs, err);
    if (code == STORE_OK) {
        store_runs_summary sum;
        store_runs_derive(c->runs, c->n_runs, c->cancel_requested, c->created, &sum);
        c->state = sum.state;
        c->finished = sum.finished;
        c->n_queued = sum.n_queued;
        c->n_running = sum.n_running;
        c->n_complete = sum.n_complete;
        c->n_failed = sum.n_failed;
        c->n_cached = sum.n_cached;
    } else {
        store_campaign_fini(c);
    }
    return code;
}

/* Submit run i (as store_job_submit, unbounded: the queue is checked once for the whole
 * campaign) and record its job: a new campaign_runs row when insert, else its job updated. */
static store_status campaign_run_submit(store *st, int64_t id, size_t i,
                                        const store_study_run_in *run, int insert, size_t *n_new,
                                        store_error *err)
{
    return store_run_submit_locked(st, S_CAMPAIGN_RUN_INSERT, S_CAMPAIGN_RUN_SET_JOB, id, i, run,
                                   insert, 0, n_new, err);
}

static store_status campaign_insert_locked(store *st, store_campaign_kind kind, const char *key,
                                           const char *spec, int64_t *id, store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, S_CAMPAIGN_INSERT);
    int rc = sqlite3_bind_text(s, 1, kinds[kind].name, -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 3, spec, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 4, store_now_ms());
    return rc == SQLITE_OK
               ? store_row_int64(s, id, "insert campaign: no id", "insert campaign", err)
               : store_sql_fail(st->db, err, rc, "insert campaign");
}

store_status store_campaign_submit(store *st, store_campaign_kind kind, const char *key,
                                   const char *spec, const store_study_run_in *runs, size_t n,
                                   size_t queue_max, store_study_outcome *outcome,
                                   store_campaign *campaign, size_t *n_new, store_error *err)
{
    store_err_clear(err);
    size_t created = 0;
    if (n_new)
        *n_new = 0;
    if (!st || (unsigned)kind >= STORE_CAMPAIGN_KIND_COUNT || !store_key_ok(key) || !spec ||
        n == 0 || !runs || !outcome || !campaign)
        return store_fail(err, STORE_EINVAL, "store_campaign_submit: bad argument");
    memset(campaign, 0, sizeof *campaign);
    store_campaign cur;
    memset(&cur, 0, sizeof cur);
    int64_t id = 0;
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = store_find_by_key(st, kinds[kind].by_key, key, &id, "find campaign", err)) !=
        STORE_OK)
        goto done;
    if (id == 0) {
        if ((code = campaign_insert_locked(st, kind, key, spec, &id, err)) != STORE_OK)
            goto done;
        for (size_t i = 0; i < n && code == STORE_OK; ++i)
            code = campaign_run_submit(st, id, i, &runs[i], 1, &created, err);
        if (code != STORE_OK)
            goto done;
        *outcome = STORE_STUDY_CREATED;
    } else {
        if ((code = campaign_get_locked(st, id, kind, &cur, err)) != STORE_OK)
            goto done;
        if (!store_job_state_is_terminal(cur.state) || cur.state == STORE_JOB_COMPLETE) {
            *outcome = STORE_STUDY_EXISTING;
        } else {
            if (cur.n_runs != n) {
                code = store_fail(err, STORE_EINVAL, "store_campaign_submit: the runs differ "
                                                     "from the stored campaign's");
                goto done;
            }
            for (size_t i = 0; i < n && code == STORE_OK; ++i)
                if (cur.runs[i].state != STORE_JOB_COMPLETE)
                    code = campaign_run_submit(st, id, i, &runs[i], 0, &created, err);
            if (code == STORE_OK)
                code = store_exec_ids(st, S_CAMPAIGN_REOPEN, 1, id, 0, "reopen campaign", err);
            if (code != STORE_OK)
                goto done;
            *outcome = STORE_STUDY_REOPENED;
        }
    }
    /* The queue bound, once for the whole campaign: all of its new jobs or none. */
    int64_t queued = 0;
    if (queue_max > 0 && created > 0 &&
        (code = store_row_int64(store_stmt(st, S_JOB_NQUEUED), &queued, "no queue count",
                                "queue length", err)) != STORE_OK)
        goto done;
    if (queue_max > 0 && created > 0 && (size_t)queued > queue_max) {
        char msg[160];
        snprintf(msg, sizeof msg,
                 "the campaign needs %zu new jobs; with them %lld would be queued, more than "
                 "%zu",
                 created, (long long)queued, queue_max);
        code = store_fail(err, STORE_EFULL, msg);
        goto done;
    }
    if ((code = campaign_get_locked(st, id, kind, campaign, err)) != STORE_OK)
        goto done;
    code = store_tx_commit(st, err);
    if (code != STORE_OK)
        store_campaign_fini(campaign);
done:
    store_campaign_fini(&cur);
    if (code != STORE_OK)
        store_tx_rollback(st);
    if (n_new && (code == STORE_OK || code == STORE_EFULL))
        *n_new = created;
    return code;
}

store_status store_campaign_get(store *st, store_campaign_kind kind, int64_t id,
                                store_campaign *campaign, store_error *err)
{
    store_err_clear(err);
    if (!st || (unsigned)kind >= STORE_CAMPAIGN_KIND_COUNT || !campaign)
        return store_fail(err, STORE_EINVAL, "store_campaign_get: bad argument");
    store_status code = store_read_begin(st, err);
    if (code != STORE_OK)
        return code;
    return store_read_end(st, campaign_get_locked(st, id, kind, campaign, err));
}

typedef struct {
    store_campaign_kind kind;
    store_campaign_fn fn;
    void *user;
} campaign_visit_ctx;

static store_status campaign_visit(store *st, int64_t id, void *user, int *stop,
                                   store_error *err)
{
    campaign_visit_ctx *v = user;
    store_campaign c;
    store_status code = campaign_get_locked(st, id, v->kind, &c, err);
    if (code == STORE_OK) {
        *stop = v->fn(v->user, &c);
        store_campaign_fini(&c);
    }
    return code;
}

store_status store_campaign_list(store *st, store_campaign_kind kind, int64_t after_id,
                                 size_t limit, store_campaign_fn fn, void *user, size_t *n_seen,
                                 store_error *err)
{
    if (!fn || (unsigned)kind >= STORE_CAMPAIGN_KIND_COUNT)
        return store_fail(err, STORE_EINVAL, "store_campaign_list: bad argument");
    campaign_visit_ctx v = {kind, fn, user};
    return store_list_walk(st, kinds[kind].list, after_id, limit, campaign_visit, &v, n_seen,
                           err);
}

store_status store_campaign_cancel(store *st, store_campaign_kind kind, int64_t id,
                                   store_campaign *campaign, store_error *err)
{
    store_err_clear(err);
    if (!st || (unsigned)kind >= STORE_CAMPAIGN_KIND_COUNT)
        return store_fail(err, STORE_EINVAL, "store_campaign_cancel: bad argument");
    store_campaign cur;
    memset(&cur, 0, sizeof cur);
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = campaign_get_locked(st, id, kind, &cur, err)) != STORE_OK)
        goto done;
    if (store_job_state_is_terminal(cur.state)) {
        code = store_fail_ended(err, kinds[kind].name, id, cur.state);
        goto done;
    }
    code = store_exec_ids(st, S_CAMPAIGN_CANCEL, 1, id, 0, "cancel campaign", err);
    if (code == STORE_OK)
        code = store_runs_cancel_locked(st, S_CAMPAIGN_JOB_SHARED, id, cur.runs, cur.n_runs,
                                        err);
    if (code != STORE_OK)
        goto done;
    store_campaign_fini(&cur);
    if ((code = campaign_get_locked(st, id, kind, &cur, err)) != STORE_OK)
        goto done;
    code = store_tx_commit(st, err);
done:
    if (code != STORE_OK)
        store_tx_rollback(st);
    if (code == STORE_OK && campaign)
        *campaign = cur;
    else
        store_campaign_fini(&cur);
    return code;
}
