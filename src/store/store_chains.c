/*
 * store_chains.c — chains of continuation steps (POST /v1/chains): a chain row per chain key
 * and one chain_steps row per step submitted so far (a step's key needs the previous step's
 * result, so steps are added one by one as the chain advances). The chain's state is derived
 * from its steps. Contracts and the state rules in store.h.
 */
#define _POSIX_C_SOURCE 200809L
#include "arch.h"
#include "store_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void store_chain_fini(store_chain *c)
{
    if (!c)
        return;
    store_runs_free(c->runs, c->n_runs);
    free(c->spec);
    memset(c, 0, sizeof *c);
}

/* The chain's state from its steps (rule in store.h). */
static void chain_derive(store_chain *c)
{
    c->n_done = 0;
    c->failed_step = -1;
    c->finished = 0;
    while (c->n_done < c->n_runs && c->runs[c->n_done].state == STORE_JOB_COMPLETE)
        ++c->n_done;
    int64_t last = c->n_runs ? c->runs[c->n_runs - 1].finished : 0;
    if (c->n_done < c->n_runs) {
        const store_study_run *r = &c->runs[c->n_done];
        if (store_job_state_is_terminal(r->state)) {
            c->failed_step = (long)c->n_done;
            c->state = c->cancel_requested ? STORE_JOB_CANCELED : r->state;
            c->finished = r->finished ? r->finished : c->created;
        } else {
            c->state = r->state == STORE_JOB_QUEUED && c->n_runs == 1 ? STORE_JOB_QUEUED
                                                                      : STORE_JOB_RUNNING;
        }
        return;
    }
    if (c->n_done == c->n_steps) {
        c->state = STORE_JOB_COMPLETE;
        c->finished = last ? last : c->created;
    } else if (c->cancel_requested) {
        c->state = STORE_JOB_CANCELED;
        c->finished = last ? last : c->created;
    } else {
        c->state = c->n_runs ? STORE_JOB_RUNNING : STORE_JOB_QUEUED;
    }
}

/* The chain row (id, key, spec, n_steps, cancel_requested, created) into *user, zeroed. */
static store_status read_chain(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    store_chain *c = user;
    int oom = 0;
    c->id = sqlite3_column_int64(s, 0);
    store_copy_key(c->key, sqlite3_column_text(s, 1));
    c->spec = store_col_dup(s, 2, &oom);
    c->n_steps = (size_t)sqlite3_column_int64(s, 3);
    c->cancel_requested = sqlite3_column_int(s, 4);
    c->created = sqlite3_column_int64(s, 5);
    return oom ? store_fail(err, STORE_ENOMEM, "out of memory reading a chain") : STORE_OK;
}

/* Read chain id (its steps, its state) inside the caller's transaction or read. On failure *c
 * is fini'd. */
static store_status chain_get_locked(store *st, int64_t id, store_chain *c, store_error *err)
{
    memset(c, 0, sizeof *c);
    sqlite3_stmt *s = store_stmt(st, S_CHAIN_GET);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    store_status code = store_row(s, read_chain, c, NULL, "no such chain", "get chain", err);
    if (code == STORE_OK)
        code = store_runs_read_locked(st, S_CHAIN_STEPS, id, &c->runs, &c->n_runs, err);
    if (code == STORE_OK)
        chain_derive(c);
    else
        store_chain_fini(c);
    return code;
}

store_status store_chain_submit(store *st, const char *key, const char *spec, size_t n_steps,
                                store_study_outcome *outcome, store_chain *chain, store_error *err)
{
    store_err_clear(err);
    if (!st || !store_key_ok(key) || !spec || n_steps == 0 || !outcome || !chain)
        return store_fail(err, STORE_EINVAL, "store_chain_submit: bad argument");
    memset(chain, 0, sizeof *chain);
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    int64_t id = 0;
    if ((code = store_find_by_key(st, S_CHAIN_BY_KEY, key, &id, "find chain", err)) != STORE_OK)
        goto done;
    if (id == 0) {
        sqlite3_stmt *s = store_stmt(st, S_CHAIN_INSERT);
        int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_text(s, 2, spec, -1, SQLITE_TRANSIENT);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_int64(s, 3, (sqlite3_int64)n_steps);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_int64(s, 4, store_now_ms());
        code = rc == SQLITE_OK ? store_row_int64(s, &id, "insert chain: no id", "insert chain", err)
                               : store_sql_fail(st->db, err, rc, "insert chain");
        if (code != STORE_OK)
            goto done;
        *outcome = STORE_STUDY_CREATED;
    } else {
        store_chain cur;
        if ((code = chain_get_locked(st, id, &cur, err)) != STORE_OK)
            goto done;
        /* A run cut short (a wall-budget end) is not deterministic either (docs/cache.md): run
         * it again. */
        const char *why = cur.failed_step >= 0 ? cur.runs[cur.failed_step].result_status : NULL;
        int reopen = cur.state == STORE_JOB_CANCELED || cur.state == STORE_JOB_SYSTEM_ERROR ||
                     arch_status_cut(arch_status_named(why));
        size_t from = cur.failed_step >= 0 ? (size_t)cur.failed_step : cur.n_runs;
        store_chain_fini(&cur);
        *outcome = STORE_STUDY_EXISTING;
        if (reopen) {
            code = store_exec_ids(st, S_CHAIN_REOPEN, 1, id, 0, "reopen chain", err);
            if (code == STORE_OK)
                code =
                    store_exec_ids(st, S_CHAIN_TRUNCATE, 2, id, (int64_t)from, "reopen chain", err);
            if (code != STORE_OK)
                goto done;
            *outcome = STORE_STUDY_REOPENED;
        }
    }
    if ((code = chain_get_locked(st, id, chain, err)) != STORE_OK)
        goto done;
    code = store_tx_commit(st, err);
    if (code != STORE_OK)
        store_chain_fini(chain);
done:
    if (code != STORE_OK)
        store_tx_rollback(st);
    return code;
}

store_status store_chain_step_submit(store *st, int64_t id, size_t idx, const char *key,
                                     const char *scene, const char *lineage, const char *label,
                                     size_t queue_max, int *new_job, store_error *err)
{
    store_err_clear(err);
    if (new_job)
        *new_job = 0;
    if (!st || !store_key_ok(key) || !scene || !lineage || !label)
        return store_fail(err, STORE_EINVAL, "store_chain_step_submit: bad argument");
    store_chain cur;
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = chain_get_locked(st, id, &cur, err)) != STORE_OK)
        goto done;
    int ready = !cur.cancel_requested && idx == cur.n_runs && idx < cur.n_steps &&
                (idx == 0 || cur.runs[idx - 1].state == STORE_JOB_COMPLETE);
    store_chain_fini(&cur);
    if (!ready) {
        code = store_fail(err, STORE_ECONFLICT, "the chain is not waiting for this step");
        goto done;
    }
    int64_t job_id = 0;
    int created = 0;
    code = store_member_submit_locked(st, key, scene, lineage, queue_max, &job_id, &created, err);
    if (code != STORE_OK)
        goto done;
    code =
        store_run_insert(st, S_CHAIN_STEP_INSERT, id, idx, key, label, job_id, "chain step", err);
    if (code != STORE_OK)
        goto done;
    code = store_tx_commit(st, err);
    if (code == STORE_OK && new_job)
        *new_job = created;
done:
    if (code != STORE_OK)
        store_tx_rollback(st);
    return code;
}

store_status store_chain_get(store *st, int64_t id, store_chain *chain, store_error *err)
{
    store_err_clear(err);
    if (!st || !chain)
        return store_fail(err, STORE_EINVAL, "store_chain_get: bad argument");
    store_status code = store_read_begin(st, err);
    if (code != STORE_OK)
        return code;
    return store_read_end(st, chain_get_locked(st, id, chain, err));
}

typedef struct {
    store_chain_fn fn;
    void *user;
} chain_visit_ctx;

static store_status chain_visit(store *st, int64_t id, void *user, int *stop, store_error *err)
{
    chain_visit_ctx *v = user;
    store_chain c;
    store_status code = chain_get_locked(st, id, &c, err);
    if (code == STORE_OK) {
        *stop = v->fn(v->user, &c);
        store_chain_fini(&c);
    }
    return code;
}

store_status store_chain_list(store *st, int64_t after_id, size_t limit, store_chain_fn fn,
                              void *user, size_t *n_seen, store_error *err)
{
    if (!fn)
        return store_fail(err, STORE_EINVAL, "store_chain_list: bad argument");
    chain_visit_ctx c = {fn, user};
    return store_list_walk(st, S_CHAIN_LIST, after_id, limit, chain_visit, &c, n_seen, err);
}

store_status store_chain_open_ids(store *st, int64_t *ids, size_t cap, size_t *n, store_error *err)
{
    store_err_clear(err);
    if (!st || !ids || !n || cap == 0)
        return store_fail(err, STORE_EINVAL, "store_chain_open_ids: bad argument");
    *n = 0;
    sqlite3_stmt *s = store_stmt(st, S_CHAIN_OPEN);
    int rc = sqlite3_bind_int64(s, 1, (sqlite3_int64)cap);
    return rc == SQLITE_OK ? store_read_ids(s, ids, cap, n, "open chains", err)
                           : store_sql_fail(st->db, err, rc, "open chains");
}

store_status store_chain_cancel(store *st, int64_t id, store_chain *chain, store_error *err)
{
    store_err_clear(err);
    if (!st)
        return store_fail(err, STORE_EINVAL, "store_chain_cancel: bad argument");
    store_chain cur;
    memset(&cur, 0, sizeof cur);
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = chain_get_locked(st, id, &cur, err)) != STORE_OK)
        goto done;
    if (store_job_state_is_terminal(cur.state)) {
        code = store_fail_ended(err, "chain", id, cur.state);
        goto done;
    }
    if ((code = store_exec_ids(st, S_CHAIN_CANCEL, 1, id, 0, "cancel chain", err)) != STORE_OK)
        goto done;
    /* Only the last step submitted can be active. */
    if (cur.n_runs && (code = store_runs_cancel_locked(st, S_CHAIN_JOB_SHARED, id,
                                                       &cur.runs[cur.n_runs - 1], 1, err)) !=
                          STORE_OK)
        goto done;
    store_chain_fini(&cur);
    if ((code = chain_get_locked(st, id, &cur, err)) != STORE_OK)
        goto done;
    code = store_tx_commit(st, err);
done:
    if (code != STORE_OK)
        store_tx_rollback(st);
    if (code == STORE_OK && chain)
        *chain = cur;
    else
        store_chain_fini(&cur);
    return code;
}
