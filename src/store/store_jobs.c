/*
 * store_jobs.c — the persistent job queue: submit (cache hit, duplicate or new job, bounded
 * queue), claim, requeue after a restart, cancel, progress, finish (with its result, in one
 * transaction), get and list. Contracts in store.h; states and transitions in docs/store.md.
 *
 * DESIGN
 *   A job's state changes only by a guarded UPDATE (… WHERE state = 'RUNNING'), so a second
 *   finisher or a late cancel finds no row instead of overwriting; RETURNING hands the changed
 *   row back in the same statement. A partial unique index keeps one active job per key.
 */
#define _POSIX_C_SOURCE 200809L
#include "store_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void store_job_fini(store_job *job)
{
    if (!job)
        return;
    free(job->scene);
    free(job->lineage);
    free(job->progress);
    free(job->error_code);
    free(job->error_message);
    free(job->error_field);
    memset(job, 0, sizeof *job);
}

store_status store_job_from_row(sqlite3_stmt *s, store_job *job, store_error *err)
{
    int oom = 0;
    memset(job, 0, sizeof *job);
    job->id = sqlite3_column_int64(s, 0);
    store_copy_key(job->key, sqlite3_column_text(s, 1));
    store_job_state state = STORE_JOB_SYSTEM_ERROR;
    (void)store_job_state_parse((const char *)sqlite3_column_text(s, 2), &state);
    job->state = state;
    job->scene = store_col_dup(s, 3, &oom);
    job->lineage = store_col_dup(s, 4, &oom);
    job->progress = store_col_dup(s, 5, &oom);
    job->cancel_requested = sqlite3_column_int(s, 6);
    job->attempts = sqlite3_column_int(s, 7);
    job->created = sqlite3_column_int64(s, 8);
    job->started = sqlite3_column_int64(s, 9);
    job->finished = sqlite3_column_int64(s, 10);
    job->error_code = store_col_dup(s, 11, &oom);
    job->error_message = store_col_dup(s, 12, &oom);
    job->error_field = store_col_dup(s, 13, &oom);
    if (oom) {
        store_job_fini(job);
        return store_fail(err, STORE_ENOMEM, "out of memory reading a job");
    }
    return STORE_OK;
}

static store_status read_job(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    return store_job_from_row(s, user, err);
}

/* Step a statement expected to return one job row into *job (an UPDATE … RETURNING completes
 * too). No row: STORE_ENOTFOUND; on a failure *job holds nothing. */
static store_status step_job(sqlite3_stmt *s, store_job *job, const char *what, store_error *err)
{
    int found = 0;
    store_status code = store_row(s, read_job, job, &found, "no such job", what, err);
    if (code != STORE_OK && found)
        store_job_fini(job);
    return code;
}

store_status store_job_submit_locked(store *st, const char *key, const char *scene,
                                     const char *lineage, size_t queue_max,
                                     store_submit_outcome *outcome, store_job *job,
                                     store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, S_RES_HIT);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "cache lookup");
    int hit = 0;
    store_status code = store_row(s, NULL, NULL, &hit, NULL, "cache lookup", err);
    if (code != STORE_OK)
        return code;
    if (hit) {
        *outcome = STORE_SUBMIT_CACHED;
        return STORE_OK;
    }

    s = store_stmt(st, S_JOB_ACTIVE);
    rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    code = step_job(s, job, "active job lookup", err);
    if (code == STORE_OK) {
        *outcome = STORE_SUBMIT_DUPLICATE;
        return STORE_OK;
    }
    if (code != STORE_ENOTFOUND)
        return code;
    store_err_clear(err);

    if (queue_max > 0) {
        int64_t n = 0;
        code = store_row_int64(store_stmt(st, S_JOB_NQUEUED), &n, NULL, "queue length", err);
        if (code != STORE_OK)
            return code;
        if ((size_t)n >= queue_max)
            return store_fail(err, STORE_EFULL, "the job queue is full");
    }

    s = store_stmt(st, S_JOB_INSERT);
    rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, scene, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 3, lineage, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 4, store_now_ms());
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    code = step_job(s, job, "insert job", err);
    if (code == STORE_OK)
        *outcome = STORE_SUBMIT_CREATED;
    return code;
}

store_status store_job_submit(store *st, const char *key, const char *scene, const char *lineage,
                              size_t queue_max, store_submit_outcome *outcome, store_job *job,
                              store_error *err)
{
    store_err_clear(err);
    if (!st || !store_key_ok(key) || !scene || !lineage || !outcome || !job)
        return store_fail(err, STORE_EINVAL, "store_job_submit: bad argument");
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    code = store_job_submit_locked(st, key, scene, lineage, queue_max, outcome, job, err);
    if (code == STORE_OK) {
        code = store_tx_commit(st, err);
        if (code != STORE_OK && *outcome != STORE_SUBMIT_CACHED)
            store_job_fini(job);
    }
    if (code != STORE_OK)
        store_tx_rollback(st);
    return code;
}

store_status store_job_claim(store *st, store_job *job, store_error *err)
{
    store_err_clear(err);
    if (!st || !job)
        return store_fail(err, STORE_EINVAL, "store_job_claim: bad argument");
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    sqlite3_stmt *s = store_stmt(st, S_JOB_CLAIM);
    int rc = sqlite3_bind_int64(s, 1, store_now_ms());
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "bind");
        goto done;
    }
    code = step_job(s, job, "claim job", err);
    if (code != STORE_OK)
        goto done;
    code = store_tx_commit(st, err);
    if (code != STORE_OK)
        store_job_fini(job);
done:
    if (code != STORE_OK)
        store_tx_rollback(st);
    return code;
}

store_status store_job_requeue_running(store *st, int max_attempts, size_t *n_requeued,
                                       size_t *n_failed, store_error *err)
{
    return store_job_requeue_running_except(st, max_attempts, NULL, 0, n_requeued, n_failed, err);
}

/* keep[0..n_keep) as a JSON array text ("[3,17]"; malloc'ed), for json_each(?3). */
static char *id_list(const int64_t *keep, size_t n_keep)
{
    size_t cap = 3 + 21 * n_keep, used = 1;
    char *t = malloc(cap);
    if (!t)
        return NULL;
    t[0] = '[';
    for (size_t k = 0; k < n_keep; ++k)
        used += (size_t)snprintf(t + used, cap - used, "%s%lld", k ? "," : "", (long long)keep[k]);
    snprintf(t + used, cap - used, "]");
    return t;
}

store_status store_job_requeue_running_except(store *st, int max_attempts, const int64_t *keep,
                                              size_t n_keep, size_t *n_requeued, size_t *n_failed,
                                              store_error *err)
{
    store_err_clear(err);
    if (!st || max_attempts < 0 || (n_keep > 0 && !keep))
        return store_fail(err, STORE_EINVAL, "store_job_requeue_running: bad argument");
    char *kept = id_list(keep, n_keep);
    if (!kept)
        return store_fail(err, STORE_ENOMEM, "store_job_requeue_running: out of memory");
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK) {
        free(kept);
        return code;
    }
    int64_t now = store_now_ms();
    sqlite3_stmt *s = store_stmt(st, S_JOB_REQUEUE_CANCELED);
    int rc = sqlite3_bind_int64(s, 1, now);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 3, kept, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "cancel requested jobs");
        goto done;
    }
    s = store_stmt(st, S_JOB_REQUEUE_EXHAUSTED);
    rc = sqlite3_bind_int64(s, 1, now);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 2, max_attempts);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 3, kept, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "fail exhausted jobs");
        goto done;
    }
    size_t failed = (size_t)sqlite3_changes(st->db);
    s = store_stmt(st, S_JOB_REQUEUE);
    rc = sqlite3_bind_text(s, 3, kept, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "requeue");
        goto done;
    }
    size_t n = (size_t)sqlite3_changes(st->db);
    code = store_tx_commit(st, err);
    if (code == STORE_OK && n_requeued)
        *n_requeued = n;
    if (code == STORE_OK && n_failed)
        *n_failed = failed;
done:
    if (code != STORE_OK)
        store_tx_rollback(st);
    free(kept);
    return code;
}

/* Fetch a job inside an open transaction (no store_err_clear). */
static store_status job_get_locked(store *st, int64_t id, store_job *job, store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, S_JOB_GET);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    return step_job(s, job, "get job", err);
}

store_status store_job_cancel_locked(store *st, int64_t job_id, int queued, const char *what,
                                     store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, queued ? S_JOB_CANCEL_QUEUED : S_JOB_CANCEL_RUNNING);
    int rc = sqlite3_bind_int64(s, 1, job_id);
    if (rc == SQLITE_OK && queued)
        rc = sqlite3_bind_int64(s, 2, store_now_ms());
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    return rc == SQLITE_OK ? STORE_OK : store_sql_fail(st->db, err, rc, what);
}

store_status store_job_cancel(store *st, int64_t id, store_job *job, store_error *err)
{
    store_err_clear(err);
    if (!st)
        return store_fail(err, STORE_EINVAL, "store_job_cancel: bad argument");
    store_job cur = {0};
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    code = job_get_locked(st, id, &cur, err);
    if (code != STORE_OK)
        goto done;
    if (store_job_state_is_terminal(cur.state)) {
        code = store_fail_ended(err, "job", id, cur.state);
        goto done;
    }
    code = store_job_cancel_locked(st, id, cur.state == STORE_JOB_QUEUED, "cancel", err);
    if (code != STORE_OK)
        goto done;
    store_job_fini(&cur);
    code = job_get_locked(st, id, &cur, err);
    if (code != STORE_OK)
        goto done;
    code = store_tx_commit(st, err);
done:
    if (code != STORE_OK)
        store_tx_rollback(st);
    if (code == STORE_OK && job)
        *job = cur;
    else
        store_job_fini(&cur);
    return code;
}

/* The cancel flag RETURNING hands back, into *user (an int; NULL: not wanted). */
static store_status read_cancel_flag(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    (void)err;
    if (user)
        *(int *)user = sqlite3_column_int(s, 0);
    return STORE_OK;
}

store_status store_job_progress(store *st, int64_t id, const char *progress_json,
                                int *cancel_requested, store_error *err)
{
    store_err_clear(err);
    if (!st || !progress_json)
        return store_fail(err, STORE_EINVAL, "store_job_progress: bad argument");
    sqlite3_stmt *s = store_stmt(st, S_JOB_PROGRESS);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, progress_json, -1, SQLITE_TRANSIENT);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    return store_row(s, read_cancel_flag, cancel_requested, NULL, "job is not running", "progress",
                     err);
}

store_status store_job_finish(store *st, int64_t id, store_job_state state, const store_result *res,
                              const char *error_code, const char *error_message,
                              const char *error_field, store_error *err)
{
    store_err_clear(err);
    if (!st || state == STORE_JOB_RUNNING || (int)state < 0 || state >= STORE_JOB_STATE_COUNT)
        return store_fail(err, STORE_EINVAL, "store_job_finish: bad argument");
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if (res) {
        code = store_result_put_locked(st, res, err);
        if (code != STORE_OK)
            goto done;
    }
    sqlite3_stmt *s;
    int rc;
    if (state == STORE_JOB_QUEUED) {
        s = store_stmt(st, S_JOB_BACK);
        rc = sqlite3_bind_int64(s, 1, id);
    } else {
        s = store_stmt(st, S_JOB_FINISH);
        rc = sqlite3_bind_int64(s, 1, id);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_text(s, 2, store_job_state_name(state), -1, SQLITE_STATIC);
        if (rc == SQLITE_OK)
            rc = sqlite3_bind_int64(s, 3, store_now_ms());
        if (rc == SQLITE_OK)
            rc = store_bind_text(s, 4, error_code);
        if (rc == SQLITE_OK)
            rc = store_bind_text(s, 5, error_message);
        if (rc == SQLITE_OK)
            rc = store_bind_text(s, 6, error_field);
    }
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "finish job");
        goto done;
    }
    if (sqlite3_changes(st->db) != 1) {
        code = store_fail(err, STORE_ENOTFOUND, "job is not running");
        goto done;
    }
    code = store_tx_commit(st, err);
done:
    if (code != STORE_OK)
        store_tx_rollback(st);
    return code;
}

store_status store_job_get(store *st, int64_t id, store_job *job, store_error *err)
{
    store_err_clear(err);
    if (!st || !job)
        return store_fail(err, STORE_EINVAL, "store_job_get: bad argument");
    return job_get_locked(st, id, job, err);
}

typedef struct {
    store_job_fn fn;
    void *user;
} job_visit_ctx;

/* One row of a job list: read it, hand it to the caller's callback, release it. */
static store_status job_visit(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    job_visit_ctx *c = user;
    store_job job;
    store_status code = store_job_from_row(s, &job, err);
    if (code == STORE_OK) {
        *stop = c->fn(c->user, &job);
        store_job_fini(&job);
    }
    return code;
}

store_status store_job_list(store *st, int filter_state, int64_t after_id, size_t limit,
                            store_job_fn fn, void *user, size_t *n_seen, store_error *err)
{
    store_err_clear(err);
    if (n_seen)
        *n_seen = 0;
    if (!st || !fn || limit == 0 || filter_state >= STORE_JOB_STATE_COUNT)
        return store_fail(err, STORE_EINVAL, "store_job_list: bad argument");
    sqlite3_stmt *s = store_stmt(st, S_JOB_LIST);
    int rc = sqlite3_bind_int64(s, 1, after_id);
    if (rc == SQLITE_OK && filter_state >= 0)
        rc = sqlite3_bind_text(s, 2, store_job_state_name((store_job_state)filter_state), -1,
                               SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 3, limit > INT64_MAX ? INT64_MAX : (sqlite3_int64)limit);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    job_visit_ctx c = {fn, user};
    return store_rows(s, job_visit, &c, n_seen, "list jobs", err);
}
