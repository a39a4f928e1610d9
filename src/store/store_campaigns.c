/*
 * store_campaigns.c — campaigns of a kind (sweeps: POST /v1/sweeps; fits: POST /v1/fits): a
 * campaigns row per (kind, key) and one campaign_runs row per member run — a sweep's every run
 * submitted with the campaign in one transaction, a fit's (a planned kind) added round by round
 * with its plan rewritten in the same transaction — the campaign's state and progress derived
 * from its runs, cancel that spares a job another open study, chain or campaign shares. Contracts and the state rules
 * in store.h; the member runs and the state rule are store_runs.c's, shared with studies.
 */
#define _POSIX_C_SOURCE 200809L
#include "store_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Per kind: its name, the statements that select by kind (the kind is a literal in each) and,
 * for a planned kind, its open ones. */
static const struct {
    const char *name;
    int by_key, list;
    int planned, open, ready;
} kinds[STORE_CAMPAIGN_KIND_COUNT] = {
    [STORE_CAMPAIGN_SWEEP] = {"sweep", S_SWEEP_BY_KEY, S_SWEEP_LIST, 0, 0, 0},
    [STORE_CAMPAIGN_FIT] = {"fit", S_FIT_BY_KEY, S_FIT_LIST, 1, S_FIT_OPEN, S_FIT_READY},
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
    free(c->plan);
    memset(c, 0, sizeof *c);
}

typedef struct {
    store_campaign *c;
    char kind[16];
    int has_final;
    store_job_state final_state;
    int64_t final_at;
} campaign_read;

/* The campaign row (id, kind, key, spec, cancel_requested, created, revision, final_state,
 * finished, plan or NULL) into the zeroed record. */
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
    c->revision = sqlite3_column_int64(s, 6);
    cr->has_final = sqlite3_column_type(s, 7) != SQLITE_NULL &&
                    store_job_state_parse((const char *)sqlite3_column_text(s, 7),
                                          &cr->final_state) == 0;
    cr->final_at = sqlite3_column_int64(s, 8);
    c->plan = store_col_dup(s, 9, &oom);
    return oom ? store_fail(err, STORE_ENOMEM, "out of memory reading a campaign") : STORE_OK;
}

/* What a read of a campaign includes besides its row, runs and state. */
enum { WITH_SPEC = 1, WITH_PLAN = 2 };

/* Read campaign id of kind with its runs and derived state (its spec and plan as with asks)
 * inside the caller's transaction or read. A campaign of another kind is STORE_ENOTFOUND. On
 * failure *c is fini'd. */
static store_status campaign_get_full(store *st, int64_t id, store_campaign_kind kind, int with,
                                      store_campaign *c, store_error *err)
{
    memset(c, 0, sizeof *c);
    sqlite3_stmt *s = store_stmt(st, S_CAMPAIGN_GET);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 2, (with & WITH_PLAN) != 0);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 3, (with & WITH_SPEC) != 0);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    campaign_read cr = {c, "", 0, STORE_JOB_QUEUED, 0};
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
        if (kinds[kind].planned && cr.has_final) { /* the driver ended it */
            c->finalised = 1;
            c->state = cr.final_state;
            c->finished = cr.final_at ? cr.final_at : c->created;
        } else if (kinds[kind].planned && !c->cancel_requested) { /* between rounds: open */
            c->state = c->n_runs == 0 || c->n_queued == c->n_runs ? STORE_JOB_QUEUED
                                                                  : STORE_JOB_RUNNING;
            c->finished = 0;
        }
    } else {
        store_campaign_fini(c);
    }
    return code;
}

static store_status campaign_get_locked(store *st, int64_t id, store_campaign_kind kind,
                                        store_campaign *c, store_error *err)
{
    return campaign_get_full(st, id, kind, WITH_SPEC, c, err);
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

/* A new campaigns row (plan NULL for a kind that is not planned). */
static store_status campaign_insert_locked(store *st, store_campaign_kind kind, const char *key,
                                           const char *spec, const char *plan, int64_t *id,
                                           store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, S_CAMPAIGN_INSERT);
    int rc = sqlite3_bind_text(s, 1, kinds[kind].name, -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 3, spec, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 4, plan);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 5, store_now_ms());
    return rc == SQLITE_OK
               ? store_row_int64(s, id, "insert campaign: no id", "insert campaign", err)
               : store_sql_fail(st->db, err, rc, "insert campaign");
}

/* The queue bound, once for a whole submit: STORE_EFULL (what names it) when the created new
 * jobs took the queue past queue_max (> 0). */
static store_status queue_bound_locked(store *st, size_t created, size_t queue_max,
                                       const char *what, store_error *err)
{
    int64_t queued = 0;
    if (queue_max == 0 || created == 0)
        return STORE_OK;
    store_status code = store_row_int64(store_stmt(st, S_JOB_NQUEUED), &queued,
                                        "no queue count", "queue length", err);
    if (code != STORE_OK || (size_t)queued <= queue_max)
        return code;
    char msg[160];
    snprintf(msg, sizeof msg, "the %s needs %zu new jobs; with them %lld would be queued, more "
             "than %zu", what, created, (long long)queued, queue_max);
    return store_fail(err, STORE_EFULL, msg);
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
    if (!st || (unsigned)kind >= STORE_CAMPAIGN_KIND_COUNT || kinds[kind].planned ||
        !store_key_ok(key) || !spec || n == 0 || !runs || !outcome || !campaign)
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
        if ((code = campaign_insert_locked(st, kind, key, spec, NULL, &id, err)) != STORE_OK)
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
    if ((code = queue_bound_locked(st, created, queue_max, "campaign", err)) != STORE_OK)
        goto done;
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

static store_status campaign_read_one(store *st, store_campaign_kind kind, int64_t id, int with,
                                      store_campaign *campaign, store_error *err)
{
    store_err_clear(err);
    if (!st || (unsigned)kind >= STORE_CAMPAIGN_KIND_COUNT || !campaign)
        return store_fail(err, STORE_EINVAL, "store_campaign_get: bad argument");
    store_status code = store_read_begin(st, err);
    if (code != STORE_OK)
        return code;
    return store_read_end(st, campaign_get_full(st, id, kind, with, campaign, err));
}

store_status store_campaign_get(store *st, store_campaign_kind kind, int64_t id,
                                store_campaign *campaign, store_error *err)
{
    return campaign_read_one(st, kind, id, WITH_SPEC, campaign, err);
}

store_status store_campaign_get_plan(store *st, store_campaign_kind kind, int64_t id,
                                     store_campaign *campaign, store_error *err)
{
    return campaign_read_one(st, kind, id, WITH_SPEC | WITH_PLAN, campaign, err);
}

store_status store_campaign_create(store *st, store_campaign_kind kind, const char *key,
                                   const char *spec, const char *plan, store_campaign *campaign,
                                   store_error *err)
{
    store_err_clear(err);
    if (!st || (unsigned)kind >= STORE_CAMPAIGN_KIND_COUNT || !kinds[kind].planned ||
        !store_key_ok(key) || !spec || !plan || !campaign)
        return store_fail(err, STORE_EINVAL, "store_campaign_create: bad argument");
    memset(campaign, 0, sizeof *campaign);
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    int64_t id = 0;
    code = campaign_insert_locked(st, kind, key, spec, plan, &id, err);
    if (code == STORE_OK)
        code = campaign_get_locked(st, id, kind, campaign, err);
    if (code == STORE_OK && (code = store_tx_commit(st, err)) != STORE_OK)
        store_campaign_fini(campaign);
    if (code != STORE_OK)
        store_tx_rollback(st);
    return code;
}

/* Begin a transaction and read campaign id of kind into cur (zeroed first). On failure nothing
 * is left open: the transaction is rolled back and cur released. */
static store_status campaign_begin_get(store *st, int64_t id, store_campaign_kind kind,
                                       store_campaign *cur, store_error *err)
{
    memset(cur, 0, sizeof *cur);
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = campaign_get_locked(st, id, kind, cur, err)) != STORE_OK) {
        store_campaign_fini(cur);
        store_tx_rollback(st);
    }
    return code;
}

store_status store_campaign_advance(store *st, store_campaign_kind kind, int64_t id,
                                    int64_t revision, const char *plan,
                                    const store_study_run_in *runs, size_t n, int final_state,
                                    size_t queue_max, size_t *n_new, store_error *err)
{
    store_err_clear(err);
    size_t created = 0;
    if (n_new)
        *n_new = 0;
    if (!st || (unsigned)kind >= STORE_CAMPAIGN_KIND_COUNT || !kinds[kind].planned || !plan ||
        (n && !runs) ||
        (final_state >= 0 && !store_job_state_is_terminal((store_job_state)final_state)))
        return store_fail(err, STORE_EINVAL, "store_campaign_advance: bad argument");
    store_campaign cur;
    store_status code = campaign_begin_get(st, id, kind, &cur, err);
    if (code != STORE_OK)
        return code;
    size_t first = cur.n_runs;
    sqlite3_stmt *s = store_stmt(st, S_CAMPAIGN_ADVANCE);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 2, revision);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 3, plan, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = final_state >= 0 ? sqlite3_bind_text(s, 4,
                                                  store_job_state_name((store_job_state)final_state),
                                                  -1, SQLITE_STATIC)
                              : sqlite3_bind_null(s, 4);
    if (rc == SQLITE_OK)
        rc = final_state >= 0 ? sqlite3_bind_int64(s, 5, store_now_ms()) : sqlite3_bind_null(s, 5);
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "advance campaign");
        goto done;
    }
    if (sqlite3_changes(st->db) != 1) {
        code = store_fail(err, STORE_ECONFLICT, "the campaign was advanced, canceled or ended "
                                                "meanwhile");
        goto done;
    }
    for (size_t i = 0; i < n && code == STORE_OK; ++i)
        code = campaign_run_submit(st, id, first + i, &runs[i], 1, &created, err);
    if (code != STORE_OK)
        goto done;
    if ((code = queue_bound_locked(st, created, queue_max, "round", err)) == STORE_OK)
        code = store_tx_commit(st, err);
done:
    store_campaign_fini(&cur);
    if (code != STORE_OK)
        store_tx_rollback(st);
    if (n_new && (code == STORE_OK || code == STORE_EFULL))
        *n_new = created;
    return code;
}

store_status store_campaign_open_ids(store *st, store_campaign_kind kind, int ready,
                                     int64_t *ids, size_t cap, size_t *n, store_error *err)
{
    store_err_clear(err);
    if (!st || (unsigned)kind >= STORE_CAMPAIGN_KIND_COUNT || !kinds[kind].planned || !ids ||
        !n || cap == 0)
        return store_fail(err, STORE_EINVAL, "store_campaign_open_ids: bad argument");
    *n = 0;
    sqlite3_stmt *s = store_stmt(st, ready ? kinds[kind].ready : kinds[kind].open);
    int rc = sqlite3_bind_int64(s, 1, (sqlite3_int64)cap);
    return rc == SQLITE_OK ? store_read_ids(s, ids, cap, n, "open campaigns", err)
                           : store_sql_fail(st->db, err, rc, "open campaigns");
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
    store_status code = campaign_get_full(st, id, v->kind, 0, &c, err); /* no spec in a list */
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
    store_status code = campaign_begin_get(st, id, kind, &cur, err);
    if (code != STORE_OK)
        return code;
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
