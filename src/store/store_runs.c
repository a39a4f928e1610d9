/*
 * store_runs.c — what studies, chains and campaigns share: their member runs (a study's runs, a
 * chain's steps, a sweep's tuples: one key, label and job each, read with their job's state and
 * their result's status; submitted and recorded; their state and counts by the study rule; the
 * cancel of their jobs that spares one another open campaign shares), and the paged list of any
 * of them, walked in one read snapshot. Declared in store_int.h; the state rules are store.h's.
 */
#define _POSIX_C_SOURCE 200809L
#include "arch.h"
#include "store_int.h"

#include <stdlib.h>
#include <string.h>

/* The run's state by the rule in store.h. */
static store_job_state run_state(const store_study_run *r, int has_job_state,
                                 store_job_state job_state)
{
    if (arch_status_named(r->result_status) == ARCH_OK)
        return STORE_JOB_COMPLETE;
    return r->job_id && has_job_state ? job_state : STORE_JOB_SYSTEM_ERROR;
}

typedef struct {
    store_study_run **runs;
    size_t *n_runs;
    size_t cap;
} runs_ctx;

/* One run row (key, label, job_id, job state, cancel flag, error code, result status, finished)
 * appended to the caller's array, grown by doubling. */
static store_status read_run(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    runs_ctx *c = user;
    if (*c->n_runs == c->cap) {
        size_t nc = c->cap ? 2 * c->cap : 16;
        store_study_run *nr = realloc(*c->runs, nc * sizeof *nr);
        if (!nr)
            return store_fail(err, STORE_ENOMEM, "out of memory reading runs");
        *c->runs = nr;
        c->cap = nc;
    }
    int oom = 0;
    store_study_run *r = &(*c->runs)[(*c->n_runs)++];
    memset(r, 0, sizeof *r);
    store_copy_key(r->key, sqlite3_column_text(s, 0));
    r->label = store_col_dup(s, 1, &oom);
    r->job_id = sqlite3_column_int64(s, 2);
    store_job_state js = STORE_JOB_SYSTEM_ERROR;
    int has_js = store_job_state_parse((const char *)sqlite3_column_text(s, 3), &js) == 0;
    r->cancel_requested = sqlite3_column_int(s, 4);
    r->error_code = store_col_dup(s, 5, &oom);
    r->result_status = store_col_dup(s, 6, &oom);
    r->finished = sqlite3_column_int64(s, 7);
    r->state = run_state(r, has_js, js);
    return oom ? store_fail(err, STORE_ENOMEM, "out of memory reading runs") : STORE_OK;
}

store_status store_runs_read_locked(store *st, int which, int64_t id, store_study_run **runs,
                                    size_t *n_runs, store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, which);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    runs_ctx c = {runs, n_runs, *n_runs};
    return store_rows(s, read_run, &c, NULL, "runs", err);
}

void store_runs_free(store_study_run *runs, size_t n_runs)
{
    for (size_t i = 0; runs && i < n_runs; ++i) {
        free(runs[i].label);
        free(runs[i].error_code);
        free(runs[i].result_status);
    }
    free(runs);
}

store_status store_list_walk(store *st, int which, int64_t after_id, size_t limit,
                             store_visit_fn visit, void *user, size_t *n_seen, store_error *err)
{
    store_err_clear(err);
    if (n_seen)
        *n_seen = 0;
    if (!st || limit == 0 || limit > LIST_PAGE_MAX)
        return store_fail(err, STORE_EINVAL, "list: bad argument");
    store_status code = store_read_begin(st, err);
    if (code != STORE_OK)
        return code;
    int64_t ids[LIST_PAGE_MAX];
    size_t n_ids = 0, n = 0;
    sqlite3_stmt *s = store_stmt(st, which);
    int rc = sqlite3_bind_int64(s, 1, after_id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 2, (sqlite3_int64)limit);
    code = rc == SQLITE_OK ? store_read_ids(s, ids, limit, &n_ids, "list", err)
                           : store_sql_fail(st->db, err, rc, "list");
    for (size_t i = 0; code == STORE_OK && i < n_ids; ++i) {
        int stop = 0;
        code = visit(st, ids[i], user, &stop, err);
        n += code == STORE_OK;
        if (stop)
            break;
    }
    (void)store_read_end(st, code);
    if (n_seen)
        *n_seen = n;
    return code;
}

store_status store_find_by_key(store *st, int which, const char *key, int64_t *id, const char *what,
                               store_error *err)
{
    *id = 0;
    sqlite3_stmt *s = store_stmt(st, which);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    return rc == SQLITE_OK ? store_row_int64(s, id, NULL, what, err)
                           : store_sql_fail(st->db, err, rc, what);
}

store_status store_member_submit_locked(store *st, const char *key, const char *scene,
                                        const char *lineage, size_t queue_max, int64_t *job_id,
                                        int *created, store_error *err)
{
    store_submit_outcome oc;
    store_job job;
    memset(&job, 0, sizeof job);
    store_status code = store_job_submit_locked(st, key, scene, lineage, queue_max, &oc, &job, err);
    if (code != STORE_OK)
        return code;
    *job_id = oc == STORE_SUBMIT_CACHED ? 0 : job.id;
    *created = oc == STORE_SUBMIT_CREATED;
    store_job_fini(&job);
    return STORE_OK;
}

store_status store_run_insert(store *st, int which, int64_t owner_id, size_t idx, const char *key,
                              const char *label, int64_t job_id, const char *what, store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, which);
    int rc = sqlite3_bind_int64(s, 1, owner_id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 2, (sqlite3_int64)idx);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 3, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 4, label, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = job_id ? sqlite3_bind_int64(s, 5, job_id) : sqlite3_bind_null(s, 5);
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    return rc == SQLITE_OK ? STORE_OK : store_sql_fail(st->db, err, rc, what);
}

store_status store_job_shared_locked(store *st, int which, int64_t job_id, int64_t owner_id,
                                     int *shared, const char *what, store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, which);
    int rc = sqlite3_bind_int64(s, 1, job_id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 2, owner_id);
    int64_t v = 0;
    store_status code = rc == SQLITE_OK ? store_row_int64(s, &v, NULL, what, err)
                                        : store_sql_fail(st->db, err, rc, what);
    *shared = v > 0;
    return code;
}

void store_runs_derive(const store_study_run *runs, size_t n, int cancel_requested,
                       int64_t created, store_runs_summary *out)
{
    size_t sys = 0, num = 0;
    int64_t last = 0;
    memset(out, 0, sizeof *out);
    for (size_t i = 0; i < n; ++i) {
        const store_study_run *r = &runs[i];
        if (r->finished > last)
            last = r->finished;
        switch (r->state) {
        case STORE_JOB_QUEUED:
            ++out->n_queued;
            break;
        case STORE_JOB_RUNNING:
            ++out->n_running;
            break;
        case STORE_JOB_SYSTEM_ERROR:
        case STORE_JOB_CANCELED:
            ++sys;
            break;
        case STORE_JOB_NUMERICAL_ERROR:
            ++num;
            break;
        case STORE_JOB_COMPLETE:
            ++out->n_complete;
            out->n_cached += r->job_id == 0;
            break;
        default:
            break;
        }
    }
    size_t active = out->n_queued + out->n_running;
    out->n_failed = sys + num;
    out->n_done = n - active;
    if (active) {
        out->state = out->n_running || out->n_done ? STORE_JOB_RUNNING : STORE_JOB_QUEUED;
        return;
    }
    out->finished = last ? last : created;
    out->state = cancel_requested ? STORE_JOB_CANCELED
                 : sys            ? STORE_JOB_SYSTEM_ERROR
                 : num            ? STORE_JOB_NUMERICAL_ERROR
                                  : STORE_JOB_COMPLETE;
}

store_status store_runs_cancel_locked(store *st, int shared, int64_t owner_id,
                                      const store_study_run *runs, size_t n, store_error *err)
{
    for (size_t i = 0; i < n; ++i) {
        const store_study_run *r = &runs[i];
        int queued = r->state == STORE_JOB_QUEUED;
        if (!r->job_id || (!queued && r->state != STORE_JOB_RUNNING))
            continue;
        int other = 0;
        store_status code =
            store_job_shared_locked(st, shared, r->job_id, owner_id, &other, "shared job", err);
        if (code == STORE_OK && !other)
            code = store_job_cancel_locked(st, r->job_id, queued, "cancel run", err);
        if (code != STORE_OK)
            return code;
    }
    return STORE_OK;
}

store_status store_run_submit_locked(store *st, int insert_stmt, int set_job_stmt,
                                     int64_t owner_id, size_t idx, const store_study_run_in *run,
                                     int insert, size_t queue_max, size_t *n_new,
                                     store_error *err)
{
    if (!store_key_ok(run->key) || !run->scene || !run->lineage || !run->label)
        return store_fail(err, STORE_EINVAL, "submit: bad member run");
    int64_t job_id = 0;
    int created = 0;
    store_status code = store_member_submit_locked(st, run->key, run->scene, run->lineage,
                                                   queue_max, &job_id, &created, err);
    if (code != STORE_OK)
        return code;
    *n_new += (size_t)created;
    if (insert)
        return store_run_insert(st, insert_stmt, owner_id, idx, run->key, run->label, job_id,
                                "member run", err);
    sqlite3_stmt *s = store_stmt(st, set_job_stmt);
    int rc = sqlite3_bind_int64(s, 1, owner_id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 2, (sqlite3_int64)idx);
    if (rc == SQLITE_OK)
        rc = job_id ? sqlite3_bind_int64(s, 3, job_id) : sqlite3_bind_null(s, 3);
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    return rc == SQLITE_OK ? STORE_OK : store_sql_fail(st->db, err, rc, "member run");
}
