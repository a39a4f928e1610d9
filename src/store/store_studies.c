/*
 * store_studies.c — accuracy studies (POST /v1/studies): a study row per study key and one
 * study_runs row per run, each run's job submitted with the study in one transaction; the
 * study's state derived from its runs until it is finalised with its outputs. Contracts and the
 * state rules in store.h.
 */
#define _POSIX_C_SOURCE 200809L
#include "store_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void store_study_fini(store_study *s)
{
    if (!s)
        return;
    store_runs_free(s->runs, s->n_runs);
    free(s->spec);
    free(s->report);
    free(s->accuracy_csv);
    free(s->orders_csv);
    free(s->work_precision_svg);
    memset(s, 0, sizeof *s);
}

/* The study's state from its runs (rule in store.h), and finished, n_done. */
static void study_derive(store_study *sd)
{
    store_runs_summary sum;
    store_runs_derive(sd->runs, sd->n_runs, sd->cancel_requested, sd->created, &sum);
    sd->n_done = sum.n_done;
    if (sd->finalised)
        return;
    sd->state = sum.state;
    sd->finished = sum.finished;
}

/* The study row (STUDY_COLS, STUDY_OUTPUTS) into *user, a zeroed store_study. */
static store_status read_study(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    store_study *sd = user;
    int oom = 0;
    sd->id = sqlite3_column_int64(s, 0);
    store_copy_key(sd->key, sqlite3_column_text(s, 1));
    sd->spec = store_col_dup(s, 2, &oom);
    sd->cancel_requested = sqlite3_column_int(s, 3);
    store_job_state fs;
    if (store_job_state_parse((const char *)sqlite3_column_text(s, 4), &fs) == 0) {
        sd->finalised = 1;
        sd->state = fs;
    }
    sd->created = sqlite3_column_int64(s, 5);
    sd->finished = sqlite3_column_int64(s, 6);
    sd->report = store_col_dup(s, 7, &oom);
    sd->accuracy_csv = store_col_dup(s, 8, &oom);
    sd->orders_csv = store_col_dup(s, 9, &oom);
    sd->work_precision_svg = store_col_dup(s, 10, &oom);
    return oom ? store_fail(err, STORE_ENOMEM, "out of memory reading a study") : STORE_OK;
}

/* Read study id (its runs, its state; outputs when asked) inside the caller's transaction or
 * read. On failure *sd is fini'd. */
static store_status study_get_locked(store *st, int64_t id, int with_outputs, store_study *sd,
                                     store_error *err)
{
    memset(sd, 0, sizeof *sd);
    sqlite3_stmt *s = store_stmt(st, S_STUDY_GET);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 2, with_outputs ? 1 : 0);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    store_status code = store_row(s, read_study, sd, NULL, "no such study", "get study", err);
    if (code == STORE_OK)
        code = store_runs_read_locked(st, S_STUDY_RUNS, sd->id, &sd->runs, &sd->n_runs, err);
    if (code == STORE_OK)
        study_derive(sd);
    else
        store_study_fini(sd);
    return code;
}

/* Submit run i of a study (as store_job_submit) and record its job in study_runs: inserted
 * when insert, else updated. *n_new counts new jobs. */
static store_status study_run_submit(store *st, int64_t study_id, size_t i,
                                     const store_study_run_in *run, int insert, size_t queue_max,
                                     size_t *n_new, store_error *err)
{
    return store_run_submit_locked(st, S_STUDY_RUN_INSERT, S_STUDY_RUN_SET_JOB, study_id, i, run,
                                   insert, queue_max, n_new, err);
}

static store_status study_insert_locked(store *st, const char *key, const char *spec, int64_t *id,
                                        store_error *err)
{
    sqlite3_stmt *s = store_stmt(st, S_STUDY_INSERT);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, spec, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 3, store_now_ms());
    return rc == SQLITE_OK ? store_row_int64(s, id, "insert study: no id", "insert study", err)
                           : store_sql_fail(st->db, err, rc, "insert study");
}

store_status store_study_submit(store *st, const char *key, const char *spec,
                                const store_study_run_in *runs, size_t n, size_t queue_max,
                                store_study_outcome *outcome, store_study *study, size_t *n_new,
                                store_error *err)
{
    store_err_clear(err);
    size_t created = 0;
    if (n_new)
        *n_new = 0;
    if (!st || !store_key_ok(key) || !spec || (n && !runs) || !outcome || !study)
        return store_fail(err, STORE_EINVAL, "store_study_submit: bad argument");
    memset(study, 0, sizeof *study);
    store_study cur;
    memset(&cur, 0, sizeof cur);
    int64_t id = 0;
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = store_find_by_key(st, S_STUDY_BY_KEY, key, &id, "find study", err)) != STORE_OK)
        goto done;
    if (id == 0) {
        if ((code = study_insert_locked(st, key, spec, &id, err)) != STORE_OK)
            goto done;
        for (size_t i = 0; i < n && code == STORE_OK; ++i)
            code = study_run_submit(st, id, i, &runs[i], 1, queue_max, &created, err);
        if (code != STORE_OK)
            goto done;
        *outcome = STORE_STUDY_CREATED;
    } else {
        if ((code = study_get_locked(st, id, 0, &cur, err)) != STORE_OK)
            goto done;
        int open = !store_job_state_is_terminal(cur.state);
        if (open || cur.state == STORE_JOB_COMPLETE) {
            *outcome = STORE_STUDY_EXISTING;
        } else {
            if (cur.n_runs != n) {
                code = store_fail(err, STORE_EINVAL,
                                  "store_study_submit: the runs differ from "
                                  "the stored study's");
                goto done;
            }
            for (size_t i = 0; i < n && code == STORE_OK; ++i)
                if (cur.runs[i].state != STORE_JOB_COMPLETE)
                    code = study_run_submit(st, id, i, &runs[i], 0, queue_max, &created, err);
            if (code != STORE_OK)
                goto done;
            code = store_exec_ids(st, S_STUDY_REOPEN, 1, id, 0, "reopen study", err);
            if (code != STORE_OK)
                goto done;
            *outcome = STORE_STUDY_REOPENED;
        }
    }
    if ((code = study_get_locked(st, id, 0, study, err)) != STORE_OK)
        goto done;
    code = store_tx_commit(st, err);
    if (code != STORE_OK)
        store_study_fini(study);
done:
    store_study_fini(&cur);
    if (code != STORE_OK)
        store_tx_rollback(st);
    else if (n_new)
        *n_new = created;
    return code;
}

store_status store_study_get(store *st, int64_t id, int with_outputs, store_study *study,
                             store_error *err)
{
    store_err_clear(err);
    if (!st || !study)
        return store_fail(err, STORE_EINVAL, "store_study_get: bad argument");
    /* One read snapshot: the study row and its runs' jobs and results agree. */
    store_status code = store_read_begin(st, err);
    if (code != STORE_OK)
        return code;
    return store_read_end(st, study_get_locked(st, id, with_outputs, study, err));
}

typedef struct {
    store_study_fn fn;
    void *user;
} study_visit_ctx;

static store_status study_visit(store *st, int64_t id, void *user, int *stop, store_error *err)
{
    study_visit_ctx *c = user;
    store_study sd;
    store_status code = study_get_locked(st, id, 0, &sd, err);
    if (code == STORE_OK) {
        *stop = c->fn(c->user, &sd);
        store_study_fini(&sd);
    }
    return code;
}

store_status store_study_list(store *st, int64_t after_id, size_t limit, store_study_fn fn,
                              void *user, size_t *n_seen, store_error *err)
{
    if (!fn)
        return store_fail(err, STORE_EINVAL, "store_study_list: bad argument");
    study_visit_ctx c = {fn, user};
    return store_list_walk(st, S_STUDY_LIST, after_id, limit, study_visit, &c, n_seen, err);
}

store_status store_study_cancel(store *st, int64_t id, store_study *study, store_error *err)
{
    store_err_clear(err);
    if (!st)
        return store_fail(err, STORE_EINVAL, "store_study_cancel: bad argument");
    store_study cur;
    memset(&cur, 0, sizeof cur);
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = study_get_locked(st, id, 0, &cur, err)) != STORE_OK)
        goto done;
    if (store_job_state_is_terminal(cur.state)) {
        code = store_fail_ended(err, "study", id, cur.state);
        goto done;
    }
    if ((code = store_exec_ids(st, S_STUDY_CANCEL, 1, id, 0, "cancel study", err)) != STORE_OK)
        goto done;
    code = store_runs_cancel_locked(st, S_STUDY_JOB_SHARED, id, cur.runs, cur.n_runs, err);
    if (code != STORE_OK)
        goto done;
    store_study_fini(&cur);
    if ((code = study_get_locked(st, id, 0, &cur, err)) != STORE_OK)
        goto done;
    code = store_tx_commit(st, err);
done:
    if (code != STORE_OK)
        store_tx_rollback(st);
    if (code == STORE_OK && study)
        *study = cur;
    else
        store_study_fini(&cur);
    return code;
}

store_status store_study_finalise(store *st, int64_t id, store_job_state state, const char *report,
                                  const char *accuracy_csv, const char *orders_csv,
                                  const char *work_precision_svg, store_error *err)
{
    store_err_clear(err);
    if (!st || !store_job_state_is_terminal(state))
        return store_fail(err, STORE_EINVAL, "store_study_finalise: bad argument");
    store_study cur;
    memset(&cur, 0, sizeof cur);
    store_status code = store_tx_begin(st, err);
    if (code != STORE_OK)
        return code;
    if ((code = study_get_locked(st, id, 0, &cur, err)) != STORE_OK)
        goto done;
    if (cur.finalised || cur.state != state) {
        char msg[128];
        snprintf(msg, sizeof msg, "study %lld is %s%s, not %s", (long long)id,
                 cur.finalised ? "already " : "", store_job_state_name(cur.state),
                 store_job_state_name(state));
        code = store_fail(err, STORE_ECONFLICT, msg);
        goto done;
    }
    sqlite3_stmt *s = store_stmt(st, S_STUDY_FINALISE);
    int rc = sqlite3_bind_int64(s, 1, id);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, store_job_state_name(state), -1, SQLITE_STATIC);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 3, cur.finished);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 4, report);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 5, accuracy_csv);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 6, orders_csv);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 7, work_precision_svg);
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    if (rc != SQLITE_OK) {
        code = store_sql_fail(st->db, err, rc, "finalise study");
        goto done;
    }
    code = store_tx_commit(st, err);
done:
    store_study_fini(&cur);
    if (code != STORE_OK)
        store_tx_rollback(st);
    return code;
}
