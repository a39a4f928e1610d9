/*
 * store_results.c — the result cache: one row per cache key, put (an "ok" row is never
 * replaced), get (with or without the waveform blob) and the filtered, key-ordered list.
 * Contracts in store.h; the columns and blob formats in docs/store.md; a row's meaning is the
 * codec's (store_codec.c).
 */
#define _POSIX_C_SOURCE 200809L
#include "store_int.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void store_result_fini(store_result *res)
{
    if (!res)
        return;
    free(res->scene);
    free(res->lineage);
    free(res->status);
    free(res->error);
    free(res->metrics);
    free(res->cost);
    free(res->waveform_format);
    free(res->waveform);
    free(res->final_state);
    free(res->extra);
    memset(res, 0, sizeof *res);
}

store_status store_result_from_row(sqlite3_stmt *s, store_result *res, store_error *err)
{
    int oom = 0;
    memset(res, 0, sizeof *res);
    store_copy_key(res->key, sqlite3_column_text(s, 0));
    res->scene = store_col_dup(s, 1, &oom);
    res->model_version = sqlite3_column_int(s, 2);
    res->lineage = store_col_dup(s, 3, &oom);
    res->status = store_col_dup(s, 4, &oom);
    res->error = store_col_dup(s, 5, &oom);
    res->S = sqlite3_column_double(s, 6);
    res->rho = sqlite3_column_double(s, 7);
    res->M = sqlite3_column_double(s, 8);
    res->kappa_c = sqlite3_column_double(s, 9);
    res->metrics = store_col_dup(s, 10, &oom);
    res->cost = store_col_dup(s, 11, &oom);
    res->waveform_format = store_col_dup(s, 12, &oom);
    /* A column of the wrong type reads as a value the row check refuses (created -1, t_final
     * NaN), never as the 0 that SQLite would convert it to. */
    res->created = sqlite3_column_type(s, 13) == SQLITE_INTEGER ? sqlite3_column_int64(s, 13) : -1;
    res->t_final = sqlite3_column_type(s, 14) == SQLITE_FLOAT ||
                           sqlite3_column_type(s, 14) == SQLITE_INTEGER
                       ? sqlite3_column_double(s, 14)
                       : NAN;
    res->final_state = store_col_dup(s, 15, &oom);
    res->extra = store_col_dup(s, 16, &oom);
    const void *blob = sqlite3_column_blob(s, 17);
    size_t n = (size_t)sqlite3_column_bytes(s, 17);
    if (blob && n > 0) {
        res->waveform = malloc(n);
        if (res->waveform) {
            memcpy(res->waveform, blob, n);
            res->waveform_len = n;
        } else {
            oom = 1;
        }
    }
    if (oom) {
        store_result_fini(res);
        return store_fail(err, STORE_ENOMEM, "out of memory reading a result");
    }
    return STORE_OK;
}

store_status store_result_put_locked(store *st, const store_result *r, store_error *err)
{
    if (!store_key_ok(r->key) || !r->scene || !r->lineage || !r->status || !r->waveform_format)
        return store_fail(err, STORE_EINVAL, "store_result_put: bad result record");
    sqlite3_stmt *s = store_stmt(st, S_RES_PUT);
    int rc = sqlite3_bind_text(s, 1, r->key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 2, r->scene, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 3, r->model_version);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 4, r->lineage, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 5, r->status, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 6, r->error);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 7, r->S);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 8, r->rho);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 9, r->M);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 10, r->kappa_c);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 11, r->metrics);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 12, r->cost);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(s, 13, r->waveform_format, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 14, r->created ? r->created : store_now_ms());
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_double(s, 15, r->t_final);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 16, r->final_state);
    if (rc == SQLITE_OK)
        rc = store_bind_text(s, 17, r->extra);
    if (rc == SQLITE_OK)
        rc = r->waveform ? sqlite3_bind_blob64(s, 18, r->waveform, r->waveform_len, SQLITE_STATIC)
                         : sqlite3_bind_null(s, 18);
    if (rc == SQLITE_OK)
        rc = store_step_done(s);
    sqlite3_clear_bindings(s); /* the blob was bound SQLITE_STATIC: drop it now */
    return rc == SQLITE_OK ? STORE_OK : store_sql_fail(st->db, err, rc, "put result");
}

store_status store_result_put(store *st, const store_result *res, store_error *err)
{
    store_err_clear(err);
    if (!st || !res)
        return store_fail(err, STORE_EINVAL, "store_result_put: bad argument");
    return store_result_put_locked(st, res, err);
}

static store_status read_result(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    return store_result_from_row(s, user, err);
}

store_status store_result_get(store *st, const char *key, int with_waveform, store_result *res,
                              store_error *err)
{
    store_err_clear(err);
    if (!st || !key || !res)
        return store_fail(err, STORE_EINVAL, "store_result_get: bad argument");
    sqlite3_stmt *s = store_stmt(st, S_RES_GET);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 2, with_waveform ? 1 : 0);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    int found = 0;
    store_status code = store_row(s, read_result, res, &found, "no such result", "get result", err);
    if (code != STORE_OK && found)
        store_result_fini(res);
    return code;
}

store_status store_result_waveform_bytes(store *st, const char *key, size_t *bytes,
                                         store_error *err)
{
    store_err_clear(err);
    if (!st || !key || !bytes)
        return store_fail(err, STORE_EINVAL, "store_result_waveform_bytes: bad argument");
    sqlite3_stmt *s = store_stmt(st, S_RES_WAVE_BYTES);
    int rc = sqlite3_bind_text(s, 1, key, -1, SQLITE_TRANSIENT);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    int64_t n = 0;
    store_status code = store_row_int64(s, &n, "no such result", "waveform size", err);
    *bytes = code == STORE_OK && n > 0 ? (size_t)n : 0;
    return code;
}

typedef struct {
    store_result_fn fn;
    void *user;
} result_visit_ctx;

/* One row of a result list: read it, hand it to the caller's callback, release it. */
static store_status result_visit(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    result_visit_ctx *c = user;
    store_result res;
    store_status code = store_result_from_row(s, &res, err);
    if (code == STORE_OK) {
        *stop = c->fn(c->user, &res);
        store_result_fini(&res);
    }
    return code;
}

store_status store_result_list(store *st, const store_result_query *q, store_result_fn fn,
                               void *user, size_t *n_seen, store_error *err)
{
    store_err_clear(err);
    if (n_seen)
        *n_seen = 0;
    if (!st || !q || !fn || q->limit == 0)
        return store_fail(err, STORE_EINVAL, "store_result_list: bad argument");
    sqlite3_stmt *s = store_stmt(st, S_RES_LIST);
    int rc = sqlite3_bind_text(s, 1, q->after_key ? q->after_key : "", -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK && q->has_S)
        rc = sqlite3_bind_double(s, 2, q->S);
    if (rc == SQLITE_OK && q->has_rho)
        rc = sqlite3_bind_double(s, 3, q->rho);
    if (rc == SQLITE_OK && q->has_M)
        rc = sqlite3_bind_double(s, 4, q->M);
    if (rc == SQLITE_OK && q->has_kappa_c)
        rc = sqlite3_bind_double(s, 5, q->kappa_c);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int64(s, 6, q->limit > INT64_MAX ? INT64_MAX : (sqlite3_int64)q->limit);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_int(s, 7, q->with_waveform ? 1 : 0);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "bind");
    result_visit_ctx c = {fn, user};
    return store_rows(s, result_visit, &c, n_seen, "list results", err);
}
