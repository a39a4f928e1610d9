/*
 * store_maint.c — maintenance and the figures `archsim db` and /v1/health read: stats (one
 * snapshot), queue length, merge of another database file (every row decoded first; nothing
 * merged if one does not), vacuum and the integrity check. Contracts in store.h.
 */
#define _POSIX_C_SOURCE 200809L
#include "store_codec.h"
#include "store_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A (state, count) row into stats->jobs. */
static store_status read_job_count(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    (void)err;
    store_stats *stats = user;
    store_job_state state;
    if (store_job_state_parse((const char *)sqlite3_column_text(s, 0), &state) == 0)
        stats->jobs[state] = (size_t)sqlite3_column_int64(s, 1);
    return STORE_OK;
}

/* The (results, results ok, waveform bytes) row into stats. */
static store_status read_result_counts(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    (void)err;
    store_stats *stats = user;
    stats->results = (size_t)sqlite3_column_int64(s, 0);
    stats->results_ok = (size_t)sqlite3_column_int64(s, 1);
    stats->waveform_bytes = (uint64_t)sqlite3_column_int64(s, 2);
    return STORE_OK;
}

store_status store_get_stats(store *st, store_stats *stats, store_error *err)
{
    store_err_clear(err);
    if (!st || !stats)
        return store_fail(err, STORE_EINVAL, "store_get_stats: bad argument");
    memset(stats, 0, sizeof *stats);
    stats->schema_version = STORE_SCHEMA_VERSION;
    /* One read transaction so the figures are one snapshot. */
    store_status code = store_read_begin(st, err);
    if (code != STORE_OK)
        return code;
    int64_t pages = 0, page_size = 0;
    code = store_rows(store_stmt(st, S_STATS_JOBS), read_job_count, stats, NULL, "job stats", err);
    if (code == STORE_OK)
        code = store_row(store_stmt(st, S_STATS_RES), read_result_counts, stats, NULL, NULL,
                         "result stats", err);
    if (code == STORE_OK)
        code = store_row_int64(store_stmt(st, S_PAGE_COUNT), &pages, NULL, "page count", err);
    if (code == STORE_OK)
        code = store_row_int64(store_stmt(st, S_PAGE_SIZE), &page_size, NULL, "page count", err);
    if (code == STORE_OK)
        stats->file_bytes = (uint64_t)pages * (uint64_t)page_size;
    return store_read_end(st, code);
}

store_status store_queue_length(store *st, size_t *n, store_error *err)
{
    store_err_clear(err);
    if (!st || !n)
        return store_fail(err, STORE_EINVAL, "store_queue_length: bad argument");
    int64_t v = 0;
    store_status code =
        store_row_int64(store_stmt(st, S_JOB_NQUEUED), &v, NULL, "queue length", err);
    if (code == STORE_OK)
        *n = (size_t)v;
    return code;
}

/* Count the rows one merge statement touched. */
static store_status merge_exec(store *st, const char *sql, size_t *count, store_error *err)
{
    int rc = sqlite3_exec(st->db, sql, NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "merge");
    if (count)
        *count = (size_t)sqlite3_changes(st->db);
    return STORE_OK;
}

/* "file:" URI of a path opened read-only: every byte outside [A-Za-z0-9/._~-] percent-encoded,
 * so that '?', '#' and '%' in a file name are part of the name (sqlite3_free the result). */
static char *readonly_uri(const char *path)
{
    static const char hex[] = "0123456789ABCDEF";
    size_t n = strlen(path);
    char *uri = sqlite3_malloc64(5 + 3 * (sqlite3_uint64)n + 9 + 1);
    if (!uri)
        return NULL;
    char *p = uri;
    memcpy(p, "file:", 5);
    p += 5;
    for (const unsigned char *c = (const unsigned char *)path; *c; ++c) {
        if ((*c >= 'A' && *c <= 'Z') || (*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') ||
            *c == '/' || *c == '.' || *c == '_' || *c == '~' || *c == '-') {
            *p++ = (char)*c;
        } else {
            *p++ = '%';
            *p++ = hex[*c >> 4];
            *p++ = hex[*c & 15];
        }
    }
    memcpy(p, "?mode=ro", 9);
    return uri;
}

/* Decode every row of merge_src.results through the codec (store_result_check). STORE_OK, or
 * STORE_EINVAL naming the first bad row's key and the count of bad rows. */
typedef struct {
    size_t bad, rows;
    char first[sizeof((store_error *)0)->message]; /* the first bad row's key and error */
} merge_check_ctx;

static store_status check_row(sqlite3_stmt *s, void *user, int *stop, store_error *err)
{
    (void)stop;
    merge_check_ctx *c = user;
    store_result row;
    store_status code = store_result_from_row(s, &row, err);
    if (code != STORE_OK)
        return code;
    ++c->rows;
    arch_error aerr;
    arch_error_clear(&aerr);
    arch_status ar = store_result_check(&row, &aerr);
    if (ar == ARCH_ENOMEM) {
        code = store_fail(err, STORE_ENOMEM, "out of memory checking a merged row");
    } else if (ar != ARCH_OK && c->bad++ == 0) {
        snprintf(c->first, sizeof c->first, "row %s: %.60s%s%.120s", row.key, aerr.field,
                 aerr.field[0] ? ": " : "", aerr.message);
    }
    store_result_fini(&row);
    return code;
}

static store_status merge_check_rows(store *st, store_error *err)
{
    merge_check_ctx c = {0, 0, ""};
    store_status code =
        store_sql_rows(st->db, "SELECT " RES_COLS ", waveform FROM merge_src.results ORDER BY key",
                       check_row, &c, NULL, "merge check", err);
    if (code == STORE_OK && c.bad > 0) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "%zu of %zu rows do not decode, nothing merged; %.180s", c.bad,
                 c.rows, c.first);
        code = store_fail(err, STORE_EINVAL, msg);
    }
    return code;
}

store_status store_merge(store *st, const char *other_path, store_merge_stats *ms, store_error *err)
{
    store_err_clear(err);
    if (!st || !other_path || !ms)
        return store_fail(err, STORE_EINVAL, "store_merge: bad argument");
    memset(ms, 0, sizeof *ms);

    /* Check the other file through the public path: opens read-only, refuses other schemas. */
    store *other = NULL;
    store_config ocfg = {.path = other_path, .read_only = 1};
    store_status code = store_open(&ocfg, &other, err);
    store_close(other);
    if (code != STORE_OK)
        return code;

    char *uri = readonly_uri(other_path);
    if (!uri)
        return store_fail(err, STORE_ENOMEM, "store_merge: out of memory");
    sqlite3_stmt *att = NULL;
    int rc = sqlite3_prepare_v2(st->db, "ATTACH DATABASE ?1 AS merge_src", -1, &att, NULL);
    if (rc == SQLITE_OK)
        rc = sqlite3_bind_text(att, 1, uri, -1, SQLITE_TRANSIENT);
    if (rc == SQLITE_OK)
        rc = sqlite3_step(att) == SQLITE_DONE ? SQLITE_OK : sqlite3_errcode(st->db);
    sqlite3_finalize(att);
    sqlite3_free(uri);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "attach");

    size_t total = 0, ours_before = 0;
    code = store_tx_begin(st, err);
    if (code != STORE_OK)
        goto detach;
    int64_t ours = 0;
    code = store_sql_rows(st->db,
                          "SELECT count(*) FROM merge_src.results WHERE key IN "
                          "(SELECT key FROM main.results)",
                          store_read_int64, &ours, NULL, "merge count", err);
    if (code != STORE_OK)
        goto rollback;
    ours_before = (size_t)ours;
    code = merge_check_rows(st, err);
    if (code != STORE_OK)
        goto rollback;
    code = merge_exec(st,
                      "UPDATE main.results AS r SET scene = o.scene, model_version = "
                      "o.model_version, lineage = o.lineage, status = o.status, error = o.error, "
                      "S = o.S, rho = o.rho, M = o.M, kappa_c = o.kappa_c, metrics = o.metrics, "
                      "cost = o.cost, waveform_format = o.waveform_format, waveform = o.waveform, "
                      "created = o.created, t_final = o.t_final, final_state = o.final_state, "
                      "extra = o.extra "
                      "FROM merge_src.results AS o "
                      "WHERE r.key = o.key AND r.status <> 'ok' AND o.status = 'ok'",
                      &ms->replaced, err);
    if (code != STORE_OK)
        goto rollback;
    code = merge_exec(st,
                      "INSERT INTO main.results (" RES_COLS ", waveform) SELECT " RES_COLS
                      ", waveform FROM merge_src.results WHERE key NOT IN "
                      "(SELECT key FROM main.results)",
                      &total, err);
    if (code != STORE_OK)
        goto rollback;
    ms->inserted = total;
    ms->kept = ours_before - ms->replaced;
    code = store_tx_commit(st, err);
    if (code == STORE_OK)
        goto detach;
rollback:
    store_tx_rollback(st);
    memset(ms, 0, sizeof *ms);
detach:
    rc = sqlite3_exec(st->db, "DETACH DATABASE merge_src", NULL, NULL, NULL);
    if (rc != SQLITE_OK && code == STORE_OK)
        code = store_sql_fail(st->db, err, rc, "detach");
    return code;
}

store_status store_vacuum(store *st, store_error *err)
{
    store_err_clear(err);
    if (!st)
        return store_fail(err, STORE_EINVAL, "store_vacuum: bad argument");
    int rc = sqlite3_exec(st->db, "VACUUM", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "vacuum");
    rc = sqlite3_wal_checkpoint_v2(st->db, NULL, SQLITE_CHECKPOINT_TRUNCATE, NULL, NULL);
    if (rc != SQLITE_OK)
        return store_sql_fail(st->db, err, rc, "checkpoint");
    return STORE_OK;
}

store_status store_check(store *st, store_error *err)
{
    store_err_clear(err);
    if (!st)
        return store_fail(err, STORE_EINVAL, "store_check: bad argument");
    char first[200];
    store_status code = store_pragma_text(st->db, "PRAGMA integrity_check", first, sizeof first,
                                          "integrity_check", err);
    if (code != STORE_OK)
        return code;
    if (strcmp(first, "ok") != 0)
        return store_fail(err, STORE_ESQL, first);
    return STORE_OK;
}
